"""A dynamic planning episode run for many hyper-parameter tables at once (objective (b)'s engine).

Each member ``b = h·K + k`` (candidate table h, repeat k) plans every frame
the way :class:`sepso_planner.engine.planner.Planner` does with PI and AT on: a
fraction γ of each group seeded around the member's previous answer (the
straight line on the first frame), the prior itself as particle 0 of group
0; on a map, a fresh grid route instead where the planner makes one (the
first frame, a goal that jumped, a previous answer that this frame blocks),
with the straight line beside it as particle 0 of group 1 (the planner's
second reason for a route, a path that the prediction term says will meet
a mover, does not arise: the evolver plans without prediction); the
engine's DTPSO iteration with the best collision-free particle kept,
and AT stopping the member once its team best varied by less than δ over
the last TW iterations and the best path is free.  All members step
together as one tensor (the layout of :mod:`.lower`); a member that has
stopped keeps its free best and group bests while the batch runs on for the
others, and the frame ends when every member has stopped or the budget is
spent.  When ``config.shortcut`` is on, the answer is polished as the
planner does it (:func:`sepso_planner.engine.refine.polish` of the free best and,
with ``polish_group_bests``, every group best; the shortest free result
wins), all members' candidates in one batch; it becomes the member's prior
for the next frame.  Requests the planner would reject (start or goal in
collision or out of bounds) are not checked here: scenario frames are valid.

Random numbers are drawn per repeat and shared by the candidates, in the
planner's order (positions, velocities, PI seeds, then R1..R3 each
iteration), so one member with one repeat sees the numbers a ``Planner``
with the same seed sees.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple

import numpy as np
import torch

from sepso_planner.engine import swarm
from sepso_planner.engine.compiling import compile_static
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.geometry import contact_count
from sepso_planner.engine.planner import GOAL_JUMP_M
from sepso_planner.engine.refine import polish

from . import lower
from .lower import Batch
from .problems import PathProblem


class FrameResult(NamedTuple):
    """One frame's answers, one per member."""

    waypoints: np.ndarray  # (B, W + 2, 2) start, the W waypoints, goal
    length: np.ndarray  # (B,) metres
    fitness: np.ndarray  # (B,) length if free, else the team best's penalised fitness
    free: np.ndarray  # (B,) bool: a collision-free path was found
    iterations: np.ndarray  # (B,) iterations until AT stopped the member, else the budget


def fold_free(best_x, best_f, x, fitness, q, members):
    """Per member, keep the better of the best free particle ``(D, B)``, ``(B,)`` and this iteration's."""
    d = x.shape[0]
    masked = torch.where(q == 0, fitness, torch.full_like(fitness, math.inf)).view(members, -1)  # (B, G·N)
    f, idx = masked.min(dim=1)  # (B,)
    cand = torch.gather(x.reshape(d, members, -1), 2, idx.view(1, members, 1).expand(d, members, 1))[:, :, 0]
    return torch.where(f < best_f, cand, best_x), torch.minimum(f, best_f)


def planning_iteration(state, free_x, free_f, params, w, r, problem, members):
    """One planner iteration of every member: evaluate, fold the bests and the free best, move."""
    fitness, q = problem.evaluate_contacts(state.x)  # (B·G, N)
    state = lower.update_bests(state, fitness, members)
    free_x, free_f = fold_free(free_x, free_f, state.x, fitness, q, members)
    state = swarm.move(state, params, w, r, problem.lower, problem.upper)
    return state, free_x, free_f


compiled_planning_iteration = compile_static(planning_iteration)
compiled_polish = compile_static(polish)


def straight_prior(problem: PathProblem, waypoints: int, members: int) -> torch.Tensor:
    """The straight start-goal line as a particle ``(D, B)``, the planner's first-frame PI centre."""
    t = problem.tensors
    frac = torch.arange(1, waypoints + 1, dtype=t.start.dtype, device=t.start.device)[:, None] / (waypoints + 1)
    line = t.start + frac * (t.goal - t.start)  # (W, 2)
    return torch.cat([line[:, 0], line[:, 1]])[:, None].expand(-1, members)


