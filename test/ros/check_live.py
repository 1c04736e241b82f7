#!/usr/bin/env python3
"""Listens to a running clic_node and checks what it publishes (run with Debian's python3).

    check_live.py --out RESULT.json [--base base_link] [--odom odom] [--map map] [--lidar-frame lidar0]

Until SIGINT/SIGTERM or rospy shutdown, records /clic/odometry, /clic/window_odometry, /clic/path
tf and /clic/degeneracy, then writes a JSON summary: message counts and rates (by header stamps), how the path grew,
and how far tf odom->base disagrees with the odometry at the same stamps.
"""
import argparse
import json
import math
import signal
import sys
import time

import rospy
import tf2_ros
from nav_msgs.msg import Odometry, Path
from visualization_msgs.msg import Marker


class Recorder:
    def __init__(self, args):
        self.args = args
        self.odom, self.window, self.path_sizes, self.degeneracy = [], [], [], []
        self.buffer = tf2_ros.Buffer(cache_time=rospy.Duration(600))
        self.listener = tf2_ros.TransformListener(self.buffer)
        rospy.Subscriber("/clic/odometry", Odometry, lambda m: self.odom.append(m), queue_size=5000)
        rospy.Subscriber("/clic/window_odometry", Odometry, lambda m: self.window.append(m), queue_size=100)
        rospy.Subscriber("/clic/path", Path, lambda m: self.path_sizes.append(len(m.poses)), queue_size=100)
        rospy.Subscriber("/clic/degeneracy", Marker, lambda m: self.degeneracy.append((m.action, len(m.points))),
                         queue_size=1000)

    @staticmethod
    def rate(msgs):
        if len(msgs) < 2:
            return 0.0
        span = (msgs[-1].header.stamp - msgs[0].header.stamp).to_sec()
        return (len(msgs) - 1) / span if span > 0 else 0.0

    def tf_error(self):
        """Largest position difference between tf odom->base and the odometry (sampled)."""
        worst, checked = 0.0, 0
        for m in self.odom[::50]:
            try:
                t = self.buffer.lookup_transform(self.args.odom, self.args.base, m.header.stamp)
            except tf2_ros.TransformException:
                continue
            p, q = m.pose.pose.position, t.transform.translation
            worst = max(worst, math.dist((p.x, p.y, p.z), (q.x, q.y, q.z)))
            checked += 1
        return worst, checked

    def static_ok(self, frame):
        try:
            self.buffer.lookup_transform(self.args.base, frame, rospy.Time(0))
            self.buffer.lookup_transform(self.args.map, self.args.odom, rospy.Time(0))
            return True
        except tf2_ros.TransformException:
            return False

    def summary(self):
        worst, checked = self.tf_error()
        grew = all(b >= a for a, b in zip(self.path_sizes, self.path_sizes[1:]))
        return {"odometry": len(self.odom), "odometry_rate_hz": self.rate(self.odom),
                "window_odometry": len(self.window), "window_rate_hz": self.rate(self.window),
                "path_messages": len(self.path_sizes), "path_final_size": self.path_sizes[-1] if self.path_sizes else 0,
                "path_monotonic": grew, "tf_max_error_m": worst, "tf_checked": checked,
                "static_tf": self.static_ok(self.args.lidar_frame),
                "degeneracy_shown": sum(1 for a, n in self.degeneracy if a == Marker.ADD and n == 2),
                "degeneracy_deleted": sum(1 for a, _ in self.degeneracy if a == Marker.DELETE),
                "frames": [self.odom[-1].header.frame_id, self.odom[-1].child_frame_id] if self.odom else []}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--base", default="base_link")
    p.add_argument("--odom", default="odom")
    p.add_argument("--map", default="map")
    p.add_argument("--lidar-frame", default="lidar0")
    args = p.parse_args(rospy.myargv()[1:])
    rospy.init_node("clic_check_live", disable_signals=True)
    rec = Recorder(args)
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    while not stop and not rospy.is_shutdown():
        time.sleep(0.1)  # wall time: the sim clock stops with the bag
    with open(args.out, "w") as f:
        json.dump(rec.summary(), f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
