"""The demo (the README's first command) runs both nodes, prints a line per frame and draws the run."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from PIL import Image


def test_a_short_demo_prints_frames_and_a_summary_and_writes_pictures(tmp_path):
    out = tmp_path / "demo"
    proc = subprocess.run(
        [sys.executable, "-m", "sepso_planner.demo.cli", "--frames", "5", "--no-compile", "--device", "cpu", "--out", str(out)],
        capture_output=True, text=True, timeout=240,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith("frame ")]
    assert len(lines) == 5 and all("OK" in line and "free True" in line for line in lines)
    assert "frames truly collision-free (shapely)  5" in proc.stdout
    assert Image.open(out / "snapshots.png").size[0] > 600
    gif = Image.open(out / "run.gif")
    assert gif.n_frames == 5
    frames = json.loads((out / "frames.json").read_text())
    assert len(frames) == 5 and frames[0]["status"]["status"] == "OK"
    # the sim's own first frames, not those after the recorder happened to be matched
    assert [f["start"] for f in frames[:2]] == [pytest.approx([0.2, 0.2]), pytest.approx([0.2, 0.17])]
    assert_bag_has_every_topic(out / "run.mcap")


def assert_bag_has_every_topic(path, on_map=False):
    """The MCAP bag decodes with mcap-ros2-support (independent of the recorder) and holds each topic's type;
    the map only comes on a scenario with one."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from sepso_planner.demo.bag import TOPICS

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count > 0
        types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        assert types == TOPICS
        seen = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            seen.setdefault(channel.topic, decoded)
    assert set(seen) == set(TOPICS) - (set() if on_map else {"/map"})  # every topic carried at least one message
    assert len(seen["/plan"].poses) >= 2 and seen["/plan"].header.frame_id == "map"
    assert json.loads(seen["/obstacles"].data)["schema"] == "sepso_msgs_json/ObstacleArray"
    assert seen["/obstacle_markers"].markers and seen["/start"].header.frame_id == "map"


def test_bad_arguments_are_refused_without_a_traceback():
    proc = subprocess.run([sys.executable, "-m", "sepso_planner.demo.cli", "--frames", "0"], capture_output=True, text=True)
    assert proc.returncode == 2 and "--frames" in proc.stderr and "Traceback" not in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "sepso_planner.demo.cli", "--scenario", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2 and "nope" in proc.stderr and "Traceback" not in proc.stderr


def test_arrival_is_the_middleware_reception_time_when_the_rmw_gives_one():
    import time

    from sepso_planner.demo.recorder import arrival_ns

    assert arrival_ns({"received_timestamp": 123, "source_timestamp": 100}) == 123
    before = time.time_ns()
    assert before <= arrival_ns({"received_timestamp": 0}) <= time.time_ns()


def test_a_record_keeps_the_obstacle_text_and_decodes_it_when_read():
    import sepso_msgs_json as msgs
    from sepso_planner.demo.recorder import FrameRecord

    square = msgs.ObstacleMsg("a", ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)), (0.1, 0.0), False)
    text = msgs.encode(msgs.ObstacleArray(msgs.Header(msgs.Stamp(3, 5), "map"), (square,)))
    record = FrameRecord((3, 5), start=(0.0, 0.0), goal=(2.0, 2.0), status={"path_published": False})
    assert record.obstacles is None and not record.complete
    record = FrameRecord((3, 5), obstacles_json=text, start=(0.0, 0.0), goal=(2.0, 2.0), status={"path_published": False})
    assert record.complete
    assert record.obstacles == (square,)
    unposed = FrameRecord((3, 5), obstacles_json=text, status={"path_published": False}, poses_recorded=False)
    assert unposed.complete  # a recorder told not to record start and goal does not wait for them


def test_the_demo_on_a_map_plans_clear_of_its_walls_and_draws_it(tmp_path):
    out = tmp_path / "depot"
    proc = subprocess.run(
        [sys.executable, "-m", "sepso_planner.demo.cli", "--scenario", "depot", "--frames", "3", "--no-compile",
         "--device", "cpu", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith("frame ")]
    assert len(lines) == 3 and all("OK" in line and "free True" in line for line in lines)  # shapely, walls included
    assert "frames truly collision-free (shapely)  3" in proc.stdout
    assert Image.open(out / "snapshots.png").size[0] > 600
    assert_bag_has_every_topic(out / "run.mcap", on_map=True)


def test_a_frame_answered_no_map_waits_for_its_plan_instead_of_closing_as_unplanned():
    """The map is taken in on a worker thread: a lockstep frame that came first is shown again and then planned."""
    import rclpy
    from std_msgs.msg import String

    from sepso_planner.demo.recorder import FrameRecorder
    from sepso_planner.nodes import plan_report
    from sepso_planner.nodes.plan_report import NodeStatus, PlanStatus

    no_map = plan_report.document(NodeStatus.NO_MAP, (4, 0), "use_map is on and no map has been taken in yet")
    assert plan_report.is_final(plan_report.parse(no_map)) and plan_report.awaits_input(plan_report.parse(no_map))
    no_start = plan_report.document(NodeStatus.NO_START, (4, 0), "no start received yet")
    assert plan_report.awaits_input(plan_report.parse(no_start))  # a discovery race: its poses may still come
    ok = plan_report.document(PlanStatus.OK, (4, 0), path_published=False)
    assert not plan_report.awaits_input(plan_report.parse(ok))
    rclpy.init(args=[])
    try:
        recorder = FrameRecorder(name="no_map_probe", poses=False)
        recorder._on_obstacles(String(data=demo_document(4)), {})
        recorder._on_status(String(data=no_map), {})
        assert recorder.completed == [] and recorder.lifecycle[-1]["status"] == "NO_MAP"
        recorder._on_status(String(data=ok), {})
        assert [r.status["status"] for r in recorder.completed] == ["OK"]
        recorder.destroy_node()
    finally:
        rclpy.try_shutdown()


def demo_document(sec: int) -> str:
    import sepso_msgs_json as msgs

    square = msgs.ObstacleMsg("a", ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)), (0.0, 0.0), True)
    return msgs.encode(msgs.ObstacleArray(msgs.Header(msgs.Stamp(sec, 0), "map"), (square,)))
