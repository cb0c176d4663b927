"""DTPSO: the paper's tensor form (Eq. TOF_omega, TOF_V, TOF_X) of the grouped PSO.

Every swarm tensor is stored dimension-major, ``(D, G, N)`` for D dims, G
groups and N particles per group, so the particle axis is contiguous and a
fused kernel processes particles as SIMD lanes.  Each group has its own
(c1, c2, c3, w_init, w_end, v_limit).  One call of :func:`move` updates every
particle at once:

    V <- w_g·V + c1_g·R1·(Pbest - X) + c2_g·R2·(Gbest_g - X) + c3_g·R3·(Tbest - X)
    V <- clip(V, ±v_limit_g·range);  X <- clip(X + V, lower, upper)

with R1..R3 one uniform scalar per particle, as in the paper's Table EXP_TOF.
Unlike the authors' code, the inertia term is not multiplied by zero.
The functions are pure (no in-place updates), so ``torch.compile`` can fuse them.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from .hyperparams import HyperParams


class GroupParams(NamedTuple):
    """Hyper-parameters as tensors shaped to broadcast against ``(D, G, N)``."""

    c: torch.Tensor  # (3, 1, G, 1): c1, c2, c3
    w_init: torch.Tensor  # (1, G, 1)
    w_end: torch.Tensor  # (1, G, 1)
    v_max: torch.Tensor  # (D, G, 1): v_limit_g · range_d


class SwarmState(NamedTuple):
    """Positions, velocities and the personal/group/team bests of one swarm."""

    x: torch.Tensor  # (D, G, N)
    v: torch.Tensor  # (D, G, N)
    pbest_x: torch.Tensor  # (D, G, N)
    pbest_f: torch.Tensor  # (G, N)
    gbest_x: torch.Tensor  # (D, G, 1)
    gbest_f: torch.Tensor  # (G,)
    tbest_x: torch.Tensor  # (D, 1, 1)
    tbest_f: torch.Tensor  # ()
    tbest_index: torch.Tensor  # () flat index g·N + n of the team best's particle


def group_params(hp: HyperParams, lower: torch.Tensor, upper: torch.Tensor) -> GroupParams:
    """Tensors of ``hp`` for a search box ``lower``/``upper`` ``(D,)``."""
    dev, dt = lower.device, lower.dtype

    def col(name):
        return torch.tensor(hp.column(name), dtype=dt, device=dev)

    c = torch.stack([col("c1"), col("c2"), col("c3")])[:, None, :, None]  # (3, 1, G, 1)
    v_max = col("v_limit")[None, :, None] * (upper - lower)[:, None, None]  # (D, G, 1)
    return GroupParams(c, col("w_init")[None, :, None], col("w_end")[None, :, None], v_max)


def inertia(params: GroupParams, k: int | torch.Tensor, budget: int) -> torch.Tensor:
    """Eq. TOF_omega: per-group inertia ``(1, G, 1)`` at iteration k of ``budget``.

    ``k`` may be a tensor of iterations ``(T, 1, 1, 1)``, giving all T at once
    ``(T, 1, G, 1)``, each equal to its one-iteration value.
    """
    return params.w_init - (params.w_init - params.w_end) * (k / budget)


def init_state(x: torch.Tensor, v: torch.Tensor) -> SwarmState:
    """A swarm at positions ``x`` and velocities ``v`` ``(D, G, N)`` with no bests yet.

    The bests are new tensors laid out as an iteration returns them, not
    views: an aliased or strided input would make a compiled iteration
    specialise (and compile again) for the first call.
    """
    d, g, n = x.shape
    inf = torch.full((g, n), float("inf"), dtype=x.dtype, device=x.device)
    return SwarmState(
        x=x,
        v=v,
        pbest_x=x.clone(),
        pbest_f=inf,
        gbest_x=x[:, :, :1].clone(),
        gbest_f=inf[:, 0].clone(),
        tbest_x=x[:, :1, :1].clone(),
        tbest_f=inf[0, 0].clone(),
        tbest_index=torch.zeros((), dtype=torch.long, device=x.device),
    )


def update_bests(state: SwarmState, fitness: torch.Tensor) -> SwarmState:
    """Fold the fitness ``(G, N)`` of ``state.x`` into Pbest, Gbest and Tbest."""
    d, g, n = state.x.shape
    pbest_f = torch.minimum(fitness, state.pbest_f)  # (G, N)
    improved = pbest_f < state.pbest_f  # fitness < pbest_f, read from pbest_f rather than recomputed per dim
    pbest_x = torch.where(improved[None], state.x, state.pbest_x)  # (D, G, N)
    gbest_f, g_idx = pbest_f.min(dim=1)  # (G,)
    gbest_x = torch.gather(pbest_x, 2, g_idx.view(1, g, 1).expand(d, g, 1))  # (D, G, 1)
    t_idx = pbest_f.reshape(-1).argmin().view(1)
    tbest_x = pbest_x.reshape(d, g * n).index_select(1, t_idx).view(d, 1, 1)
    tbest_f = pbest_f.reshape(-1).index_select(0, t_idx).view(())
    return state._replace(
        pbest_x=pbest_x, pbest_f=pbest_f, gbest_x=gbest_x, gbest_f=gbest_f,
        tbest_x=tbest_x, tbest_f=tbest_f, tbest_index=t_idx.view(()),
    )


def update(x, v, pbest_x, gbest_x, tbest_x, c, w, r, v_max, lower, upper) -> tuple[torch.Tensor, torch.Tensor]:
    """Eq. TOF_V and TOF_X with clipping on tensors of any layout that broadcast against ``x``.

    The one place the update is written: :func:`move` calls it on the
    ``(D, G, N)`` layout, the evolver's batched lower swarms on their own.

    Args:
        c: ``(3, ...)`` c1, c2, c3; r: ``(3, ...)`` R1, R2, R3; w: inertia;
        v_max: the velocity limit; lower, upper: the box, all shaped to
        broadcast against ``x``.

    Returns:
        The new positions and velocities, both shaped like ``x``.
    """
    # The three pulls are summed term by term: a stack of them would become a
    # full (3, ...) buffer under torch.compile, written and read back each move.
    pull = c[0] * r[0] * (pbest_x - x) + c[1] * r[1] * (gbest_x - x) + c[2] * r[2] * (tbest_x - x)
    v = torch.clamp(w * v + pull, -v_max, v_max)
    return torch.clamp(x + v, lower, upper), v


def move(
    state: SwarmState,
    params: GroupParams,
    w: torch.Tensor,
    r: torch.Tensor,
    lower: torch.Tensor,
    upper: torch.Tensor,
) -> SwarmState:
    """Eq. TOF_V and TOF_X with clipping (:func:`update`) of a ``(D, G, N)`` swarm.

    Args:
        w: ``(1, G, 1)`` inertia of this iteration (:func:`inertia`).
        r: ``(3, 1, G, N)`` uniform random numbers R1, R2, R3, one per particle.
        lower, upper: ``(D,)`` search box.
    """
    x, v = update(
        state.x, state.v, state.pbest_x, state.gbest_x, state.tbest_x, params.c, w, r, params.v_max,
        lower[:, None, None], upper[:, None, None],
    )
    return state._replace(x=x, v=v)
