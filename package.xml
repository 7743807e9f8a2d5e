<?xml version="1.0"?>
<package format="2">
  <name>explore</name>
  <version>0.1.0</version>
  <description>
    Autonomous exploration of unknown buildings by a mobile robot: Karto-style 2D laser SLAM,
    a D3QN-PER decision module choosing goal points, A*/TEB navigation for a holonomic mecanum
    robot, and a Bullet-based simulator replacing Gazebo.
  </description>
  <maintainer email="explore@example.org">explore developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_depend>libbullet-dev</build_depend>
  <build_depend>libceres-dev</build_depend>
  <build_depend>libompl-dev</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <build_depend>yaml-cpp</build_depend>
  <build_depend>libpng-dev</build_depend>

  <depend>roscpp</depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>visualization_msgs</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>move_base_msgs</depend>
  <depend>tf2_msgs</depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>roslaunch</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
</package>
