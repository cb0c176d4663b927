"""Sim and planner as two processes in lockstep: every frame gets a truly collision-free path from start to goal."""

from __future__ import annotations

import signal

import pytest
from diagnostic_msgs.msg import DiagnosticArray

from sepso_planner.demo import processes
from sepso_planner.demo.recorder import FrameRecorder
from sepso_planner.demo.summary import ends_match, truly_free

from ros_graph import Graph, unique_domain_id

FRAMES = 50
OVERRIDES = {
    "sim": {"scenario": "paper", "lockstep": True, "rate_hz": 10.0, "time_scale": 10.0},  # 1 s per frame, as the paper
    # Eager here (no compile wait), so an iteration takes 10-150 ms and the node's 15 ms budget and 0.1 s limit
    # would stop most plans after an iteration or two: AT decides instead, as in the paper (with the budget, frame
    # 38 of 50 found no free path in 50 iterations, once polish rounds went from 8 to 4).
    "planner": {"compile": False, "device": "cpu", "bounds": [0.05, 0.05, 3.60, 3.60], "time_budget_s": 0.0,
                "max_plan_time_s": 2.0},
}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Both nodes, a recorder and a /diagnostics listener; yields after FRAMES frames, stops with SIGTERM."""
    out = tmp_path_factory.mktemp("graph")
    domain = unique_domain_id()
    params = processes.write_params_file(out / "params.yaml", OVERRIDES)
    g = Graph(domain_id=domain)
    recorder = g.add(FrameRecorder(context=g.context))
    diagnostics = []
    recorder.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
    with processes.NodeProcesses(params, out / "logs", domain) as nodes:
        done = g.spin_until(lambda: len(recorder.completed) >= FRAMES or bool(nodes.failed()), timeout=240.0)
        g.spin_until(lambda: bool(diagnostics), timeout=5.0)
        codes = nodes.stop(signal.SIGTERM)
        logs = {name: nodes.log(name) for name in processes.NODES}
    g.close()
    assert done and not nodes.failed() or len(recorder.completed) >= FRAMES, logs
    frames = sorted(recorder.completed, key=lambda f: f.stamp)[:FRAMES]  # completion order may differ
    yield frames, diagnostics, codes, logs


def test_every_frame_gets_a_path(run):
    frames, *_ = run
    assert len(frames) == FRAMES
    assert [f.status["status"] for f in frames] == ["OK"] * FRAMES, repr([f.status for f in frames if f.status["status"] != "OK"])
    assert all(f.path is not None for f in frames)


def test_each_path_runs_from_that_frames_start_to_its_goal(run):
    frames, *_ = run
    assert all(ends_match(f) for f in frames)


def test_paths_are_free_against_the_sims_own_obstacles_checked_with_shapely(run):
    frames, *_ = run
    assert all(truly_free(f) for f in frames)


def test_frames_are_consecutive_sim_frames(run):
    """Lockstep: no frame is skipped, so the start moves 3 cm per frame as in the paper."""
    frames, *_ = run
    steps = [abs(b.start[1] - a.start[1]) for a, b in zip(frames, frames[1:])]  # (FRAMES - 1,)
    assert all(abs(s - 0.03) < 1e-9 or s < 0.03 for s in steps), steps  # 3 cm, or less at a bounce
    assert sum(abs(s - 0.03) < 1e-9 for s in steps) >= len(steps) - 3


def test_status_and_diagnostics_arrive(run):
    frames, diagnostics, *_ = run
    assert all(f.status["iterations"] > 0 and f.status["plan_time_ms"] > 0 for f in frames)
    values = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
    assert float(values["collision_free_ratio"]) == 1.0 and int(values["plans"]) >= 1


def test_both_nodes_exit_cleanly_on_sigterm(run):
    *_, codes, logs = run
    assert codes == {"sim": 0, "planner": 0}, logs
    assert all("Traceback" not in text for text in logs.values()), logs
