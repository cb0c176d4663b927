"""The sim node publishes its four topics at its rate, steps in lockstep on plans, and refuses bad parameters."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray

import sepso_msgs_json
from sepso_planner.nodes.conversions import pose_stamped, stamp_seconds, stamp_tuple
from sepso_planner.nodes.qos import STATE_QOS
from sepso_planner.nodes.sim_node import SimNode
from sepso_planner.engine.scene import Obstacle
from sepso_sim import scenario as scenario_io
from sepso_sim.dynamic_scene import DynamicScene

from ros_graph import Graph


class Listener(Node):
    """Records every message of the sim's four topics and can answer a frame with a plan."""

    def __init__(self, **kwargs):
        super().__init__("listener", **kwargs)
        self.got = {"obstacles": [], "obstacle_markers": [], "start": [], "goal": []}
        for topic, kind in (("obstacles", String), ("obstacle_markers", MarkerArray), ("start", PoseStamped), ("goal", PoseStamped)):
            self.create_subscription(kind, topic, self.got[topic].append, 50)
        self.plan = self.create_publisher(PathMsg, "plan", STATE_QOS)

    def stamps(self, topic="obstacles"):
        if topic == "obstacles":
            return [(d.header.stamp.sec, d.header.stamp.nanosec) for d in map(lambda m: sepso_msgs_json.decode(m.data), self.got[topic])]
        return [stamp_tuple(m.header.stamp) for m in self.got[topic]]

    def answer(self, stamp) -> None:
        header = Header(frame_id="map")
        header.stamp.sec, header.stamp.nanosec = stamp
        self.plan.publish(PathMsg(header=header, poses=[pose_stamped(0.2, 0.2, header), pose_stamped(3.5, 3.5, header)]))


@pytest.fixture
def sim_graph(request):
    overrides = [Parameter(k, value=v) for k, v in getattr(request, "param", {}).items()]
    g = Graph()
    sim = g.add(SimNode(context=g.context, parameter_overrides=overrides))
    listener = g.add(Listener(context=g.context))
    assert g.spin_until(lambda: listener.got["obstacles"], timeout=10.0)
    yield g, sim, listener
    g.close()


@pytest.mark.parametrize("sim_graph", [{"rate_hz": 20.0}], indirect=True)
def test_publishes_all_four_topics_at_about_its_rate_with_one_stamp_per_frame(sim_graph):
    g, _, listener = sim_graph
    first = len(listener.got["obstacles"])
    g.spin_for(2.0)
    stamps = listener.stamps()[first:]
    assert 20 <= len(stamps) <= 60  # 20 Hz for 2 s, loosely: the machine is shared
    span = stamp_seconds_of(stamps[-1]) - stamp_seconds_of(stamps[0])
    assert 12 <= (len(stamps) - 1) / span <= 30
    common = set(stamps) & set(listener.stamps("start")) & set(listener.stamps("goal"))
    assert len(common) >= len(stamps) - 2  # the same stamp on every topic of a frame
    array = sepso_msgs_json.decode(listener.got["obstacles"][-1].data)
    assert len(array.obstacles) == 8 and array.header.frame_id == "map"
    assert listener.got["obstacle_markers"][-1].markers


def stamp_seconds_of(stamp):
    return stamp[0] + stamp[1] * 1e-9


@pytest.mark.parametrize("sim_graph", [{"lockstep": True, "rate_hz": 20.0}], indirect=True)
def test_lockstep_advances_only_when_the_plan_for_the_current_frame_arrives(sim_graph):
    g, sim, listener = sim_graph
    g.spin_for(1.0)
    assert sim.frame == 0 and len(set(listener.stamps())) == 1  # republished, never advanced
    current = listener.stamps()[-1]
    listener.answer((current[0] + 1, 0))  # a plan for some other frame changes nothing
    g.spin_for(0.5)
    assert sim.frame == 0
    for expected in (1, 2, 3):
        listener.answer(listener.stamps()[-1])
        assert g.spin_until(lambda: sim.frame == expected, timeout=5.0)
        assert g.spin_until(lambda: len(set(listener.stamps())) == expected + 1, timeout=5.0)


@pytest.mark.parametrize("sim_graph", [{"rate_hz": 20.0}], indirect=True)
def test_listens_to_the_planner_only_while_lockstep_or_follow_plan_needs_it(sim_graph):
    g, sim, listener = sim_graph
    subscribed = lambda: sim.count_subscribers("plan") + sim.count_subscribers("plan_status")  # noqa: E731
    assert subscribed() == 0  # free-running: plans are not even delivered to it
    sim.set_parameters([Parameter("follow_plan", value=True)])
    assert g.spin_until(lambda: subscribed() == 2, timeout=5.0)
    sim.set_parameters([Parameter("follow_plan", value=False)])
    assert g.spin_until(lambda: subscribed() == 0, timeout=5.0)
    sim.set_parameters([Parameter("lockstep", value=True)])
    assert g.spin_until(lambda: subscribed() == 2, timeout=5.0)


