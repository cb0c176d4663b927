"""The planner node in a ROS graph: it plans valid input, survives bad input, and takes parameters."""

from __future__ import annotations

import gc
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.msg import Path as PathMsg
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Header, String
from diagnostic_msgs.msg import DiagnosticArray

import sepso_msgs_json
from sepso_planner.demo.recorder import STATUS_QOS
from sepso_planner.nodes import plan_report
from sepso_planner.nodes.conversions import path_points, pose_stamped
from sepso_planner.nodes.planner_node import PlannerNode
from sepso_planner.nodes.planner_params import PARAMS
from sepso_planner.nodes.qos import MAP_QOS, STATE_QOS
from sepso_planner.engine.scene import Disc, Obstacle, Scene
from shapely.geometry import LineString, Point, box
from shapely.ops import unary_union

from ros_graph import Graph

REPO = Path(__file__).resolve().parents[1]
FAST = [  # small, eager swarm: the graph is under test here, not the engine's speed
    Parameter("particles", value=24), Parameter("compile", value=False), Parameter("device", value="cpu"),
    Parameter("bounds", value=[0.0, 0.0, 4.0, 4.0]),
]
BOX = Obstacle("box", ((1.6, 1.6), (2.4, 1.6), (2.4, 2.4), (1.6, 2.4)), (0.01, 0.0))


class Client(Node):
    """Plays the sim's part: publishes frames, records what the planner answers."""

    def __init__(self, **kwargs):
        super().__init__("client", **kwargs)
        self.obstacles = self.create_publisher(String, "obstacles", STATE_QOS)
        self.start = self.create_publisher(PoseStamped, "start", STATE_QOS)
        self.goal = self.create_publisher(PoseStamped, "goal", STATE_QOS)
        self.plans, self.statuses, self.diagnostics = [], [], []
        self.create_subscription(PathMsg, "plan", self.plans.append, STATE_QOS)
        self.create_subscription(String, "plan_status", self._on_status, STATUS_QOS)
        self.status_times: list[float] = []  # time.monotonic() at which each status arrived
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 10)
        self._sec = 0
        self.pose_frame_id = "map"

    def send(self, start=(0.5, 0.5), goal=(3.5, 3.5), obstacles=(BOX,), frame_id="map", raw: str | None = None, discs=()):
        """Publish one frame with a fresh stamp; returns the stamp (sec, nanosec)."""
        self._sec += 1
        header = Header(frame_id=self.pose_frame_id)
        header.stamp.sec = self._sec
        self.start.publish(pose_stamped(*start, header))
        self.goal.publish(pose_stamped(*goal, header))
        stamp = sepso_msgs_json.Stamp(self._sec, 0)
        text = raw if raw is not None else sepso_msgs_json.encode(sepso_msgs_json.from_obstacles(obstacles, stamp, frame_id, discs))
        self.obstacles.publish(String(data=text))
        return (self._sec, 0)

    def _on_status(self, msg: String) -> None:
        self.statuses.append(plan_report.parse(msg.data))
        self.status_times.append(time.monotonic())

    def final_status(self, stamp):
        for doc in reversed(self.statuses):
            fs = doc.get("frame_stamp")
            if fs and (fs["sec"], fs["nanosec"]) == stamp and plan_report.is_final(doc):
                return doc
        return None

    def connected(self) -> bool:
        return self.obstacles.get_subscription_count() > 0 and self.count_publishers("plan") > 0


@pytest.fixture
def graph():
    g = Graph()
    planner = g.add(PlannerNode(context=g.context, parameter_overrides=FAST))
    client = g.add(Client(context=g.context))
    assert g.spin_until(client.connected, timeout=10.0)
    yield g, planner, client
    g.close()


def send_and_wait(g, client, **frame):
    stamp = client.send(**frame)
    assert g.spin_until(lambda: client.final_status(stamp) is not None, timeout=15.0), f"no status for {frame}"
    return stamp, client.final_status(stamp)


def test_a_frame_gets_a_stamped_path_from_start_to_goal_and_a_status(graph):
    g, _, client = graph
    stamp, status = send_and_wait(g, client)
    assert status["status"] == "OK" and status["path_published"] and status["collision_free"]
    assert g.spin_until(lambda: client.plans, timeout=5.0)
    path = client.plans[-1]
    assert (path.header.stamp.sec, path.header.stamp.nanosec) == stamp and path.header.frame_id == "map"
    points = path_points(path)
    assert tuple(points[0]) == pytest.approx((0.5, 0.5)) and tuple(points[-1]) == pytest.approx((3.5, 3.5))
    q = path.poses[0].pose.orientation  # the first pose faces along the first segment
    heading = math.atan2(points[1, 1] - points[0, 1], points[1, 0] - points[0, 0])
    assert 2 * math.atan2(q.z, q.w) == pytest.approx(heading, abs=1e-6)
    assert status["iterations"] > 0 and status["plan_time_ms"] > 0 and status["length_m"] > 4.2
    assert status["predicted_contacts"] == 0  # the box drifts at 1 cm/s: nothing to meet
    assert status["stop_reason"] in ("auto_truncation", "time_budget") and status["truncated"]


