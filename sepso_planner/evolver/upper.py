"""H-SEPSO: the upper swarm, whose particles are whole ``(G, 6)`` hyper-parameter tables.

A particle is a lower table flattened row by row (D = 6G: group 1's c1, c2,
c3, w_init, w_end, v_limit, then group 2's, ...).  The upper swarm is the
engine's DTPSO unchanged (:mod:`sepso_planner.engine.swarm`) with its own fixed
hyper-parameters, the paper's Table hyper8 (``paper_dtpso``): as the paper
reports, evolving them too ("bootstrap") does not help, so it is not done.
One evolution is one upper iteration: :meth:`UpperSwarm.ask` gives the
``H = G_up · M`` candidate tables, the objective scores them (lower is
better) and :meth:`UpperSwarm.tell` folds the scores into the bests and
moves the swarm; the inertia falls over the planned number of evolutions.

The search box, per column and the same for every group (:data:`SEARCH_BOUNDS`):
c1, c2, c3 in [0, 3] (the paper's tables use 1 to 2; 3 leaves room on both
sides of the usual c1 + c2 ≈ 4), w_init and w_end in [0, 1] (inertia above 1
makes the swarm diverge until the velocity clip), v_limit in [0.01, 1]
(fractions of the range; 1 lets a particle cross the whole box in one
step).  It lies inside :data:`sepso_planner.engine.hyperparams.LIMITS`, so every
candidate is a valid table.  The upper swarm is tiny and runs on the CPU in
float64 whatever device the lower swarms use.
"""

from __future__ import annotations

import numpy as np
import torch

from sepso_planner.engine import hyperparams, swarm
from sepso_planner.engine.hyperparams import COLUMNS, HyperParams

SEARCH_BOUNDS = {
    "c1": (0.0, 3.0),
    "c2": (0.0, 3.0),
    "c3": (0.0, 3.0),
    "w_init": (0.0, 1.0),
    "w_end": (0.0, 1.0),
    "v_limit": (0.01, 1.0),
}


def search_box(groups: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Lower and upper bounds ``(6G,)`` of a flattened table."""
    lo = torch.tensor([SEARCH_BOUNDS[c][0] for c in COLUMNS], dtype=torch.float64).repeat(groups)
    hi = torch.tensor([SEARCH_BOUNDS[c][1] for c in COLUMNS], dtype=torch.float64).repeat(groups)
    return lo, hi


class UpperSwarm:
    """The H-SEPSO algorithm: swarm state plus an ask/tell step over candidate tables."""

    def __init__(self, lower_groups: int, candidates_per_group: int, evolutions: int, gen: torch.Generator,
                 hyper: HyperParams | None = None, start: np.ndarray | None = None):
        """Uniform candidates in the search box; ``start`` ``(G, 6)``, if given, is candidate 0."""
        self.hyper = hyper or hyperparams.load(hyperparams.shipped("paper_dtpso"))
        self.lower_groups, self.evolutions = lower_groups, evolutions
        self.lower, self.upper = search_box(lower_groups)  # (6G,)
        self.params = swarm.group_params(self.hyper, self.lower, self.upper)
        d, g, n = len(self.lower), self.hyper.groups, candidates_per_group
        span = (self.upper - self.lower)[:, None, None]  # (6G, 1, 1)
        x = self.lower[:, None, None] + span * torch.rand((d, g, n), generator=gen, dtype=torch.float64)
        if start is not None:
            x[:, 0, 0] = torch.tensor(np.asarray(start, dtype=np.float64).reshape(-1)).clamp(self.lower, self.upper)
        v = (2 * torch.rand((d, g, n), generator=gen, dtype=torch.float64) - 1) * self.params.v_max * 0.5
        self.state = swarm.init_state(x, v)  # (6G, G_up, M)
        self.evolution = 0

    @property
    def candidates(self) -> int:
        """H, the candidate tables per evolution."""
        _, g, n = self.state.x.shape
        return g * n

    def ask(self) -> np.ndarray:
        """This evolution's candidate tables ``(H, G, 6)``, candidate ``h = g_up·M + m``."""
        return self._tables(self.state.x)

    def tell(self, scores: np.ndarray, gen: torch.Generator) -> None:
        """Fold the candidates' scores ``(H,)`` into the bests, then move the swarm (one evolution)."""
        _, g, n = self.state.x.shape
        fitness = torch.as_tensor(np.asarray(scores, dtype=np.float64)).view(g, n)  # (G_up, M)
        fitness = torch.nan_to_num(fitness, nan=float("inf"))
        state = swarm.update_bests(self.state, fitness)
        w = swarm.inertia(self.params, min(self.evolution, self.evolutions), self.evolutions)
        r = torch.rand((3, 1, g, n), generator=gen, dtype=torch.float64)
        self.state = swarm.move(state, self.params, w, r, self.lower, self.upper)
        self.evolution += 1

    def personal_bests(self) -> np.ndarray:
        """Every upper particle's best table so far ``(H, G, 6)`` (the team best among them)."""
        return self._tables(self.state.pbest_x)

    def best(self) -> tuple[np.ndarray, float]:
        """The best table found so far ``(G, 6)`` and its score."""
        return self._tables(self.state.tbest_x)[0], float(self.state.tbest_f)

    def _tables(self, x: torch.Tensor) -> np.ndarray:
        d, g, n = x.shape
        return x.permute(1, 2, 0).reshape(g * n, self.lower_groups, len(COLUMNS)).numpy().copy()

    def state_dict(self) -> dict:
        """Everything needed to continue: the swarm tensors and the evolution counter."""
        return {"swarm": dict(self.state._asdict()), "evolution": self.evolution}

    def load_state_dict(self, saved: dict) -> None:
        self.state = swarm.SwarmState(**saved["swarm"])
        self.evolution = int(saved["evolution"])
