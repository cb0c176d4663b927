"""Start the nodes as separate processes, the way ``ros2 launch`` would, without the ros2 CLI.

Each node runs as ``python -m sepso_planner.nodes.<module> --ros-args
--params-file FILE``; the file holds every node's ``ros__parameters`` block.
Processes share a ROS domain id and keep DDS discovery on this host.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import yaml

from sepso_planner.engine.shipped import shipped_file

NODES = {"sim": "sepso_planner.nodes.sim_node", "planner": "sepso_planner.nodes.planner_node"}


def unique_domain_id() -> int:
    """A ROS domain id from this process id (1..200), so parallel runs on one host do not meet."""
    return 1 + os.getpid() % 200


# How the processes of a run reach each other on this host: "shm" is rmw_fastrtps's LOCALHOST pair (shared memory
# and loopback UDP); "udp" is loopback UDP alone, from the shipped Fast DDS profile.
TRANSPORTS = ("shm", "udp")
LOOPBACK_UDP_PROFILE = "fastdds_loopback_udp.xml"


def loopback_udp_environment() -> dict[str, str]:
    """The variables that put a process on loopback UDP without shared memory (``config/fastdds_loopback_udp.xml``).

    Shared memory is what stalls a process's sends for about 333 ms when a participant joins (its port health
    check; README, Middleware). The discovery range must be SYSTEM_DEFAULT: under LOCALHOST rmw_fastrtps_cpp
    puts its own shared-memory transport back. Both profile variables are set: Fast DDS 2 reads the first, 3 the
    second."""
    profile = str(shipped_file(LOOPBACK_UDP_PROFILE, what="Fast DDS profile"))
    return {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
            "FASTRTPS_DEFAULT_PROFILES_FILE": profile, "FASTDDS_DEFAULT_PROFILES_FILE": profile}


def node_environment(domain_id: int, transport: str = "shm") -> dict[str, str]:
    """The environment of a run's processes: its own domain, discovery on this host only, unbuffered output, and
    the ``transport`` (one of :data:`TRANSPORTS`).

    "shm" sets the LOCALHOST range whatever the caller's environment says: under it rmw_fastrtps_cpp always runs
    its shared-memory pair, so a shell that exported the profile (README, Middleware) still gets what it asked."""
    if transport not in TRANSPORTS:
        raise ValueError(f"transport must be one of {TRANSPORTS}, not {transport!r}")
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    if transport == "udp":
        env.update(loopback_udp_environment())
    else:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _parameters(file: str, node: str) -> dict:
    """The ``ros__parameters`` of ``node`` in the shipped ``config/<file>`` (source tree or install)."""
    return yaml.safe_load(shipped_file(file, what="parameter file").read_text())[node]["ros__parameters"]


def shipped_parameters(node: str) -> dict:
    """The node's declared defaults, as ``config/<node>.yaml`` ships them."""
    return _parameters(f"{node}.yaml", node)


def paper_parameters() -> dict:
    """The planner parameters of ``config/paper.yaml``: the paper's robot (no clearance, no prediction)."""
    return _parameters("paper.yaml", "planner")


def write_params_file(path: Path, overrides: dict[str, dict], paper: bool = True) -> Path:
    """One params file for all nodes: shipped defaults, the paper's planner settings (unless not ``paper``),
    then ``overrides[node]``.  The runs here are the paper's scene, so by default they plan as the paper does."""
    layers = {node: shipped_parameters(node) for node in NODES}
    if paper:
        layers["planner"].update(paper_parameters())
    doc = {node: {"ros__parameters": {**layers[node], **overrides.get(node, {})}} for node in NODES}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def planner_parameter(params_file: Path, name: str):
    """The planner's value of ``name`` in a params file written by :func:`write_params_file`."""
    return yaml.safe_load(params_file.read_text())["planner"]["ros__parameters"][name]


class NodeProcesses:
    """The sim and planner processes of one run; a context manager that always stops them."""

    def __init__(self, params_file: Path, log_dir: Path, domain_id: int, nodes=tuple(NODES), transport: str = "shm"):
        self.params_file, self.log_dir, self.domain_id, self.nodes = params_file, log_dir, domain_id, nodes
        self.transport = transport
        self.procs: dict[str, subprocess.Popen] = {}

    def __enter__(self) -> "NodeProcesses":
        for name in self.nodes:
            self.start(name)
        return self

    def start(self, name: str) -> None:
        """Start the node ``name`` (a key of :data:`NODES`) now; ``__enter__`` starts those given as ``nodes``."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log = open(self.log_dir / f"{name}.log", "w")
        cmd = [sys.executable, "-m", NODES[name], "--ros-args", "--params-file", str(self.params_file)]
        env = node_environment(self.domain_id, self.transport)
        self.procs[name] = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
        log.close()

    def failed(self) -> dict[str, int]:
        """Nodes that have already exited, with their exit codes."""
        return {n: p.returncode for n, p in self.procs.items() if p.poll() is not None}

    def log(self, name: str) -> str:
        return (self.log_dir / f"{name}.log").read_text()

    def stop(self, sig=signal.SIGINT, timeout: float = 15.0) -> dict[str, int]:
        """Signal every node, wait for it, kill what does not stop; returns exit codes."""
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(sig)
        codes = {}
        for name, p in self.procs.items():
            try:
                codes[name] = p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[name] = p.wait()
        return codes

    def __exit__(self, *exc) -> None:
        self.stop()
