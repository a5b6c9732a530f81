"""``mm topic list|echo|hz`` and ``mm bag play``: what ros2cli would give, on rclpy alone.

Errors (topic not found, a bad bag) are one line, exit status 2 (the CLI prints ``mm: error: …``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from mm_dynamics.errors import ConfigError

from .common import LOCKSTEP_QOS, message_class


def _to_plain(msg):
    """An rclpy message as nested dicts and lists (for YAML)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: _to_plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or hasattr(msg, "tolist") or type(msg).__name__ == "array":
        return [_to_plain(v) for v in msg]
    if isinstance(msg, (np.floating, np.integer)):
        return msg.item()
    return msg


class _Tool:
    def __init__(self, name: str) -> None:
        rclpy.init(args=None)
        self.node = Node(name)
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.node)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def topic_type(self, topic: str, wait: float) -> str:
        end = time.monotonic() + wait
        while True:
            types = dict(self.node.get_topic_names_and_types())
            if topic in types:
                return types[topic][0]
            if time.monotonic() > end:
                raise ConfigError(topic, "topic", f"not found within {wait:g} s (is the graph running in this "
                                  "ROS_DOMAIN_ID?)")
            self.ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()


def topic_list(wait: float = 1.5) -> int:
    tool = _Tool("mm_topic_list")
    try:
        tool.spin_for(wait)
        for name, types in sorted(tool.node.get_topic_names_and_types()):
            print(f"{name} [{', '.join(types)}]")
    finally:
        tool.close()
    return 0


def topic_echo(topic: str, count: int = 0, wait: float = 5.0) -> int:
    import yaml

    tool = _Tool("mm_topic_echo")
    seen = [0]
    try:
        cls = message_class(tool.topic_type(topic, wait))

        def cb(msg):
            seen[0] += 1
            sys.stdout.write(yaml.safe_dump(_to_plain(msg), sort_keys=False, default_flow_style=None) + "---\n")
            sys.stdout.flush()
        tool.node.create_subscription(cls, topic, cb, LOCKSTEP_QOS)
        while not count or seen[0] < count:
            tool.ex.spin_once(timeout_sec=0.1)
    finally:
        tool.close()
    return 0


def topic_hz(topic: str, window: int = 100, count: int = 0, wait: float = 5.0) -> int:
    """Print the message rate over the last ``window`` messages once a second: on the wall clock and, for
    stamped types, in sim time (header stamps); ``count``: stop after that many rate reports."""
    tool = _Tool("mm_topic_hz")
    arrivals, stamps = [], []
    reports = 0
    try:
        msg_type = tool.topic_type(topic, wait)
        cls = message_class(msg_type)
        stamped = "header" in cls.get_fields_and_field_types()

        def cb(msg):
            arrivals.append(time.monotonic())
            if stamped:
                stamps.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
            del arrivals[:-window], stamps[:-window]
        tool.node.create_subscription(cls, topic, cb, LOCKSTEP_QOS)
        next_report = time.monotonic() + 1.0
        while not count or reports < count:
            tool.ex.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_report:
                next_report += 1.0
                if len(arrivals) > 1:
                    wall = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
                    line = f"{topic}: {wall:.2f} Hz wall clock"
                    if len(stamps) > 1 and stamps[-1] > stamps[0]:
                        line += f", {(len(stamps) - 1) / (stamps[-1] - stamps[0]):.2f} Hz sim time"
                    print(line + f" (window {len(arrivals)})", flush=True)
                    reports += 1
                else:
                    print(f"{topic}: no messages yet", flush=True)
    finally:
        tool.close()
    return 0


def bag_play(bag: Path | str, rate: float = 1.0, wait: float = 1.0) -> int:
    """Republish every message of ``bag`` (wire bytes unchanged) at its recorded time scaled by ``rate``,
    with /clock carrying the recorded time (the recorded /clock itself is not replayed twice).  Waits
    ``wait`` s for subscribers to match first; at the end, until every subscriber acknowledged."""
    from rclpy.duration import Duration
    from rosgraph_msgs.msg import Clock

    from ..bag.reader import bag_info, iter_messages

    if not rate > 0:
        raise ConfigError("--rate", "--rate", "must be positive")
    info = bag_info(bag)   # BagError for a truncated or corrupt bag, before any publishing
    tool = _Tool("mm_bag_play")
    try:
        pubs = {t.name: tool.node.create_publisher(message_class(t.type), t.name, LOCKSTEP_QOS)
                for t in info.topics if t.name != "/clock"}
        clock = tool.node.create_publisher(Clock, "/clock", LOCKSTEP_QOS)
        tool.spin_for(wait)
        tick, last = Clock(), None
        t0 = time.monotonic()
        lateness = []
        for topic, _, t_ns, data in iter_messages(bag):
            if topic == "/clock":
                continue
            target = t0 + (t_ns - info.start_ns) * 1e-9 / rate
            delay = target - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            lateness.append(time.monotonic() - target)
            if t_ns != last:
                tick.clock.sec, tick.clock.nanosec = t_ns // 1_000_000_000, t_ns % 1_000_000_000
                clock.publish(tick)
                last = t_ns
            pubs[topic].publish(bytes(data))
        for p in [*pubs.values(), clock]:
            p.wait_for_all_acked(Duration(seconds=10.0))
        late = 1e3 * np.asarray(lateness)
        print(f"played {len(lateness)} messages of {info.path} at rate {rate:g}: lateness median "
              f"{np.median(late):.2f} ms, p99 {np.percentile(late, 99):.2f} ms, max {late.max():.2f} ms")
    finally:
        tool.close()
    return 0
