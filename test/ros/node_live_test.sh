#!/usr/bin/env bash
# clic_node live: its own roscore, a short simulated bag played with --clock, a listener checking
# the odometry rate, the path and tf, the saved trajectory against clic_offline on the same bag,
# and Ctrl-C in the middle of a run leaving readable trajectory.tum and map.pcd.
# Usage: node_live_test.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -u
src=$1 build=$2 work=$3
fail() { echo "FAIL: $*"; cleanup; exit 1; }
pids=()
cleanup() { for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done; sleep 1; for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; }
trap cleanup EXIT
export CLIC_BUILD_DIR="$build"
set --
source "$src/scripts/env.sh"
rm -rf "$work" && mkdir -p "$work"
port=$((11500 + RANDOM % 3000))
export ROS_MASTER_URI=http://localhost:$port ROS_HOME="$work/ros_home"
roscore -p "$port" > "$work/roscore.log" 2>&1 & pids+=($!)
for i in $(seq 50); do rosparam list > /dev/null 2>&1 && break; sleep 0.2; done
rosparam list > /dev/null 2>&1 || fail "roscore did not start"
rosparam set /use_sim_time true
bash "$src/scripts/simulate" --layout viral --scene hall --motion drone --duration 10 --no-camera --seed 2 \
  --out "$work/seq" > "$work/sim.log" 2>&1 || fail "simulate"
node="$build/devel/lib/clic/clic_node" cfg="$src/config/viral/clio.yaml" bag="$work/seq/sequence.bag"
"$build/devel/lib/clic/clic_offline" --config "$cfg" --bag "$bag" --out "$work/offline" --quiet > "$work/offline.log" 2>&1 \
  || fail "clic_offline"

# 1. A whole run: rates, path, tf, and the same trajectory as offline.
"$node" __name:=clic _config_file:="$cfg" _out:="$work/live" > "$work/node.log" 2>&1 & node_pid=$!; pids+=($node_pid)
/usr/bin/python3 "$src/test/ros/check_live.py" --out "$work/check.json" > "$work/check.log" 2>&1 & check_pid=$!; pids+=($check_pid)
sleep 2
rosbag play --clock -d 1 -q "$bag" > "$work/play.log" 2>&1 || fail "rosbag play"
sleep 1
kill -INT $check_pid $node_pid
wait $node_pid $check_pid
cat "$work/check.json"
/usr/bin/python3 - "$work/check.json" "$work/offline/timing.json" <<'PY' || fail "live checks"
import json, sys
c = json.load(open(sys.argv[1]))
# The drone stands on the floor first: its LiDAR degenerate along the vertical (clic_offline's
# timing.json: one span of 17 windows, 0.62-2.66 s). A line for each such window, deleted after.
t = json.load(open(sys.argv[2]))
spans, windows = len(t["degenerate_spans"]), t["degenerate_windows"]
checks = {
  "~degeneracy: a line in each of the %d degenerate windows offline, deleted after its %d span(s)" % (windows, spans):
      spans > 0 and c["degeneracy_shown"] == windows and c["degeneracy_deleted"] in (spans - 1, spans),
  "IMU-rate odometry (385 Hz)": 370 < c["odometry_rate_hz"] < 400,
  "window odometry (1 / 0.12 s = 8.33 Hz)": 8.0 < c["window_rate_hz"] < 8.7,
  "the path grows": c["path_monotonic"] and c["path_final_size"] > 80,
  "tf odom->base_link equals the odometry": c["tf_checked"] > 20 and c["tf_max_error_m"] < 1e-6,
  "static tf base_link->lidar0 and map->odom": c["static_tf"],
  "REP-105 frames": c["frames"] == ["odom", "base_link"],
}
bad = [k for k, ok in checks.items() if not ok]
print("\n".join(("ok   " if ok else "FAIL ") + k for k, ok in checks.items()))
sys.exit(1 if bad else 0)
PY
for f in trajectory.tum timing.json config_used.yaml map.pcd; do [ -s "$work/live/$f" ] || fail "live: missing $f"; done
diff_m=$(bash "$src/scripts/evaluate" "$work/live/trajectory.tum" "$work/offline/trajectory.tum" --align none | awk '/translation max/ {print $3}')
echo "live vs offline: max difference $diff_m m"
# Measured: 0.0000 m (the same code path; only a dropped message could change it). Bound 2 mm.
awk -v d="$diff_m" 'BEGIN { exit !(d != "" && d < 0.002) }' || fail "live and offline trajectories differ by $diff_m m"

