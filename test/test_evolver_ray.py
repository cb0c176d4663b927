"""The Ray backend on local clusters of two workers: the local backend's result, a killed worker, a killed driver."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import ray
import torch

from sepso_planner.engine import hyperparams
from sepso_planner.evolver import cli, problems
from sepso_planner.evolver.backends import LocalBackend
from sepso_planner.evolver.chunks import Evaluator
from sepso_planner.evolver.objectives import LFVObjective
from sepso_planner.evolver.ray_backend import RayBackend
from sepso_planner.evolver.streams import LOWER_STREAM

TINY_PATH = ["--scenario", "paper:frames=1", "nonconvex:frames=1", "--particles", "4", "--candidates-per-group", "1",
             "--evolutions", "2", "--final-repeats", "1", "--chunks", "2", "--no-compile", "--threads", "1"]
TINY_SPHERE = ["--problem", "sphere", "--dims", "4", "--particles", "3", "--iterations", "15",
               "--candidates-per-group", "1", "--no-compile", "--threads", "1", "--checkpoint-every", "1"]


@pytest.fixture(autouse=True)
def restore_threads():
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def evolve(folder, *argv) -> dict:
    out = folder / "evolved.yaml"
    assert cli.main([*argv, "--out", str(out), "--log-dir", str(folder / "log")]) == 0
    return hyperparams.load(out)


def test_ray_on_two_workers_writes_the_local_backends_yaml(tmp_path):
    local = evolve(tmp_path / "local", *TINY_PATH)
    on_ray = evolve(tmp_path / "ray", *TINY_PATH, "--backend", "ray", "--workers", "2")
    np.testing.assert_array_equal(on_ray.table, local.table)
    for key in ("score", "best_score_seen", "scenario"):
        assert on_ray.metadata[key] == local.metadata[key]
    assert not ray.is_initialized()  # the cluster it started is stopped


class DiesOnce:
    """An objective whose first call anywhere kills the worker process running it, then scores as ``inner``."""

    def __init__(self, inner, marker):
        self.inner, self.marker = inner, str(marker)
        self.repeats = inner.repeats

    def evaluate(self, tables, gen):
        try:
            fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return self.inner.evaluate(tables, gen)
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        os._exit(1)  # the worker dies mid-task, as if killed


def test_a_killed_workers_chunk_runs_again_with_the_same_scores(tmp_path):
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # DiesOnce travels by value to the workers
    objective = LFVObjective(problems.benchmark("rastrigin", dims=3), particles=4, iterations=10, repeats=2)
    tables = np.random.default_rng(1).uniform(0.1, 1.0, size=(6, 8, 6))
    marker = tmp_path / "died"
    expected = Evaluator((objective,), ("rastrigin",), LocalBackend(), chunks=3).evaluate(tables, (5, 2, LOWER_STREAM))
    with RayBackend(workers=2, threads=1, max_retries=2) as backend:
        evaluator = Evaluator((DiesOnce(objective, marker),), ("rastrigin",), backend, chunks=3)
        got = evaluator.evaluate(tables, (5, 2, LOWER_STREAM))
    assert int(marker.read_text()) != os.getpid()  # a worker process died on its first chunk
    np.testing.assert_array_equal(got.parts, expected.parts)
    assert got.evaluations == expected.evaluations


def checkpointed_evolution(path) -> int:
    try:
        return torch.load(path, weights_only=True)["state"]["upper"]["evolution"]
    except (FileNotFoundError, EOFError, RuntimeError):
        return 0


def test_a_driver_killed_mid_run_resumes_to_the_uninterrupted_yaml(tmp_path):
    evolutions = ["--evolutions", "40"]
    straight = evolve(tmp_path / "straight", *TINY_SPHERE, *evolutions)
    cut = tmp_path / "cut"
    argv = [*TINY_SPHERE, *evolutions, "--backend", "ray", "--workers", "2", "--out", str(cut / "evolved.yaml"),
            "--log-dir", str(cut / "log")]
    driver = subprocess.Popen([sys.executable, "-m", "sepso_planner.evolver.cli", *argv], cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while checkpointed_evolution(cut / "log" / "checkpoint.pt") < 2 and driver.poll() is None:
            assert time.monotonic() < deadline, "the driver wrote no checkpoint"
            time.sleep(0.02)
        os.kill(driver.pid, signal.SIGKILL)
        assert driver.wait(timeout=30) == -signal.SIGKILL  # killed mid-run, not finished
    finally:
        try:  # the driver's own session: the local cluster it left behind
            os.killpg(driver.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert 2 <= checkpointed_evolution(cut / "log" / "checkpoint.pt") < 40
    assert not (cut / "evolved.yaml").exists()
    resumed = evolve(cut, *TINY_SPHERE, *evolutions, "--resume")  # on the local backend: the backend is no run setting
    np.testing.assert_array_equal(resumed.table, straight.table)
    assert resumed.metadata["score"] == straight.metadata["score"]
