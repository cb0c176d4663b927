"""The Ray backend: an evaluation's chunks as Ray tasks spread over the workers of a cluster.

With an ``address`` (as ``ray.init`` takes it: ``HEAD:6379``, or ``auto``
for the cluster this machine belongs to; start one with ``ray start --head``
and join machines with ``ray start --address HEAD:6379``) the backend
connects to that cluster and only disconnects on close; without one it
starts a local cluster of ``workers`` × ``threads`` CPUs and stops it on
close.  Ray does the scheduling, nothing here does.

Each part's objective (its frames' tensors) goes into Ray's object store
once and every task refers to it; a task ships its chunk of tables
(h × G × 6 floats) and its stream numbers and returns h scores.  A task
reserves ``threads`` CPUs and runs torch with that many threads.  A worker
that dies mid-task (killed, or its machine lost) costs only that task: Ray
runs it again (``max_retries``), and as the task draws from its own stream
its scores are the same.  An exception raised by the objective is not
retried: it is raised in the driver.

Ray is imported here only, when the backend is made: nothing else in the
package imports it.
"""

from __future__ import annotations

import logging
import os
from typing import Iterator

import torch

from .backends import Backend
from .chunks import Task, run_task


def run_chunk(objective, tables, entropy, device, threads: int):
    """A task's body on a worker: the chunk's scores with ``threads`` torch threads."""
    torch.set_num_threads(threads)
    return run_task(Task(objective, tables, entropy, device))


class RayBackend(Backend):
    """Tasks as Ray tasks, on the cluster at ``address`` or on a local one of ``workers`` it starts."""

    def __init__(self, address: str | None = None, workers: int | None = None, threads: int = 1,
                 max_retries: int = 3):
        import ray

        self._ray, self.threads = ray, threads
        if address:
            ray.init(address=address, logging_level=logging.WARNING)
        else:
            workers = workers or max(1, (os.cpu_count() or 1) // threads)
            ray.init(address="local", num_cpus=workers * threads, include_dashboard=False,
                     logging_level=logging.WARNING)
        self._chunk = ray.remote(run_chunk).options(num_cpus=threads, max_retries=max_retries)
        self._stored: dict[int, tuple[object, object]] = {}  # id(objective) -> (objective, its ObjectRef)

    def _ref(self, objective):
        """The object-store copy of ``objective``, put there on first use."""
        if id(objective) not in self._stored:
            self._stored[id(objective)] = (objective, self._ray.put(objective))
        return self._stored[id(objective)][1]

    def run(self, tasks: list[Task]) -> Iterator[tuple[int, object]]:
        """Submit every task, then yield each as it finishes anywhere on the cluster."""
        ray = self._ray
        index = {self._chunk.remote(self._ref(t.objective), t.tables, t.entropy, t.device, self.threads): i
                 for i, t in enumerate(tasks)}
        pending = list(index)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                yield index[done[0]], ray.get(done[0])
        finally:
            for ref in pending:  # interrupted: leave no work behind on the cluster
                ray.cancel(ref)

    def close(self) -> None:
        """Stop the local cluster, or disconnect from the given one."""
        self._stored.clear()
        self._ray.shutdown()