# 2. Ctrl-C in the middle of the bag: every output is written and readable.
"$node" __name:=clic _config_file:="$cfg" _out:="$work/interrupted" > "$work/node2.log" 2>&1 & node_pid=$!; pids+=($node_pid)
sleep 2
rosbag play --clock -d 1 -q -u 5 "$bag" > "$work/play2.log" 2>&1
kill -INT $node_pid
wait $node_pid || fail "the node did not exit cleanly on SIGINT: $(tail -3 "$work/node2.log")"
/usr/bin/python3 - "$work/interrupted" <<'PY' || fail "outputs after Ctrl-C"
import json, struct, sys
d = sys.argv[1]
rows = [l.split() for l in open(d + "/trajectory.tum") if not l.startswith("#")]
assert len(rows) > 200 and all(len(r) == 8 for r in rows), "trajectory.tum: %d rows" % len(rows)
[float(x) for r in rows for x in r]
head = open(d + "/map.pcd", "rb").read().split(b"DATA binary\n")
n = int([l for l in head[0].split(b"\n") if l.startswith(b"POINTS")][0].split()[1])
assert n > 1000 and len(head[1]) == 12 * n, "map.pcd: %d points, %d bytes" % (n, len(head[1]))
json.load(open(d + "/timing.json"))
print("after Ctrl-C: trajectory.tum %d poses, map.pcd %d points, timing.json readable" % (len(rows), n))
PY
# 3. A bag played again (time goes back): a new segment, trajectory_2.tum, and the path starts over
# in it. The second pass plays 4 s, the first 6 s, so a path that kept the first pass would end later.
"$node" __name:=clic _config_file:="$cfg" _out:="$work/looped" > "$work/node3.log" 2>&1 & node_pid=$!; pids+=($node_pid)
sleep 2
rosbag play --clock -d 1 -q -u 6 "$bag" > "$work/play3.log" 2>&1 || fail "rosbag play (first pass)"
rosbag play --clock -q -u 4 "$bag" >> "$work/play3.log" 2>&1 || fail "rosbag play (second pass)"
sleep 1
/usr/bin/python3 - "$work/path3.json" <<'PY' || fail "no latched path after the second pass"
import json, sys
import rospy
from nav_msgs.msg import Path
rospy.init_node("path_check", anonymous=True, disable_signals=True)
m = rospy.wait_for_message("/clic/path", Path, timeout=10)
json.dump({"size": len(m.poses), "first": m.poses[0].header.stamp.to_sec() if m.poses else 0,
           "last": m.poses[-1].header.stamp.to_sec() if m.poses else 0}, open(sys.argv[1], "w"))
PY
kill -INT $node_pid
wait $node_pid || fail "the node did not exit cleanly after the looped bag: $(tail -3 "$work/node3.log")"
cat "$work/path3.json"; echo
/usr/bin/python3 - "$work/looped" "$work/path3.json" <<'PY' || fail "looped bag: $(grep -m3 -i 'reset\|back in time' "$work/node3.log")"
import json, os, sys
d, path = sys.argv[1], json.load(open(sys.argv[2]))
def tum(name):
    lines = open(d + "/" + name).read().splitlines()
    return [l for l in lines if l.startswith("#")], [float(l.split()[0]) for l in lines if l and not l.startswith("#")]
