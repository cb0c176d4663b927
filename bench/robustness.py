#!/usr/bin/env python3
"""A soak and a storm: the planner node under hostile and heavy input while the sim streams at 30 Hz.

The sim (paper scene, free-running) and the planner run as two processes, as
in the demo; a third process attacks for one phase at a time, and this one
watches the planner's ``plan`` and ``plan_status``.  Phases:

- ``quiet``: nothing but the sim (the reference rate);
- ``malformed``: broken documents on ``obstacles`` at ``--rate`` per second
  (not JSON, NaN, deep nesting, unknown fields, crossing edges, wrong version);
- ``heavy``: valid documents that are expensive: 4096 triangles (beyond
  ``max_edges``) and 60 quadrilaterals (240 edges, the 256-edge engine);
- ``poses``: start and goal with NaN, far outside the map, in another frame
  or in none, at ``--rate`` per second;
- ``params``: a parameter storm through the parameter service, as fast as
  the node answers (at most 8 requests in flight; one unanswered for 1 s is
  given up, as some storms got a few replies and then none):
  invalid values (each must be refused) and valid ones, including
  rebuild-forcing ones (``particles`` 170 <-> 180) every few seconds;
- ``recovered``: nothing again, to see the rate and memory come back;
- ``join`` (not in the default run): a process that joins the graph with a
  node, its publishers and a parameter client, and sends nothing: what the
  middleware alone does to the others when, say, RViz starts.

Per phase it prints the plans per second of the sim's frames (the attacker's
heavy frames carry a marked stamp and are not counted), the sim's frames
answered per second (a plan, a refusal or ``SKIPPED``), the mean plan time,
the longest silence beyond the plan time (for each sim frame, the wait from
its stamp to the planner's next output of any kind, plan or status, less the
plan time of the plan that output belongs to: the node may be busy planning,
but not quiet otherwise), the longest delivery (from a planner output's or
a sim frame's publishing to this process receiving it), the planner's
resident memory at the end of the phase against its start, and whether it
is still running.

The silence ends when the planner *published* its next output (the
middleware's source timestamp), so a stall in delivering it to this process
is not counted as the node's; the delivery column shows such stalls.

Every process runs on ``--transport``: ``udp`` (the default, the README's
advice) is loopback UDP alone, from ``config/fastdds_loopback_udp.xml``;
``shm`` is rmw_fastrtps's LOCALHOST pair with shared memory, where a process
joining the graph (any attack phase, and ``join``) can hold back one
process's sends for about 333 ms (Fast DDS's port health check; see the
README and ``join_stall.py``).
"""

from __future__ import annotations

import argparse
import bisect
import json
import math
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

from sepso_planner.demo import processes
from sepso_planner.demo.recorder import RECORD_QOS, STATUS_QOS, arrival_ns

DEFAULT_PHASES = ("quiet", "malformed", "heavy", "poses", "params", "recovered")
PHASES = (*DEFAULT_PHASES, "join")
MARK = 789  # the attacker's frames have nanosec % 1000 == MARK, so they are told from the sim's
ATTACKS = ("malformed", "heavy", "poses", "params", "join")
REPLY_TIMEOUT_S = 1.0  # a parameter request unanswered this long is given up, so the storm goes on


# -- the attacker (a process of its own) -----------------------------------------


def malformed_documents() -> list[str]:
    """Documents the codec must refuse, each cheap to send."""
    base = {"schema": "sepso_msgs_json/ObstacleArray", "version": 1,
            "header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "map"},
            "obstacles": [{"id": "a", "polygon": [[0, 0], [1, 0], [1, 1]], "velocity": [0, 0], "static": True}]}

    def variant(**changes) -> str:
        return json.dumps({**base, **changes})

    return [
        "not json at all",
        variant(version=9),
        variant(obstacles=[{"id": "a", "polygon": [[0, 0], [4, 2], [4, 0], [0, 3]], "velocity": [0, 0], "static": True}]),
        json.dumps(base).replace("[0, 0], [1, 0]", "[NaN, 0], [1, 0]"),
        variant(extra="field"),
        "[" * 5000 + "]" * 5000,
        variant(header={"stamp": {"sec": -1, "nanosec": 0}, "frame_id": "map"}),
    ]


