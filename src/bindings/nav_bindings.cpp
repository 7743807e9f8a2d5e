// explore._core bindings of the navigation core (src/nav).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "explore/nav/astar_planner.hpp"
#include "explore/nav/costmap.hpp"

namespace py = pybind11;

namespace explore {

void BindNav(py::module_& m) {
  using nav::AStarOptions;
  using nav::AStarPlanner;
  using nav::Costmap;
  using nav::CostmapOptions;
  using nav::PlanResult;
  using nav::PlanStatus;

  py::class_<CostmapOptions>(m, "CostmapOptions")
      .def(py::init<>())
      .def_readwrite("inscribed_radius_m", &CostmapOptions::inscribed_radius_m)
      .def_readwrite("inflation_radius_m", &CostmapOptions::inflation_radius_m)
      .def_readwrite("cost_scaling_factor", &CostmapOptions::cost_scaling_factor)
      .def_readwrite("occupied_threshold", &CostmapOptions::occupied_threshold)
      .def_readwrite("unknown_is_traversable", &CostmapOptions::unknown_is_traversable)
      .def_readwrite("unknown_cost", &CostmapOptions::unknown_cost);

  py::class_<Costmap>(m, "Costmap")
      .def(py::init<CostmapOptions>(), py::arg("options") = CostmapOptions{})
      .def("set_map", &Costmap::SetMap, py::arg("map"))
      .def("set_scan_obstacles", &Costmap::SetScanObstacles, py::arg("points_m"))
      .def_property_readonly("width", &Costmap::width)
      .def_property_readonly("height", &Costmap::height)
      .def_property_readonly("resolution_m", &Costmap::resolution_m)
      .def("cost", &Costmap::cost)
      .def("distance_m", &Costmap::distance_m)
      .def("traversable", &Costmap::Traversable)
      .def_property_readonly("costs", [](const Costmap& c) {
        py::array_t<uint8_t> a({c.height(), c.width()});
        auto v = a.mutable_unchecked<2>();
        for (int y = 0; y < c.height(); ++y)
          for (int x = 0; x < c.width(); ++x) v(y, x) = c.cost(x, y);
        return a;
      });

  py::enum_<PlanStatus>(m, "PlanStatus")
      .value("SUCCESS", PlanStatus::kSuccess)
      .value("START_OUT_OF_MAP", PlanStatus::kStartOutOfMap)
      .value("GOAL_OUT_OF_MAP", PlanStatus::kGoalOutOfMap)
      .value("START_BLOCKED", PlanStatus::kStartBlocked)
      .value("GOAL_BLOCKED", PlanStatus::kGoalBlocked)
      .value("NO_PATH", PlanStatus::kNoPath)
      .value("TIMED_OUT", PlanStatus::kTimedOut);

  py::class_<AStarOptions>(m, "AStarOptions")
      .def(py::init<>())
      .def_readwrite("cost_factor", &AStarOptions::cost_factor)
      .def_readwrite("start_escape_radius_m", &AStarOptions::start_escape_radius_m)
      .def_readwrite("goal_tolerance_m", &AStarOptions::goal_tolerance_m)
      .def_readwrite("max_expansions", &AStarOptions::max_expansions)
      .def_readwrite("time_budget_s", &AStarOptions::time_budget_s);

  py::class_<PlanResult>(m, "PlanResult")
      .def_readonly("status", &PlanResult::status)
      .def_readonly("cells", &PlanResult::cells)
      .def_readonly("path_m", &PlanResult::path_m)
      .def_readonly("cost", &PlanResult::cost)
      .def_readonly("length_m", &PlanResult::length_m)
      .def_readonly("start_moved", &PlanResult::start_moved)
      .def_readonly("goal_moved", &PlanResult::goal_moved)
      .def_readonly("expansions", &PlanResult::expansions)
      .def("ok", &PlanResult::ok);

  py::class_<AStarPlanner>(m, "AStarPlanner")
      .def(py::init<AStarOptions>(), py::arg("options") = AStarOptions{})
      .def("plan", &AStarPlanner::Plan, py::arg("costmap"), py::arg("start_m"), py::arg("goal_m"),
           py::call_guard<py::gil_scoped_release>())
      .def("plan_cells", &AStarPlanner::PlanCells, py::arg("costmap"), py::arg("start"),
           py::arg("goal"), py::call_guard<py::gil_scoped_release>());
}

}  // namespace explore
