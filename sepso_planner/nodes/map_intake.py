"""Taking a map in off the planning thread: OccupancyGrid -> checked GridMap -> clearance grid on the device.

A warehouse map (1006 x 1674 cells) costs a distance transform and an
upload; frames must not wait behind that, so a worker thread does it while
the executor keeps planning on the last good map.  Only the newest map
waiting counts: a map server that republishes quickly replaces what is still
queued.  ``on_done`` is called from the worker with an ``Intake`` (the node
wakes its executor with it and swaps the map in there).

No rclpy here: the node passes the messages and the wake-up callback.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from sepso_planner.engine.grid_map import GridMap, MapError


@dataclass(frozen=True)
class MapSettings:
    """What decides how a map is read and laid out for the engines."""

    frame_id: str
    occupied_threshold: int
    unknown_is_occupied: bool
    device: object
    samples: int
    capacity: int


@dataclass(frozen=True)
class Intake:
    """One map taken in (``grid``) or refused (``error``), and how long it took."""

    grid: GridMap | None
    error: MapError | None
    seconds: float
    stamp: tuple[int, int]


def grid_from_message(msg, settings: MapSettings) -> GridMap:
    """The checked ``GridMap`` of a ``nav_msgs/OccupancyGrid``, its clearance grid built on the device; ``MapError``."""
    if msg.header.frame_id != settings.frame_id:
        raise MapError("header.frame_id", f"map in {msg.header.frame_id!r}, expected {settings.frame_id!r}")
    info, q = msg.info, msg.info.origin.orientation
    if abs(q.x) > 1e-9 or abs(q.y) > 1e-9:
        raise MapError("info.origin.orientation", "tilted out of the plane (x or y quaternion component not 0)")
    yaw = 2.0 * math.atan2(q.z, q.w)
    values = np.frombuffer(msg.data, dtype=np.int8) if len(msg.data) else np.zeros(0, dtype=np.int8)
    grid = GridMap.from_values(values, int(info.width), int(info.height), info.resolution,
                               (info.origin.position.x, info.origin.position.y, yaw),
                               settings.occupied_threshold, settings.unknown_is_occupied)
    grid.field(settings.device, samples=settings.samples, capacity=settings.capacity)  # built here, used by plans
    return grid


class MapIntake:
    """One worker thread that takes maps in, newest first; see the module docstring."""

    def __init__(self, on_done: Callable[[Intake], None]):
        self._on_done = on_done
        self._lock = threading.Lock()
        self._waiting: tuple | None = None  # (message, settings) of the newest map not taken in yet
        self._wake = threading.Event()
        self._closed = False
        self._worker = threading.Thread(target=self._work, name="map-intake", daemon=True)
        self._worker.start()

    def submit(self, msg, settings: MapSettings) -> None:
        """Take ``msg`` in on the worker; a map still waiting is dropped for it."""
        with self._lock:
            self._waiting = (msg, settings)
        self._wake.set()

    def close(self) -> None:
        self._closed = True
        self._wake.set()

    def _work(self) -> None:
        while True:
            self._wake.wait()
            self._wake.clear()
            if self._closed:
                return
            with self._lock:
                job, self._waiting = self._waiting, None
            if job is not None:
                self._on_done(self._take(*job))

    @staticmethod
    def _take(msg, settings: MapSettings) -> Intake:
        t0 = time.perf_counter()
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        try:
            return Intake(grid_from_message(msg, settings), None, time.perf_counter() - t0, stamp)
        except MapError as exc:
            return Intake(None, exc, time.perf_counter() - t0, stamp)
