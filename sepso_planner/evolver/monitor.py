"""The evolution's history, kept off the hot path: one row per evolution, a CSV log and a curve.

The curve is the paper's Fig. SE_curves: the upper swarm's best score
(the best LFV or episode score found so far) against the evolution.
"""

from __future__ import annotations

import csv
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Record:
    """What one evolution did."""

    evolution: int  # 1-based
    best_score: float  # best score found so far
    evolution_best: float  # best score among this evolution's candidates
    evolution_mean: float  # mean finite score of this evolution's candidates
    evaluations: int  # lower fitness evaluations this evolution
    seconds: float  # wall time of this evolution


class Monitor:
    """Keeps the records and the best table seen."""

    def __init__(self):
        self.records: list[Record] = []
        self.best_table: np.ndarray | None = None  # (G, 6)
        self.best_score = float("inf")

    def record(self, tables: np.ndarray, scores: np.ndarray, evaluations: int, seconds: float) -> Record:
        """Fold one evolution's candidates ``(H, G, 6)`` and scores ``(H,)``."""
        i = int(np.argmin(np.where(np.isfinite(scores), scores, np.inf)))
        if scores[i] < self.best_score:
            self.best_score, self.best_table = float(scores[i]), np.array(tables[i])
        finite = scores[np.isfinite(scores)]
        rec = Record(len(self.records) + 1, self.best_score, float(scores[i]),
                     float(finite.mean()) if finite.size else float("inf"), int(evaluations), float(seconds))
        self.records.append(rec)
        return rec

    def write_csv(self, path: Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=[f.name for f in fields(Record)])
            writer.writeheader()
            writer.writerows(asdict(r) for r in self.records)
        return path

    def plot(self, path: Path, title: str) -> Path:
        """The best-score curve as a PNG (matplotlib's Agg backend, no display needed)."""
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib import pyplot as plt

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig, ax = plt.subplots(figsize=(5, 3.5))
        ax.plot([r.evolution for r in self.records], [r.best_score for r in self.records], lw=1.5)
        ax.set_xlabel("evolution")
        ax.set_ylabel("best score (H-SEPSO fitness)")
        if self.records and min(r.best_score for r in self.records) > 0:
            ax.set_yscale("log")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return path

    def state_dict(self) -> dict:
        table = None if self.best_table is None else self.best_table.tolist()
        return {"records": [asdict(r) for r in self.records], "best_table": table, "best_score": self.best_score}

    def load_state_dict(self, saved: dict) -> None:
        self.records = [Record(**r) for r in saved["records"]]
        self.best_table = None if saved["best_table"] is None else np.asarray(saved["best_table"])
        self.best_score = float(saved["best_score"])
