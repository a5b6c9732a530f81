"""State → standard ROS 2 message contents (plain dicts for mcap_ros2's CDR encoder).

One place per message type; the node graph (later issue) builds rclpy messages from
the same dicts.  Frames follow ../shared/NOTES.md: ``world``, ``mmK/base_link``.
"""

from __future__ import annotations

import math

import numpy as np

ODOMETRY = "nav_msgs/msg/Odometry"
JOINT_STATE = "sensor_msgs/msg/JointState"


def stamp_from_ns(t_ns: int) -> dict:
    """builtin_interfaces/Time from integer nanoseconds of sim time."""
    return {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}


def quaternion_from_yaw(yaw: float) -> dict:
    """geometry_msgs/Quaternion of a rotation ``yaw`` [rad] about z."""
    return {"x": 0.0, "y": 0.0, "z": math.sin(0.5 * yaw), "w": math.cos(0.5 * yaw)}


def msg_from_odometry(robot: str, t_ns: int, q_seed: np.ndarray, twist: np.ndarray,
                      com_height: float) -> dict:
    """nav_msgs/Odometry: pose of the platform mass center ({v}) in ``world``, twist in {v}.

    Parameters
    ----------
    twist : (3,) body twist (v_x [m/s], v_y [m/s], ω [rad/s]) in {v} axes.
    """
    zero36 = [0.0] * 36
    return {
        "header": {"stamp": stamp_from_ns(t_ns), "frame_id": "world"},
        "child_frame_id": f"{robot}/base_link",
        "pose": {"pose": {"position": {"x": float(q_seed[0]), "y": float(q_seed[1]), "z": float(com_height)},
                          "orientation": quaternion_from_yaw(float(q_seed[2]))},
                 "covariance": zero36},
        "twist": {"twist": {"linear": {"x": float(twist[0]), "y": float(twist[1]), "z": 0.0},
                            "angular": {"x": 0.0, "y": 0.0, "z": float(twist[2])}},
                  "covariance": zero36},
    }


def msg_from_joint_state(t_ns: int, names: list[str], position: np.ndarray, velocity: np.ndarray,
                         effort: np.ndarray) -> dict:
    """sensor_msgs/JointState [rad, rad/s, N m]."""
    return {
        "header": {"stamp": stamp_from_ns(t_ns), "frame_id": ""},
        "name": list(names),
        "position": [float(x) for x in position],
        "velocity": [float(x) for x in velocity],
        "effort": [float(x) for x in effort],
    }
