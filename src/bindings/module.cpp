// explore._core: the ROS-free C++ core for Python (environments, tools, tests).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "explore/grid/grid_map.hpp"
#include "explore/grid/world.hpp"
#include "explore/sim/box_ray_caster.hpp"
#include "explore/sim/simulator.hpp"

namespace py = pybind11;
using namespace explore;  // NOLINT: a .cpp translation unit, never included

namespace explore {
void BindNav(py::module_& m);
void BindSlam(py::module_& m);
void BindEnv(py::module_& m);
}  // namespace explore

namespace {

py::array_t<int8_t> CellsArray(const grid::GridMap& m) {
  py::array_t<int8_t> a({m.height, m.width});
  std::copy(m.cells.begin(), m.cells.end(), a.mutable_data());
  return a;
}

grid::GridMap MapFromArray(py::array_t<int8_t, py::array::c_style> cells, double resolution_m,
                           double origin_x_m, double origin_y_m) {
  if (cells.ndim() != 2) throw std::invalid_argument("cells must be a 2D int8 array (rows = y)");
  grid::GridMap m;
  m.height = static_cast<int>(cells.shape(0));
  m.width = static_cast<int>(cells.shape(1));
  m.resolution_m = resolution_m;
  m.origin_x_m = origin_x_m;
  m.origin_y_m = origin_y_m;
  m.cells.assign(cells.data(), cells.data() + cells.size());
  return m;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "explore C++ core: worlds, simulator (and, later, SLAM and planners)";

  py::class_<Pose2>(m, "Pose2")
      .def(py::init<double, double, double>(), py::arg("x") = 0.0, py::arg("y") = 0.0,
           py::arg("yaw") = 0.0)
      .def_readwrite("x", &Pose2::x)
      .def_readwrite("y", &Pose2::y)
      .def_readwrite("yaw", &Pose2::yaw)
      .def("__repr__", [](const Pose2& p) {
        return "Pose2(x=" + std::to_string(p.x) + ", y=" + std::to_string(p.y) +
               ", yaw=" + std::to_string(p.yaw) + ")";
      });
  m.def("compose", &Compose, py::arg("a"), py::arg("b"), "a ∘ b: b given in the frame of a");
  m.def("between", &Between, py::arg("a"), py::arg("b"), "a^-1 ∘ b: b in the frame of a");

  py::class_<Twist2>(m, "Twist2")
      .def(py::init<double, double, double>(), py::arg("vx") = 0.0, py::arg("vy") = 0.0,
           py::arg("wz") = 0.0)
      .def_readwrite("vx", &Twist2::vx)
      .def_readwrite("vy", &Twist2::vy)
      .def_readwrite("wz", &Twist2::wz);
  py::class_<Box2>(m, "Box2")
      .def(py::init<double, double, double, double>(), py::arg("min_x"), py::arg("min_y"),
           py::arg("max_x"), py::arg("max_y"))
      .def_readwrite("min_x", &Box2::min_x)
      .def_readwrite("min_y", &Box2::min_y)
      .def_readwrite("max_x", &Box2::max_x)
      .def_readwrite("max_y", &Box2::max_y);

  py::class_<grid::GridMap>(m, "GridMap")
      .def(py::init(&MapFromArray), py::arg("cells"), py::arg("resolution_m"),
           py::arg("origin_x_m") = 0.0, py::arg("origin_y_m") = 0.0)
      .def_readonly("width", &grid::GridMap::width)
      .def_readonly("height", &grid::GridMap::height)
      .def_readonly("resolution_m", &grid::GridMap::resolution_m)
      .def_readonly("origin_x_m", &grid::GridMap::origin_x_m)
      .def_readonly("origin_y_m", &grid::GridMap::origin_y_m)
      .def_property_readonly("cells", &CellsArray, "int8 array [height, width], row 0 = min y")
      .def("count_free", &grid::GridMap::CountFree);
  m.def("merge_blocking_cells", &grid::MergeBlockingCells, py::arg("map"),
        py::arg("unknown_blocks") = true);

  py::register_exception<grid::WorldError>(m, "WorldError", PyExc_ValueError);
  py::class_<grid::World>(m, "World")
      .def_readonly("yaml_path", &grid::World::yaml_path)
      .def_readonly("image_path", &grid::World::image_path)
      .def_readonly("map", &grid::World::map)
      .def_readonly("start_poses", &grid::World::start_poses)
      .def_readonly("start_region", &grid::World::start_region)
      .def_readonly("completion_ratio", &grid::World::completion_ratio)
      .def_readonly("step_limit", &grid::World::step_limit);
  m.def("load_world", &grid::LoadWorld, py::arg("yaml_path"),
        "Loads and validates a world YAML; raises WorldError naming the file and problem.");
  m.def("make_world", &grid::MakeWorld, py::arg("map"), py::arg("start_poses") = std::vector<Pose2>{},
        py::arg("name") = "<memory>");

  py::class_<sim::BoxRayCaster>(m, "BoxRayCaster")
      .def(py::init<std::vector<Box2>, double>(), py::arg("boxes"), py::arg("bin_size_m") = 0.5)
      .def("cast", &sim::BoxRayCaster::Cast, py::arg("ox"), py::arg("oy"), py::arg("dx"),
           py::arg("dy"), py::arg("max_range_m"))
      .def(
          "cast_fan",
          [](const sim::BoxRayCaster& c, double ox, double oy, double yaw, double angle_min,
             double angle_increment, int n, double max_range_m) {
            py::array_t<float> out(n);
            {
              py::gil_scoped_release release;
              c.CastFan(ox, oy, yaw, angle_min, angle_increment, n, max_range_m,
                        out.mutable_data());
            }
            return out;
          },
          py::arg("ox"), py::arg("oy"), py::arg("yaw"), py::arg("angle_min"),
          py::arg("angle_increment"), py::arg("n"), py::arg("max_range_m"))
      .def(
          "cast_many",
          [](const sim::BoxRayCaster& c, py::array_t<double, py::array::c_style> rays,
             double max_range_m) {
            if (rays.ndim() != 2 || rays.shape(1) != 4) {
              throw std::invalid_argument("rays must be an (N, 4) float64 array of ox, oy, dx, dy");
            }
            const auto n = rays.shape(0);
            py::array_t<double> out(n);
            const double* r = rays.data();
            double* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              for (py::ssize_t i = 0; i < n; ++i) {
                o[i] = c.Cast(r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3], max_range_m);
              }
            }
            return out;
          },
          py::arg("rays").noconvert(), py::arg("max_range_m"))
      .def("distance_to_nearest", &sim::BoxRayCaster::DistanceToNearest)
      .def_property_readonly("boxes", &sim::BoxRayCaster::boxes);

  py::class_<sim::FootprintOptions>(m, "FootprintOptions")
      .def(py::init<>())
      .def_readwrite("length_m", &sim::FootprintOptions::length_m)
      .def_readwrite("width_m", &sim::FootprintOptions::width_m)
      .def_readwrite("bumper_offset_m", &sim::FootprintOptions::bumper_offset_m)
      .def_readwrite("bumper_width_m", &sim::FootprintOptions::bumper_width_m)
      .def("hull_length_m", &sim::FootprintOptions::hull_length_m)
      .def("hull_width_m", &sim::FootprintOptions::hull_width_m);
  py::class_<sim::LidarOptions>(m, "LidarOptions")
      .def(py::init<>())
      .def_readwrite("mount_x_m", &sim::LidarOptions::mount_x_m)
      .def_readwrite("mount_y_m", &sim::LidarOptions::mount_y_m)
      .def_readwrite("mount_z_m", &sim::LidarOptions::mount_z_m)
      .def_readwrite("mount_yaw_rad", &sim::LidarOptions::mount_yaw_rad)
      .def_readwrite("num_beams", &sim::LidarOptions::num_beams)
      .def_readwrite("fov_rad", &sim::LidarOptions::fov_rad)
      .def_readwrite("min_range_m", &sim::LidarOptions::min_range_m)
      .def_readwrite("max_range_m", &sim::LidarOptions::max_range_m)
      .def_readwrite("rate_hz", &sim::LidarOptions::rate_hz)
      .def_readwrite("range_noise_stddev_m", &sim::LidarOptions::range_noise_stddev_m)
      .def("angle_min", &sim::LidarOptions::angle_min)
      .def("angle_increment", &sim::LidarOptions::angle_increment);
  py::class_<sim::RobotModel>(m, "RobotModel")
      .def(py::init<>())
      .def_readwrite("footprint", &sim::RobotModel::footprint)
      .def_readwrite("lidar", &sim::RobotModel::lidar);
  py::class_<sim::MotionOptions>(m, "MotionOptions")
      .def(py::init<>())
      .def_readwrite("max_vel_x_mps", &sim::MotionOptions::max_vel_x_mps)
      .def_readwrite("max_vel_y_mps", &sim::MotionOptions::max_vel_y_mps)
      .def_readwrite("max_vel_theta_radps", &sim::MotionOptions::max_vel_theta_radps)
      .def_readwrite("acc_lim_x_mps2", &sim::MotionOptions::acc_lim_x_mps2)
      .def_readwrite("acc_lim_y_mps2", &sim::MotionOptions::acc_lim_y_mps2)
      .def_readwrite("acc_lim_theta_radps2", &sim::MotionOptions::acc_lim_theta_radps2)
      .def_readwrite("cmd_timeout_s", &sim::MotionOptions::cmd_timeout_s);
  py::class_<sim::OdometryNoiseOptions>(m, "OdometryNoiseOptions")
      .def(py::init<>())
      .def_readwrite("trans_stddev_per_m", &sim::OdometryNoiseOptions::trans_stddev_per_m)
      .def_readwrite("rot_stddev_per_rad", &sim::OdometryNoiseOptions::rot_stddev_per_rad)
      .def_readwrite("rot_stddev_per_m", &sim::OdometryNoiseOptions::rot_stddev_per_m);
  py::class_<sim::SimulatorOptions>(m, "SimulatorOptions")
      .def(py::init<>())
      .def_readwrite("robot", &sim::SimulatorOptions::robot)
      .def_readwrite("motion", &sim::SimulatorOptions::motion)
      .def_readwrite("odometry", &sim::SimulatorOptions::odometry)
      .def_readwrite("physics_rate_hz", &sim::SimulatorOptions::physics_rate_hz)
      .def_readwrite("bin_size_m", &sim::SimulatorOptions::bin_size_m)
      .def_readwrite("start_clearance_m", &sim::SimulatorOptions::start_clearance_m)
      .def_readwrite("unknown_is_obstacle", &sim::SimulatorOptions::unknown_is_obstacle)
      .def_readwrite("seed", &sim::SimulatorOptions::seed);

  py::enum_<sim::StartMode>(m, "StartMode")
      .value("WORLD_DEFAULT", sim::StartMode::kWorldDefault)
      .value("FIXED", sim::StartMode::kFixed)
      .value("LIST", sim::StartMode::kList)
      .value("RANDOM", sim::StartMode::kRandom);
  py::register_exception<sim::ResetError>(m, "ResetError", PyExc_ValueError);

  py::class_<sim::BumperState>(m, "BumperState")
      .def_readonly("front", &sim::BumperState::front)
      .def_readonly("rear", &sim::BumperState::rear)
      .def("any", &sim::BumperState::any);

  py::class_<sim::Simulator>(m, "Simulator")
      .def(py::init<grid::World, sim::SimulatorOptions>(), py::arg("world"), py::arg("options"))
      .def("load_world", &sim::Simulator::LoadWorld, py::arg("world"))
      .def("reset", &sim::Simulator::Reset, py::arg("mode") = sim::StartMode::kWorldDefault,
           py::arg("pose") = Pose2{}, py::arg("seed") = -1)
      .def("set_command", &sim::Simulator::SetCommand, py::arg("cmd"))
      .def("step", &sim::Simulator::Step, "One physics step; True when a scan was taken.")
      .def(
          "run",
          [](sim::Simulator& s, int64_t steps) {
            py::gil_scoped_release release;
            int64_t scans = 0;
            for (int64_t i = 0; i < steps; ++i) scans += s.Step();
            return scans;
          },
          py::arg("steps"), "Runs physics steps with the GIL released; returns scans taken.")
      .def("step_to_next_scan", &sim::Simulator::StepToNextScan,
           py::call_guard<py::gil_scoped_release>())
      .def("pose_is_free", &sim::Simulator::PoseIsFree, py::arg("pose"), py::arg("margin_m") = 0.0)
      .def_property_readonly("time_s", &sim::Simulator::time_s)
      .def_property_readonly("dt_s", &sim::Simulator::dt_s)
      .def_property_readonly("tick", &sim::Simulator::tick)
      .def_property_readonly("steps_per_scan", &sim::Simulator::steps_per_scan)
      // Copies, not views: a Python variable holding the pose must not move with the robot.
      .def_property_readonly("ground_truth", [](const sim::Simulator& s) { return s.ground_truth(); })
      .def_property_readonly("odom_pose", [](const sim::Simulator& s) { return s.odom_pose(); })
      .def_property_readonly("velocity", [](const sim::Simulator& s) { return s.velocity(); })
      .def_property_readonly("bumper", [](const sim::Simulator& s) { return s.bumper(); })
      .def_property_readonly("collision_count", &sim::Simulator::collision_count)
      .def_property_readonly("distance_travelled_m", &sim::Simulator::distance_travelled_m)
      .def_property_readonly("rotation_travelled_rad", &sim::Simulator::rotation_travelled_rad)
      .def_property_readonly("world", &sim::Simulator::world)
      .def_property_readonly("scan_stamp_s",
                             [](const sim::Simulator& s) { return s.last_scan().stamp_s; })
      .def_property_readonly("scan_ranges", [](const sim::Simulator& s) {
        const auto& r = s.last_scan().ranges_m;
        py::array_t<float> a(static_cast<py::ssize_t>(r.size()));
        std::copy(r.begin(), r.end(), a.mutable_data());
        return a;
      });

  explore::BindNav(m);
  explore::BindSlam(m);
  explore::BindEnv(m);
}