def test_a_ready_node_keeps_its_start_up_objects_out_of_full_collections(graph):
    """torch and the engine leave ~10^5 objects; frozen at start-up, a full collection no longer walks them."""
    tracked = len(gc.get_objects())  # what a full collection would walk now
    assert gc.get_freeze_count() > 100_000 and tracked < gc.get_freeze_count() / 4


def test_diagnostics_report_rate_and_plan_times(graph):
    g, _, client = graph
    send_and_wait(g, client)
    assert g.spin_until(lambda: any(s.values for d in client.diagnostics for s in d.status), timeout=5.0)
    values = {kv.key: kv.value for kv in client.diagnostics[-1].status[0].values}
    assert {"rate_hz", "mean_ms", "p99_ms", "collision_free_ratio", "plans"} <= set(values)
    assert int(values["plans"]) >= 1


@pytest.mark.parametrize(
    "raw, reason",
    [
        ("not json at all", "INVALID_OBSTACLES"),
        ('{"schema": "sepso_msgs_json/ObstacleArray", "version": 1, "header": {"stamp": {"sec": 1, "nanosec": 0}, '
         '"frame_id": "map"}, "obstacles": [{"id": "a", "polygon": [[NaN, 0], [1, 0], [1, 1]], "velocity": [0, 0], '
         '"static": true}]}', "INVALID_OBSTACLES"),
        ("[" * 100000 + "]" * 100000, "INVALID_OBSTACLES"),  # oversized and deeply nested
    ],
    ids=["garbage", "nan", "oversized"],
)
def test_bad_obstacle_messages_are_refused_and_the_last_good_scene_is_kept(graph, raw, reason):
    g, planner, client = graph
    send_and_wait(g, client)  # a good scene first
    before = len(client.statuses)
    client.send(raw=raw)
    assert g.spin_until(lambda: any(d["status"] == reason for d in client.statuses[before:]), timeout=15.0)
    assert planner._stats.invalid_messages == 1
    # the next good frame is planned as usual: the node is alive and its state intact
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"


def test_a_frame_in_another_frame_id_is_refused_with_a_status(graph):
    g, _, client = graph
    before = len(client.statuses)
    client.send(frame_id="odom")
    assert g.spin_until(lambda: any(d["status"] == "WRONG_FRAME" for d in client.statuses[before:]), timeout=15.0)
    assert not client.plans


@pytest.mark.parametrize(
    "start, goal, code",
    [
        ((0.5, 0.5), (2.0, 2.0), "GOAL_IN_COLLISION"),
        ((2.0, 2.0), (3.5, 3.5), "START_IN_COLLISION"),
        ((0.5, 0.5), (5.0, 3.5), "OUT_OF_BOUNDS"),
    ],
)
def test_bad_start_or_goal_gives_that_status_and_no_path(graph, start, goal, code):
    g, _, client = graph
    _, status = send_and_wait(g, client, start=start, goal=goal)
    assert status["status"] == code and not status["path_published"]
    assert not client.plans
    _, status = send_and_wait(g, client)  # and planning goes on
    assert status["status"] == "OK"


def test_no_start_yet_is_said_and_the_frame_is_planned_once_its_poses_come():
    """The first poses can lose a discovery race to the first obstacles: that frame is not lost (a lockstep sim waits)."""
    g = Graph()
    try:
        g.add(PlannerNode(context=g.context, parameter_overrides=FAST + [Parameter("sync_timeout_s", value=0.01)]))
        client = g.add(Client(context=g.context))
        assert g.spin_until(client.connected, timeout=10.0)
        stamp = (1, 0)
        text = sepso_msgs_json.encode(sepso_msgs_json.from_obstacles((BOX,), sepso_msgs_json.Stamp(*stamp), "map"))
        client.obstacles.publish(String(data=text))
        assert g.spin_until(lambda: client.final_status(stamp) is not None, timeout=5.0)
        assert client.final_status(stamp)["status"] == "NO_START" and not client.plans
        header = Header(frame_id="map")
        header.stamp.sec = stamp[0]
        client.start.publish(pose_stamped(0.5, 0.5, header))
        client.goal.publish(pose_stamped(3.5, 3.5, header))
        assert g.spin_until(lambda: client.final_status(stamp)["status"] == "OK", timeout=10.0)
        assert client.plans and client.plans[-1].header.stamp.sec == stamp[0]
    finally:
        g.close()


def test_ready_status_is_published_after_warm_up(graph):
    g, _, client = graph
    assert g.spin_until(lambda: any(d["status"] == "READY" for d in client.statuses), timeout=5.0)


# -- parameters ------------------------------------------------------------------


