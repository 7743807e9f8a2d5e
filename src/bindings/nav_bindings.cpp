// explore._core bindings of the navigation core (src/nav).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "explore/nav/astar_planner.hpp"
#include "explore/nav/costmap.hpp"
#include "explore/nav/ompl_planner.hpp"
#include "explore/nav/path_smoother.hpp"
#include "explore/nav/teb/teb_planner.hpp"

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
      .def_readwrite("unknown_cost", &CostmapOptions::unknown_cost)
      .def_readwrite("unknown_padding_m", &CostmapOptions::unknown_padding_m);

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
      .def_readwrite("goal_clearance_m", &AStarOptions::goal_clearance_m)
      .def_readwrite("goal_clearance_radius_m", &AStarOptions::goal_clearance_radius_m)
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
           py::arg("goal"), py::call_guard<py::gil_scoped_release>())
      .def(
          "costs_from",
          [](AStarPlanner& planner, const Costmap& costmap, const Eigen::Vector2i& start) {
            std::vector<float> costs;
            {
              py::gil_scoped_release release;
              costs = planner.CostsFrom(costmap, start);
            }
            py::array_t<float> a({costmap.height(), costmap.width()});
            std::copy(costs.begin(), costs.end(), a.mutable_data());
            return a;
          },
          py::arg("costmap"), py::arg("start"),
          "float32 [height, width]: Dijkstra costs from a map cell (x, y), cell lengths; inf "
          "where unreachable");

  py::class_<nav::OmplOptions>(m, "OmplOptions")
      .def(py::init<>())
      .def_readwrite("time_budget_s", &nav::OmplOptions::time_budget_s)
      .def_readwrite("range_m", &nav::OmplOptions::range_m)
      .def_readwrite("check_resolution_m", &nav::OmplOptions::check_resolution_m)
      .def_readwrite("max_cost", &nav::OmplOptions::max_cost)
      .def_readwrite("seed", &nav::OmplOptions::seed);
  m.def("plan_with_ompl", &nav::PlanWithOmpl, py::arg("costmap"), py::arg("start_m"),
        py::arg("goal_m"), py::arg("options") = nav::OmplOptions{},
        py::call_guard<py::gil_scoped_release>());

  py::class_<nav::PathSmootherOptions>(m, "PathSmootherOptions")
      .def(py::init<>())
      .def_readwrite("resample_step_m", &nav::PathSmootherOptions::resample_step_m);
  m.def("smooth_path", &nav::SmoothPath, py::arg("costmap"), py::arg("cells"),
        py::arg("options") = nav::PathSmootherOptions{});

  using nav::teb::TebOptions;
  py::class_<TebOptions> teb_options(m, "TebOptions");
  teb_options.def(py::init<>());
#define EXPLORE_TEB_FIELD(name) teb_options.def_readwrite(#name, &TebOptions::name)
  EXPLORE_TEB_FIELD(holonomic);
  EXPLORE_TEB_FIELD(max_vel_x_mps);
  EXPLORE_TEB_FIELD(max_vel_x_backwards_mps);
  EXPLORE_TEB_FIELD(max_vel_y_mps);
  EXPLORE_TEB_FIELD(max_speed_mps);
  EXPLORE_TEB_FIELD(max_vel_theta_radps);
  EXPLORE_TEB_FIELD(acc_lim_x_mps2);
  EXPLORE_TEB_FIELD(acc_lim_y_mps2);
  EXPLORE_TEB_FIELD(acc_lim_theta_radps2);
  EXPLORE_TEB_FIELD(dt_ref_s);
  EXPLORE_TEB_FIELD(dt_hysteresis_s);
  EXPLORE_TEB_FIELD(min_samples);
  EXPLORE_TEB_FIELD(max_samples);
  EXPLORE_TEB_FIELD(horizon_m);
  EXPLORE_TEB_FIELD(progress_window_m);
  EXPLORE_TEB_FIELD(footprint_circle_offset_m);
  EXPLORE_TEB_FIELD(footprint_circle_radius_m);
  EXPLORE_TEB_FIELD(min_obstacle_dist_m);
  EXPLORE_TEB_FIELD(inflation_dist_m);
  EXPLORE_TEB_FIELD(weight_path);
  EXPLORE_TEB_FIELD(weight_obstacle);
  EXPLORE_TEB_FIELD(weight_inflation);
  EXPLORE_TEB_FIELD(weight_velocity);
  EXPLORE_TEB_FIELD(weight_acceleration);
  EXPLORE_TEB_FIELD(weight_time);
  EXPLORE_TEB_FIELD(weight_kinematics_nh);
  EXPLORE_TEB_FIELD(weight_kinematics_forward);
  EXPLORE_TEB_FIELD(penalty_epsilon);
  EXPLORE_TEB_FIELD(max_iterations);
  EXPLORE_TEB_FIELD(time_budget_s);
  EXPLORE_TEB_FIELD(collision_check_poses);
  EXPLORE_TEB_FIELD(control_lookahead_s);
  EXPLORE_TEB_FIELD(xy_goal_tolerance_m);
  EXPLORE_TEB_FIELD(yaw_goal_tolerance_rad);
  EXPLORE_TEB_FIELD(goal_max_speed_mps);
#undef EXPLORE_TEB_FIELD

  using nav::teb::TebPlanner;
  using nav::teb::TebResult;
  using nav::teb::TebStatus;
  py::enum_<TebStatus>(m, "TebStatus")
      .value("OK", TebStatus::kOk)
      .value("GOAL_REACHED", TebStatus::kGoalReached)
      .value("COLLISION_AHEAD", TebStatus::kCollisionAhead)
      .value("NO_PATH", TebStatus::kNoPath);
  py::class_<TebResult>(m, "TebResult")
      .def_readonly("status", &TebResult::status)
      .def_readonly("cmd", &TebResult::cmd)
      .def_readonly("solve_ms", &TebResult::solve_ms)
      .def_readonly("iterations", &TebResult::iterations)
      .def_readonly("final_cost", &TebResult::final_cost);
  py::class_<TebPlanner>(m, "TebPlanner")
      .def(py::init<TebOptions>(), py::arg("options") = TebOptions{})
      .def(
          "plan",
          [](TebPlanner& teb, const Costmap& costmap, const Pose2& robot, const Twist2& velocity,
             const std::vector<Eigen::Vector2d>& path, const Pose2& goal) {
            py::gil_scoped_release release;
            const nav::teb::DistanceField field(costmap.distance_field().data(), costmap.width(),
                                                costmap.height(), costmap.resolution_m(),
                                                costmap.origin_x_m(), costmap.origin_y_m());
            return teb.Plan(robot, velocity, path, goal, field);
          },
          py::arg("costmap"), py::arg("robot"), py::arg("velocity"), py::arg("path"),
          py::arg("goal"))
      .def("reset", &TebPlanner::Reset)
      .def_property_readonly("band_poses", [](const TebPlanner& t) { return t.band().poses; });
}

}  // namespace explore
