"""Engines compiled ahead of time in a child process: they plan exactly as engines compiled here, and are kept by what was compiled."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
import torch

from sepso_planner.engine import disk_cache, engine_store, exported, hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine import native_contact
from sepso_planner.engine.engine_store import EngineStore, EngineStoreError, StoreKey
from sepso_planner.engine.geometry import contact_count_lanes
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Bounds, Obstacle, Scene
from sepso_planner.nodes import engine_build
from sepso_planner.nodes import planner_params as pp

BOUNDS = Bounds(0.0, 0.0, 4.0, 4.0)
WALL = Obstacle("wall", ((1.8, 0.0), (2.2, 0.0), (2.2, 3.0), (1.8, 3.0)))
# The compiled configuration of test_planner's no-recompile test: a compile here shares its inductor cache.
CONFIG = PlannerConfig(groups=8, particles=16, waypoints=4, compile=True, device="cpu", edge_capacity=32, refine_rounds=1)
WARMUP = Scene((), BOUNDS, 0.05)


def hyper():
    return hyperparams.load(hyperparams.shipped("paper_sepso_path"))


def frames(count: int = 6):
    """The wall sliding right, start and goal either side of it: every plan meets it and needs a detour."""
    for k in range(count):
        wall = Obstacle("wall", tuple((x + 0.05 * k, y) for x, y in WALL.polygon), (0.05, 0.0))
        yield Scene((wall,), BOUNDS, 0.05), (0.5, 0.5), (3.7, 0.5)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """One entry built by the child process; the store, its functions, and how long the build took."""
    store = EngineStore(tmp_path_factory.mktemp("engines"))
    assert store.load(CONFIG, WARMUP) is None
    t0 = time.perf_counter()
    functions = store.build(CONFIG, hyper(), WARMUP)
    return store, functions, time.perf_counter() - t0


def test_an_engine_built_in_a_child_process_plans_exactly_as_one_compiled_here(built):
    store, functions, _ = built
    prebuilt, here = Planner(CONFIG, hyper(), functions=functions), Planner(CONFIG, hyper())
    for engine in (prebuilt, here):
        engine.warmup(WARMUP)
    for scene, start, goal in frames():
        a, b = prebuilt.plan(scene, start, goal), here.plan(scene, start, goal)
        assert a.collision_free and (a.status, a.iterations, a.polished_from) == (b.status, b.iterations, b.polished_from)
        np.testing.assert_array_equal(a.waypoints, b.waypoints)
    loaded = [f for f in functions if isinstance(f, engine_store.Checked)]
    assert all(f.fallback is None for f in loaded)  # every call was one the child compiled for
    # the few-point check runs uncompiled where the native kernel runs (an eager call of it is the cheapest)
    assert (functions.kernel is contact_count_lanes) == native_contact.AVAILABLE and len(loaded) == 3 - native_contact.AVAILABLE


def test_a_stored_engine_loads_in_a_fraction_of_its_build_and_once_per_process(built):
    store, _, build_s = built
    t0 = time.perf_counter()
    assert store.load(CONFIG, WARMUP) is not None
    assert time.perf_counter() - t0 < build_s / 10
    # once per process: every rebuild of this engine shares the kernels already in memory
    assert EngineStore(store.root).load(CONFIG, WARMUP) is store.load(CONFIG.with_changes(alpha=0.5), WARMUP)
    entries = [p for p in store.root.iterdir() if not p.name.startswith(".")]
    assert len(entries) == 1 and (entries[0] / "key.json").is_file()  # and no half-built folder is left behind
    assert store.has(CONFIG, WARMUP) and not store.has(CONFIG.with_changes(particles=17), WARMUP)
    assert not any(p.name.startswith(".building-") for p in store.root.iterdir())


def test_settings_applied_at_run_time_share_an_entry_and_compiled_ones_do_not():
    threads = torch.get_num_threads()
    name = StoreKey.of(CONFIG, WARMUP, threads).name
    shared = [dict(alpha=0.5), dict(beta=3.0), dict(delta=0.2), dict(seed=7), dict(time_budget_s=0.02),
              dict(use_pi=False), dict(shortcut=False), dict(max_iterations=80)]
    for change in shared:
        assert StoreKey.of(CONFIG.with_changes(**change), WARMUP, threads).name == name, change
    apart = [dict(particles=17), dict(groups=4), dict(waypoints=5), dict(edge_capacity=64), dict(refine_rounds=2),
             dict(polish_group_bests=False), dict(prediction_horizon_s=2.0)]
    for change in apart:
        assert StoreKey.of(CONFIG.with_changes(**change), WARMUP, threads).name != name, change
    assert StoreKey.of(CONFIG.with_changes(prediction_horizon_s=2.0), WARMUP, threads).name == \
        StoreKey.of(CONFIG.with_changes(prediction_horizon_s=4.0), WARMUP, threads).name  # on is on
    assert StoreKey.of(CONFIG, Scene((), BOUNDS, 0.06), threads).name != name  # the radius is compiled in
    assert StoreKey.of(CONFIG, WARMUP, threads + 1).name != name


def test_an_entry_compiled_with_the_native_kernel_is_not_loaded_without_it(monkeypatch):
    """Its step calls sepso::contact_count, which cannot run where the kernel is off."""
    threads = torch.get_num_threads()
    with_kernel = StoreKey.of(CONFIG, WARMUP, threads).name
    monkeypatch.setattr(native_contact, "AVAILABLE", not native_contact.AVAILABLE)
    assert StoreKey.of(CONFIG, WARMUP, threads).name != with_kernel


def test_inputs_a_loaded_function_was_not_compiled_for_go_to_a_compile_here(tmp_path):
    edges = Scene((WALL,), BOUNDS, 0.07).to_tensors(32, "cpu").edges
    px, py = torch.rand(5, 2) * 4, torch.rand(5, 2) * 4  # (P, B) lanes: what it is compiled for
    exported.export(contact_count_lanes, (px, py, edges, 0.07), {}, tmp_path / "kernel.pt2")
    checked = engine_store.Checked(exported.load(tmp_path / "kernel.pt2"), contact_count_lanes, "kernel")
    torch.testing.assert_close(checked(px, py, edges, 0.07), contact_count_lanes(px, py, edges, 0.07))
    assert checked.fallback is None
    other_x, other_y = torch.rand(5, 64) * 4, torch.rand(5, 64) * 4  # another batch
    with pytest.warns(RuntimeWarning, match="refused its inputs"):
        counts = checked(other_x, other_y, edges, 0.07)
    torch.testing.assert_close(counts, contact_count_lanes(other_x, other_y, edges, 0.07))
    assert checked.fallback is not None


def test_a_build_that_fails_says_why_and_stores_nothing(tmp_path):
    store = EngineStore(tmp_path, timeout_s=0.01)
    with pytest.raises(EngineStoreError, match="took more than"):
        store.build(CONFIG, hyper(), WARMUP)
    assert list(tmp_path.iterdir()) == [] and not store.has(CONFIG, WARMUP)


def test_past_the_entry_limit_the_least_recently_used_go(tmp_path):
    for k in range(5):
        (tmp_path / f"entry{k}").mkdir()
        os.utime(tmp_path / f"entry{k}", (1000 + k, 1000 + k))
    os.utime(tmp_path / "entry0")  # loaded just now
    disk_cache.prune(tmp_path, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["entry0", "entry3", "entry4"]


class FakeStore:
    """Records what the node's build asked of the store; ``stored`` says whether load finds an entry."""

    calls: list = []
    stored = False
    fail = False

    def __init__(self, root):
        self.root = root

    def load(self, config, scene):
        FakeStore.calls.append(("load", self.root))
        return "loaded" if FakeStore.stored else None

    def build(self, config, hyper, scene):
        FakeStore.calls.append(("build", self.root))
        if FakeStore.fail:
            raise EngineStoreError("the engine builder exited with 1")
        return "built"


