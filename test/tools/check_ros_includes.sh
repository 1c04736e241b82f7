#!/usr/bin/env bash
# Fails if a ROS header is included outside the ROS shell. Allowed places: include/clic/ros,
# src/ros, src/nodes (and test/ros for the ROS tests). Usage: check_ros_includes.sh SOURCE_DIR
set -u
root=${1:?usage: check_ros_includes.sh SOURCE_DIR}
cd "$root" || exit 2
# Headers of roscpp, rosbag, tf, message packages and ROS glue libraries.
pattern='^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"](ros|rosbag|roslib|rosconsole|message_filters|tf|tf2_ros|tf2_eigen|tf2_msgs|tf2_geometry_msgs|std_msgs|std_srvs|sensor_msgs|nav_msgs|geometry_msgs|visualization_msgs|rosgraph_msgs|cv_bridge|image_transport|pcl_conversions|pcl_ros|pcl_msgs|clic/ros)/'
leaks=$(grep -rnE "$pattern" --include='*.h' --include='*.hpp' --include='*.cpp' --include='*.cc' \
          include src test 2>/dev/null \
        | grep -vE '^(include/clic/ros|src/ros|src/nodes|test/ros)/')
if [ -n "$leaks" ]; then
  echo "ROS headers included outside include/clic/ros, src/ros, src/nodes, test/ros:"
  echo "$leaks"
  exit 1
fi
n=$(find include src test -type f \( -name '*.h' -o -name '*.cpp' \) 2>/dev/null | wc -l)
echo "ROS include boundary holds ($n files checked)"