c1, t1 = tum("trajectory.tum")
c2, t2 = tum("trajectory_2.tum")
checks = {
  "trajectory.tum: the first pass, then a reset line naming trajectory_2.tum":
      len(t1) > 400 and any("reset" in c and "trajectory_2.tum" in c for c in c1),
  "trajectory_2.tum: the second pass (4 s), increasing": len(t2) > 250 and all(b > a for a, b in zip(t2, t2[1:])),
  "map.pcd and map_2.pcd": all(os.path.getsize(d + "/" + f) > 1000 for f in ("map.pcd", "map_2.pcd")),
  # (~path holds the final poses, ~1.2 s behind the newest window: ~2.6 s of the second pass's 4 s
  # against ~4.6 s of the first's 6 s)
  "the path is of the second pass only": path["size"] > 10 and t2[0] - 0.2 <= path["first"] and path["last"] <= t2[-1] + 0.2
      and path["last"] < t1[-1] - 1.0,
}
print("\n".join(("ok   " if ok else "FAIL ") + k for k, ok in checks.items()))
sys.exit(0 if all(checks.values()) else 1)
PY

# 4. CLIC: a short bag with the camera (raw Image, viral layout); the node publishes the landmarks
# and the tracked image with the features drawn.
bash "$src/scripts/simulate" --layout viral --scene hall --motion drone --duration 6 --seed 6 \
  --out "$work/seq_cam" > "$work/sim_cam.log" 2>&1 || fail "simulate with the camera"
"$node" __name:=clic _config_file:="$src/config/viral/clic.yaml" _setup:=clic _out:="$work/live_clic" \
  > "$work/node_clic.log" 2>&1 & node_pid=$!; pids+=($node_pid)
/usr/bin/python3 - "$work/visual.json" > "$work/visual.log" 2>&1 <<'PY' & check_pid=$!; pids+=($check_pid)
import json, signal, sys
import rospy
from sensor_msgs.msg import Image, PointCloud2
seen = {"landmarks": 0, "landmark_points": 0, "tracked": 0, "encoding": "", "size": [0, 0], "frames": set()}
def on_landmarks(m):
    seen["landmarks"] += 1
    seen["landmark_points"] = max(seen["landmark_points"], m.width * m.height)
    seen["frames"].add(m.header.frame_id)
def on_image(m):
    seen["tracked"] += 1
    seen["encoding"], seen["size"] = m.encoding, [m.width, m.height]
rospy.init_node("visual_check", disable_signals=True)
rospy.Subscriber("/clic/landmarks", PointCloud2, on_landmarks)
rospy.Subscriber("/clic/tracked_image", Image, on_image)
def done(*_):
    seen["frames"] = sorted(seen["frames"])
    json.dump(seen, open(sys.argv[1], "w"))
    sys.exit(0)
signal.signal(signal.SIGINT, done)
signal.pause()
PY
sleep 2
rosbag play --clock -d 1 -q "$work/seq_cam/sequence.bag" > "$work/play_cam.log" 2>&1 || fail "rosbag play (camera)"
sleep 1
kill -INT $check_pid $node_pid
wait $node_pid $check_pid
cat "$work/visual.json"; echo
/usr/bin/python3 - "$work/visual.json" <<'PY' || fail "visual topics: $(tail -3 "$work/node_clic.log")"
import json, sys
c = json.load(open(sys.argv[1]))
# 6 s of 10 Hz images: about 40 after the initialization; landmarks once the drone has moved.
checks = {"tracked images (bgr8, 752x480)": c["tracked"] > 30 and c["encoding"] == "bgr8" and c["size"] == [752, 480],
          "landmark clouds in odom": c["landmarks"] > 10 and c["landmark_points"] > 20 and c["frames"] == ["odom"]}
print("\n".join(("ok   " if ok else "FAIL ") + k for k, ok in checks.items()))
sys.exit(0 if all(checks.values()) else 1)
PY
echo "clic_node live test passed"