def test_shipped_yaml_equals_the_declared_defaults():
    shipped = yaml.safe_load((REPO / "config" / "planner.yaml").read_text())["planner"]["ros__parameters"]
    assert shipped == {s.name: s.default for s in PARAMS}


def test_parameters_load_from_a_params_file(tmp_path):
    params = yaml.safe_load((REPO / "config" / "planner.yaml").read_text())
    params["planner"]["ros__parameters"].update(particles=20, compile=False, delta=0.25, device="cpu")
    path = tmp_path / "planner.yaml"
    path.write_text(yaml.safe_dump(params))
    g = Graph(args=["--ros-args", "--params-file", str(path)])
    try:
        node = g.add(PlannerNode(context=g.context))
        assert node.get_parameter("particles").value == 20 and node.get_parameter("delta").value == 0.25
        assert node._pool.base.config.particles == 20 and node._pool.base.config.delta == 0.25
    finally:
        g.close()


def test_a_valid_runtime_change_takes_effect_before_the_next_plan(graph):
    g, planner, client = graph
    result = planner.set_parameters([Parameter("delta", value=0.3), Parameter("particles", value=16)])
    assert all(r.successful for r in result)
    assert planner._pool.base.config.delta == 0.3  # no rebuild needed: the engines in use take it
    assert g.spin_until(lambda: planner._pool.base.config.particles == 16, timeout=15.0)  # built off the executor
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"


def test_prediction_switched_off_and_on_at_runtime_rebuilds_and_plans_with_it(graph):
    g, planner, client = graph
    assert planner._pool.base.config.predicts  # on by default
    (result,) = planner.set_parameters([Parameter("prediction_horizon_s", value=0.0)])
    assert result.successful and g.spin_until(lambda: not planner._pool.base.config.predicts, timeout=15.0)
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"
    result = planner.set_parameters([Parameter("prediction_horizon_s", value=3.0), Parameter("robot_speed", value=0.5)])
    assert all(r.successful for r in result)
    assert g.spin_until(lambda: planner._pool.base.config.predicts, timeout=15.0)  # switching it on is a rebuild
    _, status = send_and_wait(g, client)
    assert planner._pool.base.config.robot_speed == 0.5
    assert status["status"] == "OK" and status["predicted_contacts"] == 0


@pytest.mark.parametrize(
    "name, value, reason",
    [
        ("groups", 4, "8 groups"),
        ("bounds", [0.0, 0.0, 1.0], "bounds"),
        ("bounds", [1.0, 0.0, 0.0, 1.0], "empty"),
        ("device", "tpu", "device"),
        ("hyperparams_file", "no_such_set", "no_such_set"),
        ("particles", 0, "particles"),
        ("robot_speed", 0.0, "robot_speed"),
    ],
)
def test_an_invalid_runtime_change_is_refused_with_a_reason(graph, name, value, reason):
    _, planner, _ = graph
    before = planner.get_parameter(name).value
    (result,) = planner.set_parameters([Parameter(name, value=value)])
    assert not result.successful and reason in result.reason
    assert planner.get_parameter(name).value == before


# -- defects found by probing (each test failed before its fix) -----------------


@pytest.mark.parametrize(
    "name, value, reason",
    [
        ("plan_rate_hz", 1e-300, "plan_rate_hz"),  # was an OverflowError in create_timer that killed the node
        ("frame_id", "bad frame!", "frame_id"),  # was accepted, then every frame was WRONG_FRAME
    ],
)
def test_values_that_once_broke_the_node_are_refused_with_a_reason(graph, name, value, reason):
    g, planner, client = graph
    (result,) = planner.set_parameters([Parameter(name, value=value)])
    assert not result.successful and reason in result.reason
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"


def test_an_undeclared_parameter_is_refused_naming_it(graph):
    """Through the parameter service, as `ros2 param set` does (rclpy's own reason named no parameter)."""
    from rcl_interfaces.srv import SetParameters

    g, planner, client = graph
    service = client.create_client(SetParameters, f"{planner.get_fully_qualified_name()}/set_parameters")
    assert service.wait_for_service(timeout_sec=5.0)
    future = service.call_async(SetParameters.Request(parameters=[Parameter("no_such_param", value=1).to_parameter_msg()]))
    assert g.spin_until(future.done, timeout=5.0)
    (result,) = future.result().results
    assert not result.successful and "no_such_param" in result.reason


def test_a_start_without_a_frame_id_is_refused_as_wrong_frame(graph):
    g, _, client = graph
    client.pose_frame_id = ""
    _, status = send_and_wait(g, client)
    assert any(d["status"] == "WRONG_FRAME" and "start without a frame_id" in d["message"] for d in client.statuses)
    assert status["status"] == "NO_START" and not client.plans  # it was never taken