def test_the_first_frame_is_held_until_the_asked_for_subscribers_are_there():
    """A recorder started beside a lockstep planner sees the run from the sim's first frame on."""
    g = Graph()
    try:
        sim = g.add(SimNode(context=g.context, parameter_overrides=[Parameter("wait_for_subscribers", value=2),
                                                                       Parameter("rate_hz", value=20.0)]))
        first = g.add(Listener(context=g.context))
        g.spin_for(1.0)
        assert first.got["obstacles"] == [] and first.got["start"] == [] and sim.frame == 0
        second = g.add(Listener(context=g.context))
        topics = ("obstacles", "start", "goal")
        assert g.spin_until(lambda: all(node.got[t] for node in (first, second) for t in topics), timeout=10.0)
        assert sim.frame == 0 and first.stamps()[0] == second.stamps()[0] == first.stamps("start")[0]
    finally:
        g.close()


@pytest.mark.parametrize("sim_graph", [{"rate_hz": 20.0}], indirect=True)
@pytest.mark.parametrize(
    "name, value, reason",
    [("scenario", "no_such_scenario", "no_such_scenario"), ("rate_hz", 0.0, ""), ("robot_speed", -1.0, ""),
     ("frame_id", "my frame", "frame_id")],
)
def test_a_bad_runtime_value_is_refused_with_a_reason(sim_graph, name, value, reason):
    _, sim, _ = sim_graph
    (result,) = sim.set_parameters([Parameter(name, value=value)])
    assert not result.successful and reason in result.reason and result.reason


def test_a_bad_scenario_file_fails_at_start_naming_the_file_and_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    paper = (Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper.yaml").read_text()
    bad.write_text(paper.replace("frame_dt: 1.0", "frame_dt: -1.0"))
    proc = subprocess.run(
        [sys.executable, "-m", "sepso_planner.nodes.sim_node", "--ros-args", "-p", f"scenario:={bad}"],
        capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode == 2
    assert str(bad) in proc.stderr and "frame_dt" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_obstacle_states_are_the_obstacles_as_plain_values():
    """The sim node encodes these unchecked values (encode checks them): they must be exactly the obstacles."""
    sim = DynamicScene(scenario_io.load("paper"), velocity_change_rate=0.5)
    for _ in range(40):
        sim.step(0.3)
        assert [Obstacle(*state) for state in sim.obstacle_states()] == list(sim.obstacles())


@pytest.mark.parametrize("sim_graph", [{"scenario": "random", "seed": 2, "random_discs": 3, "rate_hz": 20.0}], indirect=True)
def test_random_scenes_publish_walkers_as_discs_with_markers(sim_graph):
    g, _, listener = sim_graph
    array = sepso_msgs_json.decode(listener.got["obstacles"][-1].data)
    assert [d.id for d in array.discs] == ["walker_0", "walker_1", "walker_2"]
    assert all(d.radius == 0.25 for d in array.discs)
    assert g.spin_until(lambda: listener.got["obstacle_markers"], timeout=5.0)
    namespaces = [m.ns for m in listener.got["obstacle_markers"][-1].markers]
    assert namespaces.count("discs") == 3 and namespaces.count("disc_velocities") == 3


def test_sigusr1_prints_every_threads_stack_and_the_node_goes_on(tmp_path):
    """To see what a node gone quiet is doing, without a debugger and without stopping it."""
    import os
    import signal
    import time

    from sepso_planner.demo import processes

    env = processes.node_environment(processes.unique_domain_id())
    log = (tmp_path / "sim.log").open("w")
    proc = subprocess.Popen([sys.executable, "-m", "sepso_planner.nodes.sim_node", "--ros-args", "-p", "rate_hz:=5.0"],
                            env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 60
        while "lockstep=" not in (tmp_path / "sim.log").read_text() and time.monotonic() < deadline:
            time.sleep(0.2)
        os.kill(proc.pid, signal.SIGUSR1)
        time.sleep(1.0)
        assert proc.poll() is None
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=30)
    text = (tmp_path / "sim.log").read_text()
    assert code == 0 and "Thread 0x" in text and "(MainThread), most recent call last" in text
    assert "sim_node.py" in text  # the main thread's stack reaches the node's own code
