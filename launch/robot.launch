<launch>
  <!-- The robot model: config/robot.yaml into /robot (read by every node) and the URDF built
       from the same file, published by robot_state_publisher as static frames. -->
  <arg name="robot_yaml" default="$(find explore)/config/robot.yaml"/>
  <rosparam command="load" file="$(arg robot_yaml)" ns="robot"/>
  <param name="robot_description"
         command="xacro $(find explore)/urdf/explore_robot.urdf.xacro robot_yaml:=$(arg robot_yaml)"/>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
    <param name="publish_frequency" value="10.0"/>
  </node>
</launch>
