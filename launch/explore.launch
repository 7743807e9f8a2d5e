<launch>
  <!-- Autonomous exploration on a physical robot (README "Running on a robot"). No simulator:
       the robot's driver provides /scan, /odom and tf odom -> base_link, and drives from
       /cmd_vel. Our SLAM (or an external one publishing /map and map -> odom), our navigation
       (or an external move_base), the safety layer (config/deploy.yaml) between the planner and
       the base, and the decision node in deploy mode: no resets, no ground truth, done when no
       reachable frontier is left or the known area stops growing; the map is saved in
       map_server format (run_dir/map.yaml, .pgm, .png) after every decision. -->
  <!-- Topics and frames of the robot -->
  <arg name="scan_topic" default="scan"/>
  <arg name="odom_topic" default="odom"/>
  <arg name="cmd_vel_topic" default="cmd_vel" doc="what the base driver drives from"/>
  <arg name="map_frame" default="map"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="base_frame" default="base_link"/>
  <!-- Geometry: footprint and lidar (config/robot.yaml layout); the URDF built from it -->
  <arg name="robot_yaml" default="$(find explore)/config/robot.yaml"/>
  <arg name="publish_robot_model" default="true"
       doc="robot_state_publisher with our URDF; false when the driver publishes its own tf"/>
  <!-- The exploration policy -->
  <arg name="policy" default="frontier" doc="frontier | d3qn | nearest | random"/>
  <arg name="checkpoint" default="" doc="d3qn: the trained checkpoint (.pt); empty: the shipped generalist, models/qmap_generalist.pt"/>
  <arg name="agent_config" default="$(find explore)/config/agent.yaml"/>
  <arg name="run_dir" default="$(env HOME)/.ros/explore/deploy" doc="log, map files, bags"/>
  <arg name="return_to_start" default="false" doc="drive back to the start pose when done"/>
  <arg name="episodes" default="1" doc="exploration runs, then the decision node is done"/>
  <arg name="step_limit" default="200" doc="decisions per run at most"/>
  <!-- Swapping our parts for others -->
  <arg name="external_slam" default="false"
       doc="true: another SLAM publishes /map and tf map -> odom (slam_toolbox, gmapping)"/>
  <arg name="external_move_base" default="false"
       doc="true: another move_base serves the action; remap its cmd_vel to cmd_vel_nav"/>
  <arg name="slam_yaml" default="$(find explore)/config/slam.yaml"/>
  <arg name="nav_yaml" default="$(find explore)/config/nav.yaml"/>
  <arg name="deploy_yaml" default="$(find explore)/config/deploy.yaml"/>
  <arg name="use_sim_time" default="false" doc="true against a simulator (the rostest)"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="false" doc="bag of the run: run_dir/deploy_YYYY-MM-DD-HH-MM-SS.bag"/>
  <arg name="respawn" default="true" doc="restart SLAM, navigation, safety and decision if they die"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <remap from="scan" to="$(arg scan_topic)"/>
  <remap from="odom" to="$(arg odom_topic)"/>

  <group if="$(arg publish_robot_model)">
    <include file="$(find explore)/launch/robot.launch">
      <arg name="robot_yaml" value="$(arg robot_yaml)"/>
    </include>
  </group>
  <group unless="$(arg publish_robot_model)">
    <rosparam command="load" file="$(arg robot_yaml)" ns="robot"/>
  </group>

  <node unless="$(arg external_slam)" pkg="explore" type="explore_slam" name="explore_slam"
        output="screen" respawn="$(arg respawn)" respawn_delay="1">
    <rosparam command="load" file="$(arg slam_yaml)"/>
    <param name="frames/map" value="$(arg map_frame)"/>
    <param name="frames/odom" value="$(arg odom_frame)"/>
    <param name="frames/base" value="$(arg base_frame)"/>
  </node>

  <node unless="$(arg external_move_base)" pkg="explore" type="explore_nav" name="explore_nav"
        output="screen" respawn="$(arg respawn)" respawn_delay="1">
    <rosparam command="load" file="$(arg nav_yaml)"/>
    <param name="frames/map" value="$(arg map_frame)"/>
    <param name="frames/base" value="$(arg base_frame)"/>
    <remap from="cmd_vel" to="cmd_vel_nav"/>
  </node>

  <node pkg="explore" type="explore_safety" name="explore_safety" output="screen"
        respawn="$(arg respawn)" respawn_delay="1">
    <rosparam command="load" file="$(arg deploy_yaml)"/>
    <param name="frames/odom" value="$(arg odom_frame)"/>
    <param name="frames/base" value="$(arg base_frame)"/>
    <remap from="cmd_vel_in" to="cmd_vel_nav"/>
    <remap from="cmd_vel" to="$(arg cmd_vel_topic)"/>
  </node>

  <node pkg="explore" type="explore_decision" name="explore_decision" output="screen"
        respawn="$(arg respawn)" respawn_delay="2">
    <param name="mode" value="deploy"/>
    <param name="policy" value="$(arg policy)"/>
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="agent_config" value="$(arg agent_config)"/>
    <param name="run_dir" value="$(arg run_dir)"/>
    <param name="episodes" value="$(arg episodes)"/>
    <param name="return_to_start" value="$(arg return_to_start)"/>
    <param name="reset_services" value="false"/>
    <param name="stay_when_done" value="$(arg respawn)"/>
    <param name="step_limit" value="$(arg step_limit)"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find explore)/config/explore.rviz -f $(arg map_frame)"/>
  <include if="$(arg record)" file="$(find explore)/launch/record.launch">
    <arg name="prefix" value="$(arg run_dir)/deploy"/>
  </include>
</launch>
