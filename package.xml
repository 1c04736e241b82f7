<?xml version="1.0"?>
<package format="3">
  <name>clic</name>
  <version>0.1.0</version>
  <description>
    Continuous-time fixed-lag smoothing for LiDAR-inertial(-camera) SLAM: a reimplementation of
    Lv et al., "Continuous-Time Fixed-Lag Smoothing for LiDAR-Inertial-Camera SLAM" with a
    ROS-free core (clic_core) and a thin ROS 1 shell (clic_ros).
  </description>
  <maintainer email="maintainers@users.noreply.clic.example">clic maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>std_srvs</depend>
  <depend>tf2_ros</depend>
  <exec_depend>rviz</exec_depend>
  <depend>yaml-cpp</depend>
  <depend>libopencv-dev</depend>
  <depend>eigen</depend>
  <depend>libceres-dev</depend>

  <test_depend>gtest</test_depend>
  <test_depend>gmock</test_depend>
  <test_depend>benchmark</test_depend>
</package>
