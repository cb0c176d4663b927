"""The node's engines by edge capacity: built off the planning thread, never waited for, and back down after a big scene."""

from __future__ import annotations

import os
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from sepso_planner.nodes.engine_pool import EnginePool


class FakeEngine:
    """Stands in for a Planner: its capacity, the values it was built from, and the memory it was handed."""

    def __init__(self, values: dict, capacity: int):
        self.capacity, self.values = capacity, dict(values)
        self.config = SimpleNamespace(waypoints=values.get("waypoints", 8))
        self.applied: list[dict] = []
        self.memory_from = None

    def take_memory(self, other) -> None:
        self.memory_from = other


class Builds:
    """A build function whose builds above ``instant`` capacity wait until released, and a log of what was built."""

    def __init__(self, instant: int = 32, fail: int | None = None):
        self.instant, self.fail = instant, fail
        self.release = threading.Event()
        self.built: list[tuple[int, dict]] = []
        self.beside: list[bool] = []  # for each build, whether the pool said it runs beside planning
        self.reports = []
        self.done = threading.Condition()

    def __call__(self, values: dict, capacity: int, beside_planning: bool) -> FakeEngine:
        self.beside.append(beside_planning)
        if capacity > self.instant:
            assert self.release.wait(10.0), "test never released the build"
        if capacity == self.fail:
            raise RuntimeError("out of memory")
        self.built.append((capacity, dict(values)))
        return FakeEngine(values, capacity)

    def on_built(self, report) -> None:
        with self.done:
            self.reports.append(report)
            self.done.notify_all()

    def wait_reports(self, count: int) -> None:
        with self.done:
            assert self.done.wait_for(lambda: len(self.reports) >= count, timeout=10.0), self.reports


def apply(engine: FakeEngine, values: dict) -> None:
    engine.applied.append(dict(values))


@pytest.fixture
def builds():
    b = Builds()
    yield b
    b.release.set()


def pool_with(builds: Builds, capacities=(32,), values=None) -> EnginePool:
    pool = EnginePool(builds, apply, values or {"particles": 170}, on_built=builds.on_built)
    pool.start(list(capacities))
    return pool


def test_start_builds_the_whole_ladder_before_the_first_plan():
    builds = Builds(instant=2048)
    progress = []
    pool = EnginePool(builds, apply, {}, on_built=builds.on_built)
    pool.start([1024, 32, 256], progress=lambda capacity, seconds: progress.append(capacity))
    assert pool.capacities == [32, 256, 1024] and pool.building() == [] and progress == [32, 256, 1024]
    assert builds.reports == []  # nothing was built off the caller's thread
    assert builds.beside == [False, False, False]  # nothing plans yet: the build may take the whole process


def test_a_scene_beyond_every_built_engine_gets_none_at_once_and_its_engine_is_built(builds):
    pool = pool_with(builds)
    t0 = time.perf_counter()
    assert pool.engine_for(96) is None  # three times the compiled capacity
    assert time.perf_counter() - t0 < 0.1  # never waits for the build
    assert pool.building() == [128]
    assert pool.engine_for(100) is None and pool.building() == [128]  # queued once
    builds.release.set()
    builds.wait_reports(1)
    assert pool.engine_for(96).capacity == 128
    assert builds.beside == [False, True]  # the worker's build is told it runs beside planning


def test_small_scenes_go_back_to_the_small_engine_and_keep_the_stream_memory(builds):
    pool = pool_with(builds)
    small = pool.engine_for(20)
    builds.release.set()
    pool.engine_for(300)
    builds.wait_reports(1)
    big = pool.engine_for(300)
    assert big.capacity == 512 and big.memory_from is small
    again = pool.engine_for(20)
    assert again is small and small.memory_from is big


