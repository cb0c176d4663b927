"""A node that watches a sim + planner run and assembles, per frame, what each side published.

A frame (keyed by its stamp) is complete once the planner's final
``plan_status`` for it is in, and, when that status says a path was
published, the path too.  Completed frames go to ``on_frame`` in order of
completion; nothing here plans or checks, it only records.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

import sepso_msgs_json
from sepso_planner.nodes import plan_report
from sepso_planner.nodes.conversions import path_points, pose_xy, stamp_tuple

# Deeper than the nodes' depth 1: the recorder must not drop frames while it draws or prints.
RECORD_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
STATUS_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass
class FrameRecord:
    """One frame as the sim published it and the planner answered it."""

    stamp: tuple[int, int]
    obstacles: tuple | None = None  # decoded ObstacleMsg items
    start: tuple[float, float] | None = None
    goal: tuple[float, float] | None = None
    path: np.ndarray | None = None  # (P, 2)
    status: dict | None = None

    @property
    def complete(self) -> bool:
        if self.status is None or self.obstacles is None or self.start is None or self.goal is None:
            return False
        return self.path is not None or not self.status.get("path_published", False)


class FrameRecorder(Node):
    """Subscribes to a run's topics and hands each completed frame to ``on_frame``."""

    def __init__(self, on_frame: Callable[[FrameRecord], None] | None = None, name: str = "recorder", **kwargs):
        super().__init__(name, **kwargs)
        self._frames: dict[tuple[int, int], FrameRecord] = {}
        self._on_frame = on_frame or (lambda record: None)
        self.completed: list[FrameRecord] = []
        self.lifecycle: list[dict] = []  # planner statuses that close no frame (WARMING_UP, READY, ...)
        self._answered = False  # a final plan_status has arrived
        self.create_subscription(String, "obstacles", self._on_obstacles, RECORD_QOS)
        self.create_subscription(PoseStamped, "start", lambda m: self._set(m.header.stamp, start=pose_xy(m)), RECORD_QOS)
        self.create_subscription(PoseStamped, "goal", lambda m: self._set(m.header.stamp, goal=pose_xy(m)), RECORD_QOS)
        self.create_subscription(Path, "plan", lambda m: self._set(m.header.stamp, path=path_points(m)), RECORD_QOS)
        self.create_subscription(String, "plan_status", self._on_status, STATUS_QOS)

    @property
    def ready(self) -> bool:
        """Whether the planner is ready: it said so, or it has already answered a frame.

        ``plan_status`` keeps only its latest message for late joiners, so a
        recorder that matches after the first answer never sees READY itself.
        """
        return self._answered or any(doc["status"] == "READY" for doc in self.lifecycle)

    def _record(self, stamp) -> FrameRecord:
        key = stamp if isinstance(stamp, tuple) else stamp_tuple(stamp)
        return self._frames.setdefault(key, FrameRecord(key))

    def _set(self, stamp, **fields) -> None:
        record = self._record(stamp)
        for name, value in fields.items():
            setattr(record, name, value)
        self._maybe_complete(record)

    def _on_obstacles(self, msg: String) -> None:
        try:
            array = sepso_msgs_json.decode(msg.data)
        except sepso_msgs_json.ObstacleMessageError:
            return  # a test's deliberate garbage; the sim never sends it
        self._set((array.header.stamp.sec, array.header.stamp.nanosec), obstacles=tuple(array.obstacles))

    def _on_status(self, msg: String) -> None:
        doc = plan_report.parse(msg.data)
        stamp = doc["frame_stamp"]
        if not plan_report.is_final(doc) or stamp is None:
            self.lifecycle.append(doc)
            return
        self._answered = True
        self._set((stamp["sec"], stamp["nanosec"]), status=doc)

    def _maybe_complete(self, record: FrameRecord) -> None:
        if record.complete and self._frames.pop(record.stamp, None) is not None:
            self.completed.append(record)
            self._on_frame(record)
