"""DPPSO, the paper's particle-by-particle baseline (Eq. DPPSO_V and DPPSO_X).

The same grouped PSO as :mod:`sepso_planner.engine.swarm`, written as plain Python
loops over groups, particles and dimensions; each particle's fitness is the
engine's exact check run on that one path in numpy, so the loop times the
method, not a torch dispatch per particle.  It exists to check the tensor
form against the paper's equations and to time the speed-up the TOF buys;
``Planner(config, hyper, iteration=per_particle_iteration)`` runs it.
"""

from __future__ import annotations

import numpy as np
import torch

from .geometry import Edges, contact_terms
from .planner import FreeBest
from .swarm import SwarmState


def move_per_particle(x, v, pbest_x, gbest_x, tbest_x, c, w, r, v_max, lower, upper):
    """Eq. DPPSO_V and DPPSO_X with clipping, one particle and one dimension at a time.

    Args (numpy, the layout of :mod:`sepso_planner.engine.swarm`):
        x, v, pbest_x: ``(D, G, N)``; gbest_x: ``(D, G, 1)``; tbest_x: ``(D, 1, 1)``.
        c: ``(3, G)`` c1, c2, c3 per group; w: ``(G,)`` inertia of this iteration.
        r: ``(3, G, N)`` R1, R2, R3, one scalar per particle.
        v_max: ``(D, G)`` velocity limit; lower, upper: ``(D,)`` search box.
    Returns:
        New ``(x, v)``, both ``(D, G, N)`` in the dtype of ``x``.
    """
    d_count, g_count, n_count = x.shape
    new_x, new_v = np.empty_like(x), np.empty_like(x)  # (D, G, N)
    for g in range(g_count):
        c1, c2, c3 = float(c[0, g]), float(c[1, g]), float(c[2, g])
        for n in range(n_count):
            r1, r2, r3 = float(r[0, g, n]), float(r[1, g, n]), float(r[2, g, n])
            for d in range(d_count):
                xi = float(x[d, g, n])
                vi = (
                    float(w[g]) * float(v[d, g, n])
                    + c1 * r1 * (float(pbest_x[d, g, n]) - xi)
                    + c2 * r2 * (float(gbest_x[d, g, 0]) - xi)
                    + c3 * r3 * (float(tbest_x[d, 0, 0]) - xi)
                )
                limit = float(v_max[d, g])
                vi = max(min(vi, limit), -limit)
                new_v[d, g, n] = vi
                new_x[d, g, n] = max(min(xi + vi, float(upper[d])), float(lower[d]))
    return new_x, new_v


def _numpy_edges(edges: Edges, dtype) -> Edges:
    """The scene's rows as numpy arrays in ``dtype``; DPPSO checks polygons and discs, not a map."""
    if edges.grid is not None:
        raise ValueError("the per-particle DPPSO evaluates polygon and disc scenes, not a map")
    as_np = lambda t: t.detach().cpu().numpy()  # noqa: E731
    return Edges(as_np(edges.c).astype(dtype), as_np(edges.d).astype(dtype), as_np(edges.valid),
                 as_np(edges.reach).astype(dtype))


def particle_fitness(path: np.ndarray, edges: Edges, alpha: float, beta: float, radius: float) -> tuple[float, float]:
    """Fitness ``length + alpha·Q^beta`` and ``Q`` of one path ``(P, 2)``, in numpy (the engine's exact check)."""
    step = np.diff(path, axis=0)  # (S, 2)
    length = np.sqrt((step * step).sum(axis=1)).sum()
    pair, last = contact_terms(path[:, 0, None, None], path[:, 1, None, None], edges, radius, radius)  # (S, E, 1)
    q = pair.sum() + last.sum()
    return float(length + alpha * q**beta), float(q)


