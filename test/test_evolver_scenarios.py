"""Many scenarios in one objective: each part on its own chunk streams, the score their mean; held-out work."""

import csv

import numpy as np
import pytest
import torch

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import MAP_WAYPOINTS, ROBOT_RADIUS_M, PlannerConfig
from sepso_planner.engine.hyperparams import HyperParams
from sepso_planner.engine.planner import Planner
from sepso_planner.evolver import cli, holdout, problems, scenarios
from sepso_planner.evolver.backends import LocalBackend
from sepso_planner.evolver.chunks import Evaluator, chunk_bounds
from sepso_planner.evolver.objectives import LFVObjective
from sepso_planner.evolver.streams import LOWER_STREAM, generator
from sepso_sim import scenario as scenario_io
from sepso_sim.frames import stepped_frames

PAPER_PATH = hyperparams.load(hyperparams.shipped("paper_sepso_path")).table


@pytest.fixture(autouse=True)
def one_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def by_hand_lfv_after_one_iteration(problem, gen, repeats, groups, particles):
    """The LFV of a one-iteration run: the best initial sphere fitness, from the run's first draw, mean over repeats."""
    lo, hi = problem.lower, problem.upper
    u = torch.rand((len(lo), repeats, groups, particles), generator=gen)  # (D, K, G, N) shared by the candidates
    x = lo[:, None, None, None] + (hi - lo)[:, None, None, None] * u
    return float((x * x).sum(0).reshape(repeats, -1).min(dim=1).values.double().mean())


def test_multi_scenario_score_is_the_mean_of_every_parts_chunk_streams_by_hand():
    parts = (problems.benchmark("sphere", dims=2, bound=1.0), problems.benchmark("sphere", dims=3, bound=2.0))
    objectives = tuple(LFVObjective(p, particles=3, iterations=1, repeats=2) for p in parts)
    evaluator = Evaluator(objectives, ("small", "wide"), LocalBackend(), chunks=2)
    tables = np.random.default_rng(0).uniform(0.1, 1.0, size=(5, 4, 6))  # H = 5 in chunks of 3 and 2
    result = evaluator.evaluate(tables, (7, 4, LOWER_STREAM))
    assert chunk_bounds(5, 2) == [(0, 3), (3, 5)]
    expected = np.empty((2, 5))
    for p, problem in enumerate(parts):
        for c, (a, b) in enumerate(chunk_bounds(5, 2)):
            expected[p, a:b] = by_hand_lfv_after_one_iteration(problem, generator(7, 4, LOWER_STREAM, p, c), 2, 4, 3)
    np.testing.assert_allclose(result.parts, expected, rtol=1e-6)
    np.testing.assert_allclose(result.scores, expected.mean(axis=0), rtol=1e-6)
    assert expected[0, 0] != expected[0, 3] and expected[0, 0] != expected[1, 0]  # every chunk and part draws anew
    assert result.evaluations == 2 * 5 * 2 * 4 * 3


def test_specs_take_their_own_keys_and_the_commands_defaults():
    defaults = {"frames": 20, "frame_step": 1, "repeats": 1, "frame": 0}
    paper, depot = scenarios.parse_specs(["paper", "depot:frames=5:step=3:repeats=2"], defaults)
    assert (paper.name, paper.frames, paper.frame_step, paper.repeats) == ("paper", 20, 1, 1)
    assert (depot.label, depot.name, depot.frames, depot.frame_step, depot.repeats) == (
        "depot:frames=5:step=3:repeats=2", "depot", 5, 3, 2)
    for bad, message in (("paper:speed=2", "keys frames"), ("paper:frames=0", ">= 1"), ("paper:frames=x", "integer")):
        with pytest.raises(ValueError, match=message):
            scenarios.parse_spec(bad, defaults)
    with pytest.raises(ValueError, match="named twice"):
        scenarios.parse_specs(["paper", "paper"], defaults)


