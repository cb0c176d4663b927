"""Conversions between engine data (numpy, metres) and standard ROS messages."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import Header


def pose_stamped(x: float, y: float, header: Header, yaw: float = 0.0) -> PoseStamped:
    """A pose at ``(x, y)`` facing ``yaw``, filled in place (cheaper than building each part by keyword)."""
    msg = PoseStamped()
    msg.header = header
    position, orientation = msg.pose.position, msg.pose.orientation
    position.x, position.y = float(x), float(y)
    orientation.z, orientation.w = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
    return msg


def pose_xy(msg: PoseStamped) -> tuple[float, float]:
    return float(msg.pose.position.x), float(msg.pose.position.y)


def pose_is_finite(msg: PoseStamped) -> bool:
    """Whether every number of the pose's position and orientation is finite."""
    p, q = msg.pose.position, msg.pose.orientation
    return all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w))


def path_message(waypoints: np.ndarray, header: Header) -> Path:
    """A ``nav_msgs/Path`` through ``waypoints`` ``(P, 2)``, each pose facing along the path.

    The last pose keeps the heading of the last segment, as Nav2's planners do.
    """
    step = np.diff(waypoints, axis=0)  # (P - 1, 2)
    yaw = np.arctan2(step[:, 1], step[:, 0]) if len(step) else np.zeros(0)
    yaw = np.append(yaw, yaw[-1] if len(yaw) else 0.0)  # (P,)
    return Path(header=header, poses=[pose_stamped(x, y, header, a) for (x, y), a in zip(waypoints.tolist(), yaw.tolist())])


def path_points(msg: Path) -> np.ndarray:
    """The ``(P, 2)`` positions of a ``nav_msgs/Path``."""
    return np.array([pose_xy(p) for p in msg.poses], dtype=np.float64).reshape(-1, 2)


def stamp_tuple(stamp: Time) -> tuple[int, int]:
    return int(stamp.sec), int(stamp.nanosec)


def stamp_seconds(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9
