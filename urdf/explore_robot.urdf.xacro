<?xml version="1.0"?>
<!-- The thesis's omnidirectional mecanum robot (thesis 4.2.3, figures 4.5-4.9).
     Every dimension comes from config/robot.yaml, the one source shared with the simulator,
     the SLAM and the planners:  xacro explore_robot.urdf.xacro robot_yaml:=PATH/robot.yaml
     Wheel joints are fixed: the simulator moves the base holonomically and does not spin them. -->
<robot name="explore_robot" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="robot_yaml" default="../config/robot.yaml"/>
  <xacro:property name="cfg" value="${xacro.load_yaml('$(arg robot_yaml)')}"/>
  <xacro:property name="fp" value="${cfg['footprint']}"/>
  <xacro:property name="lidar" value="${cfg['lidar']}"/>
  <xacro:property name="wheel" value="${cfg['wheels']}"/>
  <xacro:property name="body_height" value="0.05"/>
  <xacro:property name="bumper_depth" value="0.01"/>

  <material name="body"><color rgba="0.15 0.35 0.75 1"/></material>
  <material name="wheel"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="bumper"><color rgba="0.9 0.6 0.1 1"/></material>
  <material name="lidar"><color rgba="0.2 0.2 0.2 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 ${wheel['radius_m'] + body_height / 2}"/>
      <geometry><box size="${fp['length_m']} ${fp['width_m']} ${body_height}"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 ${wheel['radius_m'] + body_height / 2}"/>
      <geometry><box size="${fp['length_m']} ${fp['width_m']} ${body_height}"/></geometry>
    </collision>
  </link>

  <xacro:macro name="mecanum_wheel" params="name sx sy">
    <link name="${name}_wheel_link">
      <visual>
        <origin rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="${wheel['radius_m']}" length="${wheel['width_m']}"/></geometry>
        <material name="wheel"/>
      </visual>
    </link>
    <joint name="${name}_wheel_joint" type="fixed">
      <parent link="base_link"/>
      <child link="${name}_wheel_link"/>
      <origin xyz="${sx * wheel['x_offset_m']} ${sy * wheel['y_offset_m']} ${wheel['radius_m']}"/>
    </joint>
  </xacro:macro>
  <xacro:mecanum_wheel name="front_left" sx="1" sy="1"/>
  <xacro:mecanum_wheel name="front_right" sx="1" sy="-1"/>
  <xacro:mecanum_wheel name="rear_left" sx="-1" sy="1"/>
  <xacro:mecanum_wheel name="rear_right" sx="-1" sy="-1"/>

  <xacro:macro name="bumper" params="name sx">
    <link name="${name}_bumper_link">
      <visual>
        <geometry><box size="${bumper_depth} ${fp['bumper_width_m']} 0.02"/></geometry>
        <material name="bumper"/>
      </visual>
      <collision>
        <geometry><box size="${bumper_depth} ${fp['bumper_width_m']} 0.02"/></geometry>
      </collision>
    </link>
    <joint name="${name}_bumper_joint" type="fixed">
      <parent link="base_link"/>
      <child link="${name}_bumper_link"/>
      <origin xyz="${sx * (fp['bumper_offset_m'] - bumper_depth / 2)} 0 ${wheel['radius_m']}"/>
    </joint>
  </xacro:macro>
  <xacro:bumper name="front" sx="1"/>
  <xacro:bumper name="rear" sx="-1"/>

  <link name="laser_link">
    <visual>
      <origin xyz="0 0 -0.01"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="lidar"/>
    </visual>
  </link>
  <joint name="laser_joint" type="fixed">
    <parent link="base_link"/>
    <child link="laser_link"/>
    <origin xyz="${lidar['mount_x_m']} ${lidar['mount_y_m']} ${lidar['mount_z_m']}"
            rpy="0 0 ${lidar['mount_yaw_rad']}"/>
  </joint>
</robot>
