"""A node that watches a sim + planner run and assembles, per frame, what each side published.

A frame (keyed by its stamp) is complete once the planner's final
``plan_status`` for it is in, and, when that status says a path was
published, the path too.  Completed frames go to ``on_frame`` in order of
completion; nothing here plans or checks, it only records: what arrived,
and when (wall clock, the clock the sim stamps frames with), so a benchmark
reads end-to-end latency off the records.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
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
    obstacles_json: str | None = None  # the obstacle message as it came, decoded on first use
    start: tuple[float, float] | None = None
    goal: tuple[float, float] | None = None
    path: np.ndarray | None = None  # (P, 2)
    status: dict | None = None
    arrived_ns: dict[str, int] = field(default_factory=dict)  # field name -> first arrival, ns since the epoch
    poses_recorded: bool = True  # whether start and goal are recorded (and so needed to complete the frame)

    def latency_ms(self, name: str = "path") -> float | None:
        """Time from the frame's stamp to the first arrival of ``name`` here, ms (None if it never came)."""
        if name not in self.arrived_ns:
            return None
        return (self.arrived_ns[name] - (self.stamp[0] * 10**9 + self.stamp[1])) / 1e6

    @functools.cached_property
    def obstacles(self) -> tuple | None:
        """The frame's decoded ``ObstacleMsg`` items (None if they never came).

        Decoded here, not on arrival, so that a recorder watching a run does
        not spend CPU checking polygons while the planner plans on them.
        """
        return None if self.array is None else self.array.obstacles

    @property
    def discs(self) -> tuple:
        """The frame's decoded ``DiscMsg`` items (none if the obstacles never came)."""
        return () if self.array is None else self.array.discs

    @functools.cached_property
    def array(self) -> sepso_msgs_json.ObstacleArray | None:
        """The frame's whole decoded obstacle message (None if it never came)."""
        return None if self.obstacles_json is None else sepso_msgs_json.decode(self.obstacles_json)

    @property
    def complete(self) -> bool:
        if self.status is None or self.obstacles_json is None:
            return False
        if self.poses_recorded and (self.start is None or self.goal is None):
            return False
        return self.path is not None or not self.status.get("path_published", False)


def arrival_ns(info) -> int:
    """When the middleware received a message (``MessageInfo``), so this process's own scheduling is not
    counted; the callback's time where the rmw gives no reception timestamp."""
    return info.get("received_timestamp") or time.time_ns()


class FrameRecorder(Node):
    """Subscribes to a run's topics and hands each completed frame to ``on_frame``."""

    def __init__(self, on_frame: Callable[[FrameRecord], None] | None = None, name: str = "recorder",
                 poses: bool = True, **kwargs):
        """``poses=False`` leaves start and goal unrecorded: fewer wake-ups while the planner works (a benchmark)."""
        super().__init__(name, **kwargs)
        self._poses = poses
        self._frames: dict[tuple[int, int], FrameRecord] = {}
        self._on_frame = on_frame or (lambda record: None)
        self.completed: list[FrameRecord] = []
        self.lifecycle: list[dict] = []  # planner statuses that close no frame (WARMING_UP, READY, ...)
        self._answered = False  # a final plan_status has arrived
        self.create_subscription(String, "obstacles", self._on_obstacles, RECORD_QOS)
        if poses:
            self.create_subscription(PoseStamped, "start", self._storing("start", pose_xy), RECORD_QOS)
            self.create_subscription(PoseStamped, "goal", self._storing("goal", pose_xy), RECORD_QOS)
        self._planner_topics = (
            self.create_subscription(Path, "plan", self._storing("path", path_points), RECORD_QOS),
            self.create_subscription(String, "plan_status", self._on_status, STATUS_QOS),
        )

    @property
    def planner_matched(self) -> bool:
        """Whether ``plan`` and ``plan_status`` each have a publisher here: a plan sent from now on is recorded."""
        return all(sub.get_publisher_count() > 0 for sub in self._planner_topics)

    @property
    def ready(self) -> bool:
        """Whether the planner is ready: it said so, or it has already answered a frame.

        ``plan_status`` keeps only its latest message for late joiners, so a
        recorder that matches after the first answer never sees READY itself.
        """
        return self._answered or any(doc["status"] == "READY" for doc in self.lifecycle)

    @property
    def pending(self) -> tuple[FrameRecord, ...]:
        """Frames seen but not complete (yet, or ever: a frame the planner skipped stays here)."""
        return tuple(self._frames.values())

    @property
    def seen(self) -> int:
        """How many distinct frames anything has arrived for."""
        return len(self._frames) + len(self.completed)

    def _record(self, stamp) -> FrameRecord:
        key = stamp if isinstance(stamp, tuple) else stamp_tuple(stamp)
        return self._frames.setdefault(key, FrameRecord(key, poses_recorded=self._poses))

    def _storing(self, name: str, read: Callable) -> Callable:
        """A callback for a stamped message: ``read(msg)`` becomes the field ``name`` of the message's frame."""
        def callback(msg, info) -> None:
            self._set(msg.header.stamp, arrival_ns(info), **{name: read(msg)})
        return callback

    def _set(self, stamp, arrived_ns: int, **fields) -> None:
        """Store ``fields`` on the frame's record; ``arrived_ns`` is when the message reached this process."""
        record = self._record(stamp)
        for name, value in fields.items():
            setattr(record, name, value)
            record.arrived_ns.setdefault(name, arrived_ns)
        self._maybe_complete(record)

    def _on_obstacles(self, msg: String, info) -> None:
        arrived_ns = arrival_ns(info)
        try:
            stamp = sepso_msgs_json.decode_header(msg.data).stamp
        except sepso_msgs_json.ObstacleMessageError:
            return  # a test's deliberate garbage; the sim never sends it
        self._set((stamp.sec, stamp.nanosec), arrived_ns, obstacles_json=msg.data)

    def _on_status(self, msg: String, info) -> None:
        arrived_ns = arrival_ns(info)
        doc = plan_report.parse(msg.data)
        stamp = doc["frame_stamp"]
        if not plan_report.is_final(doc) or stamp is None or plan_report.awaits_input(doc):
            self.lifecycle.append(doc)  # NO_MAP / NO_START / NO_GOAL: planned once that input is in
            return
        self._answered = True
        self._set((stamp["sec"], stamp["nanosec"]), arrived_ns, status=doc)

    def _maybe_complete(self, record: FrameRecord) -> None:
        if record.complete and self._frames.pop(record.stamp, None) is not None:
            self.completed.append(record)
            self._on_frame(record)