def _fitness_per_particle(x: np.ndarray, problem, alpha, beta, radius):
    """Fitness and contact count ``(G, N)`` as nested lists, one particle at a time, with no torch call.

    ``x`` is ``(D, G, N)`` numpy; each particle's path is its waypoints between start and goal.
    """
    if problem.prediction is not None:
        raise ValueError("the per-particle DPPSO has no moving-obstacle prediction")
    d_count, g_count, n_count = x.shape
    w = d_count // 2
    edges = _numpy_edges(problem.edges, x.dtype)
    start = problem.start.detach().cpu().numpy().astype(x.dtype)[None]  # (1, 2)
    goal = problem.goal.detach().cpu().numpy().astype(x.dtype)[None]
    fitness = [[0.0] * n_count for _ in range(g_count)]
    q = [[0.0] * n_count for _ in range(g_count)]
    for g in range(g_count):
        for n in range(n_count):
            path = np.concatenate([start, np.stack([x[:w, g, n], x[w:, g, n]], axis=1), goal])  # (W + 2, 2)
            fitness[g][n], q[g][n] = particle_fitness(path, edges, alpha, beta, radius)
    return fitness, q


def per_particle_iteration(state, best, problem, params, w, r, lower, upper, alpha, beta, radius):
    """One DPPSO iteration with the signature and result of :func:`planner.tensor_iteration`.

    Evaluates each particle, updates Pbest, Gbest, Tbest and the best free
    particle one particle at a time, then moves each particle with
    :func:`move_per_particle`.  Ties go to the lowest flat index ``g·N + n``,
    as with the tensor form's ``argmin``.
    """
    dev, dt = state.x.device, state.x.dtype
    x = state.x.detach().cpu().numpy()  # (D, G, N)
    d_count, g_count, n_count = x.shape
    fitness, q = _fitness_per_particle(x, problem, float(alpha), float(beta), float(radius))

    pbest_x = state.pbest_x.detach().cpu().numpy().copy()  # (D, G, N)
    pbest_f = state.pbest_f.detach().cpu().tolist()  # (G, N)
    for g in range(g_count):
        for n in range(n_count):
            if fitness[g][n] < pbest_f[g][n]:
                pbest_f[g][n] = fitness[g][n]
                pbest_x[:, g, n] = x[:, g, n]

    group_index = []
    for g in range(g_count):
        best_n = 0
        for n in range(1, n_count):
            if pbest_f[g][n] < pbest_f[g][best_n]:
                best_n = n
        group_index.append(best_n)
    team_g = 0
    for g in range(1, g_count):
        if pbest_f[g][group_index[g]] < pbest_f[team_g][group_index[team_g]]:
            team_g = g
    team_n = group_index[team_g]
    gbest_x = np.stack([pbest_x[:, g, group_index[g]] for g in range(g_count)], axis=1)[:, :, None]  # (D, G, 1)
    tbest_x = pbest_x[:, team_g, team_n].reshape(d_count, 1, 1)  # (D, 1, 1)

    free_x = best.x.detach().cpu().numpy().copy()  # (D,)
    free_f = float(best.f)
    for g in range(g_count):
        for n in range(n_count):
            if q[g][n] == 0 and fitness[g][n] < free_f:
                free_f, free_x = fitness[g][n], x[:, g, n].copy()

    new_x, new_v = move_per_particle(
        x, state.v.detach().cpu().numpy(), pbest_x, gbest_x, tbest_x,
        params.c[:, 0, :, 0].cpu().numpy(),  # (3, G)
        w[0, :, 0].cpu().numpy(),  # (G,)
        r[:, 0].cpu().numpy(),  # (3, G, N)
        params.v_max[:, :, 0].cpu().numpy(),  # (D, G)
        lower.cpu().numpy(), upper.cpu().numpy(),
    )

    def tensor(a, dtype=dt):
        return torch.as_tensor(np.asarray(a), dtype=dtype, device=dev)

    new_state = SwarmState(
        x=tensor(new_x),
        v=tensor(new_v),
        pbest_x=tensor(pbest_x),
        pbest_f=tensor(pbest_f),  # (G, N)
        gbest_x=tensor(gbest_x),
        gbest_f=tensor([pbest_f[g][group_index[g]] for g in range(g_count)]),  # (G,)
        tbest_x=tensor(tbest_x),
        tbest_f=tensor(pbest_f[team_g][team_n]),  # ()
        tbest_index=tensor(team_g * n_count + team_n, torch.long),  # ()
    )
    return new_state, FreeBest(tensor(free_x), tensor(free_f))
