"""Per-frame lines and the closing table of a run, computed from recorded frames only."""

from __future__ import annotations

import numpy as np

from sepso_planner.demo.shapely_check import path_collides
from sepso_planner.nodes import plan_report

from .recorder import FrameRecord


def truly_free(record: FrameRecord, radius: float = 0.0, walls=None) -> bool:
    """Shapely's verdict on the frame's path against the frame's own obstacles and the map's ``walls`` (False without a path)."""
    if record.path is None or len(record.path) == 0:
        return False
    return not path_collides(record.path, [o.polygon for o in record.obstacles], radius, record.discs, walls)


def ends_match(record: FrameRecord, tol: float = 1e-6) -> bool:
    """Whether the path starts at the frame's start and ends at its goal."""
    if record.path is None or len(record.path) < 2:
        return False
    return bool(np.allclose(record.path[0], record.start, atol=tol) and np.allclose(record.path[-1], record.goal, atol=tol))


def frame_line(index: int, record: FrameRecord, radius: float = 0.0, walls=None) -> str:
    s = record.status
    length = "-" if s.get("length_m") is None or record.path is None else f"{s['length_m']:.3f}"
    return (f"frame {index:4d}  {s['status']:<24} it {s.get('iterations', 0):3d}  "
            f"{s.get('plan_time_ms', 0.0):7.2f} ms  length {length:>6} m  free {truly_free(record, radius, walls)}")


def summarise(records: list[FrameRecord], wall_s: float, radius: float = 0.0, walls=None) -> dict:
    """The run's figures: plan time, rate, length, iterations, and frames free by shapely."""
    planned = [r for r in records if not plan_report.was_skipped(r.status)]
    with_path = [r for r in planned if r.path is not None]
    times = np.array([r.status.get("plan_time_ms", np.nan) for r in records if "plan_time_ms" in r.status])
    return {
        "frames": len(records),
        "frames_skipped": len(records) - len(planned),
        "frames_with_path": len(with_path),
        "frames_truly_free": sum(truly_free(r, radius, walls) for r in records),
        "mean_length_m": float(np.mean([r.status["length_m"] for r in with_path])) if with_path else float("nan"),
        "mean_iterations": float(np.mean([r.status.get("iterations", 0) for r in planned])) if planned else float("nan"),
        "ms_mean": float(times.mean()) if times.size else float("nan"),
        "ms_p99": float(np.percentile(times, 99)) if times.size else float("nan"),
        "plans_per_s": float(1e3 / times.mean()) if times.size else float("nan"),
        "frames_per_s_wall": len(records) / wall_s if wall_s > 0 else float("nan"),
    }


def format_summary(summary: dict) -> str:
    rows = [
        ("frames", f"{summary['frames']}"),
        ("frames skipped (newer came first)", f"{summary['frames_skipped']}"),
        ("frames with a path", f"{summary['frames_with_path']}"),
        ("frames truly collision-free (shapely)", f"{summary['frames_truly_free']}"),
        ("mean path length", f"{summary['mean_length_m']:.3f} m"),
        ("mean iterations per frame", f"{summary['mean_iterations']:.1f}"),
        ("plan time mean / p99", f"{summary['ms_mean']:.2f} / {summary['ms_p99']:.2f} ms"),
        ("plans/s (planner time)", f"{summary['plans_per_s']:.1f}"),
        ("frames/s end to end (DDS, both nodes)", f"{summary['frames_per_s_wall']:.1f}"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)
