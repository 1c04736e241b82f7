#!/usr/bin/env bash
# The boundary check must fail on a leak and pass on a clean tree. Usage: ..._selftest.sh CHECK_SCRIPT
set -u
check=${1:?usage: check_ros_includes_selftest.sh CHECK_SCRIPT}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/include/clic/spline" "$tmp/include/clic/ros" "$tmp/src/ros" "$tmp/src/nodes" "$tmp/src/core"
echo '#include <ros/ros.h>' > "$tmp/src/ros/ok.cpp"
echo '#include <sensor_msgs/Imu.h>' > "$tmp/include/clic/ros/ok.h"
echo '#include "rosbag/bag.h"' > "$tmp/src/nodes/ok.cpp"
echo '#include <Eigen/Core>' > "$tmp/src/core/clean.cpp"
bash "$check" "$tmp" >/dev/null || { echo "FAIL: clean tree rejected"; exit 1; }
for leak in '#include <ros/ros.h>' '  #  include "sensor_msgs/PointCloud2.h"' '#include <tf2_ros/buffer.h>' \
            '#include "clic/ros/rosconsole_sink.h"'; do
  echo "$leak" > "$tmp/include/clic/spline/leak.h"
  if bash "$check" "$tmp" >/dev/null; then echo "FAIL: leak not detected: $leak"; exit 1; fi
done
rm "$tmp/include/clic/spline/leak.h"
echo '#include <nav_msgs/Odometry.h>' > "$tmp/src/core/leak.cpp"
if bash "$check" "$tmp" >/dev/null; then echo "FAIL: leak in src/core not detected"; exit 1; fi
echo "boundary check detects leaks and accepts the shell"