def heavy_documents():
    """Two valid but expensive obstacle sets, checked and serialised once: 4096 triangles, 60 quadrilaterals."""
    import sepso_msgs_json
    from sepso_planner.engine.scene import Obstacle

    triangles = [Obstacle(f"t{k}", ((x, y), (x + 0.02, y), (x, y + 0.02)))
                 for k in range(4096) for x, y in [(0.1 + 0.05 * (k % 64), 0.1 + 0.05 * (k // 64))]]
    quads = [Obstacle(f"q{k}", ((x, y), (x + 0.05, y), (x + 0.05, y + 0.05), (x, y + 0.05)))
             for k in range(60) for x, y in [(0.2 + 0.3 * (k % 10), 2.2 + 0.2 * (k // 10))]]
    return [sepso_msgs_json.prepare(sepso_msgs_json.from_obstacles(obs, sepso_msgs_json.Stamp(0, 0), "map").obstacles)
            for obs in (triangles, quads)]


def marked_now(prepared) -> str:
    """``prepared`` under a header stamped now, marked as the attacker's (nanosec % 1000 == MARK)."""
    import sepso_msgs_json

    marked = time.time_ns() // 1000 * 1000 + MARK
    stamp = sepso_msgs_json.Stamp(marked // 10**9, marked % 10**9)
    return sepso_msgs_json.encode_prepared(sepso_msgs_json.Header(stamp, "map"), prepared)


def attack(kind: str, seconds: float, rate: float) -> None:
    """Run one attack for ``seconds`` at about ``rate`` messages per second (a process of its own)."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from std_msgs.msg import String

    from sepso_planner.nodes.qos import STATE_QOS

    rclpy.init()
    node = rclpy.create_node("attacker")
    obstacles = node.create_publisher(String, "obstacles", STATE_QOS)
    poses = [node.create_publisher(PoseStamped, name, STATE_QOS) for name in ("start", "goal")]
    params = node.create_client(SetParameters, "planner/set_parameters")
    bad_docs = malformed_documents()
    bad_poses = [(math.nan, 1.0, "map"), (1e6, 1.0, "map"), (1.0, 1.0, "odom"), (1.0, 1.0, "")]
    invalid = [("particles", 0), ("device", "tpu"), ("frame_id", "bad frame!"), ("plan_rate_hz", 1e-300),
               ("no_such_param", 1), ("bounds", [1.0, 0.0, 0.0, 1.0])]
    mix = [*invalid, ("alpha", None)]  # each invalid value, then a valid change, in turn
    period, k, t_end = 1.0 / rate, 0, time.monotonic() + seconds
    heavy = heavy_documents() if kind == "heavy" else None
    next_rebuild, particles, in_flight, refused, lost = time.monotonic() + 2.0, 170, [], 0, 0
    sent, answered, unready = 0, 0, 0  # requests sent and answered; turns the service was not ready (said at the end)
    while time.monotonic() < t_end:
        if kind == "malformed":
            obstacles.publish(String(data=bad_docs[k % len(bad_docs)]))
        elif kind == "heavy" and k % max(1, int(rate / 10)) == 0:  # heavy ones at about 10 per second
            obstacles.publish(String(data=marked_now(heavy[(k // max(1, int(rate / 10))) % 2])))
        elif kind == "poses":
            x, y, frame = bad_poses[k % len(bad_poses)]
            msg = PoseStamped()
            msg.header.frame_id, msg.pose.position.x, msg.pose.position.y = frame, x, y
            msg.pose.orientation.w = 1.0
            poses[k % 2].publish(msg)
        elif kind == "params" and not params.service_is_ready():
            unready += 1
        elif kind == "params" and len(in_flight) < 8:
            # Chosen by the requests sent, not the loop's turns: when a slot freed every third turn, every
            # request of a storm was the valid alpha change (2530 sent, 180 refused, none lost).
            name, value = mix[sent % len(mix)]
            if time.monotonic() > next_rebuild:  # a valid, rebuild-forcing change every few seconds
                particles = 350 - particles  # 170 <-> 180
                name, value, next_rebuild = "particles", particles, time.monotonic() + 4.0
            elif name == "alpha":  # a valid change that needs no rebuild
                value = 0.3 + 0.01 * (sent % 5)
            request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
            in_flight.append((params.call_async(request), time.monotonic()))
            sent += 1
        rclpy.spin_once(node, timeout_sec=0.0)
        before = len(in_flight)
        newly_refused, given_up, in_flight = settle(in_flight, time.monotonic())
        answered += before - len(in_flight) - len(given_up)
        for future in given_up:
            params.remove_pending_request(future)
        refused, lost, k = refused + newly_refused, lost + len(given_up), k + 1
        time.sleep(period)
    deadline = time.monotonic() + 10.0  # a reply to a client that is gone stalls the node's middleware ~100 ms
    while in_flight and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
        in_flight = [(f, at) for f, at in in_flight if not f.done()]
    if kind == "params":
        print(f"attacker: {sent} parameter requests sent, {refused} refused, {answered - refused} accepted, {lost} given "
              f"up unanswered after {REPLY_TIMEOUT_S:g} s; the service was not ready in {unready} of {k} turns"
              + (" (a weak storm)" if unready > k / 2 else ""), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def settle(in_flight: list, now: float, timeout: float = REPLY_TIMEOUT_S) -> tuple[int, list, list]:
    """Parameter requests ``[(future, sent)]``: how many were answered refused, the futures given up
    (unanswered for ``timeout`` seconds) and those still awaited.

    A reply may never come (seen: a client whose first few requests got answers and then none, its
    8 requests in flight for the rest of the phase), and a storm that waits for it stops.
    """
    answered = [f for f, _ in in_flight if f.done()]
    refused = sum(not f.result().results[0].successful for f in answered)
    waiting = [(f, sent) for f, sent in in_flight if not f.done() and now - sent < timeout]
    given_up = [f for f, sent in in_flight if not f.done() and now - sent >= timeout]
    return refused, given_up, waiting


# -- the watcher -----------------------------------------------------------------


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


class Watcher:
    """Records every plan and status the planner sends, with its arrival time."""

    def __init__(self):
        import rclpy
        from nav_msgs.msg import Path as PathMsg
        from std_msgs.msg import String


        from geometry_msgs.msg import PoseStamped

        self.node = rclpy.create_node("robustness_watcher")
        # (wall-clock time the planner published it, kind, frame stamp, status document); the sim stamps
        # frames with the wall clock
        self.events: list[tuple[float, str, tuple[int, int] | None, dict | None]] = []
        # (published, seconds until this process received it): the planner's outputs and the sim's start poses
        self.deliveries: list[tuple[float, float]] = []
        self.frames: list[tuple[int, int]] = []  # stamps of the sim's frames, from its start poses
        self.stall_probe: tuple[int, float] | None = None  # (planner pid, seconds): SIGUSR1 it once a silence is this long
        self._last_output, self._probed = time.monotonic(), False
        self.node.create_subscription(PathMsg, "plan", self._on_plan, RECORD_QOS)
        self.node.create_subscription(String, "plan_status", self._on_status, STATUS_QOS)
        self.node.create_subscription(PoseStamped, "start", self._on_start, RECORD_QOS)

    def _on_plan(self, msg, info) -> None:
        self._record(info, "plan", (msg.header.stamp.sec, msg.header.stamp.nanosec), None)

    def _on_status(self, msg, info) -> None:
        from sepso_planner.nodes import plan_report

        doc = plan_report.parse(msg.data)
        fs = doc.get("frame_stamp")
        self._record(info, "status", None if fs is None else (fs["sec"], fs["nanosec"]), doc)

    def _record(self, info, kind: str, stamp, doc) -> None:
        """An output at the time the planner published it."""
        self._heard()
        self.events.append((self._delivered(info), kind, stamp, doc))

    def _delivered(self, info) -> float:
        """When a message was published, noting how long it took to get here (``MessageInfo`` timestamps, so
        this process's own scheduling is not counted)."""
        received = arrival_ns(info)
        published = (info.get("source_timestamp") or received) * 1e-9
        self.deliveries.append((published, received * 1e-9 - published))
        return published

    def _on_start(self, msg, info) -> None:
        self._delivered(info)
        if msg.header.stamp.sec > 0 and msg.header.frame_id:  # not the attacker's poses
            self.frames.append((msg.header.stamp.sec, msg.header.stamp.nanosec))

    def _heard(self) -> None:
        self._last_output, self._probed = time.monotonic(), False

    def spin_for(self, seconds: float) -> None:
        import rclpy

        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.01)
            if self.stall_probe and not self._probed and time.monotonic() - self._last_output > self.stall_probe[1]:
                os.kill(self.stall_probe[0], signal.SIGUSR1)  # the node prints every thread's stack into its log
                self._probed = True

    def ready(self) -> bool:
        """READY seen, or (joined late: plan_status keeps only its latest) a frame answered."""
        return any(doc is not None and doc["code"] != 20 for *_, doc in self.events)


def longest_silence_s(frames: list[tuple[int, int]], events, t0: float, t1: float) -> float:
    """Over the sim frames stamped in [t0, t1): the longest wait from a frame to the node's next output,
    less the plan time of the plan that output belongs to (wall-clock seconds).

    ``events`` come in the order the watcher's callbacks ran, which is not the
    order they arrived in (plans and statuses are two subscriptions; up to
    70 ms apart under load), so they are put in arrival order first.
    """
    events = sorted(events, key=lambda e: e[0])
    plan_s = {stamp: doc["plan_time_ms"] / 1e3 for _, _, stamp, doc in events if doc is not None and "plan_time_ms" in doc}
    times = [e[0] for e in events]
    longest = 0.0
    for stamp in frames:
        sent = stamp[0] + stamp[1] * 1e-9
        if not t0 <= sent < t1:
            continue
        k = bisect.bisect_left(times, sent)
        if k == len(times):  # nothing after it: silent until the end of the phase
            longest = max(longest, t1 - sent)
            continue
        t, _, answered, _ = events[k]
        longest = max(longest, t - sent - plan_s.get(answered, 0.0))
    return longest


def answered_per_s(frames: list[tuple[int, int]], events, t0: float, t1: float) -> float:
    """Sim frames stamped in [t0, t1) that got a final answer (a plan's status, a refusal, SKIPPED), per second."""
    from sepso_planner.nodes import plan_report

    closed = {stamp for _, _, stamp, doc in events if doc is not None and stamp is not None and plan_report.is_final(doc)}
    return sum(1 for f in frames if t0 <= f[0] + f[1] * 1e-9 < t1 and f in closed) / (t1 - t0)


def longest_delivery_s(deliveries: list[tuple[float, float]], t0: float, t1: float) -> float:
    """The longest wait from a message published in [t0, t1) (a planner output or a sim frame's start pose)
    to the watcher receiving it."""
    return max((delay for published, delay in deliveries if t0 <= published < t1), default=0.0)


def phase_figures(events, frames, t0: float, t1: float, deliveries=()) -> dict:
    """Plans per second of the sim's frames, frames answered, plan time, silence, delivery and refusals in [t0, t1)
    (wall clock)."""
    window = [e for e in events if t0 <= e[0] < t1]
    plans = [e for e in window if e[1] == "plan" and e[2][1] % 1000 != MARK]
    longest = longest_silence_s(frames, events, t0, t1)
    refused = sum(1 for *_, doc in window if doc is not None and doc["code"] < 20 and doc["status"] != "OK")
    outcomes = Counter(doc["status"] for *_, doc in window if doc is not None)
    plan_ms = [doc["plan_time_ms"] for *_, doc in window if doc is not None and "plan_time_ms" in doc]
    return {"plans_per_s": len(plans) / (t1 - t0), "answered_per_s": answered_per_s(frames, events, t0, t1),
            "longest_silence_ms": 1e3 * longest, "longest_delivery_ms": 1e3 * longest_delivery_s(deliveries, t0, t1),
            "refusals": refused,
            "plan_ms_mean": sum(plan_ms) / len(plan_ms) if plan_ms else float("nan"),
            "statuses": dict(outcomes.most_common())}


def run(args) -> list[dict]:
    import rclpy

    domain = processes.unique_domain_id()
    os.environ.update(processes.node_environment(domain, args.transport))  # the attacker inherits it
    overrides = {"sim": {"scenario": "paper", "rate_hz": args.frame_rate, "time_scale": 10.0, "lockstep": False},
                 "planner": {"device": args.device, "compile": not args.no_compile, "publish_markers": False,
                             "prebuilt_engines": not args.no_prebuilt}}
    params = processes.write_params_file(args.out / "params.yaml", overrides)
    rclpy.init(args=[])
    watcher = Watcher()
    rows, windows = [], []
    try:
        with processes.NodeProcesses(params, args.out / "logs", domain, transport=args.transport) as nodes:
            pid = nodes.procs["planner"].pid
            deadline = time.monotonic() + args.startup_timeout
            while not watcher.ready():
                if nodes.failed() or time.monotonic() > deadline:
                    raise RuntimeError(f"planner not ready (exited: {nodes.failed()}):\n{nodes.log('planner')[-1500:]}")
                watcher.spin_for(0.1)
            watcher.spin_for(3.0)  # settle
            rss_start = rss_mb(pid)
            if args.dump_stalls:
                watcher.stall_probe = (pid, args.dump_stalls / 1e3)
            for phase in args.phases:
                attacker = None
                if phase in ATTACKS:
                    attacker = subprocess.Popen([sys.executable, __file__, "--attack", phase, "--seconds",
                                                 str(args.seconds + 2), "--rate", str(args.rate)])
                    watcher.spin_for(2.0)  # the attacker's start-up and discovery
                t0 = time.time()
                watcher.spin_for(args.seconds)
                t1 = time.time()
                windows.append((phase, t0, t1))
                if attacker is not None:  # spun meanwhile: a watcher that stops reading loses what its queue cannot hold
                    deadline = time.monotonic() + 30.0
                    while attacker.poll() is None and time.monotonic() < deadline:
                        watcher.spin_for(0.05)
                alive = nodes.procs["planner"].poll() is None
                row = {"phase": phase, **phase_figures(watcher.events, watcher.frames, t0, t1, watcher.deliveries),
                       "rss_mb": rss_mb(pid) if alive else float("nan"), "alive": alive}
                rows.append(row)
                print(format_row(row, rss_start), flush=True)
                if not alive:
                    break
                watcher.spin_for(2.0)  # the tail of the phase, not counted in the next one
    finally:
        write_events(args.out / "events.json", watcher, windows)
        watcher.node.destroy_node()
        rclpy.try_shutdown()
    for row in rows:
        row["rss_mb_start"] = rss_start
    return rows


def write_events(path: Path, watcher: Watcher, windows: list[tuple[str, float, float]]) -> None:
    """Every plan and status the watcher saw, the sim's frame stamps and each phase's window, as JSON: to find what
    made a silence."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"phases": windows, "frames": watcher.frames, "events": watcher.events,
                                "deliveries": watcher.deliveries}))


HEADER = (f"{'phase':<10} {'plans/s':>8} {'answered/s':>10} {'plan ms':>8} {'silence ms':>11} {'delivery ms':>12} {'refusals':>9} {'RSS MiB':>8} {'vs start':>9} {'alive':>6}  "
          "most frequent statuses")


def format_row(row: dict, rss_start: float) -> str:
    return (f"{row['phase']:<10} {row['plans_per_s']:8.1f} {row['answered_per_s']:10.1f} {row['plan_ms_mean']:8.1f} {row['longest_silence_ms']:11.1f} {row['longest_delivery_ms']:12.1f} {row['refusals']:9d} "
            f"{row['rss_mb']:8.1f} {row['rss_mb'] - rss_start:+9.1f} {str(row['alive']):>6}  "
            + ", ".join(f"{k} {v}" for k, v in list(row["statuses"].items())[:4]))


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--phases", default=",".join(DEFAULT_PHASES),
                   help=f"comma-separated, from {', '.join(PHASES)} (default: all but join)")
    p.add_argument("--seconds", type=float, default=30.0, help="length of each phase (default 30)")
    p.add_argument("--rate", type=float, default=300.0, help="attack messages per second (default 300)")
    p.add_argument("--frame-rate", type=float, default=30.0, help="sim frames per second (default 30)")
    p.add_argument("--transport", choices=processes.TRANSPORTS, default="udp",
                   help="udp: loopback UDP alone (default); shm: rmw_fastrtps's LOCALHOST shared memory and UDP")
    p.add_argument("--device", default="auto")
    p.add_argument("--no-compile", action="store_true")
    p.add_argument("--no-prebuilt", action="store_true",
                   help="the planner compiles rebuilds in its own process (prebuilt_engines: false)")
    p.add_argument("--dump-stalls", type=float, default=0.0, metavar="MS",
                   help="once nothing has come from the planner for this long, have it print every thread's stack into "
                        "its log (SIGUSR1)")
    p.add_argument("--startup-timeout", type=float, default=900.0, help="for the start-up compile (default 900 s)")
    p.add_argument("--out", type=Path, default=Path("bench/out/robustness"))
    p.add_argument("--json", metavar="PATH", help="also write the rows as JSON")
    p.add_argument("--attack", choices=ATTACKS, help=argparse.SUPPRESS)  # the attacker process itself
    args = p.parse_args(argv)
    args.phases = args.phases.split(",")
    unknown = [ph for ph in args.phases if ph not in PHASES]
    if unknown:
        p.error(f"unknown phase(s) {unknown}; choose from {list(PHASES)}")
    if args.seconds <= 0 or args.rate <= 0:
        p.error("--seconds and --rate must be > 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.attack:
        attack(args.attack, args.seconds, args.rate)
        return 0
    print(f"transport: {args.transport}", flush=True)
    print(HEADER, flush=True)
    try:
        rows = run(args)
    except RuntimeError as exc:
        print(f"robustness: {exc}", file=sys.stderr)
        return 1
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0 if rows and all(r["alive"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
