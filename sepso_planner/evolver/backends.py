"""Where an evaluation's chunks run: ``local`` (this process, one after another) or ``ray`` (a cluster).

A backend's ``run(tasks)`` yields ``(index, scores)`` of each
:class:`~.chunks.Task` as it finishes, in any order; the evaluator puts
them back by index, so the order never changes a result.  The Ray backend
(:mod:`.ray_backend`) is imported only when asked for: the local evolver
and the planner never import Ray, which is an optional dependency of that
backend alone.
"""

from __future__ import annotations

from typing import Iterator

from .chunks import Task, run_task

BACKENDS = ("local", "ray")


class Backend:
    """A context manager that closes the backend (and whatever it started) on exit."""

    def close(self) -> None:
        """Release what the backend holds."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class LocalBackend(Backend):
    """Every task in this process, in order, with this process's torch threads."""

    def run(self, tasks: list[Task]) -> Iterator[tuple[int, object]]:
        for i, task in enumerate(tasks):
            yield i, run_task(task)


def open_backend(name: str, address: str | None = None, workers: int | None = None, threads: int = 1,
                 max_retries: int = 3) -> Backend:
    """The backend ``name``; for ``ray``, connected to ``address`` or to a local cluster of ``workers`` it starts."""
    if name == "local":
        return LocalBackend()
    if name == "ray":
        from .ray_backend import RayBackend

        return RayBackend(address, workers, threads, max_retries)
    raise ValueError(f"unknown backend {name!r}; choose from {BACKENDS}")