@pytest.mark.parametrize("stored, beside, want, calls", [
    (True, False, "loaded", ["load"]),  # start-up loads what is stored
    (False, False, None, ["load"]),  # and compiles the rest here, before anything plans
    (True, True, "loaded", ["load"]),
    (False, True, "built", ["load", "build"]),  # beside planning, a child builds it
])
def test_the_node_loads_stored_engines_and_builds_missing_ones_in_a_child_only_beside_planning(
        monkeypatch, stored, beside, want, calls):
    monkeypatch.setattr(engine_build, "EngineStore", FakeStore)
    monkeypatch.setattr(FakeStore, "calls", [])
    monkeypatch.setattr(FakeStore, "stored", stored)
    values = pp.defaults() | {"engine_store_dir": "/somewhere"}
    got = engine_build.prebuilt_functions(values, CONFIG, hyper(), WARMUP, beside)
    assert got == want and [c for c, _ in FakeStore.calls] == calls and FakeStore.calls[0][1] == "/somewhere"


@pytest.mark.parametrize("stored, beside, warmed", [
    (True, True, False),  # loaded beside planning: its builder ran it; a warm-up would only hold the GIL
    (True, False, True),  # at start-up nothing plans yet: the first plan gets every cache filled
    (False, True, True),  # compiled here after all: the warm-up is its compile
    (False, False, True),
])
def test_only_an_engine_loaded_beside_planning_skips_its_warm_up_plan(monkeypatch, stored, beside, warmed):
    from sepso_planner.engine.planner import EAGER

    monkeypatch.setattr(engine_build, "prebuilt_functions", lambda *args: EAGER if stored else None)
    plans = []
    monkeypatch.setattr(Planner, "warmup", lambda self, scene: plans.append(scene))
    values = pp.defaults() | {"particles": 8, "compile": False}
    engine = engine_build.build_engine(values, 32, beside)
    assert (len(plans) == 1) is warmed and engine.config.edge_capacity == 32


