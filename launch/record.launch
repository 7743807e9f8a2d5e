<launch>
  <!-- Records the topics that matter for replaying and scoring a run (issue 7, analyze_bag):
       map, scan, odometry, tf, bumper, plans, goals, commands and episode metrics.
       Bags are named <prefix>_YYYY-MM-DD-HH-MM-SS.bag (rosbag record -o), split every
       split_mb megabytes. Included by every top-level launch file with record:=true. -->
  <arg name="prefix" doc="path and name stem of the bags, e.g. runs/simple/train"/>
  <arg name="split_mb" default="1024"/>
  <arg name="extra_topics" default="" doc="more topics, space-separated"/>
  <node pkg="explore" type="record_bag" name="record" output="log"
        args="$(arg prefix) --split --size=$(arg split_mb) --lz4
              /map /scan /odom /tf /tf_static /bumper /cmd_vel /clock /ground_truth
              /explore_sim/odometer /explore_slam/pose /explore_nav/global_plan
              /explore_nav/local_plan /explore_decision/goal /explore_decision/episode
              /move_base/goal /move_base/result /move_base/status $(arg extra_topics)"/>
</launch>
