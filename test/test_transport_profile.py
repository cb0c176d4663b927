"""The loopback-UDP transport: the shipped Fast DDS profile, the environment that selects it, and processes on it
that talk, to each other and to processes on rmw_fastrtps's LOCALHOST pair, with no shared-memory transport of
their own (the one that stalls sends when a node joins)."""

import json
import signal
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

import pytest

from sepso_planner.demo import processes

NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}

# A child process: publishes or listens on one topic; the listener prints whether a message came and the names of
# the middleware's threads (Fast DDS names them dds.shm.*, dds.udp.*, ...).
CHILD = textwrap.dedent("""
    import json, os, sys, time
    import rclpy
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node("transport_" + sys.argv[1])
    if sys.argv[1] == "talk":
        pub = node.create_publisher(String, "transport_check", 10)
        node.create_timer(0.1, lambda: pub.publish(String(data="x")))
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    else:
        got = []
        node.create_subscription(String, "transport_check", got.append, 10)
        deadline = time.monotonic() + 25.0
        while not got and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        names = [open(f"/proc/self/task/{t}/comm").read().strip() for t in os.listdir("/proc/self/task")]
        print(json.dumps({"received": bool(got), "threads": sorted(n for n in names if n.startswith("dds."))}))
""")


def stop(process: subprocess.Popen) -> None:
    """Interrupt a child and wait for it, so that its middleware removes its shared-memory files; kill it if stuck."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def default_participant(profile_path: str):
    root = ET.parse(profile_path).getroot()
    (participant,) = [p for p in root.findall("f:participant", NS) if p.get("is_default_profile") == "true"]
    return root, participant


def test_udp_environment_selects_the_shipped_profile_outside_the_localhost_range():
    env = processes.node_environment(7, "udp")
    assert env["ROS_DOMAIN_ID"] == "7"
    # under LOCALHOST rmw_fastrtps_cpp would put its own shared-memory transport back
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == env["FASTDDS_DEFAULT_PROFILES_FILE"]
    root, participant = default_participant(env["FASTRTPS_DEFAULT_PROFILES_FILE"])
    assert participant.find("f:rtps/f:useBuiltinTransports", NS).text == "false"
    (used,) = [t.text for t in participant.findall("f:rtps/f:userTransports/f:transport_id", NS)]
    (transport,) = [t for t in root.findall("f:transport_descriptors/f:transport_descriptor", NS)
                    if t.find("f:transport_id", NS).text == used]
    assert transport.find("f:type", NS).text == "UDPv4"
    assert [a.text for a in transport.findall("f:interfaceWhiteList/f:address", NS)] == ["127.0.0.1"]


def test_shared_memory_environment_is_the_localhost_range_even_from_a_shell_on_the_profile(monkeypatch):
    for name, value in processes.loopback_udp_environment().items():
        monkeypatch.setenv(name, value)
    assert processes.node_environment(7)["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE")
    assert processes.node_environment(7, "shm")["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_an_unknown_transport_is_refused_by_name():
    with pytest.raises(ValueError, match="tcp"):
        processes.node_environment(7, "tcp")


@pytest.mark.parametrize("talker", processes.TRANSPORTS)
@pytest.mark.parametrize("listener", processes.TRANSPORTS)
def test_processes_talk_on_either_transport_and_only_shm_runs_shared_memory_threads(talker, listener):
    """A stack may move only some nodes to the profile: they still find and hear the others, both ways."""
    domain = processes.unique_domain_id()
    talking = subprocess.Popen([sys.executable, "-c", CHILD, "talk"], env=processes.node_environment(domain, talker))
    try:
        out = subprocess.run([sys.executable, "-c", CHILD, "listen"], env=processes.node_environment(domain, listener),
                             capture_output=True, text=True, timeout=60, check=True).stdout
    finally:
        stop(talking)
    report = json.loads(out.strip().splitlines()[-1])
    assert report["received"], report
    assert any(n.startswith("dds.udp") for n in report["threads"]), report
    assert any(n.startswith("dds.shm") for n in report["threads"]) == (listener == "shm"), report
