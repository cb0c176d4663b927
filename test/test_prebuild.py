"""prebuild: the engines a planner of given parameters will load, stored ahead, read from params files as the node reads them."""

from __future__ import annotations

import pytest
import yaml

from sepso_planner.nodes import prebuild


def params_file(tmp_path, name, section, **values):
    path = tmp_path / name
    path.write_text(yaml.safe_dump({section: {"ros__parameters": values}}))
    return path


def test_parameters_layer_as_the_node_reads_them_later_files_and_sets_winning(tmp_path):
    first = params_file(tmp_path, "a.yaml", "planner", particles=100, robot_radius=0.1, edge_capacities=[32, 64])
    second = params_file(tmp_path, "b.yaml", "/**", robot_radius=0.0)
    values = prebuild.read_values([first, second], ["particles=120", "prediction_horizon_s=0.0"])
    assert (values["particles"], values["robot_radius"], values["edge_capacities"]) == (120, 0.0, [32, 64])
    assert values["prediction_horizon_s"] == 0.0 and values["waypoints"] == 8  # the rest: the node's defaults


@pytest.mark.parametrize("sets, reason", [
    (["no_such_param=1"], "undeclared parameter(s) ['no_such_param']"),
    (["particles=0"], "particles must be a positive integer"),
    (["particles"], "expected NAME=VALUE"),
])
def test_bad_parameters_are_refused_with_the_reason(sets, reason, capsys):
    assert prebuild.main(["--set", *sets]) == 2
    assert reason in capsys.readouterr().err


class FakeStore:
    """Stands in for the engine store: capacity 32 is stored already, 256 builds, 1024 fails (if ``failing``)."""

    calls: list = []
    failing = False

    def __init__(self, root=None):
        self.root = root

    def has(self, config, scene):
        return config.edge_capacity == 32

    def build(self, config, hyper, scene):
        if self.failing and config.edge_capacity == 1024:
            raise prebuild.EngineStoreError("the engine builder exited with 1")
        self.calls.append((self.root, config.edge_capacity, config.particles, scene.robot_radius))
        return object()


@pytest.mark.parametrize("failing, code", [(False, 0), (True, 1)])
def test_every_capacity_of_the_ladder_is_stored_once_and_a_failure_is_the_exit_code(monkeypatch, capsys, tmp_path,
                                                                                     failing, code):
    monkeypatch.setattr(prebuild, "EngineStore", FakeStore)
    monkeypatch.setattr(FakeStore, "calls", [])
    monkeypatch.setattr(FakeStore, "failing", failing)
    argv = ["--set", f"engine_store_dir={tmp_path}", "--set", "particles=180", "--set", "robot_radius=0.0", "--jobs", "2"]
    assert prebuild.main(argv) == code
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "engine for 32 edges: stored already"
    assert out[1].startswith("engine for 256 edges: built in")
    assert out[2].startswith("engine for 1024 edges: " + ("failed: the engine builder" if failing else "built in"))
    built = [(str(tmp_path), c, 180, 0.0) for c in ((256,) if failing else (256, 1024))]
    assert sorted(FakeStore.calls) == built


def test_without_compile_there_is_nothing_to_store(capsys):
    assert prebuild.main(["--set", "compile=false"]) == 2
    assert "loads no stored engines" in capsys.readouterr().err
