"""Conversions between engine data (numpy, metres) and standard ROS messages."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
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


MAX_PATH_POSES = 100_000  # a path longer than this many resolutions gets coarser poses, not unbounded memory


def densify(waypoints: np.ndarray, resolution: float) -> np.ndarray:
    """The polyline ``waypoints`` ``(P, 2)`` with points at most ``resolution`` metres apart (0: as it is).

    Each segment is cut into equal pieces, so every waypoint stays a point of
    the result; at most about ``MAX_PATH_POSES`` points come out.
    """
    if resolution <= 0 or len(waypoints) < 2:
        return waypoints
    step = np.diff(waypoints, axis=0)  # (S, 2)
    lengths = np.hypot(step[:, 0], step[:, 1])  # (S,)
    resolution = max(resolution, lengths.sum() / MAX_PATH_POSES)
    pieces = np.maximum(1, np.ceil(lengths / resolution)).astype(int)  # (S,)
    fractions = np.concatenate([np.arange(n) / n for n in pieces])  # (sum(pieces),)
    starts = np.repeat(np.arange(len(step)), pieces)
    points = waypoints[starts] + fractions[:, None] * step[starts]
    return np.vstack([points, waypoints[-1:]])


def path_message(waypoints: np.ndarray, header: Header, resolution: float = 0.0, goal_yaw: float | None = None) -> Path:
    """A ``nav_msgs/Path`` along ``waypoints`` ``(P, 2)``, poses at most ``resolution`` apart (0: the waypoints).

    Every pose faces along its segment; the last one faces ``goal_yaw`` when it
    is given (the goal's own heading, as Nav2's planners end their paths), else
    along the last segment (Nav2's ``use_final_approach_orientation``).
    """
    points = densify(waypoints, resolution)
    step = np.diff(points, axis=0)  # (P - 1, 2)
    yaw = np.arctan2(step[:, 1], step[:, 0]) if len(step) else np.zeros(0)
    last = goal_yaw if goal_yaw is not None else (yaw[-1] if len(yaw) else 0.0)
    yaw = np.append(yaw, last)  # (P,)
    return Path(header=header, poses=[pose_stamped(x, y, header, a) for (x, y), a in zip(points.tolist(), yaw.tolist())])


def pose_yaw(msg: PoseStamped) -> float:
    """The heading of a pose about z (its orientation's yaw), radians."""
    q = msg.pose.orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def path_points(msg: Path) -> np.ndarray:
    """The ``(P, 2)`` positions of a ``nav_msgs/Path``."""
    return np.array([pose_xy(p) for p in msg.poses], dtype=np.float64).reshape(-1, 2)


def stamp_tuple(stamp: Time) -> tuple[int, int]:
    return int(stamp.sec), int(stamp.nanosec)


def stamp_seconds(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def occupancy_grid(values: np.ndarray, width: int, height: int, resolution: float, origin, header: Header) -> OccupancyGrid:
    """The ``nav_msgs/OccupancyGrid`` of row-major ``values`` (row 0 at ``origin`` = (x, y, yaw)), as map_server sends it."""
    msg = OccupancyGrid(header=header)
    msg.info.map_load_time = header.stamp
    msg.info.width, msg.info.height, msg.info.resolution = int(width), int(height), float(resolution)
    msg.info.origin.position.x, msg.info.origin.position.y = float(origin[0]), float(origin[1])
    msg.info.origin.orientation.z, msg.info.origin.orientation.w = math.sin(origin[2] / 2), math.cos(origin[2] / 2)
    msg.data = np.asarray(values, dtype=np.int8).tobytes()
    return msg