def initial_swarm(gen, batch: Batch, params, problem: PathProblem, prior, config: PlannerConfig, routed=None):
    """The planner's initial swarm for every member: uniform, γ of each group around ``prior`` ``(D, B)``.

    Members marked in ``routed`` ``(B,)`` start from a grid route and get the
    straight line as particle 0 of group 1, as the planner's do.
    """
    lo, hi = problem.lower, problem.upper
    x, v = lower.initial_swarm(gen, batch, params, lo, hi)  # (D, B·G, N)
    seeded = int(round(config.gamma * batch.particles))
    if prior is None or seeded == 0:
        return x, v
    d, g = lo.shape[0], batch.groups
    centre = prior[:, :, None].expand(d, batch.members, g).reshape(d, -1, 1)  # (D, B·G, 1)
    half = config.pi_interval * (hi - lo)[:, None, None] / (config.waypoints + 1)
    u = lower.shared_uniform(gen, batch._replace(particles=seeded), d, like=lo)  # (D, B·G, seeded)
    x = torch.cat([centre + half * (2 * u - 1), x[:, :, seeded:]], dim=2)
    x = torch.maximum(torch.minimum(x, hi[:, None, None]), lo[:, None, None])
    inside = lambda paths: torch.maximum(torch.minimum(paths, hi[:, None]), lo[:, None])  # noqa: E731 (D, B)
    x[:, ::g, 0] = inside(prior)  # the prior competes too
    if routed is not None and g > 1:
        line = straight_prior(problem, config.waypoints, batch.members)  # (D, B)
        x[:, 1::g, 0] = torch.where(routed, inside(line), x[:, 1::g, 0])
    return x, v


def pi_prior(problem: PathProblem, prior, goal_before, config: PlannerConfig, members: int):
    """PI's centre ``(D, B)`` for this frame from each member's last answer ``prior`` (None on the first
    frame), and which members start from a fresh grid route ``(B,)`` (None off a map), as the planner decides."""
    if problem.fresh_prior is None:
        return (straight_prior(problem, config.waypoints, members) if prior is None else prior), None
    t = problem.tensors
    fresh = torch.as_tensor(problem.fresh_prior.T.reshape(-1), dtype=t.start.dtype, device=t.start.device)  # (D,)
    if prior is None or torch.linalg.vector_norm(t.goal - goal_before) > GOAL_JUMP_M:
        routed = torch.ones(members, dtype=torch.bool, device=fresh.device)
    else:
        routed = contact_count(_full_paths(prior.T, problem), t.edges, problem.radius) > 0  # (B,) blocked now
    prior = fresh[:, None].expand(-1, members) if prior is None else prior
    return torch.where(routed, fresh[:, None], prior), routed


class _Truncation:
    """AT bookkeeping: the last TW team-best values per member and who has stopped when."""

    def __init__(self, config: PlannerConfig, members: int):
        self.config = config
        self.history: deque[np.ndarray] = deque(maxlen=config.truncation_window)  # each (B,) float64
        self.stopped_at = np.zeros(members, dtype=int)  # 0: still running

    def observe(self, k: int, tbest_f: np.ndarray, free_f: np.ndarray) -> None:
        """Stop the members that the planner's AT test stops after iteration ``k`` (0-based)."""
        cfg = self.config
        self.history.append(tbest_f)
        if not cfg.use_at or k + 1 < cfg.min_iterations:
            return
        still = np.std(np.stack(self.history), axis=0) < cfg.delta
        stop = (self.stopped_at == 0) & (free_f <= tbest_f) & still
        self.stopped_at[stop] = k + 1


