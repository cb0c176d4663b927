"""One evaluation cut into chunks: the tasks a backend runs, and the scores put back together.

An evaluation scores H candidate tables on P scenario parts (one objective
each; a benchmark function is one part).  It is cut into P × C tasks:
part p's objective on chunk c of the candidates (``np.array_split`` of the
H into C runs of nearly equal size), each still one batched tensor run,
each drawing from its own generator seeded from (run seed, evolution,
stream, [call,] p, c).  What a task draws depends only on those numbers and
the chunking, never on where or when it runs: the local backend runs the
tasks one after another in this process, the Ray backend on a cluster's
workers, and both give the same scores.  (An episode's draws depend on how
long the slowest member of its batch plans each frame, so a candidate's
score does depend on the chunk it shares: the chunking ``--chunks`` is a
run setting, not the backend's choice.)

A candidate's score is the mean of its parts' scores.
"""

from __future__ import annotations

import sys
from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from .streams import generator


class Task(NamedTuple):
    """One chunk of one part: what a backend runs with :func:`run_task`."""

    objective: object  # the part's objective
    tables: np.ndarray  # (h, G, 6) the chunk's candidates
    entropy: tuple[int, ...]  # seeds the chunk's generator
    device: str  # where the generator draws (the objective's device)


class PartScores(NamedTuple):
    """An evaluation's answer: every part's scores and the lower evaluations spent."""

    parts: np.ndarray  # (P, H) lower is better
    evaluations: int

    @property
    def scores(self) -> np.ndarray:
        """The candidates' scores ``(H,)``: the mean over parts."""
        return self.parts.mean(axis=0)


def run_task(task: Task):
    """The chunk's :class:`~.objectives.Scores`, drawn from its own generator."""
    return task.objective.evaluate(task.tables, generator(*task.entropy, device=task.device))


def chunk_bounds(candidates: int, chunks: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of each of ``min(chunks, candidates)`` nearly equal runs of the candidates."""
    sizes = [len(a) for a in np.array_split(np.arange(candidates), min(chunks, candidates))]
    stops = np.cumsum(sizes)
    return [(int(stop - size), int(stop)) for size, stop in zip(sizes, stops)]


class Evaluator:
    """Scores candidate tables on every part, in chunks, on a backend."""

    def __init__(self, objectives: tuple, labels: tuple[str, ...], backend, chunks: int, device="cpu",
                 progress: bool = False):
        if len(objectives) != len(labels) or len(set(labels)) != len(labels):
            raise ValueError(f"one unique label per objective, got {labels}")
        self.objectives, self.labels, self.backend, self.chunks = tuple(objectives), tuple(labels), backend, chunks
        self.device, self.progress = str(device), progress

    @property
    def repeats(self) -> int:
        """The fewest repeats any part runs per candidate and call."""
        return min(o.repeats for o in self.objectives)

    def tasks(self, tables: np.ndarray, entropy: tuple[int, ...], bounds: list[tuple[int, int]]) -> list[Task]:
        """Part-major: task ``p·C + c`` is part p on chunk c, ``bounds[c]``."""
        return [Task(objective, tables[a:b], (*entropy, p, c), self.device)
                for p, objective in enumerate(self.objectives) for c, (a, b) in enumerate(bounds)]

    def evaluate(self, tables: np.ndarray, entropy: tuple[int, ...]) -> PartScores:
        """Every part's scores of candidate tables ``(H, G, 6)``, drawn from streams under ``entropy``."""
        bounds = chunk_bounds(len(tables), self.chunks)
        tasks = self.tasks(tables, entropy, bounds)
        parts = np.full((len(self.objectives), len(tables)), np.nan)  # (P, H)
        evaluations = 0
        done = self.backend.run(tasks)
        if self.progress:
            done = tqdm(done, total=len(tasks), desc="chunks", unit="chunk", leave=False, position=1, file=sys.stderr)
        for i, result in done:
            p, c = divmod(i, len(bounds))
            parts[p, slice(*bounds[c])] = result.scores
            evaluations += result.evaluations
        return PartScores(parts, evaluations)

    def combine(self, calls: list[PartScores]) -> np.ndarray:
        """Each part's score ``(P, H)`` over several calls, as each part's objective merges its calls."""
        return np.stack([o.combine(np.stack([c.parts[p] for c in calls])) for p, o in enumerate(self.objectives)])
