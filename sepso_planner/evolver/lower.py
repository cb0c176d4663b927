"""L-SEPSO, batched: one DTPSO swarm per (candidate, repeat), all stepped as one tensor.

Member ``b = h·K + k`` (candidate h, repeat k of K) owns groups ``b·G …
b·G + G - 1`` of ``B·G`` groups.  Two layouts of that swarm:

* ``(D, B·G, N)``, the engine's, for the episode (:mod:`.episode`), which
  shares the planner's code: the engine's :func:`swarm.move` and its
  Pbest/Gbest fold run unchanged on it; only the team best is per member,
  recomputed by :func:`update_bests` and kept as ``(D, B·G, 1)`` (each
  member's Tbest repeated over its groups).
* ``(N, D, B·G)``, particle-major, for :func:`run`: every per-group value
  (Gbest, Tbest, c, w, v_max) and per-particle value (R, fitness) then
  broadcasts along whole ``B·G`` rows, so every loop is full SIMD vectors
  (the engine's N = 10 innermost fills 10 of 16 lanes), and under
  ``torch.compile`` the Pbest fold, the velocity and the position update
  share one loop nest and fuse into one pass over the swarm.  The update is
  the engine's (:func:`swarm.update`); the fold (:func:`fold_lanes`) keeps
  the bests the engine's fold keeps, ties included.

Random numbers are drawn per repeat and shared by all candidates (common
random numbers): candidate h's repeat k sees exactly the numbers that a lone
run of candidate h from the same generator sees, so a batched run equals H
one-candidate runs, and the candidates of one evolution are compared on the
same draws.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from sepso_planner.engine import swarm
from sepso_planner.engine.hyperparams import COLUMNS, HyperParams
from sepso_planner.engine.swarm import GroupParams, SwarmState


class Batch(NamedTuple):
    """Sizes of a batched lower run."""

    candidates: int  # H
    repeats: int  # K
    groups: int  # G per candidate
    particles: int  # N per group

    @property
    def members(self) -> int:
        """B = H·K independent swarms."""
        return self.candidates * self.repeats


def member_params(tables: np.ndarray, repeats: int, lower: torch.Tensor, upper: torch.Tensor) -> GroupParams:
    """Engine tensors for candidate tables ``(H, G, 6)``, each repeated for its K members."""
    rows = np.repeat(np.asarray(tables, dtype=np.float64), repeats, axis=0).reshape(-1, len(COLUMNS))  # (B·G, 6)
    return swarm.group_params(HyperParams(rows), lower, upper)


def shared_uniform(gen: torch.Generator, batch: Batch, *lead: int, like: torch.Tensor) -> torch.Tensor:
    """Uniform numbers ``(*lead, B·G, N)``: one draw ``(*lead, K, G, N)`` shared by all H candidates."""
    h, k, g, n = batch
    u = torch.rand((*lead, k, g, n), generator=gen, device=like.device, dtype=like.dtype)
    return u.unsqueeze(len(lead)).expand(*lead, h, k, g, n).reshape(*lead, h * k * g, n)


def init_members(x: torch.Tensor, v: torch.Tensor, members: int) -> SwarmState:
    """Swarm state for positions and velocities ``(D, B·G, N)`` with a team best per member."""
    state = swarm.init_state(x, v)
    inf = torch.full((members,), float("inf"), dtype=x.dtype, device=x.device)
    return state._replace(
        tbest_x=x[:, :, :1].clone(),  # (D, B·G, 1)
        tbest_f=inf,  # (B,)
        tbest_index=torch.zeros(members, dtype=torch.long, device=x.device),  # (B,) g·N + n in the member
    )


def update_bests(state: SwarmState, fitness: torch.Tensor, members: int) -> SwarmState:
    """Fold fitness ``(B·G, N)`` into Pbest and Gbest (the engine's fold) and each member's Tbest."""
    state = swarm.update_bests(state, fitness)  # its Tbest spans all members: replaced below
    d, bg, n = state.x.shape
    g = bg // members
    flat_f = state.pbest_f.view(members, g * n)  # (B, G·N)
    tbest_f, t_idx = flat_f.min(dim=1)  # (B,) first minimum, as the engine's argmin
    flat_x = state.pbest_x.view(d, members, g * n)  # (D, B, G·N)
    tbest_x = torch.gather(flat_x, 2, t_idx.view(1, members, 1).expand(d, members, 1))  # (D, B, 1)
    tbest_x = tbest_x.expand(d, members, g).reshape(d, bg, 1)  # (D, B·G, 1)
    return state._replace(tbest_x=tbest_x, tbest_f=tbest_f, tbest_index=t_idx)


def initial_swarm(gen: torch.Generator, batch: Batch, params: GroupParams, lower, upper):
    """Positions uniform in the box and velocities uniform in ``±v_max/2``, both ``(D, B·G, N)``, as the planner's."""
    d = lower.shape[0]
    span = (upper - lower)[:, None, None]  # (D, 1, 1)
    x = lower[:, None, None] + span * shared_uniform(gen, batch, d, like=lower)
    v = (2 * shared_uniform(gen, batch, d, like=lower) - 1) * params.v_max * 0.5
    return x, v


def lane_params(params: GroupParams) -> GroupParams:
    """``params`` of a ``(D, B·G, N)`` swarm as views shaped for its ``(N, D, B·G)`` layout.

    c ``(3, 1, 1, B·G)``, w_init and w_end ``(1, 1, B·G)``, v_max ``(1, D, B·G)``.
    """
    lanes = lambda t: t.movedim(-1, -3)  # noqa: E731  (…, B·G, 1) -> (…, 1, B·G), same memory
    return GroupParams(lanes(params.c), lanes(params.w_init), lanes(params.w_end), lanes(params.v_max))


def lane_uniform(u: torch.Tensor, candidates: int) -> torch.Tensor:
    """R ``(3, N, 1, B·G)``, contiguous, of every member from one draw ``u`` ``(3, K, G, N)`` shared by all H.

    Built outside the compiled iteration: inside, the repeat over candidates
    would become a scalar gather per lane instead of vector loads.
    """
    three, k, g, n = u.shape
    lanes = u.permute(0, 3, 1, 2).unsqueeze(2).expand(three, n, candidates, k, g)  # (3, N, H, K, G)
    return lanes.reshape(three, n, 1, candidates * k * g)


def init_lanes(x: torch.Tensor, v: torch.Tensor, members: int) -> SwarmState:
    """Particle-major swarm state for positions and velocities ``(N, D, B·G)`` with no bests yet."""
    n, d, bg = x.shape
    inf = torch.full((n, bg), float("inf"), dtype=x.dtype, device=x.device)
    return SwarmState(
        x=x,
        v=v,
        pbest_x=x.clone(),
        pbest_f=inf,  # (N, B·G)
        gbest_x=x[:1].clone(),  # (1, D, B·G)
        gbest_f=inf[0],  # (B·G,)
        tbest_x=x[:1].clone(),  # (1, D, B·G) each member's Tbest repeated over its groups
        tbest_f=torch.full((members,), float("inf"), dtype=x.dtype, device=x.device),  # (B,)
        tbest_index=torch.zeros(members, dtype=torch.long, device=x.device),  # (B,) g·N + n in the member
    )


def fold_lanes(state: SwarmState, fitness: torch.Tensor, members: int) -> SwarmState:
    """Fold fitness ``(N, B·G)`` of ``state.x`` ``(N, D, B·G)`` into Pbest, Gbest and each member's Tbest.

    The bests of the engine's fold on the ``(D, B·G, N)`` layout, ties
    included: a group's first best particle, a member's first best in
    ``g·N + n`` order (the first best group's Gbest).
    """
    n, d, bg = state.x.shape
    g = bg // members
    improved = fitness < state.pbest_f  # (N, B·G)
    pbest_f = torch.where(improved, fitness, state.pbest_f)
    pbest_x = torch.where(improved[:, None], state.x, state.pbest_x)  # (N, D, B·G)
    gbest_f, g_idx = pbest_f.min(dim=0)  # (B·G,)
    # Gbest gathered from the inputs, not from the new pbest_x: under
    # torch.compile a read of pbest_x here would keep its pass apart from the move's.
    at = g_idx.view(1, 1, bg).expand(1, d, bg)
    took = improved.gather(0, g_idx.view(1, bg)).view(1, 1, bg)
    gbest_x = torch.where(took, state.x.gather(0, at), state.pbest_x.gather(0, at))  # (1, D, B·G)
    tbest_f, t_group = gbest_f.view(members, g).min(dim=1)  # (B,)
    t_particle = g_idx.view(members, g).gather(1, t_group[:, None])[:, 0]  # (B,)
    tbest_x = gbest_x.view(d, members, g).gather(2, t_group.view(1, members, 1).expand(d, members, 1))  # (D, B, 1)
    return state._replace(
        pbest_x=pbest_x, pbest_f=pbest_f, gbest_x=gbest_x, gbest_f=gbest_f,
        tbest_x=tbest_x.expand(d, members, g).reshape(1, d, bg), tbest_f=tbest_f,
        tbest_index=t_group * n + t_particle,
    )


def iteration(state, params, w, r, lower, upper, problem, members):
    """One DTPSO iteration of every particle-major member: evaluate, fold the bests, move (Algorithm 1).

    ``w`` is this iteration's inertia ``(1, 1, B·G)``, ``r`` its R1..R3 ``(3, N, 1, B·G)``.
    """
    state = fold_lanes(state, problem.evaluate(state.x.transpose(0, 1)), members)  # fitness (N, B·G)
    x, v = swarm.update(
        state.x, state.v, state.pbest_x, state.gbest_x, state.tbest_x, params.c, w, r, params.v_max,
        lower[:, None], upper[:, None],
    )
    return state._replace(x=x, v=v)


# Inductor would otherwise realise the unclipped velocity (many reads) as its
# own buffer, and the position update would then run as a pass of its own.
compiled_iteration = torch.compile(
    iteration, dynamic=False, fullgraph=True, options={"realize_acc_reads_threshold": 64},
)


def run(problem, tables: np.ndarray, repeats: int, iterations: int, particles: int,
        gen: torch.Generator, compile: bool = False) -> torch.Tensor:
    """The LFV (final team-best fitness) ``(H, K)`` of each candidate table ``(H, G, 6)`` and repeat.

    Every member runs ``iterations`` DTPSO iterations of ``particles`` per
    group on ``problem`` (Algorithm 1: ``iterations`` evaluations, inertia
    falling over them; the Tbest of the last evaluation is the LFV), laid
    out particle-major.  The random numbers of all iterations are drawn at
    once, in the order the iterations would draw them one by one.
    """
    tables = np.asarray(tables, dtype=np.float64)
    batch = Batch(tables.shape[0], repeats, tables.shape[1], particles)
    lower, upper = problem.lower, problem.upper
    group_major = member_params(tables, repeats, lower, upper)
    x, v = initial_swarm(gen, batch, group_major, lower, upper)  # (D, B·G, N)
    state = init_lanes(x.permute(2, 0, 1).contiguous(), v.permute(2, 0, 1).contiguous(), batch.members)
    params = lane_params(group_major)
    k = torch.arange(iterations, dtype=lower.dtype, device=lower.device).view(iterations, 1, 1, 1)
    w = swarm.inertia(params, k, iterations)  # (T, 1, 1, B·G)
    u = torch.rand((iterations, 3, repeats, batch.groups, particles), generator=gen,
                   device=lower.device, dtype=lower.dtype)  # (T, 3, K, G, N)
    step = compiled_iteration if compile else iteration
    for i in range(iterations):
        r = lane_uniform(u[i], batch.candidates)  # (3, N, 1, B·G)
        state = step(state, params, w[i], r, lower, upper, problem, batch.members)
    return state.tbest_f.view(batch.candidates, repeats)