def test_a_non_finite_pose_is_refused_and_the_last_good_one_stays(graph):
    g, _, client = graph
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"
    _, status = send_and_wait(g, client, start=(0.5, math.nan))
    assert any(d["status"] == "INVALID_POSE" and "start" in d["message"] for d in client.statuses)
    assert status["status"] == "OK"  # planned from the last good start
    assert tuple(path_points(client.plans[-1])[0]) == pytest.approx((0.5, 0.5))


def test_a_frame_older_than_the_last_planned_one_is_refused_as_stale(graph):
    g, _, client = graph
    send_and_wait(g, client)
    client._sec += 3
    send_and_wait(g, client)  # stamped 5 s
    plans = len(client.plans)
    client._sec -= 3  # the next frame is stamped 3 s, before the last planned one
    stamp, status = send_and_wait(g, client)
    assert status["status"] == "STALE_FRAME" and not status.get("path_published")
    g.spin_for(0.2)
    assert len(client.plans) == plans
    client._sec += 5
    _, status = send_and_wait(g, client)  # newer frames are planned again
    assert status["status"] == "OK"


def test_a_clock_reset_is_not_stale(graph):
    """A sim or bag restarted from zero stamps far back: the node takes that as a new clock, not a late frame."""
    g, _, client = graph
    client._sec = 100
    send_and_wait(g, client)
    client._sec = 0
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"


def test_a_frame_a_newer_one_overtakes_is_answered_skipped_not_left_silent():
    """Newest frame wins, and the frames it wins over are told so: waiting for their poses, or queued behind it."""
    g = Graph()
    g.add(PlannerNode(context=g.context, parameter_overrides=FAST + [Parameter("sync_timeout_s", value=5.0)]))
    client = g.add(Client(context=g.context))
    try:
        assert g.spin_until(client.connected, timeout=10.0)
        send_and_wait(g, client)  # the poses now stream with the frames
        waiting = (client._sec + 1, 0)  # its obstacles alone: it waits for its start and goal
        client._sec += 1
        client.obstacles.publish(String(data=sepso_msgs_json.encode(
            sepso_msgs_json.from_obstacles((BOX,), sepso_msgs_json.Stamp(*waiting), "map"))))
        g.spin_for(0.3)
        assert client.final_status(waiting) is None
        newer, status = send_and_wait(g, client)
        assert status["status"] == "OK"
        skipped = client.final_status(waiting)
        assert skipped["status"] == "SKIPPED" and str(newer) in skipped["message"]
        queued = client.send()  # two frames at once: the first is read from the queue behind the second
        last, status = send_and_wait(g, client)
        assert status["status"] == "OK"
        assert g.spin_until(lambda: client.final_status(queued) is not None, timeout=5.0)
        assert client.final_status(queued)["status"] == "SKIPPED"
        client._sec -= 1  # a lockstep sim shows its frame again until it is answered: a repeat is not skipped
        client.send()
        _, status = send_and_wait(g, client)
        assert status["status"] == "OK" and client.final_status(last)["status"] == "OK"
    finally:
        g.close()


# -- heavy scenes: engines are built off the executor ----------------------------


