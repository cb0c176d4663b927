"""L-SEPSO, batched: one DTPSO swarm per (candidate, repeat), all stepped as one tensor.

The layout is the engine's ``(D, G, N)`` with ``B·G`` groups on the group
axis: member ``b = h·K + k`` (candidate h, repeat k of K) owns groups
``b·G … b·G + G - 1``.  The engine's :func:`swarm.move` and its Pbest/Gbest
fold (:func:`swarm.update_bests`) run unchanged on that axis; only the team
best is per member, so it is recomputed here and kept as ``(D, B·G, 1)``
(each member's Tbest repeated over its groups), which ``swarm.move``
broadcasts against ``(D, B·G, N)`` exactly as it does the one-swarm
``(D, 1, 1)``.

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

from sepso_planner import swarm
from sepso_planner.hyperparams import COLUMNS, HyperParams
from sepso_planner.swarm import GroupParams, SwarmState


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


def iteration(state, params, w, r, lower, upper, problem, members):
    """One DTPSO iteration of every member: evaluate, fold the bests, move (Algorithm 1)."""
    state = update_bests(state, problem.evaluate(state.x), members)
    return swarm.move(state, params, w, r, lower, upper)


compiled_iteration = torch.compile(iteration, dynamic=False, fullgraph=True)


def initial_swarm(gen: torch.Generator, batch: Batch, params: GroupParams, lower, upper):
    """Positions uniform in the box and velocities uniform in ``±v_max/2``, both ``(D, B·G, N)``, as the planner's."""
    d = lower.shape[0]
    span = (upper - lower)[:, None, None]  # (D, 1, 1)
    x = lower[:, None, None] + span * shared_uniform(gen, batch, d, like=lower)
    v = (2 * shared_uniform(gen, batch, d, like=lower) - 1) * params.v_max * 0.5
    return x, v


def run(problem, tables: np.ndarray, repeats: int, iterations: int, particles: int,
        gen: torch.Generator, compile: bool = False) -> torch.Tensor:
    """The LFV (final team-best fitness) ``(H, K)`` of each candidate table ``(H, G, 6)`` and repeat.

    Every member runs ``iterations`` DTPSO iterations of ``particles`` per
    group on ``problem`` (Algorithm 1: ``iterations`` evaluations, inertia
    falling over them; the Tbest of the last evaluation is the LFV).
    """
    tables = np.asarray(tables, dtype=np.float64)
    batch = Batch(tables.shape[0], repeats, tables.shape[1], particles)
    lower, upper = problem.lower, problem.upper
    params = member_params(tables, repeats, lower, upper)
    state = init_members(*initial_swarm(gen, batch, params, lower, upper), batch.members)
    step = compiled_iteration if compile else iteration
    for k in range(iterations):
        w = swarm.inertia(params, k, iterations)
        r = shared_uniform(gen, batch, 3, 1, like=lower)  # (3, 1, B·G, N)
        state = step(state, params, w, r, lower, upper, problem, batch.members)
    return state.tbest_f.view(batch.candidates, repeats)
