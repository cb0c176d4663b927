"""The path-planning problem: particles are waypoint lists, fitness is length + α·Q^β.

A particle is ``D = 2W`` numbers, the x coordinates of the W free waypoints
then their y coordinates (the paper's Eq. coordinate); start and goal are
fixed and added around them.  Like an EvoX ``Problem`` it only evaluates.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from .geometry import contact_count_lanes, path_length_lanes


class PathTensors(NamedTuple):
    """One frame's fixed inputs on the planning device."""

    start: torch.Tensor  # (2,)
    goal: torch.Tensor  # (2,)
    edge_c: torch.Tensor  # (E, 2)
    edge_d: torch.Tensor  # (E, 2)
    edge_valid: torch.Tensor  # (E,) bool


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
    """Fitness and contact count, both ``(G, N)``, of every particle in ``x`` ``(D, G, N)``."""
    _, g, n = x.shape
    px, py = path_lanes(x, problem)
    q = contact_count_lanes(px, py, problem.edge_c, problem.edge_d, problem.edge_valid, radius)  # (B,)
    fitness = path_length_lanes(px, py) + alpha * q.pow(beta)
    return fitness.view(g, n), q.view(g, n)
