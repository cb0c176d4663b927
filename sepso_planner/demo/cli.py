"""``demo``: the sim and the planner as two processes over loopback DDS, one line per frame, pictures at the end.

By default the sim runs in lockstep (a frame advances once its plan is in)
with the paper's one second of motion per frame, so the run is the paper's
scenario frame by frame.  Writes ``<out>/snapshots.png``, ``<out>/run.gif``,
``<out>/frames.json``, ``<out>/run.mcap`` (every topic of the run, an MCAP bag
for ``ros2 bag play`` and Foxglove), the nodes' logs and the params file it used.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import asdict
from pathlib import Path

from sepso_planner.engine.config import MAP_WAYPOINTS
from sepso_planner.engine.grid_map import cell_capacity_for
from sepso_planner.engine.scene import edge_capacity_for
from sepso_sim import scenario as scenario_io

from . import processes
from .shapely_check import occupied_cells

DEFAULT_RATE_HZ = 10.0


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="paper", help="scenario name or YAML path (default paper)")
    p.add_argument("--frames", type=int, default=100, help="stop after this many planned frames (default 100)")
    p.add_argument("--seconds", type=float, default=0.0, help="also stop after this many seconds (0: no limit)")
    p.add_argument("--free-running", action="store_true", help="sim runs at its rate instead of lockstep")
    p.add_argument("--rate-hz", type=float, default=DEFAULT_RATE_HZ, help="sim frame rate (default 10)")
    p.add_argument("--frame-dt", type=float, default=None,
                   help="scene seconds per frame (default: the scenario's frame_dt, 1 s for paper)")
    p.add_argument("--device", default="auto", help="planner device: auto, cpu, cuda (default auto)")
    p.add_argument("--no-compile", action="store_true", help="plan eagerly (no warm-up, slower plans)")
    p.add_argument("--robot-radius", type=float, default=None,
                   help="clearance in metres (default: 0, the paper's, on the paper's scenes; the node's on a map)")
    p.add_argument("--out", type=Path, default=Path("demo_out"), help="output folder (default demo_out)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG and GIF")
    p.add_argument("--no-bag", action="store_true", help="do not record <out>/run.mcap")
    p.add_argument("--startup-timeout", type=float, default=600.0,
                   help="seconds to wait for the planner's warm-up (default 600: with empty compile caches a map "
                        "engine with prediction took 197 s on a 2-core CPU)")
    args = p.parse_args(argv)
    if args.frames < 1 or args.rate_hz <= 0 or args.seconds < 0:
        p.error("--frames must be >= 1, --rate-hz > 0 and --seconds >= 0")
    return args


def recording_subscribers(args) -> int:
    """Subscribers each of the sim's frame topics has in a demo run: the planner, the recorder and the bag."""
    return 2 if args.no_bag else 3


def node_overrides(args, scenario) -> dict[str, dict]:
    """Parameters that differ from config/{sim,planner}.yaml for this run."""
    frame_dt = scenario.frame_dt if args.frame_dt is None else args.frame_dt
    b = scenario.search_bounds
    planner = {"bounds": [b.xmin, b.ymin, b.xmax, b.ymax], "device": args.device, "compile": not args.no_compile}
    if args.robot_radius is not None:
        planner["robot_radius"] = args.robot_radius
    if scenario.grid is not None:  # the map comes over DDS; the engines are built for its size and the scene's rows
        rows = sum(len(o.polygon) for o in scenario.obstacles) + len(scenario.discs)
        planner.update(use_map=True, waypoints=MAP_WAYPOINTS, map_cell_capacity=cell_capacity_for(scenario.grid.occupied.size),
                       edge_capacities=[edge_capacity_for(rows, minimum=32)])
    return {
        "sim": {"scenario": args.scenario, "lockstep": not args.free_running, "rate_hz": args.rate_hz,
                "time_scale": frame_dt * args.rate_hz, "wait_for_subscribers": recording_subscribers(args)},
        "planner": planner,
    }


