"""The planner's timer mode (plan_rate_hz > 0) in a graph: sim at 30 Hz and planner at 4 Hz as two processes.

Plans come at about the planner's rate, each on the newest frame it has; the
frames in between are skipped, never queued (a queue would make each plan
older than the one before).
"""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest

from sepso_planner.demo import processes
from sepso_planner.demo.recorder import FrameRecorder

from ros_graph import Graph, unique_domain_id

SIM_HZ, PLAN_HZ = 30.0, 4.0
WINDOW_S = 4.0  # measured after the first plan
OVERRIDES = {
    "sim": {"scenario": "paper", "lockstep": False, "rate_hz": SIM_HZ, "time_scale": 10.0},
    "planner": {"compile": False, "device": "cpu", "particles": 100, "plan_rate_hz": PLAN_HZ,
                "bounds": [0.05, 0.05, 3.60, 3.60], "publish_markers": False},
}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Both nodes and a recorder; yields the records of every frame seen in the window, and the exit codes."""
    out = tmp_path_factory.mktemp("timer")
    domain = unique_domain_id()
    params = processes.write_params_file(out / "params.yaml", OVERRIDES)
    g = Graph(domain_id=domain)
    recorder = g.add(FrameRecorder(context=g.context))
    with processes.NodeProcesses(params, out / "logs", domain) as nodes:
        started = g.spin_until(lambda: recorder.completed or bool(nodes.failed()), timeout=120.0)
        before = {r.stamp for r in (*recorder.completed, *recorder.pending)}
        t0 = time.monotonic()
        g.spin_for(WINDOW_S)
        window = time.monotonic() - t0
        codes = nodes.stop(signal.SIGTERM)
        logs = {name: nodes.log(name) for name in processes.NODES}
    g.spin_for(0.5)  # take what already arrived: a plan's status can be taken before its path
    records = [r for r in (*recorder.completed, *recorder.pending) if r.stamp not in before]
    g.close()
    assert started and not nodes.failed() or recorder.completed, logs
    yield sorted(records, key=lambda r: r.stamp), window, codes, logs


def answered(records):
    return [r for r in records if r.status is not None]


def test_plans_arrive_at_about_the_configured_rate(run):
    records, window, *_ = run
    arrivals = np.array([r.arrived_ns["status"] for r in answered(records)]) * 1e-9
    assert len(arrivals) >= 0.5 * PLAN_HZ * window, len(arrivals)
    rate = (len(arrivals) - 1) / (arrivals.max() - arrivals.min())
    assert 0.6 * PLAN_HZ <= rate <= 1.25 * PLAN_HZ, rate  # loosely: the cores are shared


def test_every_plan_is_on_the_latest_frame_and_the_frames_between_are_skipped(run):
    records, *_ = run
    planned = answered(records)
    stamps = [r.stamp for r in sorted(planned, key=lambda r: r.arrived_ns["status"])]
    # Never an older frame; the same one again only if no newer frame came in a plan period (a busy sim).
    assert stamps == sorted(stamps), stamps
    # Every answer is a plan that ran, and an OK one came with its path. With this small eager swarm about
    # one plan in 150 ends without a free path in its 50 iterations (seen in a full run here): the engine's
    # search, not the timer this test is about; most are OK.
    detail = [(r.stamp, r.status["status"], r.path is None, sorted(r.arrived_ns)) for r in planned]
    assert all(r.status["status"] in ("OK", "NO_COLLISION_FREE_PATH") for r in planned), detail
    assert all(r.path is not None for r in planned if r.status["status"] == "OK"), detail
    assert sum(r.status["status"] == "OK" for r in planned) >= 0.9 * len(planned), detail
    assert len(planned) <= 0.5 * len(records), (len(planned), len(records))  # about PLAN_HZ / SIM_HZ of them


def test_each_plan_uses_the_latest_frame_so_answers_do_not_age(run):
    """Queued frames would age by a plan period with every plan; the latest frame is at most a few sim periods old."""
    records, *_ = run
    planned = answered(records)
    age_at_plan_s = np.array([r.latency_ms("status") - r.status["plan_time_ms"] for r in planned]) * 1e-3
    assert np.median(age_at_plan_s) < 0.2 and age_at_plan_s.max() < 1.0, age_at_plan_s


def test_both_nodes_exit_cleanly_on_sigterm(run):
    *_, codes, logs = run
    assert codes == {"sim": 0, "planner": 0}, logs
    assert all("Traceback" not in text for text in logs.values()), logs
