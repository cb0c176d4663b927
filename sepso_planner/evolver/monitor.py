"""The evolution's history, kept off the hot path: one row per evolution, a CSV log and a curve.

The curve is the paper's Fig. SE_curves: the upper swarm's best score
(the best LFV or episode score found so far) against the evolution.  With
several scenario parts the score is the mean of the parts' scores; each
record also keeps the best table's score on every part (the CSV's
``best_<label>`` columns, one thin line each in the curve).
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
    best_parts: tuple[float, ...]  # the best table's score on each part (their mean is best_score)


class Monitor:
    """Keeps the records and the best table seen, for parts named ``labels``."""

    def __init__(self, labels: tuple[str, ...] = ("score",)):
        self.labels = tuple(labels)
        self.records: list[Record] = []
        self.best_table: np.ndarray | None = None  # (G, 6)
        self.best_score = float("inf")
        self.best_parts = (float("inf"),) * len(self.labels)

    def record(self, tables: np.ndarray, parts: np.ndarray, evaluations: int, seconds: float) -> Record:
        """Fold one evolution's candidates ``(H, G, 6)`` and their scores on every part ``(P, H)``."""
        scores = parts.mean(axis=0)  # (H,)
        i = int(np.argmin(np.where(np.isfinite(scores), scores, np.inf)))
        if scores[i] < self.best_score:
            self.best_score, self.best_table = float(scores[i]), np.array(tables[i])
            self.best_parts = tuple(float(v) for v in parts[:, i])
        finite = scores[np.isfinite(scores)]
        rec = Record(len(self.records) + 1, self.best_score, float(scores[i]),
                     float(finite.mean()) if finite.size else float("inf"), int(evaluations), float(seconds),
                     self.best_parts)
        self.records.append(rec)
        return rec

    def rows(self) -> list[dict]:
        """The records as CSV rows, the best table's part scores as ``best_<label>`` columns."""
        rows = []
        for r in self.records:
            row = {k: v for k, v in asdict(r).items() if k != "best_parts"}
            rows.append(row | {f"best_{label}": v for label, v in zip(self.labels, r.best_parts)})
        return rows

    def write_csv(self, path: Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        names = [f.name for f in fields(Record) if f.name != "best_parts"] + [f"best_{label}" for label in self.labels]
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=names)
            writer.writeheader()
            writer.writerows(self.rows())
        return path

    def plot(self, path: Path, title: str) -> Path:
        """The best-score curve as a PNG (matplotlib's Agg backend, no display needed)."""
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib import pyplot as plt

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig, ax = plt.subplots(figsize=(5, 3.5))
        evolutions = [r.evolution for r in self.records]
        several = len(self.labels) > 1
        ax.plot(evolutions, [r.best_score for r in self.records], lw=1.5, label="mean over scenarios" if several else None)
        for p, label in enumerate(self.labels if several else ()):
            ax.plot(evolutions, [r.best_parts[p] for r in self.records], lw=0.8, label=label)
        ax.set_xlabel("evolution")
        ax.set_ylabel("best score (H-SEPSO fitness)")
        values = [v for r in self.records for v in (r.best_score, *r.best_parts)]
        if values and min(values) > 0:
            ax.set_yscale("log")
        if several:
            ax.legend(fontsize="small")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return path

    def state_dict(self) -> dict:
        table = None if self.best_table is None else self.best_table.tolist()
        return {"records": [asdict(r) | {"best_parts": list(r.best_parts)} for r in self.records],
                "best_table": table, "best_score": self.best_score, "best_parts": list(self.best_parts)}

    def load_state_dict(self, saved: dict) -> None:
        self.records = [Record(**(r | {"best_parts": tuple(r["best_parts"])})) for r in saved["records"]]
        self.best_table = None if saved["best_table"] is None else np.asarray(saved["best_table"])
        self.best_score = float(saved["best_score"])
        self.best_parts = tuple(saved["best_parts"])
