<launch>
  <!-- Training through the ROS graph (thesis figure 4.10): simulator in lockstep, robot model,
       SLAM, navigation (move_base) and the decision node in train mode. The launch exits once
       `steps` decisions are done (the decision node is required); every `checkpoint_every`
       episodes and at shutdown it writes run_dir/checkpoint.pt, and resume:=true continues it.
         roslaunch explore train.launch world:=simple steps:=10000 run_dir:=runs/simple -->
  <arg name="world" default="simple" doc="shipped world name, or use world_yaml"/>
  <arg name="world_yaml" default="$(find explore)/worlds/$(arg world).yaml"/>
  <arg name="mode" default="train" doc="train | eval (greedy, no learning: use eval.launch)"/>
  <arg name="policy" default="d3qn" doc="d3qn | frontier | nearest | random (baselines: mode eval)"/>
  <arg name="reward" default="" doc="entropy | known_points; empty: config/agent.yaml's"/>
  <arg name="network" default="" doc="thesis_cnn | resnet | qmap; empty: config/agent.yaml's"/>
  <arg name="agent_config" default="$(find explore)/config/agent.yaml"/>
  <arg name="steps" default="10000" doc="decisions in total, then the launch exits"/>
  <arg name="episodes" default="0" doc="episodes in total, then the launch exits; 0 = no limit"/>
  <arg name="seed" default="0" doc="agent and simulator seed"/>
  <arg name="run_dir" default="$(env HOME)/.ros/explore/train_$(arg world)"
       doc="logs, checkpoints, TensorBoard, PNGs"/>
  <arg name="resume" default="false" doc="continue from run_dir/checkpoint.pt"/>
  <arg name="checkpoint" default="" doc="eval: the trained checkpoint"/>
  <arg name="checkpoint_every" default="50" doc="episodes between checkpoints"/>
  <arg name="render_every" default="50" doc="episodes between PNGs of the final map"/>
  <arg name="start_mode" default="" doc="'' world default | list | random start poses"/>
  <arg name="real_time_factor" default="0.0" doc="0 = lockstep, as fast as the nodes allow"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="false" doc="bag of the run in run_dir (launch/record.launch)"/>
  <arg name="backend" default="ros"
       doc="ros: the ROS graph below | core: the same C++ stack in one process (rosrun explore train)"/>
  <arg name="envs" default="2" doc="backend core: environments stepping in parallel"/>
  <arg name="ros" value="$(eval backend == 'ros')"/>

  <node unless="$(arg ros)" pkg="explore" type="train" name="train" output="screen" required="true"
        args="--backend core --mode $(arg mode) --world $(arg world_yaml) --run_dir $(arg run_dir)
              --steps $(arg steps) --episodes $(arg episodes) --seed $(arg seed) --envs $(arg envs)
              --agent_config $(arg agent_config) --checkpoint_every $(arg checkpoint_every)
              --render_every $(arg render_every) --start_mode '$(arg start_mode)'
              --resume $(arg resume) --reward '$(arg reward)' --network '$(arg network)'
              --checkpoint '$(arg checkpoint)'"/>

  <group if="$(arg ros)">
    <include file="$(find explore)/launch/sim_nav.launch">
      <arg name="world_yaml" value="$(arg world_yaml)"/>
      <arg name="map" value="slam"/>
      <arg name="real_time_factor" value="$(arg real_time_factor)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="rviz" value="$(arg rviz)"/>
      <arg name="hold_between_goals" value="true"/>
    </include>
    <node pkg="explore" type="explore_decision" name="explore_decision" output="screen"
          required="true">
      <param name="mode" value="$(arg mode)"/>
      <param name="policy" value="$(arg policy)"/>
      <param name="world" value="$(arg world_yaml)"/>
      <param name="agent_config" value="$(arg agent_config)"/>
      <param name="reward" value="$(arg reward)"/>
      <param name="network" value="$(arg network)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="steps" value="$(arg steps)"/>
      <param name="episodes" value="$(arg episodes)"/>
      <param name="run_dir" value="$(arg run_dir)"/>
      <param name="resume" value="$(arg resume)"/>
      <param name="checkpoint" value="$(arg checkpoint)"/>
      <param name="checkpoint_every" value="$(arg checkpoint_every)"/>
      <param name="render_every" value="$(arg render_every)"/>
      <param name="start_mode" value="$(arg start_mode)"/>
      <!-- explore_nav holds sim time between goals in lockstep: the pose at the held scan -->
      <param name="hold_topic" value="$(eval '/explore_nav/holding' if real_time_factor == 0 else '')"/>
    </node>
    <include if="$(arg record)" file="$(find explore)/launch/record.launch">
      <arg name="prefix" value="$(arg run_dir)/$(arg mode)"/>
    </include>
  </group>
</launch>
