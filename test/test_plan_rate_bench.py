"""The plan-rate benchmark runs end to end, and its profile accounts for the plan's time."""

import json

import pytest

import plan_rate


def test_a_small_run_prints_the_profile_and_its_stages_add_up_to_the_plan_time(tmp_path, capsys):
    out = tmp_path / "rows.json"
    assert plan_rate.main(["--frames", "3", "--variants", "SEPSO,DTPSO", "--no-compile", "--device", "cpu", "--profile",
                           "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "per iter" in printed and "SEPSO" in printed
    row, dtpso = json.loads(out.read_text())
    stages = row["stage_ms"]
    assert set(stages) == set(plan_rate.STAGES) and stages["iterations"] > 0 and stages["route"] < 0.5  # no map
    assert sum(stages.values()) == pytest.approx(row["ms_per_frame"], rel=0.05)
    picks = row["polish_picks"]
    assert picks["best_free"] + picks["group_best"] + picks["none"] == 3  # every frame's answer is accounted for
    assert sum(picks["by_candidate"]) == 3 - picks["none"] and picks["by_candidate"][0] == picks["best_free"]
    assert dtpso["polish_picks"]["none"] == 3  # the paper's baseline: no polish, and no PI either
    assert dtpso["frames_colliding"] == 3 - dtpso["frames_collision_free"]


def test_the_gpu_check_runs_on_the_cpu_with_at_read_back_every_few_iterations(tmp_path):
    out = tmp_path / "rows.json"
    assert plan_rate.main(["--frames", "2", "--variants", "SEPSO", "--no-compile", "--device", "cpu",
                           "--at-read-every", "4", "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())
    assert row["frames_collision_free"] == 2 and row["iterations_per_frame"] >= 5  # AT's minimum, still the rule


def test_passes_plan_the_same_paths_and_report_the_median_pass(tmp_path, capsys):
    out = tmp_path / "rows.json"
    assert plan_rate.main(["--frames", "2", "--variants", "SEPSO", "--no-compile", "--device", "cpu", "--passes", "3",
                           "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())
    rates = row["plans_per_s_by_pass"]
    assert len(rates) == 3 and row["plans_per_s"] == sorted(rates)[1]
    assert row["ms_per_frame"] == pytest.approx(1e3 / row["plans_per_s"])
    assert "plans/s by pass" in capsys.readouterr().out
