"""The planner node's engines: one warmed-up Planner per edge capacity, built off the planning thread.

A compiled plan runs on tensors padded to a fixed edge capacity, and a new
capacity, or a parameter that changes the compiled step (swarm sizes, device,
polish rounds, robot radius, prediction on or off), means compiling again: tens of
seconds on a busy CPU.  None of that may happen inside a callback.  The pool
keeps a ladder of engines, one per capacity, compiled at start-up, and builds
new ones on a worker thread:

- a frame is planned by the smallest built engine it fits, so after a large
  scene the small ones go back to the small engine and plan as fast as before;
- a frame that fits no built engine queues one and gets ``None``, at once
  (the node answers REBUILDING); when it is built, ``on_built`` is called
  from the worker thread (the node wakes its executor with it);
- ``rebuild`` starts a new generation from new parameter values; the old one
  keeps planning until every capacity it had is rebuilt, then the two swap;
- ``reconfigure`` applies what needs no new engine (AT, PI, penalties,
  prediction numbers, the hyper-parameter table, the seed) to every engine
  at once.

The build function is told whether it runs beside planning: the node's then
compiles in a child process (:mod:`sepso_planner.engine.engine_store`), so the
worker thread only waits, without the GIL; a compile that does run in this
process anyway (prebuilt engines off, or the child failed) gets the settings
below.

No rclpy here: the node passes the build function and the wake-up callback.
"""

from __future__ import annotations

import contextlib
import ctypes
import queue
import sys
import threading
import time
from dataclasses import dataclass
from typing import Callable

from torch._inductor import config as inductor_config

from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import edge_capacity_for

# While an engine compiles on the worker, the planning thread waits for the GIL whenever it lets
# go of it.  A shorter switch interval hands it back sooner: measured on the paper scene (2-core
# CPU, one build beside 100-frame loops), plan p99 during a build 822 -> 286 ms and max 956 -> 407 ms
# (5 ms, Python's default, against this); a plan alone takes 14 ms p50 either way.
BUILD_SWITCH_INTERVAL_S = 0.0005
# And Inductor's pool of compile worker processes (one per core by default) takes both cores of a
# small machine from the planning thread: a build on the worker compiles its kernels in this
# process, one at a time, instead. Measured with a 1 ms sleeper thread beside a rebuild (paper
# engine, a new particle count, heap frozen as the node's, 2-core CPU): longest gap 98-243 ms
# (four builds) with the pool against 92-101 ms (four builds) without, builds 11.6-16.0 s either way.
BUILD_COMPILE_THREADS = 1

# glibc's malloc_trim, where there is one: a build's warm-up frees megabytes that the heap keeps (params storm,
# warm store: +8.1 MiB after one particle count's three engines loaded, +1.1 MiB once trimmed).
_MALLOC_TRIM = getattr(ctypes.CDLL(None), "malloc_trim", None) if sys.platform.startswith("linux") else None

Build = Callable[[dict, int, bool], Planner]  # (parameter values, edge capacity, beside planning) -> a warmed-up engine
Apply = Callable[[Planner, dict], None]  # the values' engine-free settings onto an engine


@dataclass(frozen=True)
class Built:
    """What ``on_built`` reports: the capacity, its build time, and the error if the build failed."""

    capacity: int
    seconds: float
    generation: int
    error: str = ""


