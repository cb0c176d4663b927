"""Planning statistics over a sliding window and their ``/diagnostics`` message."""

from __future__ import annotations

import math
import time
from collections import deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header

from sepso_planner.engine.status import PlanResult

WINDOW_S = 10.0  # rate and times are over the plans of the last this many seconds


class PlanStatistics:
    """Plan times and outcomes of the last :data:`WINDOW_S` seconds, plus running counters."""

    def __init__(self, clock=time.monotonic):
        self._clock = clock
        self._recent: deque[tuple[float, float, bool]] = deque()  # (when, plan seconds, collision-free)
        self.plans = 0
        self.invalid_messages = 0
        self.stale_frames = 0
        self.engine_builds = 0
        self.warmup_s = 0.0
        self.map_intake_ms = float("nan")  # how long the last map took to take in (NaN: none yet)

    def record(self, result: PlanResult) -> None:
        self.plans += 1
        self._recent.append((self._clock(), result.elapsed_s, result.collision_free))

    def _window(self) -> list[tuple[float, float, bool]]:
        cutoff = self._clock() - WINDOW_S
        while self._recent and self._recent[0][0] < cutoff:
            self._recent.popleft()
        return list(self._recent)

    def summary(self) -> dict[str, float]:
        """rate_hz, mean_ms, p99_ms and collision_free_ratio over the window (NaN when empty)."""
        window = self._window()
        if not window:
            return {"rate_hz": 0.0, "mean_ms": float("nan"), "p99_ms": float("nan"), "collision_free_ratio": float("nan")}
        times = np.array([w[1] for w in window]) * 1e3
        span = max(window[-1][0] - window[0][0], 1e-9)
        return {
            "rate_hz": (len(window) - 1) / span if len(window) > 1 else 0.0,
            "mean_ms": float(times.mean()),
            "p99_ms": float(np.percentile(times, 99)),
            "collision_free_ratio": sum(w[2] for w in window) / len(window),
        }


def _level(summary: dict[str, float]) -> tuple[bytes, str]:
    if math.isnan(summary["mean_ms"]):
        return DiagnosticStatus.WARN, "no plans in the last window"
    if summary["collision_free_ratio"] < 1.0:
        return DiagnosticStatus.WARN, "some frames had no collision-free path"
    return DiagnosticStatus.OK, "planning"


def diagnostic_array(stats: PlanStatistics, stamp, node_name: str) -> DiagnosticArray:
    """One ``DiagnosticStatus`` named after the node with the window's figures as key/values."""
    summary = stats.summary()
    level, message = _level(summary)
    values = {**summary, "plans": stats.plans, "invalid_messages": stats.invalid_messages, "stale_frames": stats.stale_frames,
              "engine_builds": stats.engine_builds, "warmup_s": stats.warmup_s, "map_intake_ms": stats.map_intake_ms}
    status = DiagnosticStatus(
        level=level, name=f"{node_name.lstrip('/')}: planning", message=message, hardware_id="sepso_planner",
        values=[KeyValue(key=k, value=f"{v:.6g}" if isinstance(v, float) else str(v)) for k, v in values.items()],
    )
    return DiagnosticArray(header=Header(stamp=stamp), status=[status])
