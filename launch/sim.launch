<launch>
  <!-- The simulator alone: explore_sim, the robot model, optionally rviz and keyboard teleop.
       roslaunch explore sim.launch world:=complex rviz:=true -->
  <arg name="world" default="simple" doc="shipped world name, or use world_yaml"/>
  <arg name="world_yaml" default="$(find explore)/worlds/$(arg world).yaml"/>
  <arg name="real_time_factor" default="1.0" doc="0 = lockstep as fast as possible"/>
  <arg name="seed" default="0"/>
  <arg name="start_mode" default="" doc="'' world default | fixed | list | random"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="false" doc="bag of the topics of launch/record.launch"/>
  <arg name="bag_prefix" default="$(env HOME)/.ros/explore/sim" doc="bags: PREFIX_YYYY-MM-DD-HH-MM-SS.bag"/>
  <arg name="sim_yaml" default="$(find explore)/config/sim.yaml"/>

  <param name="/use_sim_time" value="true"/>
  <include file="$(find explore)/launch/robot.launch"/>

  <node pkg="explore" type="explore_sim" name="explore_sim" output="screen" required="true">
    <rosparam command="load" file="$(arg sim_yaml)"/>
    <param name="world" value="$(arg world_yaml)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="start_mode" value="$(arg start_mode)"/>
  </node>

  <!-- Without SLAM there is no map frame yet: view the simulator in odom. -->
  <arg name="fixed_frame" default="odom"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find explore)/config/explore.rviz -f $(arg fixed_frame)"/>
  <!-- Drive it from a second terminal: ws/devel/env.sh rosrun explore teleop -->
  <include if="$(arg record)" file="$(find explore)/launch/record.launch">
    <arg name="prefix" value="$(arg bag_prefix)"/>
  </include>
</launch>
