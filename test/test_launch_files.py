"""The launch files and the RViz config name what exists: arguments, executables, files and topics.

``launch`` and ``launch_ros`` are not on PyPI, so each launch file runs here
against stand-ins that record what it builds.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest
import yaml

from test_package_layout import console_scripts

REPO = Path(__file__).resolve().parents[1]


class Recorded:
    """Any launch entity: its positional and keyword arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration(Recorded):
    def __eq__(self, other):
        return isinstance(other, LaunchConfiguration) and self.args == other.args

    def __hash__(self):
        return hash(self.args)


def run_launch_file(name: str, monkeypatch) -> list:
    """The entities ``launch/<name>`` describes, built against recording stand-ins."""
    fakes = {
        "launch": types.SimpleNamespace(LaunchDescription=lambda entities: list(entities)),
        "launch.actions": types.SimpleNamespace(DeclareLaunchArgument=Recorded),
        "launch.substitutions": types.SimpleNamespace(LaunchConfiguration=LaunchConfiguration),
        "launch_ros": types.SimpleNamespace(),
        "launch_ros.actions": types.SimpleNamespace(Node=Recorded),
    }
    for module, fake in fakes.items():
        monkeypatch.setitem(sys.modules, module, fake)
    import ament_index_python.packages as packages

    monkeypatch.setattr(packages, "get_package_share_directory", lambda package: str(REPO))
    spec = importlib.util.spec_from_file_location(name.replace(".", "_"), REPO / "launch" / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def split(entities):
    arguments = {e.args[0]: e.kwargs.get("default_value") for e in entities if "default_value" in e.kwargs}
    nodes = [e.kwargs for e in entities if "executable" in e.kwargs]
    return arguments, nodes


def test_the_planner_launch_file_takes_namespace_params_sim_time_and_remappings(monkeypatch):
    arguments, (node,) = split(run_launch_file("planner.launch.py", monkeypatch))
    assert {"namespace", "params_file", "use_sim_time", "autostart"} <= set(arguments)
    assert Path(arguments["params_file"]) == REPO / "config" / "planner.yaml"
    assert node["executable"] == "planner" and node["executable"] in console_scripts()
    assert node["namespace"] == LaunchConfiguration("namespace")
    params_file, overrides = node["parameters"]
    assert params_file == LaunchConfiguration("params_file")
    assert overrides == {"use_sim_time": LaunchConfiguration("use_sim_time"), "autostart": LaunchConfiguration("autostart")}
    remapped = dict(node["remappings"])
    assert set(remapped) == {"obstacles", "start", "goal", "plan"}
    assert all(arguments[f"{topic}_topic"] == topic for topic in remapped)  # relative names unless remapped


def test_the_demo_launch_file_starts_both_nodes_with_shipped_files(monkeypatch):
    _, nodes = split(run_launch_file("sepso_demo.launch.py", monkeypatch))
    assert sorted(n["executable"] for n in nodes) == ["planner", "sim"]
    for node in nodes:
        assert node["executable"] in console_scripts()
        assert Path(node["parameters"][0]).is_file()
    planner = next(n for n in nodes if n["executable"] == "planner")
    assert [Path(f).name for f in planner["parameters"][:2]] == ["planner.yaml", "paper.yaml"]  # the paper's scene


def test_the_rviz_config_shows_map_plan_markers_and_poses_in_the_map_frame():
    config = yaml.safe_load((REPO / "config" / "sepso.rviz").read_text())["Visualization Manager"]
    topics = {d["Class"].split("/")[-1] + ":" + d["Topic"]["Value"] for d in config["Displays"] if "Topic" in d}
    assert {"Map:/map", "Path:plan", "MarkerArray:plan_markers", "MarkerArray:obstacle_markers",
            "Pose:start", "Pose:goal"} <= topics
    assert config["Global Options"]["Fixed Frame"] == "map"
    map_display = next(d for d in config["Displays"] if d["Class"].endswith("/Map"))
    assert map_display["Topic"]["Durability Policy"] == "Transient Local"  # as map_server publishes
