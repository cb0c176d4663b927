"""The map benchmark runs end to end on a tiny budget and checks its paths independently."""

import json

import map_rate


def test_a_small_map_run_reports_intake_plans_and_an_independent_check(tmp_path):
    out = tmp_path / "rows.json"
    assert map_rate.main(["--maps", "depot", "--pairs", "2", "--replans", "1", "--particles", "16", "--no-compile",
                          "--device", "cpu", "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())
    assert row["map"] == "depot" and row["plans"] == 4 and row["cells"] == 604 * 307
    assert row["intake_ms"] > 0 and row["first_ms_mean"] > 0 and row["robot_radius"] == 0.08
    assert row["all_ms_p99"] >= row["first_ms_mean"] > 0  # first plans and replans together
    assert row["free"] >= 1 and row["touching_shapely"] == 0  # every free path clear of walls and movers by shapely
    assert row["length_over_straight_mean"] >= 1.0
    assert row["optimum_frames"] >= 1 and row["length_over_optimum_mean"] >= 1.0  # never below the optimum's lower bound
