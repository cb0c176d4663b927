"""What a candidate table scores: the upper swarm's fitness (lower is better).

Tuning is just another problem: an objective's ``evaluate(tables, gen)``
maps candidate tables ``(H, G, 6)`` to :class:`Scores` (one score per
candidate and the lower evaluations spent), running every candidate's lower
swarms as one batch with the random numbers of ``gen``; ``combine`` merges
the scores of several such calls as if their repeats had run in one.

(a) :class:`LFVObjective`, the paper's Eq. fit_h: the lowest fitness the
    lower swarm reaches after T iterations on one fixed problem instance (a
    benchmark function, or one frame of a scenario), averaged over K repeats
    (arithmetic mean, or the geometric mean for heavy-tailed LFVs such as
    Rosenbrock's, where one bad repeat would otherwise decide; LFVs under
    1e-10 count as 1e-10 there, see :data:`GEOMEAN_FLOOR`).
(b) :class:`EpisodeObjective`, for dynamic planning: a short episode of a
    scenario planned with PI and AT on (:mod:`.episode`), scored per repeat as

        mean over frames of (fitness + no_path_penalty · [no free path])
        + iteration_weight · mean iterations per frame

    where fitness is the answer's length when it is collision-free (after the
    planner's polish, when its config asks for it) and the team
    best's penalised fitness otherwise; then averaged over K repeats.  The
    defaults weigh 10 iterations like 5 cm of path and a frame without a
    free path like 10 m (more than twice the paper map's diagonal).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import torch

from sepso_planner.engine.config import PlannerConfig

from . import episode, lower
from .problems import PathProblem


# LFVs below this count as this in a geometric mean: a float32 lower swarm at the
# optimum underflows towards 0, and one such run would otherwise outweigh any
# number of runs stuck far away.
GEOMEAN_FLOOR = 1e-10


def geomean(values: torch.Tensor, dim: int) -> torch.Tensor:
    """Geometric mean along ``dim`` of ``values`` floored at :data:`GEOMEAN_FLOOR`."""
    return values.clamp_min(GEOMEAN_FLOOR).log().mean(dim=dim).exp()


class Scores(NamedTuple):
    """An objective's answer for one batch of candidates."""

    scores: np.ndarray  # (H,) lower is better
    evaluations: int  # lower fitness evaluations computed for them


@dataclass(frozen=True)
class LFVObjective:
    """(a) Mean LFV over ``repeats`` runs of ``iterations`` on ``problem``."""

    problem: object
    particles: int
    iterations: int
    repeats: int = 1
    compile: bool = False
    aggregate: str = "mean"  # or "geomean"
    name = "lfv"

    def evaluate(self, tables: np.ndarray, gen: torch.Generator) -> Scores:
        lfv = lower.run(self.problem, tables, self.repeats, self.iterations, self.particles, gen, self.compile)
        lfv = lfv.double()  # (H, K)
        score = geomean(lfv, dim=1) if self.aggregate == "geomean" else lfv.mean(dim=1)
        h, g, _ = np.shape(tables)
        return Scores(score.cpu().numpy(), h * self.repeats * g * self.particles * self.iterations)

    def combine(self, scores: np.ndarray) -> np.ndarray:
        """One score ``(H,)`` from several calls' ``(calls, H)``, each over the same number of repeats."""
        scores = torch.as_tensor(scores, dtype=torch.float64)
        return (geomean(scores, dim=0) if self.aggregate == "geomean" else scores.mean(dim=0)).numpy()


@dataclass(frozen=True)
class EpisodeObjective:
    """(b) Episode score over ``frames`` planned with ``config`` (PI and AT as it sets them)."""

    frames: tuple[PathProblem, ...]
    config: PlannerConfig
    repeats: int = 1
    iteration_weight: float = 0.005  # metres per iteration
    no_path_penalty: float = 10.0  # metres per frame without a collision-free path
    compile: bool = False
    name = "episode"

    def evaluate(self, tables: np.ndarray, gen: torch.Generator) -> Scores:
        return self.evaluate_detailed(tables, gen)[0]

    def combine(self, scores: np.ndarray) -> np.ndarray:
        """One score ``(H,)`` from several calls' ``(calls, H)``: their mean."""
        return np.mean(scores, axis=0)

    def evaluate_detailed(self, tables: np.ndarray, gen: torch.Generator) -> tuple[Scores, dict]:
        """Scores and the per-frame arrays ``(F, H, K)`` behind them.

        The evaluation count is what the batch computed: it runs each frame
        until its slowest member stops.
        """
        h, g, _ = np.shape(tables)
        results = episode.run_episode(list(self.frames), tables, self.repeats, self.config, gen, self.compile)
        per_frame = {
            name: np.stack([getattr(r, name) for r in results]).reshape(len(results), h, self.repeats)
            for name in ("fitness", "length", "free", "iterations")
        }
        cost = per_frame["fitness"] + self.no_path_penalty * ~per_frame["free"]  # (F, H, K)
        score = cost.mean(0) + self.iteration_weight * per_frame["iterations"].mean(0)  # (H, K)
        steps = int(per_frame["iterations"].max(axis=(1, 2)).sum())
        return Scores(score.mean(1), steps * h * self.repeats * g * self.config.particles), per_frame
