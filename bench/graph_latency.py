#!/usr/bin/env python3
"""End-to-end latency in a ROS graph: sim free-running at a fixed rate, planner event-driven.

Starts the sim and the planner as two processes (as the demo does) and
watches from a third with the demo's :class:`~sepso_planner.demo.recorder.FrameRecorder`:
latency is the time from a frame's stamp (taken by the sim when it
publishes) to the moment its plan arrives at the recorder's middleware (the
rmw's reception timestamp, so the recorder's own scheduling is left out), so
it includes DDS both ways, the planner's input sync and the plan itself.  Frames the
planner never answered were skipped (depth-1 subscriptions drop stale frames
instead of queueing them).  The planner's resident memory is read from /proc
once it is ready and again at the end.  Besides the summary it writes one row
per frame to ``OUT/frames.csv``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from sepso_planner.demo import processes
from sepso_planner.demo.summary import truly_free
from sepso_planner.nodes import plan_report


def rss_mb(pid: int) -> float:
    """Resident set size of process ``pid`` in MiB (Linux /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def measure(args, out: Path) -> dict:
    """Run the graph until ``args.frames`` sim frames have gone by after warm-up; returns the figures."""
    import rclpy

    from sepso_planner.demo.recorder import FrameRecorder

    domain = processes.unique_domain_id()
    os.environ.update(processes.node_environment(domain))
    overrides = {
        # The sim holds its first frame until the planner subscribes (after its warm-up): start and goal, which
        # this probe does not subscribe to, then have one subscriber each. Without the hold, frames published
        # while DDS matched the planner's new subscriptions were never delivered and counted as skipped
        # (48-53 of 1000 in two of three runs once the warm-up took 0.6 s).
        "sim": {"scenario": args.scenario, "rate_hz": args.rate, "time_scale": args.time_scale, "lockstep": False,
                "wait_for_subscribers": 1},
        "planner": {"device": args.device, "compile": not args.no_compile, "publish_markers": False},
    }
    params = processes.write_params_file(out / "params.yaml", overrides)
    rclpy.init(args=[])
    recorder = FrameRecorder(name="latency_probe", poses=False)
    try:
        with processes.NodeProcesses(params, out / "logs", domain) as nodes:
            planner_pid = nodes.procs["planner"].pid
            _spin_until(recorder, lambda: recorder.ready, args.startup_timeout, nodes)
            rss_start = rss_mb(planner_pid)
            warm_up = {r.stamp for r in (*recorder.completed, *recorder.pending)}
            _spin_until(recorder, lambda: recorder.seen - len(warm_up) >= args.frames, args.frames / args.rate * 5 + 60, nodes)
            measured = {r.stamp for r in (*recorder.completed, *recorder.pending)} - warm_up
            _spin_for(recorder, 0.5)  # the plans of the last measured frames, still in flight
            rss_end = rss_mb(planner_pid)
        # frames published during that wait are not measured: their plans may come after it
        records = [r for r in (*recorder.completed, *recorder.pending) if r.stamp in measured and r.obstacles_json is not None]
    finally:
        recorder.destroy_node()
        rclpy.try_shutdown()
    write_frames_csv(records, out / "frames.csv")
    return summarise(records, rss_start, rss_end, processes.planner_parameter(params, "robot_radius"))


FRAME_COLUMNS = ("stamp_s", "latency_ms", "plan_ms", "overhead_ms", "iterations", "stop_reason", "collision_free")


def write_frames_csv(records: list, path: Path) -> None:
    """One row per frame (empty cells where it was skipped): the run behind the summary, to look into its tail."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(FRAME_COLUMNS)
        for r in sorted(records, key=lambda r: r.stamp):
            status, latency = r.status or {}, r.latency_ms("path")
            plan_ms = status.get("plan_time_ms")
            overhead = None if latency is None or plan_ms is None else round(latency - plan_ms, 3)
            writer.writerow([f"{r.stamp[0]}.{r.stamp[1]:09d}", None if latency is None else round(latency, 3), plan_ms,
                             overhead, status.get("iterations"), status.get("stop_reason"), status.get("collision_free")])


def _spin_until(node, predicate, timeout: float, nodes) -> None:
    import rclpy

    deadline = time.monotonic() + timeout
    while not predicate():
        if nodes.failed() or time.monotonic() > deadline:
            raise RuntimeError(f"graph stalled (exited: {nodes.failed()}); planner log:\n{nodes.log('planner')[-1500:]}")
        rclpy.spin_once(node, timeout_sec=0.05)


def _spin_for(node, seconds: float) -> None:
    import rclpy

    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.02)


def summarise(records: list, rss_start: float, rss_end: float, radius: float) -> dict:
    """The figures over ``records`` (FrameRecord of every frame after warm-up, answered or not).

    ``collision_free_ratio`` is the benchmark's own verdict: each received
    path against the sim's obstacles of its frame at ``radius``, the robot
    radius in the params file the planner was started with (the paper's 0 m
    here: until the sixteenth session the node's default 0.08 m was assumed,
    and 89 % of the paper model's paths were counted as colliding), with
    shapely; ``reported_free_ratio`` is what the planner said of its paths,
    beside it.
    """
    planned = [r for r in records if r.status is not None and not plan_report.was_skipped(r.status)]
    latency = np.array([r.latency_ms("path") for r in planned if r.path is not None])
    plan_ms = np.array([r.status["plan_time_ms"] for r in planned if "plan_time_ms" in r.status])
    # Per frame, latency less that frame's own plan time: transport, decoding, and any wait behind
    # the previous plan.  Its p99 is steadier than the difference of the two p99s when about 1 % of
    # plans are long ones (AT waiting out its window), which put both p99s on a knife edge.
    overhead = np.array([r.latency_ms("path") - r.status["plan_time_ms"] for r in planned
                         if r.path is not None and "plan_time_ms" in r.status])
    free = [truly_free(r, radius) for r in planned]
    reported = [r.status.get("collision_free", False) for r in planned]
    return {
        "frames": len(records),
        "frames_planned": len(planned),
        "frames_skipped": len(records) - len(planned),
        "latency_ms_mean": float(latency.mean()) if latency.size else float("nan"),
        "latency_ms_p99": float(np.percentile(latency, 99)) if latency.size else float("nan"),
        "plan_ms_mean": float(plan_ms.mean()) if plan_ms.size else float("nan"),
        "plan_ms_p99": float(np.percentile(plan_ms, 99)) if plan_ms.size else float("nan"),
        "overhead_ms_mean": float(overhead.mean()) if overhead.size else float("nan"),
        "overhead_ms_p99": float(np.percentile(overhead, 99)) if overhead.size else float("nan"),
        "collision_free_ratio": float(np.mean(free)) if free else float("nan"),
        "reported_free_ratio": float(np.mean(reported)) if reported else float("nan"),
        "rss_mb_start": rss_start,
        "rss_mb_end": rss_end,
    }


def format_table(row: dict) -> str:
    labels = {
        "frames": "sim frames (after warm-up)", "frames_planned": "frames planned", "frames_skipped": "frames skipped",
        "latency_ms_mean": "latency mean, ms (stamp -> plan received)", "latency_ms_p99": "latency p99, ms",
        "plan_ms_mean": "plan time mean, ms", "plan_ms_p99": "plan time p99, ms",
        "overhead_ms_mean": "latency - own plan time, mean, ms", "overhead_ms_p99": "latency - own plan time, p99, ms",
        "collision_free_ratio": "collision-free ratio (shapely, the sim's obstacles)",
        "reported_free_ratio": "collision-free ratio (as the planner reported)", "rss_mb_start": "planner RSS at start, MiB",
        "rss_mb_end": "planner RSS at end, MiB",
    }
    width = max(map(len, labels.values()))
    return "\n".join(f"{labels[k]:<{width}}  {v:.2f}" if isinstance(v, float) else f"{labels[k]:<{width}}  {v}"
                     for k, v in row.items())


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=1000, help="sim frames to measure after warm-up (default 1000)")
    p.add_argument("--rate", type=float, default=30.0, help="sim rate in Hz (default 30)")
    p.add_argument("--time-scale", type=float, default=10.0, help="scene seconds per wall second (default 10)")
    p.add_argument("--scenario", default="paper")
    p.add_argument("--device", default="auto")
    p.add_argument("--no-compile", action="store_true")
    p.add_argument("--startup-timeout", type=float, default=180.0)
    p.add_argument("--out", type=Path, default=Path("bench/out/graph_latency"))
    p.add_argument("--json", metavar="PATH", help="also write the figures as one JSON object")
    args = p.parse_args(argv)
    if args.frames < 1 or args.rate <= 0:
        p.error("--frames must be >= 1 and --rate > 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        row = measure(args, args.out)
    except RuntimeError as exc:
        print(f"graph_latency: {exc}", file=sys.stderr)
        return 1
    print(format_table(row))
    if args.json:
        Path(args.json).write_text(json.dumps(row, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
