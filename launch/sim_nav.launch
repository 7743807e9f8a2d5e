<launch>
  <!-- Simulator and navigation, with the map from our SLAM (map:=slam) or, for testing the
       navigation alone, the world itself (map:=gt: the simulator publishes the world as /map and
       the exact map->odom). Lockstep by default: the simulator waits on every scan until the
       SLAM and the navigation are done with it. Used by nav_eval and the rostests. -->
  <arg name="world" default="simple"/>
  <arg name="world_yaml" default="$(find explore)/worlds/$(arg world).yaml"/>
  <arg name="map" default="gt" doc="gt | slam"/>
  <arg name="real_time_factor" default="0.0"/>
  <arg name="seed" default="0"/>
  <arg name="hold_between_goals" default="false"
       doc="lockstep with goals from a program (the decision node): sim time stands still while it thinks, as in the in-process backend"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="false" doc="bag of the topics of launch/record.launch"/>
  <arg name="bag_prefix" default="$(env HOME)/.ros/explore/sim_nav" doc="bags: PREFIX_YYYY-MM-DD-HH-MM-SS.bag"/>
  <arg name="slam" value="$(eval map == 'slam')"/>
  <param name="/use_sim_time" value="true"/>
  <include file="$(find explore)/launch/robot.launch"/>
  <node pkg="explore" type="explore_sim" name="explore_sim" output="screen" required="true">
    <rosparam command="load" file="$(find explore)/config/sim.yaml"/>
    <param name="world" value="$(arg world_yaml)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="fake_localization" value="$(eval not slam)"/>
    <rosparam if="$(arg slam)" param="lockstep_ack_topics">[/explore_slam/scan_ack]</rosparam>
    <param name="lockstep_command_topic" value="/explore_nav/command_ack"/>
    <param name="min_scan_subscribers" value="$(eval 2 if slam else 1)"/>
    <rosparam if="$(arg slam)" param="reset_services">[/explore_slam/reset]</rosparam>
  </node>
  <include if="$(arg slam)" file="$(find explore)/launch/slam.launch"/>
  <!-- In lockstep map -> odom comes with each scan only: a timer tick at a scan's stamp before
       the scan is done would publish the old correction for that stamp (tf keeps the first). -->
  <param if="$(eval slam and real_time_factor == 0)"
         name="/explore_slam/transform_publish_period_s" value="0.0"/>
  <include file="$(find explore)/launch/nav.launch">
    <arg name="control_on_scan" value="$(eval real_time_factor == 0)"/>
    <arg name="hold_between_goals" value="$(eval arg('hold_between_goals') and real_time_factor == 0)"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find explore)/config/explore.rviz -f map"/>
  <include if="$(arg record)" file="$(find explore)/launch/record.launch">
    <arg name="prefix" value="$(arg bag_prefix)"/>
  </include>
</launch>
