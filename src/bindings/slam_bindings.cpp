// explore._core SLAM bindings: option structs, the Slam class and its graph.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <stdexcept>
#include <vector>

#include "explore/slam/slam.hpp"

namespace py = pybind11;
using explore::Pose2;
using namespace explore::slam;  // NOLINT: a .cpp translation unit, never included

namespace {

py::array_t<double> PosesArray(const std::vector<Pose2>& poses) {
  py::array_t<double> a({static_cast<py::ssize_t>(poses.size()), py::ssize_t{3}});
  double* d = a.mutable_data();
  for (size_t i = 0; i < poses.size(); ++i) {
    d[3 * i] = poses[i].x;
    d[3 * i + 1] = poses[i].y;
    d[3 * i + 2] = poses[i].yaw;
  }
  return a;
}

py::array_t<float> PointsArray(const std::vector<Eigen::Vector2f>& points) {
  py::array_t<float> a({static_cast<py::ssize_t>(points.size()), py::ssize_t{2}});
  float* d = a.mutable_data();
  for (size_t i = 0; i < points.size(); ++i) {
    d[2 * i] = points[i].x();
    d[2 * i + 1] = points[i].y();
  }
  return a;
}

std::vector<Eigen::Vector2f> PointsFromArray(const py::array_t<float, py::array::c_style>& a) {
  if (a.ndim() != 2 || a.shape(1) != 2) throw std::invalid_argument("points must be float32 [N, 2]");
  std::vector<Eigen::Vector2f> out(a.shape(0));
  const float* d = a.data();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = Eigen::Vector2f(d[2 * i], d[2 * i + 1]);
  return out;
}

std::vector<float> RangesFromArray(const py::array_t<float, py::array::c_style>& a) {
  if (a.ndim() != 1) throw std::invalid_argument("ranges must be a 1D float32 array");
  return std::vector<float>(a.data(), a.data() + a.shape(0));
}

Pose2 PoseFromRow(const double* r) { return {r[0], r[1], r[2]}; }

}  // namespace

