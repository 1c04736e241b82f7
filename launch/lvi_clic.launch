<launch>
  <!-- LVI-SAM dataset, CLIC: the VLP-16, the IMU and the fisheye camera.
       roslaunch clic lvi_clic.launch bag:=/path/to/sequence.bag [rviz:=false] [out:=DIR] [rate:=1.0]
       Without bag:= the node waits for the live topics. -->
  <arg name="bag" default="" doc="bag to play with rosbag play --clock (optional)"/>
  <arg name="rviz" default="true" doc="start rviz with rviz/clic.rviz"/>
  <arg name="out" default="/tmp/clic/lvi_clic" doc="output folder: trajectory.tum, timing.json, config_used.yaml, map.pcd"/>
  <arg name="rate" default="1.0" doc="rosbag play rate"/>
  <arg name="config" default="$(find clic)/config/lvi/clic.yaml" doc="config file"/>
  <param name="use_sim_time" value="$(eval bag != '')"/>
  <node pkg="clic" type="clic_node" name="clic" output="screen" required="true">
    <param name="config_file" value="$(arg config)"/>
    <param name="out" value="$(arg out)"/>
    <param name="setup" value="clic"/>
  </node>
  <!-- When the bag ends, roslaunch stops the node, which then writes its outputs. -->
  <node if="$(eval bag != '')" pkg="rosbag" type="play" name="player" args="--clock -d 2 -r $(arg rate) $(arg bag)" required="true"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find clic)/rviz/clic.rviz"/>
</launch>
