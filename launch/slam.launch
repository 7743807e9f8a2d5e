<launch>
  <!-- explore_slam: /scan + tf odom->base_link in; /map, tf map->odom, ~pose, ~graph out. -->
  <arg name="slam_yaml" default="$(find explore)/config/slam.yaml"/>
  <node pkg="explore" type="explore_slam" name="explore_slam" output="screen" required="true">
    <rosparam command="load" file="$(arg slam_yaml)"/>
  </node>
</launch>