def test_a_map_part_is_planned_as_the_node_plans_a_map_unless_its_spec_says_otherwise():
    defaults = {"frames": 20, "frame_step": 1, "repeats": 1, "frame": 0}
    base = PlannerConfig(device="cpu")
    paper, depot, narrow = scenarios.parse_specs(["paper", "depot", "depot:waypoints=24:radius=0.2"], defaults)
    assert paper.planned_as(base, on_map=False) == (base, 0.0)
    config, radius = depot.planned_as(base, on_map=True)
    assert (config.waypoints, radius) == (MAP_WAYPOINTS, ROBOT_RADIUS_M)
    config, radius = narrow.planned_as(base, on_map=True)
    assert (config.waypoints, radius) == (24, 0.2)
    assert narrow.settings("episode")["waypoints"] == 24 and narrow.settings("episode")["radius"] == 0.2
    for bad, message in (("depot:radius=-1", ">= 0.0"), ("depot:radius=inf", "finite"), ("depot:waypoints=0.5", "integer")):
        with pytest.raises(ValueError, match=message):
            scenarios.parse_spec(bad, defaults)


TINY_PATH = ["--particles", "6", "--candidates-per-group", "1", "--evolutions", "2", "--no-compile",
             "--threads", "1", "--chunks", "3"]


def test_a_map_scenario_and_the_paper_in_one_run_log_each_part(tmp_path):
    out = tmp_path / "two.yaml"
    code = cli.main([*TINY_PATH, "--scenario", "paper:frames=2", "depot:frames=1:repeats=2", "--out", str(out),
                     "--log-dir", str(tmp_path / "log")])
    assert code == 0
    meta = hyperparams.load(out).metadata
    assert [s["name"] for s in meta["scenario"]] == ["paper", "depot"] and meta["scenario"][1]["repeats"] == 2
    rows = list(csv.DictReader((tmp_path / "log" / "history.csv").open()))
    assert len(rows) == 2
    for row in rows:
        parts = [float(row["best_paper:frames=2"]), float(row["best_depot:frames=1:repeats=2"])]
        assert float(row["best_score"]) == pytest.approx(np.mean(parts))
    assert float(rows[-1]["best_score"]) == pytest.approx(meta["score"])


def test_held_out_seeds_are_planner_seeds_and_the_paper_set_is_scored_beside(tmp_path):
    out = tmp_path / "held.yaml"
    code = cli.main([*TINY_PATH, "--evolutions", "1", "--scenario", "paper:frames=1",
                     "--holdout", "paper:frames=2", "seeds=11,12", "--out", str(out), "--log-dir", str(tmp_path / "log")])
    assert code == 0
    held = hyperparams.load(out).metadata["holdout"]
    assert held["seeds"] == [11, 12] and held["reference"] == holdout.REFERENCE
    assert [s["label"] for s in held["scenarios"]] == ["paper:frames=2"]
    ours, paper = held["results"]["paper:frames=2"]["evolved"], held["results"]["paper:frames=2"][holdout.REFERENCE]
    assert held["mean_score"] == {"evolved": ours["score"], holdout.REFERENCE: paper["score"]}
    # the reference's held-out lengths are what the planner itself plans with those seeds
    lengths = []
    for seed in (11, 12):
        planner = Planner(PlannerConfig(particles=6, compile=False, device="cpu", seed=seed), HyperParams(PAPER_PATH))
        lengths += [planner.plan(*frame).length for frame in stepped_frames(scenario_io.load("paper"), 2)]
    assert paper["length_m"] == pytest.approx(np.mean(lengths), abs=1e-4)


@pytest.mark.parametrize("argv, message", [
    (["--problem", "sphere", "--holdout", "paper"], "--holdout needs --problem path"),
    (["--groups", "4", "--init", "none", "--holdout", "seeds=1"], "a table of 8 groups"),
    (["--holdout", "seeds=1,x"], "seeds=S1,S2"),
    (["--scenario", "paper:step=0"], ">= 1"),
    (["--address", "auto"], "need --backend ray"),
])
def test_bad_scenario_and_holdout_arguments_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([*argv, "--out", "x.yaml"])
    assert exc.value.code == 2 and message in capsys.readouterr().err
