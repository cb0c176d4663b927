"""Quality benchmark: a one-frame smoke run, and the shapely check agreeing with the engine's."""

import csv
import json

import numpy as np
import pytest
import torch

import quality
from sepso_planner.demo.shapely_check import path_collides
from sepso_planner.engine.geometry import contact_count
from sepso_planner.engine.scene import Bounds, Obstacle, Scene

JSON_KEYS = {
    "scenario", "planner", "frames", "ms_mean", "ms_p95", "ms_p95_solvable", "plans_per_s",
    "length_ratio_to_optimum", "frames_colliding", "frames_no_path",
}
SQUARE = ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0))
PATHS = {  # name: (path (P, 2), touches or enters the square)
    "through": ([(0.0, 1.5), (3.0, 1.5)], True),
    "beside": ([(0.0, 0.5), (3.0, 0.5)], False),
    "bends around": ([(0.0, 0.5), (2.5, 0.5), (2.5, 3.0)], False),
    "touches a vertex": ([(0.0, 0.0), (3.0, 3.0)], True),
    "grazes a vertex": ([(0.0, 2.0), (1.0, 2.0), (1.0, 3.0)], True),
    "along an edge": ([(0.0, 1.0), (3.0, 1.0)], True),
    "inside": ([(1.2, 1.2), (1.8, 1.8)], True),
    "ends on the boundary": ([(0.0, 1.5), (1.0, 1.5)], True),
}


def test_one_frame_smoke_run_writes_table_csv_png_and_json(tmp_path, capsys):
    out, js = tmp_path / "out", tmp_path / "rows.json"
    rc = quality.main(["--frames", "1", "--scenarios", "paper", "--no-compile", "--threads", "1",
                       "--out", str(out), "--json", str(js)])
    assert rc == 0
    table = capsys.readouterr().out
    for planner in quality.PLANNERS:
        assert planner in table
    rows = json.loads(js.read_text())
    assert [r["planner"] for r in rows] == list(quality.PLANNERS)
    for r in rows:
        assert JSON_KEYS <= set(r) and r["scenario"] == "paper" and r["frames"] == 1
    optimum = next(r for r in rows if r["planner"] == quality.OPTIMUM)
    assert optimum["length_ratio_to_optimum"] == pytest.approx(1.0) and optimum["frames_no_path"] == 0
    with open(out / "quality.csv") as fh:
        assert len(list(csv.DictReader(fh))) == len(quality.PLANNERS)
    assert (out / "quality.png").stat().st_size > 0


def test_the_solvable_p95_leaves_out_frames_without_any_path():
    """A planner that searches 100 ms where no path exists keeps a 10 ms p95 over the frames that have one."""
    scene = Scene((), Bounds(0.0, 0.0, 4.0, 4.0))
    frames = [(scene, (0.5, 0.5), (3.5, 3.5))] * 20
    line = np.array([(0.5, 0.5), (3.5, 3.5)])
    optimum = [quality.Outcome(0.001, None if i < 2 else line) for i in range(20)]
    outcomes = [quality.Outcome(0.1 if i < 2 else 0.01, None if i < 2 else line) for i in range(20)]
    row = quality.summarise("toy", "slow_on_misses", outcomes, optimum, frames)
    assert row["ms_p95"] > 50.0 and row["ms_p95_solvable"] == pytest.approx(10.0)


def test_on_a_map_sepso_is_never_below_the_reference_and_its_paths_clear_the_walls(tmp_path):
    js = tmp_path / "rows.json"
    rc = quality.main(["--frames", "2", "--scenarios", "depot", "--no-compile", "--threads", "1",
                       "--out", str(tmp_path / "out"), "--json", str(js)])
    assert rc == 0
    rows = {r["planner"]: r for r in json.loads(js.read_text())}
    sepso = rows["sepso_default"]
    assert sepso["frames_no_path"] < 2 and sepso["frames_colliding"] == 0  # walls, boxes and walkers by shapely
    assert sepso["length_ratio_to_optimum"] >= 1.0  # the reference is a lower bound
    assert rows[quality.OPTIMUM]["frames_no_path"] == 0


def test_unknown_scenario_is_a_clean_error(tmp_path, capsys):
    assert quality.main(["--frames", "1", "--scenarios", "no_such_scene", "--out", str(tmp_path)]) == 2
    assert "no_such_scene" in capsys.readouterr().err


@pytest.mark.parametrize("radius", [0.0, 0.1])
def test_shapely_check_agrees_with_the_engine_contact_count(radius):
    scene = Scene((Obstacle("square", SQUARE),), Bounds(-1, -1, 4, 4), radius)
    tensors = scene.to_tensors(16, "cpu", torch.float64)
    for name, (path, touches) in PATHS.items():
        engine = float(contact_count(torch.tensor([path], dtype=torch.float64), tensors.edges, radius)[0]) > 0
        independent = path_collides(np.array(path), [SQUARE], radius)
        assert engine == independent, name
        if radius == 0:
            assert independent == touches, name


def test_shapely_check_agrees_with_the_engine_on_a_batch_of_random_paths():
    rng = np.random.default_rng(42)
    scene = Scene((Obstacle("square", SQUARE),), Bounds(-1, -1, 4, 4))
    tensors = scene.to_tensors(16, "cpu", torch.float64)
    paths = rng.uniform(-0.5, 3.5, (200, 4, 2))  # (B, P, 2)
    engine = (contact_count(torch.as_tensor(paths), tensors.edges, 0.0) > 0).numpy()
    independent = np.array([path_collides(p, [SQUARE]) for p in paths])
    np.testing.assert_array_equal(engine, independent)
