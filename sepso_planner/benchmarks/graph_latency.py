"""End-to-end latency in a ROS graph: sim free-running at a fixed rate, planner event-driven.

Starts the sim and the planner as two processes (as the demo does) and
watches from a third: latency is the time from a frame's stamp (taken by the
sim when it publishes) to the moment its plan arrives here, so it includes
DDS both ways, the planner's input sync and the plan itself.  Frames the
planner never answered were skipped (depth-1 subscriptions drop stale frames
instead of queueing them).  The planner's resident memory is read from /proc
once it is ready and again at the end.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from sepso_planner.demo import processes


def rss_mb(pid: int) -> float:
    """Resident set size of process ``pid`` in MiB (Linux /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


class LatencyProbe:
    """Counts sim frames and times each plan's arrival against its frame stamp."""

    def __init__(self, node):
        from nav_msgs.msg import Path as PathMsg
        from std_msgs.msg import String

        from sepso_planner.demo.recorder import RECORD_QOS, STATUS_QOS

        self.node = node
        self.frames: set[tuple[int, int]] = set()
        self.latency_ms: dict[tuple[int, int], float] = {}
        self.status: dict[tuple[int, int], dict] = {}
        self.ready = False
        node.create_subscription(String, "obstacles", self._on_obstacles, RECORD_QOS)
        node.create_subscription(PathMsg, "plan", self._on_plan, RECORD_QOS)
        node.create_subscription(String, "plan_status", self._on_status, STATUS_QOS)

    @staticmethod
    def _now_ns() -> int:
        return time.time_ns()

    def _on_obstacles(self, msg) -> None:
        import sepso_msgs_json

        stamp = sepso_msgs_json.decode(msg.data).header.stamp
        if self.ready:
            self.frames.add((stamp.sec, stamp.nanosec))

    def _on_plan(self, msg) -> None:
        s = msg.header.stamp
        self.latency_ms[(s.sec, s.nanosec)] = (self._now_ns() - (s.sec * 10**9 + s.nanosec)) / 1e6

    def _on_status(self, msg) -> None:
        from sepso_planner.nodes import plan_report

        doc = plan_report.parse(msg.data)
        self.ready |= doc["status"] == "READY"
        if doc["frame_stamp"] and plan_report.is_final(doc):
            self.status[(doc["frame_stamp"]["sec"], doc["frame_stamp"]["nanosec"])] = doc


def measure(args, out: Path) -> dict:
    """Run the graph until ``args.frames`` sim frames have gone by after warm-up; returns the figures."""
    import rclpy
    from rclpy.node import Node

    domain = processes.unique_domain_id()
    os.environ.update(processes.node_environment(domain))
    overrides = {
        "sim": {"scenario": args.scenario, "rate_hz": args.rate, "time_scale": args.time_scale, "lockstep": False},
        "planner": {"device": args.device, "compile": not args.no_compile, "publish_markers": False},
    }
    params = processes.write_params_file(out / "params.yaml", overrides)
    rclpy.init(args=[])
    node = Node("latency_probe")
    probe = LatencyProbe(node)
    try:
        with processes.NodeProcesses(params, out / "logs", domain) as nodes:
            planner_pid = nodes.procs["planner"].pid
            _spin_until(node, lambda: probe.ready, args.startup_timeout, nodes)
            rss_start = rss_mb(planner_pid)
            _spin_until(node, lambda: len(probe.frames) >= args.frames, args.frames / args.rate * 5 + 60, nodes)
            _spin_for(node, 0.5)  # the last plans in flight
            rss_end = rss_mb(planner_pid)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return summarise(probe, rss_start, rss_end)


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


def summarise(probe: LatencyProbe, rss_start: float, rss_end: float) -> dict:
    frames = sorted(probe.frames)
    planned = [f for f in frames if f in probe.status]
    latency = np.array([probe.latency_ms[f] for f in planned if f in probe.latency_ms])
    plan_ms = np.array([probe.status[f]["plan_time_ms"] for f in planned if "plan_time_ms" in probe.status[f]])
    free = [probe.status[f].get("collision_free", False) for f in planned]
    return {
        "frames": len(frames),
        "frames_planned": len(planned),
        "frames_skipped": len(frames) - len(planned),
        "latency_ms_mean": float(latency.mean()) if latency.size else float("nan"),
        "latency_ms_p99": float(np.percentile(latency, 99)) if latency.size else float("nan"),
        "plan_ms_mean": float(plan_ms.mean()) if plan_ms.size else float("nan"),
        "plan_ms_p99": float(np.percentile(plan_ms, 99)) if plan_ms.size else float("nan"),
        "collision_free_ratio": float(np.mean(free)) if free else float("nan"),
        "rss_mb_start": rss_start,
        "rss_mb_end": rss_end,
    }


def format_table(row: dict) -> str:
    labels = {
        "frames": "sim frames (after warm-up)", "frames_planned": "frames planned", "frames_skipped": "frames skipped",
        "latency_ms_mean": "latency mean, ms (stamp -> plan received)", "latency_ms_p99": "latency p99, ms",
        "plan_ms_mean": "plan time mean, ms", "plan_ms_p99": "plan time p99, ms",
        "collision_free_ratio": "collision-free ratio", "rss_mb_start": "planner RSS at start, MiB",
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