def test_without_prebuilt_engines_or_compile_the_node_asks_no_store(monkeypatch):
    monkeypatch.setattr(engine_build, "EngineStore", FakeStore)
    monkeypatch.setattr(FakeStore, "calls", [])
    values = pp.defaults() | {"prebuilt_engines": False}
    assert engine_build.prebuilt_functions(values, CONFIG, hyper(), WARMUP, True) is None
    assert engine_build.prebuilt_functions(pp.defaults(), CONFIG.with_changes(compile=False), hyper(), WARMUP, True) is None
    assert FakeStore.calls == []


@pytest.mark.parametrize("beside, said", [
    (True, ["compiling it in this process", "exited with 1"]),  # a failed child build
    (False, ["no stored engine for 32 edges", "prebuild"]),  # start-up without a stored engine: how to store it
])
def test_an_engine_compiled_here_after_all_is_logged_with_the_reason(monkeypatch, beside, said):
    monkeypatch.setattr(engine_build, "EngineStore", FakeStore)
    monkeypatch.setattr(FakeStore, "calls", [])
    monkeypatch.setattr(FakeStore, "fail", True)
    monkeypatch.setattr(FakeStore, "stored", False)
    logged = []
    assert engine_build.prebuilt_functions(pp.defaults(), CONFIG, hyper(), WARMUP, beside, logged.append) is None
    assert len(logged) == 1 and all(words in logged[0] for words in said)


def test_a_builder_whose_parent_has_ended_stops_before_compiling(tmp_path):
    """Nobody would load what it makes (on Linux it also ends with its parent, by PR_SET_PDEATHSIG)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "sepso_planner.engine.aot_build", str(tmp_path / "request.pkl"),
                           str(tmp_path), "1"], capture_output=True, text=True, timeout=120)
    assert done.returncode != 0 and "has ended" in done.stderr and list(tmp_path.iterdir()) == []


def test_a_builder_runs_at_its_lower_priority_from_its_first_instruction():
    """Before it imports torch (some 3 s of CPU), not only once it has: the planner beside it keeps its turn."""
    import subprocess
    import sys

    from sepso_planner.engine.aot_build import NICENESS, niced

    probe = niced([sys.executable, "-S", "-c", "import os; print(os.nice(0))"])
    done = subprocess.run(probe, capture_output=True, text=True, timeout=60, check=True)
    assert int(done.stdout) >= min(19, os.nice(0) + NICENESS)
