"""The ``evolve`` command as a user runs it: clear errors, a tiny run's files, Ctrl-C, resume."""

import csv

import numpy as np
import pytest
import torch
import yaml

import sepso_planner
from sepso_planner.engine import hyperparams
from sepso_planner.evolver import cli
from sepso_planner.evolver.workflow import Workflow

TINY = ["--problem", "sphere", "--dims", "4", "--particles", "3", "--iterations", "15",
        "--candidates-per-group", "1", "--no-compile", "--threads", "1"]


def run(tmp_path, *extra, evolutions=3):
    out = tmp_path / "evolved_sphere.yaml"
    argv = [*TINY, "--evolutions", str(evolutions), "--out", str(out), "--log-dir", str(tmp_path / "log"), *extra]
    return cli.main(argv), out


@pytest.fixture(autouse=True)
def restore_threads():
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


@pytest.mark.parametrize("argv, message", [
    (["--evolutions", "0", "--out", "x.yaml"], "positive integer"),
    (["--problem", "sphere", "--objective", "episode", "--out", "x.yaml"], "needs --problem path"),
    (["--problem", "ackley", "--out", "x.yaml"], "invalid choice"),
    (["--device", "tpu", "--out", "x.yaml"], "device must be one of"),
    (["--init", "no_such_set", "--out", "x.yaml"], "no_such_set"),
    (["--problem", "sphere"], "--out"),
])
def test_bad_arguments_exit_2_with_a_message(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_ros_arguments_are_ignored():
    assert cli.strip_ros_args(["--seed", "3", "--ros-args", "-r", "__node:=evolve", "--", "--resume"]) == [
        "--seed", "3", "--resume"]
    assert cli.strip_ros_args(["--ros-args", "-p", "a:=1"]) == []


def test_a_tiny_run_writes_yaml_csv_and_png_with_metadata(tmp_path):
    code, out = run(tmp_path, "--final-repeats", "2", "--ros-args", "-r", "__node:=evolve")
    assert code == 0
    hp = hyperparams.load(out, expect_groups=8)
    meta = hp.metadata
    assert meta["problem"] == "sphere" and meta["objective"] == "lfv" and meta["evolutions"] == 3
    assert meta["package_version"] == sepso_planner.__version__ and meta["seed"] == 0
    assert {"scenario", "score", "date"} <= set(meta)
    rows = list(csv.DictReader((tmp_path / "log" / "history.csv").open()))
    assert [int(r["evolution"]) for r in rows] == [1, 2, 3]
    assert float(rows[-1]["best_score"]) == pytest.approx(meta["best_score_seen"])
    assert meta["final_repeats"] == 2 and np.isfinite(meta["score"])
    assert (tmp_path / "log" / "curve.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="has 8 groups but the planner is configured for 4"):
        hyperparams.load(out, expect_groups=4)


def test_ctrl_c_saves_and_resume_ends_where_an_uninterrupted_run_ends(tmp_path, monkeypatch, capsys):
    straight, out = run(tmp_path / "straight", evolutions=4)
    expected = hyperparams.load(out).table

    real_step, calls = Workflow.step, []

    def step_then_interrupt(self):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real_step(self)

    monkeypatch.setattr(Workflow, "step", step_then_interrupt)
    code, out = run(tmp_path / "cut", "--checkpoint-every", "1", evolutions=4)
    err = capsys.readouterr().err
    assert code == 130 and "interrupted after 2 of 4" in err and "Traceback" not in err
    assert hyperparams.load(out).metadata["evolutions"] == 2
    monkeypatch.setattr(Workflow, "step", real_step)
    code, out = run(tmp_path / "cut", "--resume", evolutions=4)
    assert code == 0 and straight == 0
    rows = list(csv.DictReader((tmp_path / "cut" / "log" / "history.csv").open()))
    assert [int(r["evolution"]) for r in rows] == [1, 2, 3, 4]
    np.testing.assert_array_equal(hyperparams.load(out).table, expected)


def test_resume_refuses_a_checkpoint_of_another_run(tmp_path, capsys):
    assert run(tmp_path, evolutions=1)[0] == 0
    code, _ = run(tmp_path, "--resume", "--seed", "5", evolutions=2)
    assert code == 2 and "different run" in capsys.readouterr().err


def test_shipped_evolved_files_load_with_the_planner_loader():
    for path in sorted(hyperparams.SHIPPED_DIR.glob("evolved_*.yaml")):
        hp = hyperparams.load(path, expect_groups=8)
        assert hp.metadata["source"].startswith("sepso_planner evolve")
        assert hp.metadata["name"] == path.stem
        assert yaml.safe_load(path.read_text())["sepso_hyperparams"]["metadata"]["evolutions"] >= 1
