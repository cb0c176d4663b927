"""Scaling benchmark: a tiny smoke run prints the three tables, the slopes, the profile and a plot."""

import pytest

import scaling


def test_tiny_sweep_prints_tables_slopes_profile_and_writes_the_plot(tmp_path, capsys):
    rc = scaling.main(["--frames", "1", "--no-compile", "--threads", "1", "--obstacles", "4,8",
                       "--waypoints", "2,4", "--particles", "5,10", "--out", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    for dimension in ("obstacles (cpu)", "waypoints (cpu)", "particles (cpu)"):
        assert dimension in out
    assert out.count("log-log slope") == 3 and "linearly" in out
    for label, _, _ in scaling.PHASES:
        assert label in out
    assert "contact count" in out  # eager: the profile sees inside the iteration
    assert (tmp_path / "scaling.png").stat().st_size > 0


def test_slope_of_a_quadratic_is_two():
    points = [scaling.Point("x", v, "cpu", float(v * v), 1.0, float(v), 1, 1) for v in (2, 4, 8, 16)]
    assert scaling.slope(points, "ms_per_plan") == pytest.approx(2.0)
    assert scaling.slope(points, "ms_per_iteration") == pytest.approx(1.0)
    assert "x (slope 2.00" in scaling.worse_than_linear(points)


def test_a_sweep_needs_two_positive_values():
    with pytest.raises(SystemExit):
        scaling.parse_args(["--waypoints", "8"])
    with pytest.raises(SystemExit):
        scaling.parse_args(["--particles", "0,10"])