def crates(count: int) -> tuple[Obstacle, ...]:
    """``count`` 10 cm squares in the top-left corner, clear of the diagonal from (0.5, 0.5) to (3.5, 3.5)."""
    return tuple(
        Obstacle(f"crate{k}", ((x, y), (x + 0.1, y), (x + 0.1, y + 0.1), (x, y + 0.1)))
        for k in range(count) for x, y in [(0.1 + 0.2 * (k % 6), 2.8 + 0.2 * (k // 6))]
    )


@pytest.fixture
def small_engine_graph():
    g = Graph()
    planner = g.add(PlannerNode(context=g.context, parameter_overrides=FAST + [Parameter("edge_capacities", value=[32])]))
    client = g.add(Client(context=g.context))
    assert g.spin_until(client.connected, timeout=10.0)
    yield g, planner, client
    g.close()


def test_a_scene_of_three_times_the_compiled_edges_gets_a_status_at_once_then_plans(small_engine_graph):
    g, planner, client = small_engine_graph
    _, before = send_and_wait(g, client)
    assert before["status"] == "OK" and planner._pool.capacities == [32]
    heavy = (BOX,) + crates(23)  # 96 edges
    sent = time.monotonic()
    stamp = client.send(obstacles=heavy)
    assert g.spin_until(lambda: any(d.get("frame_stamp") == {"sec": stamp[0], "nanosec": 0} for d in client.statuses), 5.0)
    k = next(i for i, d in enumerate(client.statuses) if d.get("frame_stamp") == {"sec": stamp[0], "nanosec": 0})
    assert client.statuses[k]["status"] == "REBUILDING" and "96 obstacle edges" in client.statuses[k]["message"]
    assert client.status_times[k] - sent < 0.1
    # once the engine for 128 edges is in, the waiting frame is planned without another one arriving
    assert g.spin_until(lambda: (client.final_status(stamp) or {}).get("status") == "OK", timeout=30.0)
    assert planner._pool.capacities == [32, 128]
    assert any(d["status"] == "ENGINE_BUILT" and d.get("capacity") == 128 for d in client.statuses)
    _, after = send_and_wait(g, client)  # the small scene again: the small engine again
    assert after["status"] == "OK" and planner._pool.engine_for(4).capacity == 32
    assert after["plan_time_ms"] < 2 * before["plan_time_ms"] + 20


def test_a_scene_beyond_max_edges_is_refused_without_building_anything(small_engine_graph):
    g, planner, client = small_engine_graph
    (result,) = planner.set_parameters([Parameter("max_edges", value=64)])
    assert result.successful
    _, status = send_and_wait(g, client, obstacles=(BOX,) + crates(23))
    assert status["status"] == "TOO_MANY_EDGES" and "max_edges 64" in status["message"]
    assert planner._pool.building() == [] and planner._pool.capacities == [32]
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"


def test_a_burst_of_bad_documents_cannot_push_a_good_frame_out(graph):
    """Ten bad documents right behind a good frame, before the planner reads: the good one is still planned
    (with depth-1 queues the flood replaced it, and the valid plan rate halved)."""
    g, planner, client = graph
    send_and_wait(g, client)
    stamp = client.send()
    for _ in range(10):
        client.obstacles.publish(String(data="not json at all"))
    assert g.spin_until(lambda: client.final_status(stamp) is not None, timeout=10.0)
    assert client.final_status(stamp)["status"] == "OK"
    assert g.spin_until(lambda: planner._stats.invalid_messages == 10, timeout=5.0)


# -- the published path ------------------------------------------------------------


def test_path_resolution_puts_poses_along_the_path_and_the_last_keeps_the_goals_heading(graph):
    from sepso_planner.nodes.conversions import densify

    g, planner, client = graph
    (result,) = planner.set_parameters([Parameter("path_resolution", value=0.05)])
    assert result.successful
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK" and g.spin_until(lambda: client.plans, timeout=5.0)
    points = path_points(client.plans[-1])
    gaps = np.hypot(*np.diff(points, axis=0).T)
    assert gaps.max() <= 0.05 + 1e-9 and len(points) > 80  # a > 4.2 m path
    assert np.sum(gaps) == pytest.approx(status["length_m"], rel=1e-6)  # the same polyline, only denser
    q = client.plans[-1].poses[-1].pose.orientation  # the client's goal faces yaw 0 (pose_stamped's default)
    assert (q.z, q.w) == pytest.approx((0.0, 1.0))
    (result,) = planner.set_parameters([Parameter("use_final_approach_orientation", value=True)])
    send_and_wait(g, client)
    assert g.spin_until(lambda: len(client.plans) >= 2, timeout=5.0)
    points, q = path_points(client.plans[-1]), client.plans[-1].poses[-1].pose.orientation
    approach = math.atan2(*(points[-1] - points[-2])[::-1])
    assert 2 * math.atan2(q.z, q.w) == pytest.approx(approach, abs=1e-6) and abs(approach) > 0.1
    coarse = densify(points[[0, -1]], 1e-9)  # a hostile resolution is capped, not a billion poses
    assert len(coarse) <= 100_001


# -- plans on request (~/get_plan) ---------------------------------------------------


def plan_request(start, goal, tolerance=0.0, frame_id="map"):
    from nav_msgs.srv import GetPlan

    header = Header(frame_id=frame_id)
    return GetPlan.Request(start=pose_stamped(*start, header), goal=pose_stamped(*goal, header), tolerance=tolerance)


def get_plan_client(g, planner, node):
    from nav_msgs.srv import GetPlan

    service = node.create_client(GetPlan, f"{planner.get_fully_qualified_name()}/get_plan")
    assert service.wait_for_service(timeout_sec=5.0)
    return service


def call(g, service, request):
    future = service.call_async(request)
    assert g.spin_until(future.done, timeout=15.0)
    return future.result().plan


def test_get_plan_without_a_scene_answers_an_empty_path(graph):
    g, planner, client = graph
    plan = call(g, get_plan_client(g, planner, client), plan_request((0.5, 0.5), (3.5, 3.5)))
    assert plan.poses == [] and plan.header.frame_id == "map"


def test_get_plan_plans_on_the_latest_scene_and_a_tolerance_moves_a_blocked_goal(graph):
    g, planner, client = graph
    send_and_wait(g, client)
    service = get_plan_client(g, planner, client)
    plan = call(g, service, plan_request((3.5, 0.5), (0.5, 3.5)))
    points = path_points(plan)
    assert tuple(points[0]) == pytest.approx((3.5, 0.5)) and tuple(points[-1]) == pytest.approx((0.5, 3.5))
    assert not planner._pool.base.blocked(planner._current_scene(), points).any()
    assert call(g, service, plan_request((0.5, 0.5), (2.0, 2.0))).poses == []  # the goal is in the box
    points = path_points(call(g, service, plan_request((0.5, 0.5), (2.0, 2.0), tolerance=0.6)))
    assert 0.4 < math.dist(points[-1], (2.0, 2.0)) <= 0.6
    assert call(g, service, plan_request((0.5, 0.5), (3.5, 3.5), frame_id="odom")).poses == []


def test_two_clients_at_once_while_frames_stream_each_get_their_plan(graph):
    g, planner, client = graph
    other = g.add(Node("other_client", context=g.context))
    services = [get_plan_client(g, planner, client), get_plan_client(g, planner, other)]
    send_and_wait(g, client)
    requests = [plan_request((0.5, 3.5), (3.5, 0.5)), plan_request((3.5, 0.5), (0.5, 3.5))]
    futures = [s.call_async(r) for s, r in zip(services, requests)]
    statuses = [send_and_wait(g, client)[1] for _ in range(3)]  # frames keep coming meanwhile
    assert g.spin_until(lambda: all(f.done() for f in futures), 20.0)
    for future, request in zip(futures, requests):
        points = path_points(future.result().plan)
        assert tuple(points[0]) == pytest.approx((request.start.pose.position.x, request.start.pose.position.y))
        assert tuple(points[-1]) == pytest.approx((request.goal.pose.position.x, request.goal.pose.position.y))
    assert [s["status"] for s in statuses] == ["OK"] * 3


# -- life cycle (lifecycle_msgs services, as a lifecycle manager drives it) ---------------


class Manager(Node):
    """Drives the planner's transitions through its lifecycle services."""

    def __init__(self, target: str, **kwargs):
        from lifecycle_msgs.srv import ChangeState, GetState

        super().__init__("manager", **kwargs)
        self.change = self.create_client(ChangeState, f"{target}/change_state")
        self.get = self.create_client(GetState, f"{target}/get_state")

    def transition(self, g, label: str) -> bool:
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        assert self.change.wait_for_service(timeout_sec=5.0)
        ids = {"configure": Transition.TRANSITION_CONFIGURE, "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE, "cleanup": Transition.TRANSITION_CLEANUP,
               "shutdown": Transition.TRANSITION_INACTIVE_SHUTDOWN}
        future = self.change.call_async(ChangeState.Request(transition=Transition(id=ids[label])))
        assert g.spin_until(future.done, timeout=30.0)
        return future.result().success

    def state(self, g) -> str:
        from lifecycle_msgs.srv import GetState

        assert self.get.wait_for_service(timeout_sec=5.0)
        future = self.get.call_async(GetState.Request())
        assert g.spin_until(future.done, timeout=5.0)
        return future.result().current_state.label


@pytest.fixture
def managed():
    g = Graph()
    planner = g.add(PlannerNode(context=g.context, parameter_overrides=FAST + [Parameter("autostart", value=False)]))
    client = g.add(Client(context=g.context))
    manager = g.add(Manager(planner.get_fully_qualified_name(), context=g.context))
    yield g, planner, client, manager
    g.close()


def test_a_managed_node_plans_only_between_activate_and_deactivate(managed):
    g, planner, client, manager = managed
    assert manager.state(g) == "unconfigured" and planner._pool is None
    assert manager.transition(g, "configure") and manager.state(g) == "inactive"
    assert planner._pool is not None and planner.count_subscribers("obstacles") == 0  # engines built, no inputs yet
    assert manager.transition(g, "activate") and manager.state(g) == "active"
    assert g.spin_until(client.connected, timeout=10.0)
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK" and g.spin_until(lambda: client.plans, timeout=5.0)
    assert manager.transition(g, "deactivate") and manager.state(g) == "inactive"
    plans = len(client.plans)
    stamp = client.send()
    g.spin_for(0.5)
    assert client.final_status(stamp) is None and len(client.plans) == plans  # inactive: no plan, no answer
    assert manager.transition(g, "cleanup") and manager.state(g) == "unconfigured" and planner._pool is None
    assert manager.transition(g, "configure") and manager.transition(g, "activate")  # and up again
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK"


def test_a_bad_parameter_file_fails_configure_with_the_reason(tmp_path):
    params = yaml.safe_load((REPO / "config" / "planner.yaml").read_text())
    params["planner"]["ros__parameters"].update(compile=False, device="cpu", particles=20, autostart=False, groups=4)
    path = tmp_path / "planner.yaml"
    path.write_text(yaml.safe_dump(params))
    g = Graph(args=["--ros-args", "--params-file", str(path)])
    try:
        planner = g.add(PlannerNode(context=g.context))
        manager = g.add(Manager(planner.get_fully_qualified_name(), context=g.context))
        statuses = []
        sub = manager.create_subscription(String, "plan_status", lambda m: statuses.append(plan_report.parse(m.data)), STATUS_QOS)
        assert not manager.transition(g, "configure")
        assert manager.state(g) == "unconfigured" and planner._pool is None
        assert g.spin_until(lambda: any(d["status"] == "UNCONFIGURED" and "8 groups" in d["message"] for d in statuses), 5.0)
        manager.destroy_subscription(sub)
    finally:
        g.close()


def test_autostart_with_a_bad_parameter_file_stops_with_the_reason(tmp_path):
    params = yaml.safe_load((REPO / "config" / "planner.yaml").read_text())
    params["planner"]["ros__parameters"].update(compile=False, device="cpu", groups=4)
    path = tmp_path / "planner.yaml"
    path.write_text(yaml.safe_dump(params))
    g = Graph(args=["--ros-args", "--params-file", str(path)])
    try:
        with pytest.raises(ValueError, match="8 groups"):
            PlannerNode(context=g.context)
    finally:
        g.close()


def test_a_new_robot_radius_applies_once_its_engines_are_built(graph):
    """The radius is compiled into the engines: the current ones keep planning with the old one meanwhile."""
    from shapely.geometry import LineString, Polygon

    g, planner, client = graph
    (result,) = planner.set_parameters([Parameter("robot_radius", value=0.3)])
    assert result.successful
    assert g.spin_until(lambda: planner._pool.built_from["robot_radius"] == 0.3, timeout=15.0)
    _, status = send_and_wait(g, client)
    assert status["status"] == "OK" and g.spin_until(lambda: client.plans, timeout=5.0)
    assert LineString(path_points(client.plans[-1])).distance(Polygon(BOX.polygon)) > 0.3


def plan_of(client, stamp):
    return next(p for p in reversed(client.plans) if (p.header.stamp.sec, p.header.stamp.nanosec) == stamp)


def test_discs_in_a_version_2_message_are_kept_clear_by_the_robot_radius(graph):
    g, planner, client = graph
    crowd = (Disc("person_0", (2.0, 2.0), 0.4, (0.0, 0.03)), Disc("person_1", (1.2, 2.6), 0.25), Disc("person_2", (2.8, 1.3), 0.3))
    stamp, status = send_and_wait(g, client, obstacles=(), discs=crowd)
    assert status["status"] == "OK" and status["collision_free"]
    assert g.spin_until(lambda: any((p.header.stamp.sec, p.header.stamp.nanosec) == stamp for p in client.plans), 5.0)
    line = LineString(path_points(plan_of(client, stamp)))
    radius = planner.get_parameter("robot_radius").value
    assert radius > 0 and min(line.distance(Point(d.center)) - d.radius for d in crowd) > radius


def test_a_version_1_message_is_still_planned(graph):
    g, _, client = graph
    doc = json.loads(sepso_msgs_json.encode(sepso_msgs_json.from_obstacles((BOX,), sepso_msgs_json.Stamp(0, 0), "map")))
    doc["version"] = 1
    del doc["discs"]
    stamp = client._sec + 1
    doc["header"]["stamp"] = {"sec": stamp, "nanosec": 0}
    _, status = send_and_wait(g, client, raw=json.dumps(doc))
    assert status["status"] == "OK" and status["collision_free"]


def wall_map(stamp_sec=1, frame_id="map", width=80, height=80, data=None) -> OccupancyGrid:
    """A 4 x 4 m room at 5 cm: a wall across x = 2 m, open above y = 3.1 m."""
    values = np.zeros((height, width), dtype=np.int8)
    values[:62, 39:41] = 100
    msg = OccupancyGrid()
    msg.header.frame_id, msg.header.stamp.sec = frame_id, stamp_sec
    msg.info.width, msg.info.height, msg.info.resolution = width, height, 0.05
    msg.info.origin.orientation.w = 1.0
    msg.data = values.reshape(-1).tolist() if data is None else data
    return msg


def wall_cells(msg: OccupancyGrid):
    values = np.array(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
    rows, cols = np.nonzero(values >= 65)
    r = msg.info.resolution
    return unary_union([box(c * r, w * r, (c + 1) * r, (w + 1) * r) for w, c in zip(rows, cols)])


@pytest.fixture
def map_graph():
    g = Graph()
    planner = g.add(PlannerNode(context=g.context, parameter_overrides=FAST + [Parameter("use_map", value=True)]))
    client = g.add(Client(context=g.context))
    client.map = client.create_publisher(OccupancyGrid, "map", MAP_QOS)
    assert g.spin_until(client.connected, timeout=10.0)
    yield g, planner, client
    g.close()


def map_status(client, code):
    return [d for d in client.statuses if d["status"] == code]


def test_with_use_map_frames_wait_for_a_map_then_plan_clear_of_every_occupied_cell(map_graph):
    g, planner, client = map_graph
    first, status = send_and_wait(g, client, start=(1.0, 1.0), goal=(3.0, 1.0), obstacles=())
    assert status["status"] == "NO_MAP"
    grid = wall_map()
    client.map.publish(grid)
    assert g.spin_until(lambda: map_status(client, "MAP_READY"), timeout=10.0)
    assert g.spin_until(lambda: any(d["status"] == "OK" for d in client.statuses), timeout=10.0)
    ready = map_status(client, "MAP_READY")[-1]
    assert ready["cells"] == 6400 and ready["intake_ms"] >= 0 and ready["bounds"] == pytest.approx([0.0, 0.0, 4.0, 4.0])
    waited = [d for d in client.statuses if d["status"] == "OK" and d["frame_stamp"] == {"sec": first[0], "nanosec": first[1]}]
    assert waited, "the frame answered NO_MAP was planned once the map was in, without being sent again"
    stamp, status = send_and_wait(g, client, start=(1.0, 1.0), goal=(3.0, 1.0), obstacles=())
    assert status["status"] == "OK", status
    assert g.spin_until(lambda: any((p.header.stamp.sec, p.header.stamp.nanosec) == stamp for p in client.plans), 5.0)
    line = LineString(path_points(plan_of(client, stamp)))
    assert wall_cells(grid).distance(line) > planner.get_parameter("robot_radius").value
    assert g.spin_until(lambda: client.diagnostics and any(
        kv.key == "map_intake_ms" and kv.value != "nan" for kv in client.diagnostics[-1].status[0].values), 5.0)


def test_a_frame_answered_rebuilding_when_use_map_is_switched_on_is_planned_once_the_engines_are_in():
    g = Graph()
    try:
        planner = g.add(PlannerNode(context=g.context, parameter_overrides=FAST))
        client = g.add(Client(context=g.context))
        client.map = client.create_publisher(OccupancyGrid, "map", MAP_QOS)
        assert g.spin_until(client.connected, timeout=10.0)
        client.map.publish(wall_map())  # kept, not used, while use_map is off
        (result,) = planner.set_parameters([Parameter("use_map", value=True)])
        assert result.successful, result.reason
        stamp = client.send(start=(1.0, 1.0), goal=(3.0, 1.0), obstacles=())
        assert g.spin_until(lambda: any(d.get("frame_stamp") == {"sec": stamp[0], "nanosec": 0}
                                        for d in client.statuses), 5.0)
        first = next(d for d in client.statuses if d.get("frame_stamp") == {"sec": stamp[0], "nanosec": 0})
        assert first["status"] in ("REBUILDING", "NO_MAP"), first
        # planned without another frame once the engines with the map check (and the map) are in
        assert g.spin_until(lambda: (client.final_status(stamp) or {}).get("status") == "OK", timeout=60.0)
    finally:
        g.close()


@pytest.mark.parametrize("bad, field", [
    (dict(data=[0] * 10), "data"),
    (dict(width=0, data=[]), "info.width"),
    (dict(frame_id="odom"), "header.frame_id"),
], ids=["short-data", "zero-width", "other-frame"])
def test_a_bad_map_is_refused_naming_the_field_and_the_last_good_map_stays(map_graph, bad, field):
    g, planner, client = map_graph
    good = wall_map()
    client.map.publish(good)
    assert g.spin_until(lambda: map_status(client, "MAP_READY"), timeout=10.0)
    client.map.publish(wall_map(**bad))
    assert g.spin_until(lambda: map_status(client, "BAD_MAP"), timeout=10.0)
    assert map_status(client, "BAD_MAP")[-1]["field"] == field
    stamp, status = send_and_wait(g, client, start=(1.0, 1.0), goal=(3.0, 1.0), obstacles=())
    assert status["status"] == "OK"
    assert g.spin_until(lambda: any((p.header.stamp.sec, p.header.stamp.nanosec) == stamp for p in client.plans), 5.0)
    assert wall_cells(good).distance(LineString(path_points(plan_of(client, stamp)))) > 0.0  # still the wall's map


@pytest.mark.parametrize("bounds", [(0.0, 0.0, 30.2, 15.35), (-15.1, -25.0, 15.08, 25.22), (0.05, 0.05, 3.6, 3.6)])
def test_the_warm_up_map_covers_the_bounds_so_the_warm_up_plan_runs_every_stage(bounds):
    from sepso_planner.engine.scene import Bounds
    from sepso_planner.nodes.engine_build import free_grid

    b = Bounds(*bounds)
    g = free_grid(b).bounds
    assert g.xmin == b.xmin and g.ymin == b.ymin and g.xmax >= b.xmax - 1e-9 and g.ymax >= b.ymax - 1e-9
    from sepso_planner.engine.planner import Planner
    from sepso_planner.nodes import planner_params as pp

    values = pp.defaults() | {"compile": False, "bounds": list(bounds), "use_map": True}

    engine = Planner(pp.engine_config(values, 32), pp.load_hyper(values))
    lower, upper = np.array(b.lower), np.array(b.upper)
    result = engine.plan(Scene((), b, 0.08, grid=free_grid(b)), 0.75 * lower + 0.25 * upper, 0.25 * lower + 0.75 * upper)
    assert result.ok and result.collision_free  # so the warm-up compiles the polish and the prediction's check too