def test_a_rebuild_keeps_the_old_engines_planning_until_the_new_generation_is_complete(builds):
    builds.release.set()
    pool = pool_with(builds, (32, 256))
    builds.release.clear()
    old32, old256 = pool.engine_for(10), pool.engine_for(200)
    pool.rebuild({"particles": 20})
    builds.wait_reports(1)  # the 32 one is built at once, the 256 one waits
    assert pool.engine_for(10) is old32 and pool.engine_for(200) is old256  # not swapped in one by one
    assert old32.applied[-1] == {"particles": 20}  # what the old engines can take, they take now
    builds.release.set()
    builds.wait_reports(2)
    new32, new256 = pool.engine_for(10), pool.engine_for(200)
    assert (new32.values, new256.values) == ({"particles": 20}, {"particles": 20})
    assert pool.base is new32


def test_a_rebuild_superseded_by_another_builds_only_the_newest(builds):
    builds.release.set()
    pool = pool_with(builds, (32, 256))
    builds.release.clear()
    pool.rebuild({"particles": 20})
    pool.rebuild({"particles": 30})
    builds.release.set()
    builds.wait_reports(2)
    time.sleep(0.05)
    assert pool.engine_for(200).values == {"particles": 30}
    assert all(values["particles"] != 20 for capacity, values in builds.built if capacity == 256)


def test_reconfigure_reaches_every_engine_without_a_build(builds):
    builds.release.set()
    pool = pool_with(builds, (32, 256))
    count = len(builds.built)
    pool.reconfigure({"particles": 170, "alpha": 0.5})
    assert len(builds.built) == count
    assert pool.engine_for(10).applied[-1]["alpha"] == 0.5 and pool.engine_for(200).applied[-1]["alpha"] == 0.5


def test_a_failed_build_is_reported_and_not_retried_for_every_frame():
    builds = Builds(fail=128)
    builds.release.set()
    pool = pool_with(builds)
    assert pool.engine_for(96) is None
    builds.wait_reports(1)
    assert "out of memory" in builds.reports[0].error
    assert pool.engine_for(96) is None and pool.building() == [] and "out of memory" in pool.failure(96)


def test_a_build_beside_planning_compiles_in_process_with_a_short_switch_interval_and_puts_both_back():
    """Inductor's compile worker processes would take a small machine's cores from the planning thread."""
    import sys

    from torch._inductor import config as inductor_config

    seen = []

    def build(values, capacity, beside_planning):
        seen.append((inductor_config.compile_threads, sys.getswitchinterval()))
        return FakeEngine(values, capacity)

    before = (inductor_config.compile_threads, sys.getswitchinterval())
    reports = []
    pool = EnginePool(build, apply, {}, on_built=reports.append)
    pool.start([32])
    assert seen[0] == before  # the start-up ladder compiles with every core: nothing plans yet
    assert pool.engine_for(100) is None
    deadline = time.monotonic() + 10.0
    while not reports and time.monotonic() < deadline:
        time.sleep(0.01)
    assert reports and seen[1][0] == 1 and seen[1][1] <= 0.0005
    assert (inductor_config.compile_threads, sys.getswitchinterval()) == before


def test_each_build_on_the_worker_hands_the_memory_its_warm_up_freed_back(builds, monkeypatch):
    """Before the node hears of it: the params storm's RSS came back to within about 1 MiB with it, not 8."""
    from sepso_planner.nodes import engine_pool

    trims = []
    monkeypatch.setattr(engine_pool, "return_freed_memory", lambda: trims.append(len(builds.reports)))
    builds.release.set()
    pool = pool_with(builds, (32, 256))
    pool.rebuild({"particles": 20})
    builds.wait_reports(2)
    assert trims == [0, 1]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc_trim")
def test_freed_memory_goes_back_to_the_system():
    """Freed heap that the allocator keeps (it cannot shrink past live blocks) leaves the resident set."""
    from sepso_planner.nodes.engine_pool import return_freed_memory

    def rss_mib():
        return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20

    # 64 MiB on the heap, each 16 KiB block followed by a live 1 KiB one (above pymalloc's 512 bytes, so on the
    # heap too): the freed blocks are holes below live ones, which free() itself cannot hand back
    pairs = [(bytearray(b"x") * (16 * 1024), bytearray(b"y") * 1024) for _ in range(4096)]
    chunks, kept = [p[0] for p in pairs], [p[1] for p in pairs]
    del pairs, chunks
    before = rss_mib()
    return_freed_memory()
    assert before - rss_mib() > 32 and len(kept) == 4096
