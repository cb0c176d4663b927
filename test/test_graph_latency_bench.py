"""graph_latency's figures from recorded frames: the keys the issue names, and what each one means."""

import csv
import json

import numpy as np
import pytest

import graph_latency
import sepso_msgs_json as msgs
from sepso_planner.demo.recorder import FrameRecord

REQUIRED = {"frames", "frames_planned", "frames_skipped", "latency_ms_mean", "latency_ms_p99", "plan_ms_p99",
            "collision_free_ratio", "rss_mb_start", "rss_mb_end"}


def frame(k: int, plan_ms: float | None, latency_ms: float = 0.0, path=((0.0, 0.0), (3.0, 0.0))) -> FrameRecord:
    """Frame ``k`` (stamped k seconds, a unit square at (1, 1)), answered after ``latency_ms`` with ``path`` and a plan
    of ``plan_ms``, or skipped."""
    square = msgs.ObstacleMsg("a", ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)), (0.0, 0.0), True)
    text = msgs.encode(msgs.ObstacleArray(msgs.Header(msgs.Stamp(k, 0), "map"), (square,)))
    record = FrameRecord((k, 0), obstacles_json=text, poses_recorded=False)
    record.arrived_ns["obstacles_json"] = k * 10**9
    if plan_ms is not None:
        record.status = {"plan_time_ms": plan_ms, "collision_free": True, "path_published": True}
        record.path = np.array(path)
        record.arrived_ns["path"] = k * 10**9 + int(latency_ms * 1e6)
    return record


def test_the_collision_free_ratio_is_the_benchmarks_own_check_not_the_planners_word():
    through = frame(1, 10.0, path=((0.0, 1.5), (3.0, 1.5)))  # the planner says free; it crosses the square
    grazing = frame(2, 10.0, path=((0.0, 0.95), (3.0, 0.95)))  # 5 cm off: within an 8 cm radius
    row = graph_latency.summarise([frame(0, 10.0), through, grazing], 0.0, 0.0, radius=0.08)
    assert row["reported_free_ratio"] == 1.0 and row["collision_free_ratio"] == pytest.approx(1 / 3)
    point_robot = graph_latency.summarise([frame(0, 10.0), through, grazing], 0.0, 0.0, radius=0.0)
    assert point_robot["collision_free_ratio"] == pytest.approx(2 / 3)  # 5 cm off is free for a point robot


def test_the_planner_graph_latency_starts_is_a_point_robot_so_its_judge_must_be_too(tmp_path):
    """measure() judges at the params file's radius: the paper model's 0 m, not the node's default 8 cm."""
    params = graph_latency.processes.write_params_file(tmp_path / "params.yaml", {})
    assert graph_latency.processes.planner_parameter(params, "robot_radius") == 0.0


def test_latency_is_stamp_to_path_and_overhead_is_latency_less_the_frames_own_plan_time():
    records = [frame(k, 10.0 + k, latency_ms=14.0 + k) for k in range(100)] + [frame(100, None)]
    row = graph_latency.summarise(records, 400.0, 401.0, 0.0)
    assert REQUIRED <= set(row)
    assert (row["frames"], row["frames_planned"], row["frames_skipped"]) == (101, 100, 1)
    assert row["latency_ms_mean"] == pytest.approx(14.0 + 49.5, abs=1e-3)
    assert row["plan_ms_p99"] == pytest.approx(np.percentile(10.0 + np.arange(100), 99))
    assert row["overhead_ms_mean"] == pytest.approx(4.0, abs=1e-3)
    assert row["overhead_ms_p99"] == pytest.approx(4.0, abs=1e-3)
    assert row["collision_free_ratio"] == 1.0 and (row["rss_mb_start"], row["rss_mb_end"]) == (400.0, 401.0)
    json.dumps(row, allow_nan=False)
    assert "latency - own plan time" in graph_latency.format_table(row)


def test_a_frame_answered_skipped_counts_as_skipped_not_as_a_plan_without_a_free_path():
    skipped = frame(1, None)
    skipped.status = {"code": 28, "status": "SKIPPED", "message": "not planned: the frame stamped (2, 0) came first"}
    row = graph_latency.summarise([frame(0, 10.0), skipped, frame(2, 10.0)], 0.0, 0.0, 0.0)
    assert (row["frames_planned"], row["frames_skipped"], row["collision_free_ratio"]) == (2, 1, 1.0)


def test_a_frame_queued_behind_a_long_plan_shows_as_overhead():
    records = [frame(0, 40.0, latency_ms=44.0), frame(1, 10.0, latency_ms=25.0)]  # waited 11 ms for the core
    row = graph_latency.summarise(records, 0.0, 0.0, 0.0)
    assert row["overhead_ms_mean"] == pytest.approx((4.0 + 15.0) / 2, abs=1e-3)


def test_the_frames_csv_has_a_row_per_frame_with_its_latency_and_plan_time(tmp_path):
    records = [frame(1, 10.0, latency_ms=14.5), frame(0, None)]
    records[0].status.update(iterations=7, stop_reason="time_budget")
    graph_latency.write_frames_csv(records, tmp_path / "frames.csv")
    rows = list(csv.DictReader((tmp_path / "frames.csv").open()))
    assert [r["stamp_s"] for r in rows] == ["0.000000000", "1.000000000"]
    assert rows[0]["latency_ms"] == "" and rows[0]["plan_ms"] == ""  # skipped
    assert (float(rows[1]["latency_ms"]), float(rows[1]["overhead_ms"])) == (14.5, 4.5)
    assert (rows[1]["iterations"], rows[1]["stop_reason"]) == ("7", "time_budget")