class EnginePool:
    """Engines by edge capacity for one stream of frames; see the module docstring."""

    def __init__(self, build: Build, apply: Apply, values: dict, on_built: Callable[[Built], None] | None = None):
        self._build, self._apply, self._on_built = build, apply, on_built
        self._values = dict(values)  # the latest parameter values
        self._built_from = {0: dict(values)}  # generation -> the values its engines were built from
        self._lock = threading.Lock()
        self._generation = 0
        self._in_use = 0  # the generation of the engines in use
        self._engines: dict[int, Planner] = {}  # the generation in use, by capacity
        self._next: dict[int, Planner] = {}  # the generation being rebuilt, until it is complete
        self._wanted: set[int] = set()  # capacities the next generation must have before it swaps in
        self._queued: set[tuple[int, int]] = set()  # (generation, capacity) queued or building
        self._failed: dict[int, str] = {}  # capacity -> why its build failed (this generation)
        self._last: Planner | None = None  # the engine of the last plan: its PI memory moves on
        self._jobs: queue.Queue = queue.Queue()
        # A daemon thread: an interrupted node must not wait for a compile to finish before it exits.
        self._worker = threading.Thread(target=self._work, name="engine-build", daemon=True)
        self._worker.start()

    # -- the planning thread ---------------------------------------------------

    def start(self, capacities: list[int], progress: Callable[[int, float], None] | None = None) -> float:
        """Build the ladder here, before the first plan, so no plan competes with a compile; seconds taken.

        ``progress(capacity, seconds)`` is called after each engine.
        """
        t0 = time.perf_counter()
        for capacity in sorted(set(capacities)):
            t = time.perf_counter()
            engine = self._build(self._values, capacity, False)
            with self._lock:
                self._engines[capacity] = engine
            if progress is not None:
                progress(capacity, time.perf_counter() - t)
        return time.perf_counter() - t0

    def engine_for(self, num_edges: int) -> Planner | None:
        """The smallest built engine ``num_edges`` fits, carrying on the last plan's memory; None while one is built."""
        with self._lock:
            fits = [c for c in self._engines if c >= num_edges]
            if not fits:
                capacity = edge_capacity_for(num_edges, minimum=min(self._engines))
                if capacity not in self._failed:
                    self._queue(self._generation, capacity)
                    if self._next or self._wanted:
                        self._wanted.add(capacity)
                return None
            engine = self._engines[min(fits)]
        if self._last is not None and self._last is not engine:
            engine.take_memory(self._last)
        self._last = engine
        return engine

    def reconfigure(self, values: dict) -> None:
        """Apply ``values`` that need no new engine to every engine, built or building."""
        with self._lock:
            self._values = dict(values)
            for engine in (*self._engines.values(), *self._next.values()):
                self._apply(engine, self._values)

    def rebuild(self, values: dict, capacities: list[int] | None = None) -> None:
        """Start a new generation from ``values`` with ``capacities`` (default: those in use or on the way).

        The current generation keeps planning, with ``values`` applied where
        its engines allow, until the new one has every capacity; then they swap.
        """
        with self._lock:
            self._values = dict(values)
            for engine in self._engines.values():
                self._apply(engine, self._values)
            wanted = set(capacities or (set(self._engines) | self._wanted | {c for _, c in self._queued}))
            self._generation += 1
            self._built_from[self._generation] = dict(values)
            self._next, self._failed, self._wanted = {}, {}, wanted
            for capacity in sorted(self._wanted):
                self._queue(self._generation, capacity)

    @property
    def base(self) -> Planner:
        """The smallest engine in use (its config is the node's current engine configuration)."""
        with self._lock:
            return self._engines[min(self._engines)]

    @property
    def built_from(self) -> dict:
        """The parameter values the engines in use were built from (what they compiled in)."""
        with self._lock:
            return self._built_from[self._in_use]

    @property
    def capacities(self) -> list[int]:
        """Capacities of the engines in use, ascending."""
        with self._lock:
            return sorted(self._engines)

    def building(self) -> list[int]:
        """Capacities queued or being built, ascending (any generation)."""
        with self._lock:
            return sorted({c for _, c in self._queued})

    def failure(self, num_edges: int) -> str:
        """Why no engine for ``num_edges`` can be built, or ``""`` if one is being built."""
        with self._lock:
            return self._failed.get(edge_capacity_for(num_edges, minimum=min(self._engines)), "")

    def close(self) -> None:
        """Stop taking builds; the one in progress, if any, finishes on its daemon thread."""
        self._jobs.put(None)

    # -- internals -------------------------------------------------------------

    def _queue(self, generation: int, capacity: int) -> None:
        """Queue a build unless it is queued already (call with the lock held)."""
        if (generation, capacity) not in self._queued:
            self._queued.add((generation, capacity))
            self._jobs.put((generation, capacity))

    def _swap_if_complete(self) -> None:
        """Put the rebuilt generation in use once it has every capacity it must have (lock held)."""
        if self._wanted and self._wanted <= set(self._next):
            self._engines, self._next, self._wanted = self._next, {}, set()
            self._in_use = self._generation
            self._built_from = {self._generation: self._built_from[self._generation]}

    def _work(self) -> None:
        while (job := self._jobs.get()) is not None:
            generation, capacity = job
            with self._lock:
                current, values = generation == self._generation, dict(self._values)
            if not current:  # a newer rebuild superseded it
                with self._lock:
                    self._queued.discard(job)
                continue
            t0 = time.perf_counter()
            with _beside_planning():
                try:
                    engine, error = self._build(values, capacity, True), ""
                except Exception as exc:  # noqa: BLE001 - reported to the node, which keeps planning
                    engine, error = None, f"{type(exc).__name__}: {exc}"
            seconds = time.perf_counter() - t0
            with self._lock:
                self._queued.discard(job)
                if generation == self._generation:
                    if engine is None:
                        self._failed[capacity] = error
                    else:
                        self._apply(engine, self._values)  # what changed while it was built
                        (self._next if self._wanted else self._engines)[capacity] = engine
                        self._swap_if_complete()
            return_freed_memory()
            if self._on_built is not None:
                self._on_built(Built(capacity, seconds, generation, error))


def return_freed_memory() -> None:
    """Hand the heap's free pages back to the system (``malloc_trim``; nothing without glibc).

    The call runs without the GIL (ctypes), so the planning thread goes on meanwhile.
    """
    if _MALLOC_TRIM is not None:
        _MALLOC_TRIM(0)


@contextlib.contextmanager
def _beside_planning():
    """Compile so that the planning thread keeps its turn: a short switch interval, no compile workers."""
    interval, threads = sys.getswitchinterval(), inductor_config.compile_threads
    sys.setswitchinterval(min(interval, BUILD_SWITCH_INTERVAL_S))
    inductor_config.compile_threads = BUILD_COMPILE_THREADS
    try:
        yield
    finally:
        sys.setswitchinterval(interval)
        inductor_config.compile_threads = threads