def record_run(args, params: Path, domain: int, radius: float, walls=None) -> tuple[list, float, dict]:
    """Start the nodes and spin a recorder (and the bag) until ``args.frames`` frames are planned (or time is
    up), a line per frame; the records, the wall time and the nodes' exit codes.

    The run is recorded from the sim's first frame.  A lockstep sim holds that frame only until the
    planner answers it, and an uncompiled planner answers within a frame period, so the recorder must be
    matched on both sides first: the planner starts alone, the sim once the planner is ready and its
    ``plan`` and ``plan_status`` reach the recorder, and the sim holds its first frame until the
    recorder (and the bag) subscribe to its topics (``wait_for_subscribers``, set by :func:`node_overrides`).
    """
    from rclpy.executors import SingleThreadedExecutor

    from .recorder import FrameRecorder
    from .summary import frame_line

    recorder = FrameRecorder(lambda r: print(frame_line(len(recorder.completed) - 1, r, radius, walls), flush=True))
    executor = SingleThreadedExecutor()
    executor.add_node(recorder)
    bag = None
    if not args.no_bag:
        from .bag import BagRecorder

        bag = BagRecorder(args.out / "run.mcap")
        executor.add_node(bag)
    try:
        with processes.NodeProcesses(params, args.out / "logs", domain, nodes=("planner",)) as nodes:
            return _spin_until_done(args, executor, recorder, nodes)
    finally:
        for node in (recorder, bag):
            if node is not None:
                executor.remove_node(node)
                node.destroy_node()
        if bag is not None:
            bag.close()
            print(f"wrote {bag.path} ({bag.count} messages)")


def _spin_until_done(args, executor, recorder, nodes) -> tuple[list, float, dict]:
    """Wait for the planner to be ready and matched, start the sim, record ``args.frames`` frames, stop the nodes."""
    deadline = time.monotonic() + args.startup_timeout
    while not (recorder.ready and recorder.planner_matched):
        executor.spin_once(timeout_sec=0.1)
        if nodes.failed() or time.monotonic() > deadline:
            raise RuntimeError(f"the planner did not become ready; exited: {nodes.failed()}\n{nodes.log('planner')[-2000:]}")
    notices = [d["message"] for d in recorder.lifecycle if d["status"] == "READY"]
    print(f"planner ready{': ' + notices[-1] if notices else ''}", flush=True)
    nodes.start("sim")
    t0 = time.monotonic()
    while len(recorder.completed) < args.frames and not nodes.failed():
        executor.spin_once(timeout_sec=0.1)
        if args.seconds and time.monotonic() - t0 > args.seconds:
            break
    wall = time.monotonic() - t0
    return sorted(recorder.completed, key=lambda r: r.stamp)[: args.frames], wall, nodes.stop()


def write_outputs(args, records, bounds, grid=None) -> None:
    from .figures import animation, snapshots

    frames = [{**asdict(r), "path": None if r.path is None else r.path.tolist(),
               "obstacles": [asdict(o) for o in r.obstacles]} for r in records]
    (args.out / "frames.json").write_text(json.dumps(frames, default=list))
    if not args.no_figures and records:
        print(f"wrote {snapshots(records, bounds, args.out / 'snapshots.png', grid=grid)}")
        print(f"wrote {animation(records, bounds, args.out / 'run.gif', grid=grid)}")


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        scenario = scenario_io.load(args.scenario)
    except (ValueError, OSError) as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    domain = int(os.environ.get("ROS_DOMAIN_ID") or processes.unique_domain_id())
    os.environ.update(processes.node_environment(domain))
    grid = scenario.grid
    params = processes.write_params_file(args.out / "params.yaml", node_overrides(args, scenario), paper=grid is None)
    radius = processes.planner_parameter(params, "robot_radius")  # what the planner keeps clear, for the check
    walls = None if grid is None else occupied_cells(grid)
    b = scenario.search_bounds
    bounds = (b.xmin, b.ymin, b.xmax, b.ymax)
    print(f"demo: scenario {scenario.name}, {len(scenario.obstacles)} obstacles, ROS_DOMAIN_ID={domain}, params {params}")
    import rclpy

    from .summary import format_summary, summarise

    rclpy.init(args=[])
    try:
        records, wall, codes = record_run(args, params, domain, radius, walls)
    except (KeyboardInterrupt, RuntimeError) as exc:
        print(f"demo: stopped: {exc}", file=sys.stderr)
        return 1
    finally:
        rclpy.try_shutdown()
    print(format_summary(summarise(records, wall, radius, walls)))
    write_outputs(args, records, bounds, grid)
    bad = {n: c for n, c in codes.items() if c != 0}
    if bad:
        print(f"demo: nodes exited with {bad}; logs in {args.out / 'logs'}", file=sys.stderr)
    return 0 if not bad and len(records) >= args.frames else 1


if __name__ == "__main__":
    raise SystemExit(main())