def plan_frame(problem: PathProblem, params, batch: Batch, prior, config: PlannerConfig,
               gen: torch.Generator, compile: bool = False, routed=None) -> FrameResult:
    """Plan one frame for every member from its ``prior`` ``(D, B)`` (``None``: no PI; ``routed``: see
    :func:`initial_swarm`)."""
    b, g, budget = batch.members, batch.groups, config.iteration_budget
    state = lower.init_members(*initial_swarm(gen, batch, params, problem, prior, config, routed), b)
    free_x = state.x[:, ::g, 0].clone()  # (D, B) placeholders until a free particle is seen
    free_f = torch.full((b,), math.inf, dtype=state.x.dtype, device=state.x.device)  # (B,)
    kept = (free_x, free_f, state.gbest_x)  # what each member had when AT stopped it
    at = _Truncation(config, b)
    step = compiled_planning_iteration if compile else planning_iteration
    for k in range(budget):
        w = swarm.inertia(params, k, budget)
        r = lower.shared_uniform(gen, batch, 3, 1, like=problem.lower)  # (3, 1, B·G, N)
        state, free_x, free_f = step(state, free_x, free_f, params, w, r, problem, b)
        running = torch.as_tensor(at.stopped_at == 0, device=free_f.device)  # (B,)
        per_group = running.repeat_interleave(g)[None, :, None]  # (1, B·G, 1)
        kept = (torch.where(running, free_x, kept[0]), torch.where(running, free_f, kept[1]),
                torch.where(per_group, state.gbest_x, kept[2]))
        at.observe(k, state.tbest_f.double().cpu().numpy(), free_f.double().cpu().numpy())
        if (at.stopped_at > 0).all():
            break
    iterations = np.where(at.stopped_at > 0, at.stopped_at, budget)
    return _answers(problem, config, *kept, state, batch, iterations, compile)


def _full_paths(x: torch.Tensor, problem: PathProblem) -> torch.Tensor:
    """Particles ``(C, D)`` to full paths ``(C, W + 2, 2)`` with start and goal, as the planner's."""
    c, w = x.shape[0], x.shape[1] // 2
    t = problem.tensors
    return torch.cat([t.start.expand(c, 1, 2), x.reshape(c, 2, w).transpose(1, 2), t.goal.expand(c, 1, 2)], dim=1)


def _answers(problem, config, free_x, free_f, gbest_x, state, batch, iterations, compile) -> FrameResult:
    """The planner's answer per member: its free best, polished with its group bests; else the team best."""
    b, g = batch.members, batch.groups
    free = torch.isfinite(free_f)  # (B,)
    raw = _full_paths(torch.where(free, free_x, state.tbest_x[:, ::g, 0]).T, problem)  # (B, W + 2, 2)
    paths = raw
    if config.shortcut:
        count = 1 + g if config.polish_group_bests else 1
        groups = gbest_x[:, :, 0].T.reshape(b, g, -1)  # (B, G, D)
        candidates = torch.cat([free_x.T[:, None], groups], dim=1)[:, :count]  # (B, C, D)
        t = problem.tensors
        done = (compiled_polish if compile else polish)(
            _full_paths(candidates.reshape(b * count, -1), problem), t.edges,
            problem.radius, config.refine_rounds,
        )
        lengths = torch.where(done.counts == 0, done.lengths, torch.full_like(done.lengths, math.inf)).view(b, count)
        shortest, pick = lengths.min(dim=1)  # (B,)
        polished = done.paths.view(b, count, *raw.shape[1:])[torch.arange(b, device=pick.device), pick]
        use = (free & torch.isfinite(shortest))[:, None, None]
        paths = torch.where(use, polished, raw)
    paths = paths.double().cpu().numpy()
    length = np.linalg.norm(np.diff(paths, axis=1), axis=2).sum(axis=1)  # (B,)
    free = free.cpu().numpy()
    fitness = np.where(free, length, state.tbest_f.double().cpu().numpy())
    return FrameResult(paths, length, fitness, free, iterations)


def run_episode(frames: list[PathProblem], tables: np.ndarray, repeats: int, config: PlannerConfig,
                gen: torch.Generator, compile: bool = False) -> list[FrameResult]:
    """Plan every frame in turn for every member; each member's answer is its next prior."""
    tables = np.asarray(tables, dtype=np.float64)
    batch = Batch(tables.shape[0], repeats, tables.shape[1], config.particles)
    params = lower.member_params(tables, repeats, frames[0].lower, frames[0].upper)
    prior, goal_before, results = None, None, []
    for problem in frames:
        routed = None
        if config.use_pi:
            prior, routed = pi_prior(problem, prior, goal_before, config, batch.members)
        result = plan_frame(problem, params, batch, prior, config, gen, compile, routed)
        results.append(result)
        goal_before = problem.tensors.goal
        if config.use_pi:
            inner = result.waypoints[:, 1:-1]  # (B, W, 2)
            prior = torch.as_tensor(np.concatenate([inner[:, :, 0], inner[:, :, 1]], axis=1).T,
                                    dtype=problem.lower.dtype, device=problem.lower.device)  # (D, B)
    return results
