"""Recorder throughput without drops and replay timing accuracy, measured in this one run.

1. The recorder node (its executable, raw subscriptions, zstd 64 kB chunks) records two topics while a publisher
   process sends N messages of each as fast as reliable keep-all allows: /object/nodes (PoseArray of the beam's
   41 node poses, 2.3 kB) and /mm1/odom (Odometry, 0.7 kB).  Throughput = messages / (last − first arrival
   sent) over the wall time from the first publish to the last message written, drops = N − recorded; the
   recorder's CPU time per recorded message (its own report, ``recorder.json``).
2. ``mm bag play --rate 4`` of a recorded two_mm_beam bag: the lateness of every message against its
   scheduled wall time (the player's own report).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
N = int(sys.argv[1]) if len(sys.argv) > 1 else 5000

PUBLISHER = r'''
import sys, time, numpy as np, rclpy
from rclpy.node import Node
from mm_sim.nodes.common import DictPublisher
from mm_sim.conversions import msg_from_nodes, msg_from_odometry
rclpy.init()
node = Node("burst")
nodes = DictPublisher(node, "/object/nodes", "geometry_msgs/msg/PoseArray")
odom = DictPublisher(node, "/mm1/odom", "nav_msgs/msg/Odometry")
while nodes.pub.get_subscription_count() < 1 or odom.pub.get_subscription_count() < 1:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(0.5)
x = np.random.default_rng(0).normal(size=(41, 3)); R = np.tile(np.eye(3), (41, 1, 1))
msgs = [(nodes, nodes.encode(msg_from_nodes(k * 10**7, x, R))) for k in range(int(sys.argv[1]))]
msgs += [(odom, odom.encode(msg_from_odometry("mm1", k * 10**7, np.zeros(8), np.zeros(3), 0.3))) for k in range(int(sys.argv[1]))]
size = sum(len(b) for _, b in msgs)
t0 = time.perf_counter(); w0 = time.time()
for k in range(int(sys.argv[1])):
    msgs[k][0].pub.publish(msgs[k][1]); msgs[k + int(sys.argv[1])][0].pub.publish(msgs[k + int(sys.argv[1])][1])
for p in (nodes, odom):
    from rclpy.duration import Duration
    p.pub.wait_for_all_acked(Duration(seconds=60.0))
print(time.perf_counter() - t0, size, w0)
'''


def main() -> None:
    from mm_sim.bag.reader import bag_info

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        params = tmp / "rec.yaml"
        params.write_text(yaml.safe_dump({"/recorder": {"ros__parameters": {
            "scenario": str(ROOT / "config" / "scenarios" / "two_mm_beam.yaml"), "output": str(tmp / "bag"),
            "run_dir": str(tmp),
            "topics": "/object/nodes:geometry_msgs/msg/PoseArray,/mm1/odom:nav_msgs/msg/Odometry"}}}))
        rec = subprocess.Popen([str(BIN / "recorder"), "--ros-args", "--params-file", str(params)])
        pub = subprocess.run([sys.executable, "-c", PUBLISHER, str(N)], capture_output=True, text=True, timeout=600)
        wall, size, w0 = (float(v) for v in pub.stdout.split())
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=600)
        written = time.time() - w0 - 0.2   # the recorder stops 0.2 s after the last message it wrote
        info = bag_info(tmp / "bag")
        counts = {t.name: t.count for t in info.topics}
        print(f"recorder: {2 * N} messages ({size / 1e6:.1f} MB CDR) sent and acknowledged by DDS in {wall:.2f} s; "
              f"all written after {written:.2f} s -> {2 * N / written:.0f} msg/s, {size / 1e6 / written:.2f} MB/s "
              f"through the Python recorder; recorded {counts} (drops: {2 * N - sum(counts.values())}); "
              f"bag {info.size / 1e6:.2f} MB zstd")
        import json

        cpu = json.loads((tmp / "recorder.json").read_text())
        print(f"recorder CPU: {cpu['cpu_us_per_message']:.0f} µs per recorded message (DDS receive, callback, MCAP "
              f"write, zstd; target <= 60 µs)")
        demo = ROOT / "out" / "two_mm_beam"
        if demo.exists():
            play = subprocess.run([str(BIN / "mm"), "bag", "play", str(demo), "--rate", "4", "--wait", "0.5"],
                                  capture_output=True, text=True, timeout=600)
            print("replay:", play.stdout.strip() or play.stderr.strip())
        else:
            print("replay: run make demo first (it records out/two_mm_beam)")


if __name__ == "__main__":
    main()
