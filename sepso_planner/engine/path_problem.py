"""The path-planning problem: particles are waypoint lists, fitness is length + α·Q^β.

A particle is ``D = 2W`` numbers, the x coordinates of the W free waypoints
then their y coordinates (the paper's Eq. coordinate); start and goal are
fixed and added around them.  Like an EvoX ``Problem`` it only evaluates.

With a :class:`Prediction` the fitness gains the moving-obstacle term the
paper lists as future work, ``α_p·Q_p^β``: ``Q_p`` counts where a robot
driving the path at its speed would meet the moving obstacles if they keep
their velocities up to the horizon and then stand where they are
(:func:`~sepso_planner.engine.geometry.predicted_contact_count_lanes`), and,
when the movers may turn, where the drive until the next plan could meet
them (:func:`~sepso_planner.engine.geometry.turn_contact_count_lanes`).
``Q`` (the obstacles as they are now) alone still decides what is
collision-free.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from .geometry import (Edges, contact_count_lanes, path_length_lanes, predicted_contact_count_lanes,
                       turn_contact_count_lanes)

# A contact of the drive until the next plan counts this many times in Q_p: like a near one (and for the
# same reason) it is a meeting the next plans cannot undo.
TURN_WEIGHT = 2.0


class Prediction(NamedTuple):
    """The moving obstacles' rows and velocities, and the settings of the prediction term."""

    edges: Edges  # E rows
    edge_v: torch.Tensor  # (E, 2) m/s
    # Numbers or () tensors (the planner passes tensors, so a compiled step takes new values as they are).
    speed: float | torch.Tensor  # robot speed along the path, m/s
    horizon: float | torch.Tensor  # seconds
    weight: float | torch.Tensor  # α_p, metres
    spread: float | torch.Tensor = 0.0  # m/s: clearance growth for obstacles that may change velocity
    near: float | torch.Tensor = 0.0  # s: a contact of a segment starting before this counts twice (0: none)
    # m/s and s: the movers may turn at up to turn_speed, unseen until the next plan replan_s on (None: off)
    turn_speed: float | torch.Tensor | None = None
    replan_s: float | torch.Tensor | None = None


class PathTensors(NamedTuple):
    """One frame's fixed inputs on the planning device."""

    start: torch.Tensor  # (2,)
    goal: torch.Tensor  # (2,)
    edges: Edges  # E rows
    prediction: Prediction | None = None


def straight_waypoints(start, goal, waypoints: int) -> np.ndarray:
    """``waypoints`` evenly spaced points ``(W, 2)`` strictly between ``start`` and ``goal``: PI's first prior."""
    start, goal = np.asarray(start, dtype=np.float64), np.asarray(goal, dtype=np.float64)
    frac = np.arange(1, waypoints + 1)[:, None] / (waypoints + 1)
    return start + frac * (goal - start)


def path_lanes(x: torch.Tensor, problem: PathTensors) -> tuple[torch.Tensor, torch.Tensor]:
    """Swarm positions ``(D, G, N)`` to full path coordinates ``(W + 2, G·N)`` each."""
    d, g, n = x.shape
    w, b = d // 2, g * n
    sx, sy = problem.start[0].expand(1, b), problem.start[1].expand(1, b)
    gx, gy = problem.goal[0].expand(1, b), problem.goal[1].expand(1, b)
    px = torch.cat([sx, x[:w].reshape(w, b), gx])  # (P, B)
    py = torch.cat([sy, x[w:].reshape(w, b), gy])
    return px, py


def evaluate(
    x: torch.Tensor, problem: PathTensors, alpha: float, beta: float, radius: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Fitness and contact count ``Q``, both ``(G, N)``, of every particle in ``x`` ``(D, G, N)``."""
    _, g, n = x.shape
    px, py = path_lanes(x, problem)
    q = contact_count_lanes(px, py, problem.edges, radius)  # (B,)
    fitness = path_length_lanes(px, py) + alpha * q.pow(beta)
    if problem.prediction is not None:
        fitness = fitness + prediction_penalty(px, py, problem.prediction, beta, radius)
    return fitness.view(g, n), q.view(g, n)


def predicted_contacts(px: torch.Tensor, py: torch.Tensor, p: Prediction, radius: float) -> torch.Tensor:
    """``Q_p`` ``(B,)`` of paths ``(P, B)``: where they would meet the moving obstacles soon.

    With ``turn_speed`` set, a contact with where a mover could be if it
    turned now, before the next plan, adds :data:`TURN_WEIGHT`.
    """
    q = predicted_contact_count_lanes(px, py, p.edges, p.edge_v, radius, p.speed, p.horizon, p.spread, p.near)
    if p.turn_speed is None:
        return q
    return q + TURN_WEIGHT * turn_contact_count_lanes(px, py, p.edges, radius, p.speed, p.turn_speed, p.replan_s)


def prediction_penalty(px: torch.Tensor, py: torch.Tensor, p: Prediction, beta: float, radius: float) -> torch.Tensor:
    """``α_p·Q_p^β`` ``(B,)`` of paths ``(P, B)``."""
    return p.weight * predicted_contacts(px, py, p, radius).pow(beta)
