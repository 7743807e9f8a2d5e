<launch>
  <!-- explore_nav: costmap, A* and TEB behind the move_base action. Expects /map, /scan, /odom,
       tf map->odom->base_link and the /robot parameters (launch/robot.launch). -->
  <arg name="nav_yaml" default="$(find explore)/config/nav.yaml"/>
  <arg name="control_on_scan" default="false" doc="lockstep: one control cycle per scan"/>
  <arg name="hold_between_goals" default="false"
       doc="lockstep: sim time stands still between a goal's result (plus hold_after_result_s) and the next goal"/>
  <node pkg="explore" type="explore_nav" name="explore_nav" output="screen" required="true">
    <rosparam command="load" file="$(arg nav_yaml)"/>
    <param name="control_on_scan" value="$(arg control_on_scan)"/>
    <param name="hold_between_goals" value="$(arg hold_between_goals)"/>
    <remap from="sim_reset" to="/explore_sim/reset"/>
  </node>
</launch>