namespace explore {

void BindSlam(py::module_& m) {
  py::module_ s = m.def_submodule("slam", "Karto-style graph SLAM (explore::slam)");

  py::class_<ScanPreprocessOptions>(s, "ScanPreprocessOptions")
      .def(py::init<>())
      .def_readwrite("min_range_m", &ScanPreprocessOptions::min_range_m)
      .def_readwrite("max_range_m", &ScanPreprocessOptions::max_range_m)
      .def_readwrite("miss_range_m", &ScanPreprocessOptions::miss_range_m)
      .def_readwrite("decimation", &ScanPreprocessOptions::decimation);

  py::class_<KeyframeSelectorOptions>(s, "KeyframeSelectorOptions")
      .def(py::init<>())
      .def_readwrite("min_travel_distance_m", &KeyframeSelectorOptions::min_travel_distance_m)
      .def_readwrite("min_travel_heading_rad", &KeyframeSelectorOptions::min_travel_heading_rad);

  using MO = CorrelativeScanMatcherOptions;
  py::class_<MO>(s, "CorrelativeScanMatcherOptions")
      .def(py::init<>())
      .def_readwrite("search_window_m", &MO::search_window_m)
      .def_readwrite("search_angle_rad", &MO::search_angle_rad)
      .def_readwrite("resolution_m", &MO::resolution_m)
      .def_readwrite("coarse_factor", &MO::coarse_factor)
      .def_readwrite("coarse_angle_step_rad", &MO::coarse_angle_step_rad)
      .def_readwrite("fine_angle_step_rad", &MO::fine_angle_step_rad)
      .def_readwrite("smear_sigma_m", &MO::smear_sigma_m)
      .def_readwrite("coarse_point_spacing_m", &MO::coarse_point_spacing_m)
      .def_readwrite("fine_point_spacing_m", &MO::fine_point_spacing_m)
      .def_readwrite("num_coarse_candidates", &MO::num_coarse_candidates)
      .def_readwrite("distance_penalty_gain", &MO::distance_penalty_gain)
      .def_readwrite("distance_variance_penalty_m2", &MO::distance_variance_penalty_m2)
      .def_readwrite("min_distance_penalty", &MO::min_distance_penalty)
      .def_readwrite("angle_penalty_gain", &MO::angle_penalty_gain)
      .def_readwrite("angle_variance_penalty_rad2", &MO::angle_variance_penalty_rad2)
      .def_readwrite("min_angle_penalty", &MO::min_angle_penalty)
      .def_readwrite("covariance_response_drop", &MO::covariance_response_drop)
      .def_readwrite("unconstrained_spread_fraction", &MO::unconstrained_spread_fraction)
      .def_readwrite("min_position_variance_m2", &MO::min_position_variance_m2)
      .def_readwrite("min_yaw_variance_rad2", &MO::min_yaw_variance_rad2)
      .def_readwrite("refine", &MO::refine)
      .def_readwrite("refine_translation_weight", &MO::refine_translation_weight)
      .def_readwrite("refine_rotation_weight", &MO::refine_rotation_weight)
      .def_readwrite("refine_max_iterations", &MO::refine_max_iterations)
      .def_readwrite("refine_step_tolerance", &MO::refine_step_tolerance)
      .def_readwrite("refine_point_spacing_m", &MO::refine_point_spacing_m)
      .def_readwrite("branch_and_bound", &MO::branch_and_bound);
  s.def("default_loop_matcher_options", &DefaultLoopMatcherOptions);
  s.def("default_tracking_matcher_options", &DefaultTrackingMatcherOptions);

  py::class_<PoseGraphOptions>(s, "PoseGraphOptions")
      .def(py::init<>())
      .def_readwrite("max_iterations", &PoseGraphOptions::max_iterations)
      .def_readwrite("loop_huber_scale", &PoseGraphOptions::loop_huber_scale)
      .def_readwrite("function_tolerance", &PoseGraphOptions::function_tolerance);

  py::class_<OccupancyMapperOptions>(s, "OccupancyMapperOptions")
      .def(py::init<>())
      .def_readwrite("hit_log_odds", &OccupancyMapperOptions::hit_log_odds)
      .def_readwrite("miss_log_odds", &OccupancyMapperOptions::miss_log_odds)
      .def_readwrite("min_log_odds", &OccupancyMapperOptions::min_log_odds)
      .def_readwrite("max_log_odds", &OccupancyMapperOptions::max_log_odds)
      .def_readwrite("free_log_odds_threshold", &OccupancyMapperOptions::free_log_odds_threshold)
      .def_readwrite("padding_m", &OccupancyMapperOptions::padding_m);

  py::class_<SlamOptions>(s, "SlamOptions")
      .def(py::init<>())
      .def_readwrite("scan", &SlamOptions::scan)
      .def_readwrite("keyframes", &SlamOptions::keyframes)
      .def_readwrite("sequential_matcher", &SlamOptions::sequential_matcher)
      .def_readwrite("loop_matcher", &SlamOptions::loop_matcher)
      .def_readwrite("tracking_matcher", &SlamOptions::tracking_matcher)
      .def_readwrite("pose_graph", &SlamOptions::pose_graph)
      .def_readwrite("mapper", &SlamOptions::mapper)
      .def_readwrite("sensor_pose", &SlamOptions::sensor_pose)
      .def_readwrite("min_scan_points", &SlamOptions::min_scan_points)
      .def_readwrite("scan_buffer_distance_m", &SlamOptions::scan_buffer_distance_m)
      .def_readwrite("scan_buffer_size", &SlamOptions::scan_buffer_size)
      .def_readwrite("scan_buffer_slack_keyframes", &SlamOptions::scan_buffer_slack_keyframes)
      .def_readwrite("scan_buffer_margin_m", &SlamOptions::scan_buffer_margin_m)
      .def_readwrite("track_scans", &SlamOptions::track_scans)
      .def_readwrite("min_tracking_response", &SlamOptions::min_tracking_response)
      .def_readwrite("min_sequential_response", &SlamOptions::min_sequential_response)
      .def_readwrite("sequential_narrow_first", &SlamOptions::sequential_narrow_first)
      .def_readwrite("odometry_translation_stddev_m", &SlamOptions::odometry_translation_stddev_m)
      .def_readwrite("odometry_rotation_stddev_rad", &SlamOptions::odometry_rotation_stddev_rad)
      .def_readwrite("link_near_chains", &SlamOptions::link_near_chains)
      .def_readwrite("link_max_distance_m", &SlamOptions::link_max_distance_m)
      .def_readwrite("link_min_response", &SlamOptions::link_min_response)
      .def_readwrite("link_min_chain_size", &SlamOptions::link_min_chain_size)
      .def_readwrite("link_max_chains", &SlamOptions::link_max_chains)
      .def_readwrite("link_optimize_min_correction_m", &SlamOptions::link_optimize_min_correction_m)
      .def_readwrite("close_loops", &SlamOptions::close_loops)
      .def_readwrite("loop_search_max_distance_m", &SlamOptions::loop_search_max_distance_m)
      .def_readwrite("loop_min_chain_size", &SlamOptions::loop_min_chain_size)
      .def_readwrite("loop_min_response_coarse", &SlamOptions::loop_min_response_coarse)
      .def_readwrite("loop_max_position_stddev_coarse_m",
                     &SlamOptions::loop_max_position_stddev_coarse_m)
      .def_readwrite("loop_min_response_fine", &SlamOptions::loop_min_response_fine)
      .def_readwrite("loop_max_mahalanobis", &SlamOptions::loop_max_mahalanobis);

  py::class_<SlamStats>(s, "SlamStats")
      .def_readonly("scans", &SlamStats::scans)
      .def_readonly("skipped_scans", &SlamStats::skipped_scans)
      .def_readonly("keyframes", &SlamStats::keyframes)
      .def_readonly("odometry_fallbacks", &SlamStats::odometry_fallbacks)
      .def_readonly("wide_sequential_matches", &SlamStats::wide_sequential_matches)
      .def_readonly("tracked_scans", &SlamStats::tracked_scans)
      .def_readonly("tracking_fallbacks", &SlamStats::tracking_fallbacks)
      .def_readonly("near_chain_links", &SlamStats::near_chain_links)
      .def_readonly("loop_closures", &SlamStats::loop_closures)
      .def_readonly("loop_attempts", &SlamStats::loop_attempts)
      .def_readonly("loop_rejections", &SlamStats::loop_rejections)
      .def_readonly("optimizations", &SlamStats::optimizations)
      .def_readonly("near_chain_attempts", &SlamStats::near_chain_attempts)
      .def_readonly("last_response", &SlamStats::last_response)
      .def_readonly("tracking_s", &SlamStats::tracking_s)
      .def_readonly("sequential_s", &SlamStats::sequential_s)
      .def_readonly("near_chain_s", &SlamStats::near_chain_s)
      .def_readonly("loop_s", &SlamStats::loop_s)
      .def_readonly("optimize_s", &SlamStats::optimize_s)
      .def_readonly("local_map_s", &SlamStats::local_map_s)
      .def_readonly("local_map_builds", &SlamStats::local_map_builds);

  py::class_<ScanReference>(s, "ScanReference")
      .def_readonly("keyframe", &ScanReference::keyframe)
      .def_readonly("relative", &ScanReference::relative);

  py::class_<MatchResult>(s, "MatchResult")
      .def_readonly("pose", &MatchResult::pose)
      .def_readonly("response", &MatchResult::response)
      .def_readonly("covariance", &MatchResult::covariance)
      .def_readonly("coarse_covariance", &MatchResult::coarse_covariance);

  py::class_<CorrelativeScanMatcher>(s, "CorrelativeScanMatcher")
      .def(py::init<const CorrelativeScanMatcherOptions&>(), py::arg("options"))
      .def(
          "match",
          [](const CorrelativeScanMatcher& matcher,
             const py::array_t<float, py::array::c_style>& map_points,
             const py::array_t<float, py::array::c_style>& scan_points, const Pose2& guess,
             bool penalize) {
            const auto map = PointsFromArray(map_points);
            const auto scan = PointsFromArray(scan_points);
            py::gil_scoped_release release;
            return matcher.Match(map, scan, guess, penalize);
          },
          py::arg("map_points").noconvert(), py::arg("scan_points").noconvert(),
          py::arg("guess"), py::arg("penalize") = true,
          "Pose of scan_points [N,2] (robot frame) on map_points [M,2] (world), float32, metres");

  py::enum_<EdgeType>(s, "EdgeType")
      .value("SEQUENTIAL", EdgeType::kSequential)
      .value("NEAR_CHAIN", EdgeType::kNearChain)
      .value("LOOP_CLOSURE", EdgeType::kLoopClosure);

  py::class_<Slam>(s, "Slam")
      .def(py::init<const SlamOptions&>(), py::arg("options") = SlamOptions{})
      .def(
          "add_scan",
          [](Slam& slam, double stamp_s, const Pose2& odom,
             const py::array_t<float, py::array::c_style>& ranges, double angle_min_rad,
             double angle_increment_rad, double range_min_m, double range_max_m) {
            const std::vector<float> r = RangesFromArray(ranges);
            py::gil_scoped_release release;
            return slam.AddScan(stamp_s, odom, r, angle_min_rad, angle_increment_rad,
                                range_min_m, range_max_m);
          },
          py::arg("stamp_s"), py::arg("odom_pose"), py::arg("ranges_m").noconvert(),
          py::arg("angle_min_rad"), py::arg("angle_increment_rad"), py::arg("range_min_m"),
          py::arg("range_max_m"), "One scan with odom->base at its stamp; True for a keyframe")
      .def(
          "add_scans",
          [](Slam& slam, const py::array_t<double, py::array::c_style>& stamps_s,
             const py::array_t<double, py::array::c_style>& odom_poses,
             const py::array_t<float, py::array::c_style>& ranges, double angle_min_rad,
             double angle_increment_rad, double range_min_m, double range_max_m) {
            if (ranges.ndim() != 2 || odom_poses.ndim() != 2 || odom_poses.shape(1) != 3 ||
                stamps_s.ndim() != 1 || stamps_s.shape(0) != ranges.shape(0) ||
                odom_poses.shape(0) != ranges.shape(0)) {
              throw std::invalid_argument(
                  "add_scans: stamps_s [N], odom_poses [N,3] float64, ranges_m [N,B] float32");
            }
            const py::ssize_t n = ranges.shape(0), beams = ranges.shape(1);
            py::array_t<bool> keyframe(n);
            py::array_t<int> reference(n);
            py::array_t<double> relative({n, py::ssize_t{3}});
            bool* kf = keyframe.mutable_data();
            int* ref = reference.mutable_data();
            double* rel = relative.mutable_data();
            const double* st = stamps_s.data();
            const double* od = odom_poses.data();
            const float* rg = ranges.data();
            {
              py::gil_scoped_release release;
              std::vector<float> r(beams);
              for (py::ssize_t i = 0; i < n; ++i) {
                std::memcpy(r.data(), rg + i * beams, sizeof(float) * beams);
                kf[i] = slam.AddScan(st[i], PoseFromRow(od + 3 * i), r, angle_min_rad,
                                     angle_increment_rad, range_min_m, range_max_m);
                const ScanReference sr = slam.LastScanReference();
                ref[i] = sr.keyframe;
                rel[3 * i] = sr.relative.x;
                rel[3 * i + 1] = sr.relative.y;
                rel[3 * i + 2] = sr.relative.yaw;
              }
            }
            return py::make_tuple(keyframe, reference, relative);
          },
          py::arg("stamps_s").noconvert(), py::arg("odom_poses").noconvert(),
          py::arg("ranges_m").noconvert(), py::arg("angle_min_rad"),
          py::arg("angle_increment_rad"), py::arg("range_min_m"), py::arg("range_max_m"),
          "Many scans of one geometry at once (GIL released); returns (keyframe flags [N], "
          "reference keyframe [N], pose relative to it [N,3]), see last_scan_reference")
      .def("reset", &Slam::Reset)
      .def("map_to_odom", &Slam::MapToOdom)
      .def("current_pose", &Slam::CurrentPose)
      .def("last_scan_reference", &Slam::LastScanReference)
      .def("keyframe_poses", [](const Slam& slam) { return PosesArray(slam.KeyframePoses()); },
           "Optimised keyframe poses [K,3] (x, y, yaw), map frame")
      .def("keyframe_odom_poses",
           [](const Slam& slam) {
             std::vector<Pose2> p;
             for (const Keyframe& k : slam.keyframes()) p.push_back(k.odom_pose);
             return PosesArray(p);
           })
      .def("keyframe_stamps",
           [](const Slam& slam) {
             std::vector<double> t;
             for (const Keyframe& k : slam.keyframes()) t.push_back(k.stamp_s);
             return py::array_t<double>(t.size(), t.data());
           })
      .def("keyframe_points",
           [](const Slam& slam, int i) {
             if (i < 0 || i >= static_cast<int>(slam.keyframes().size())) {
               throw py::index_error("no such keyframe");
             }
             return PointsArray(slam.keyframes()[i].scan.points_m);
           },
           py::arg("index"), "Hit points of keyframe index [N,2], robot frame")
      .def("graph_edges",
           [](const Slam& slam) {
             py::list out;
             for (const PoseGraphEdge& e : slam.graph().edges()) {
               out.append(py::make_tuple(e.from, e.to, e.type));
             }
             return out;
           },
           "(from, to, EdgeType) of every pose-graph edge")
      .def_property_readonly("stats", &Slam::stats)
      .def_property_readonly("options", &Slam::options)
      .def(
          "build_map",
          [](const Slam& slam, double resolution_m) {
            py::gil_scoped_release release;
            return slam.BuildMap(resolution_m);
          },
          py::arg("resolution_m") = 0.05, "Occupancy grid of the optimised keyframes");
}

}  // namespace explore
