"""Scores on held-out work beside the paper's set: what the YAML says about what it was not tuned on.

Held-out work is scenario parts and planner seeds that the evolution never
scored.  Every table compared plans each part once per seed, alone, from
``torch.Generator().manual_seed(seed)``: what a planner with that seed
draws (:mod:`.episode` equals the planner for one member and one repeat).
The evolver's own streams are seeded through ``SeedSequence`` from the run
seed (:mod:`.streams`), so a planner seed is never one of them.
"""

from __future__ import annotations

import numpy as np
import torch

REFERENCE = "paper_sepso_path"  # the paper's set for the path problem
DEFAULT_SEEDS = (1000, 1001, 1002)  # the planner seeds bench/compare_hyperparams.py holds out too


def measure(objective, table: np.ndarray, seed: int, device) -> dict:
    """One table ``(G, 6)`` on one part with one planner seed: its score and, for an episode, how it planned."""
    gen = torch.Generator(device=device).manual_seed(seed)
    if not hasattr(objective, "evaluate_detailed"):
        return {"score": float(objective.evaluate(table[None], gen).scores[0])}
    scores, per_frame = objective.evaluate_detailed(table[None], gen)  # per_frame (F, 1, 1)
    return {
        "score": float(scores.scores[0]),
        "length_m": float(per_frame["length"].mean()),
        "iterations": float(per_frame["iterations"].mean()),
        "frames_without_free_path": int((~per_frame["free"]).sum()),
    }


def report(tables: dict[str, np.ndarray], parts: list[tuple[str, object]], seeds: tuple[int, ...], device) -> dict:
    """Each table's mean score over parts (``mean_score``) and, per part label and table, the means over
    ``seeds`` of :func:`measure` (``results``)."""
    results = {}
    for label, objective in parts:
        runs = {name: [measure(objective, table, s, device) for s in seeds] for name, table in tables.items()}
        results[label] = {name: {k: float(np.mean([r[k] for r in rs])) for k in rs[0]} for name, rs in runs.items()}
    mean = {name: float(np.mean([results[label][name]["score"] for label, _ in parts])) for name in tables}
    return {"mean_score": mean, "results": results}
