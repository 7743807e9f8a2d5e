// explore._core bindings of the in-process backend (src/env) and the navigator it shares with
// explore_nav. Reset and navigate release the GIL for the whole call, so environments on
// several Python threads step in parallel.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "explore/env/explore_env.hpp"
#include "explore/nav/navigator.hpp"

namespace py = pybind11;

namespace explore {

void BindEnv(py::module_& m) {
  using env::ExploreEnv;
  using env::ExploreEnvOptions;
  using nav::NavigatorOptions;

  py::class_<NavigatorOptions>(m, "NavigatorOptions")
      .def(py::init<>())
      .def_readwrite("costmap", &NavigatorOptions::costmap)
      .def_readwrite("astar", &NavigatorOptions::astar)
      .def_readwrite("teb", &NavigatorOptions::teb)
      .def_readwrite("smoother", &NavigatorOptions::smoother)
      .def_readwrite("ompl", &NavigatorOptions::ompl)
      .def_readwrite("global_planner", &NavigatorOptions::global_planner)
      .def_readwrite("replan_period_s", &NavigatorOptions::replan_period_s)
      .def_readwrite("stuck_timeout_s", &NavigatorOptions::stuck_timeout_s)
      .def_readwrite("stuck_min_progress_m", &NavigatorOptions::stuck_min_progress_m)
      .def_readwrite("oscillation_timeout_s", &NavigatorOptions::oscillation_timeout_s)
      .def_readwrite("detour_factor", &NavigatorOptions::detour_factor)
      .def_readwrite("detour_slack_m", &NavigatorOptions::detour_slack_m)
      .def_readwrite("oscillation_distance_m", &NavigatorOptions::oscillation_distance_m)
      .def_readwrite("goal_timeout_s", &NavigatorOptions::goal_timeout_s)
      .def_readwrite("collision_abort_s", &NavigatorOptions::collision_abort_s)
      .def_readwrite("escape_speed_mps", &NavigatorOptions::escape_speed_mps)
      .def_readwrite("bump_backoff_m", &NavigatorOptions::bump_backoff_m)
      .def_readwrite("abort_on_bumper", &NavigatorOptions::abort_on_bumper)
      .def_readwrite("use_scan_obstacles", &NavigatorOptions::use_scan_obstacles)
      .def_readwrite("obstacle_range_m", &NavigatorOptions::obstacle_range_m)
      .def_readwrite("goal_beyond_map_m", &NavigatorOptions::goal_beyond_map_m)
      .def_readwrite("explored_goal_radius_m", &NavigatorOptions::explored_goal_radius_m)
      .def_readwrite("contact_memory_s", &NavigatorOptions::contact_memory_s);

  py::class_<ExploreEnvOptions>(m, "ExploreEnvOptions")
      .def(py::init<>())
      .def_readwrite("sim", &ExploreEnvOptions::sim)
      .def_readwrite("slam", &ExploreEnvOptions::slam)
      .def_readwrite("nav", &ExploreEnvOptions::nav)
      .def_readwrite("map_update_interval_s", &ExploreEnvOptions::map_update_interval_s)
      .def_readwrite("map_resolution_m", &ExploreEnvOptions::map_resolution_m)
      .def_readwrite("goal_timeout_s", &ExploreEnvOptions::goal_timeout_s)
      .def_readwrite("map_wait_s", &ExploreEnvOptions::map_wait_s)
      .def_readwrite("map_latency_s", &ExploreEnvOptions::map_latency_s);

  py::class_<env::NavOutcome>(m, "NavOutcome")
      .def_readonly("status", &env::NavOutcome::status)
      .def_readonly("reason", &env::NavOutcome::reason)
      .def_readonly("length_m", &env::NavOutcome::length_m)
      .def_readonly("rotation_rad", &env::NavOutcome::rotation_rad)
      .def_readonly("duration_s", &env::NavOutcome::duration_s)
      .def_property_readonly("trajectory", [](const env::NavOutcome& o) {
        py::array_t<double> a({static_cast<py::ssize_t>(o.trajectory.size()), py::ssize_t{2}});
        double* d = a.mutable_data();
        for (size_t i = 0; i < o.trajectory.size(); ++i) {
          d[2 * i] = o.trajectory[i].x();
          d[2 * i + 1] = o.trajectory[i].y();
        }
        return a;
      }, "float64 [N, 2]: the robot in the map frame at each scan, metres");

  py::class_<env::EnvStats>(m, "EnvStats")
      .def_readonly("scans", &env::EnvStats::scans)
      .def_readonly("control_cycles", &env::EnvStats::control_cycles)
      .def_readonly("maps", &env::EnvStats::maps)
      .def_readonly("goals", &env::EnvStats::goals)
      .def_readonly("physics_s", &env::EnvStats::physics_s)
      .def_readonly("slam_s", &env::EnvStats::slam_s)
      .def_readonly("slam_max_s", &env::EnvStats::slam_max_s)
      .def_readonly("map_s", &env::EnvStats::map_s)
      .def_readonly("scan_layer_s", &env::EnvStats::scan_layer_s)
      .def_readonly("control_s", &env::EnvStats::control_s);

  py::class_<ExploreEnv>(m, "ExploreEnv",
                         "Simulator + SLAM + navigator stepped in-process (explore/env)")
      .def(py::init<grid::World, ExploreEnvOptions>(), py::arg("world"), py::arg("options"))
      .def("reset", &ExploreEnv::Reset, py::arg("mode") = sim::StartMode::kWorldDefault,
           py::arg("pose") = Pose2{}, py::arg("seed") = -1,
           py::call_guard<py::gil_scoped_release>(),
           "new episode; returns the ground-truth start pose (world frame)")
      .def("navigate", &ExploreEnv::Navigate, py::arg("goal"),
           py::call_guard<py::gil_scoped_release>(), "drive to goal (map frame) until it ends")
      .def_property_readonly("map", &ExploreEnv::map, py::return_value_policy::copy)
      .def_property_readonly("pose", &ExploreEnv::pose, "map -> base_link")
      .def_property_readonly("time_s", &ExploreEnv::time_s)
      .def_property_readonly("ground_truth",
                             [](const ExploreEnv& e) { return e.simulator().ground_truth(); })
      .def_property_readonly("distance_travelled_m", [](const ExploreEnv& e) {
        return e.simulator().distance_travelled_m();
      })
      .def_property_readonly("collision_count",
                             [](const ExploreEnv& e) { return e.simulator().collision_count(); })
      .def_property_readonly("stats", &ExploreEnv::stats, py::return_value_policy::copy)
      .def_property_readonly(
          "slam_stats", [](const ExploreEnv& e) { return e.slam().stats(); },
          "the SLAM's counters (keyframes, loop closures and rejections, fallbacks)")
      .def_property_readonly("options", &ExploreEnv::options, py::return_value_policy::copy);
}

}  // namespace explore
