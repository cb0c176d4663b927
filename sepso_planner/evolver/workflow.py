"""The evolution loop: ask the upper swarm, score the candidates, tell the scores, record; checkpoints.

Every evolution draws from generators derived from (run seed, evolution,
stream, ...), never from a running one (:mod:`.streams`), so a run resumed
from a checkpoint draws exactly what the uninterrupted run would have and
ends with the same table, whichever backend scores the candidates
(:mod:`.chunks`).  A checkpoint is written atomically after whole
evolutions only, so a driver killed at any moment leaves the last one
intact.

A score is noisy (one or a few lower runs), so the best score seen is partly
luck.  :meth:`Workflow.select` counters that after the run: it re-scores
every upper particle's personal best on fresh draws with more repeats (as
repeated calls of the evaluator with its own batch shapes, so nothing is
compiled again), and the best by that score is the answer.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from .chunks import Evaluator
from .monitor import Monitor, Record
from .streams import LOWER_STREAM, SELECT_STREAM, UPPER_STREAM, generator
from .upper import UpperSwarm

# 2: scores per scenario part in the records, and each chunk on its own lower stream
CHECKPOINT_FORMAT = 2


class Workflow:
    """Runs the upper swarm on an evaluator's parts, one evolution per :meth:`step`."""

    def __init__(self, upper: UpperSwarm, evaluator: Evaluator, seed: int, monitor: Monitor | None = None):
        self.upper, self.evaluator, self.seed = upper, evaluator, seed
        self.monitor = monitor or Monitor(evaluator.labels)
        self.snapshot = self.state_dict()  # the state after the last whole evolution

    @property
    def evolution(self) -> int:
        """Evolutions done."""
        return self.upper.evolution

    def step(self) -> Record:
        """One evolution: score this evolution's candidates and move the upper swarm."""
        t0 = time.perf_counter()
        e = self.upper.evolution
        tables = self.upper.ask()  # (H, G, 6)
        result = self.evaluator.evaluate(tables, (self.seed, e, LOWER_STREAM))
        self.upper.tell(result.scores, generator(self.seed, e, UPPER_STREAM))
        record = self.monitor.record(tables, result.parts, result.evaluations, time.perf_counter() - t0)
        self.snapshot = self.state_dict()
        return record

    def select(self, repeats: int) -> tuple[np.ndarray, float]:
        """Re-score the personal bests with at least ``repeats`` fresh runs each on every part.

        Returns the best table ``(G, 6)`` by the mean over parts of that score, and the score.
        """
        tables = self.upper.personal_bests()  # (H, G, 6)
        calls = -(-repeats // self.evaluator.repeats)
        results = [self.evaluator.evaluate(tables, (self.seed, self.evolution, SELECT_STREAM, i)) for i in range(calls)]
        combined = self.evaluator.combine(results).mean(axis=0)  # (H,)
        i = int(np.argmin(np.where(np.isfinite(combined), combined, np.inf)))
        return tables[i], float(combined[i])

    def state_dict(self) -> dict:
        return {"upper": self.upper.state_dict(), "monitor": self.monitor.state_dict()}

    def load_state_dict(self, saved: dict) -> None:
        self.upper.load_state_dict(saved["upper"])
        self.monitor.load_state_dict(saved["monitor"])
        self.snapshot = self.state_dict()


def save_checkpoint(path: Path, workflow: Workflow, run: dict) -> Path:
    """Write the last whole evolution's state and the run's settings ``run`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": CHECKPOINT_FORMAT, "run": run, "state": workflow.snapshot}, tmp)
    tmp.replace(path)  # never a half-written checkpoint
    return path


def load_checkpoint(path: Path, run: dict, ignore: tuple[str, ...] = ("evolutions",)) -> dict:
    """The saved state, after checking that its run settings match ``run`` (except ``ignore``)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no checkpoint to resume from")
    saved = torch.load(path, weights_only=True)
    if saved.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: unsupported checkpoint format {saved.get('format')!r}")
    differ = sorted(k for k in set(run) | set(saved["run"]) if k not in ignore and run.get(k) != saved["run"].get(k))
    if differ:
        detail = ", ".join(f"{k}: saved {saved['run'].get(k)!r}, now {run.get(k)!r}" for k in differ)
        raise ValueError(f"{path}: checkpoint is from a different run ({detail})")
    return saved["state"]
