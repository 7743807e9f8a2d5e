<launch>
  <!-- Evaluation through the ROS graph: train.launch in eval mode (greedy, no learning, no
       checkpoint writes) with a trained checkpoint, or a baseline (policy:=frontier), for
       `episodes` episodes.
         roslaunch explore eval.launch checkpoint:=runs/simple/checkpoint.pt episodes:=20 -->
  <arg name="world" default="simple"/>
  <arg name="world_yaml" default="$(find explore)/worlds/$(arg world).yaml"/>
  <arg name="checkpoint" default="" doc="the trained checkpoint (.pt; empty: the shipped generalist, models/qmap_generalist.pt); not used by baselines"/>
  <arg name="policy" default="d3qn" doc="d3qn | frontier | nearest | random"/>
  <arg name="agent_config" default="$(find explore)/config/agent.yaml"/>
  <arg name="episodes" default="20"/>
  <arg name="seed" default="0"/>
  <arg name="start_mode" default="random" doc="'' world default | list | random"/>
  <arg name="run_dir" default="$(env HOME)/.ros/explore/eval_$(arg world)"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="false"/>
  <include file="$(find explore)/launch/train.launch">
    <arg name="mode" value="eval"/>
    <arg name="policy" value="$(arg policy)"/>
    <arg name="world_yaml" value="$(arg world_yaml)"/>
    <arg name="checkpoint" value="$(arg checkpoint)"/>
    <arg name="agent_config" value="$(arg agent_config)"/>
    <arg name="episodes" value="$(arg episodes)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="start_mode" value="$(arg start_mode)"/>
    <arg name="run_dir" value="$(arg run_dir)"/>
    <arg name="render_every" value="1"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="record" value="$(arg record)"/>
  </include>
</launch>
