"""Problems the lower swarm minimises: the paper's benchmark functions and the path problem.

As in EvoX, a problem only evaluates: ``evaluate(x)`` maps positions
``(D, G, N)`` to fitness ``(G, N)`` for any number of groups (the evolver
stacks candidates × repeats × groups on that axis), and ``lower``/``upper``
``(D,)`` give its search box.  The benchmark functions are the paper's
Table BFs (D = 30, range [-600, 600]^D, minimum 0 at the origin); the path
problem is one frame of a scenario, evaluated by the engine's
:func:`sepso_planner.engine.path_problem.evaluate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import torch

from sepso_planner.engine import path_problem
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.grid_route import route
from sepso_planner.engine.path_problem import PathTensors
from sepso_planner.engine.scene import Scene, edge_capacity_for
from sepso_sim import scenario as scenario_io
from sepso_sim.frames import stepped_frames


def sphere(x: torch.Tensor) -> torch.Tensor:
    """BF1, sum of squares over the first axis: ``(D, ...) -> (...)``."""
    return (x * x).sum(0)


def rosenbrock(x: torch.Tensor) -> torch.Tensor:
    """BF2, the Rosenbrock valley: ``(D, ...) -> (...)``."""
    a, b = x[:-1], x[1:]
    return (100.0 * (b - a * a) ** 2 + (1.0 - a) ** 2).sum(0)


def rastrigin(x: torch.Tensor) -> torch.Tensor:
    """BF3, the Rastrigin function: ``(D, ...) -> (...)``.

    Written as x² + 20·sin²(πx), which equals x² - 10·cos(2πx) + 10 but keeps
    its precision near the optimum (the textbook form cancels to exactly 0
    in float32 once |x| < 1e-4).
    """
    s = torch.sin(math.pi * x)
    return (x * x + 20.0 * s * s).sum(0)


def griewank(x: torch.Tensor) -> torch.Tensor:
    """BF4, the Griewank function: ``(D, ...) -> (...)``.

    ``1 - prod(cos θ_i)`` is taken as ``-expm1(sum(log1p(-2 sin²(θ_i / 2))))``
    while every cosine is positive, so it too keeps its precision near the
    optimum instead of cancelling to 0 in float32.
    """
    d = x.shape[0]
    i = torch.arange(1, d + 1, dtype=x.dtype, device=x.device).view(d, *([1] * (x.dim() - 1)))  # (D, 1, ...)
    theta = x / i.sqrt()
    half = torch.sin(0.5 * theta)
    cos = 1.0 - 2.0 * half * half  # (D, ...) cos θ
    near = -torch.expm1(torch.log1p(-2.0 * half * half).sum(0))
    one_minus_prod = torch.where((cos > 0).all(0), near, 1.0 - cos.prod(0))
    return (x * x).sum(0) / 4000.0 + one_minus_prod


FUNCTIONS: dict[str, Callable[[torch.Tensor], torch.Tensor]] = {
    "sphere": sphere,
    "rosenbrock": rosenbrock,
    "rastrigin": rastrigin,
    "griewank": griewank,
}


@dataclass(frozen=True)
class FunctionProblem:
    """A benchmark function on the box ``[lower, upper]``."""

    name: str
    lower: torch.Tensor  # (D,)
    upper: torch.Tensor  # (D,)

    def evaluate(self, x: torch.Tensor) -> torch.Tensor:
        """Fitness ``(G, N)`` of positions ``(D, G, N)``."""
        return FUNCTIONS[self.name](x)


def benchmark(name: str, dims: int = 30, bound: float = 600.0, device="cpu", dtype=torch.float32) -> FunctionProblem:
    """The paper's benchmark function ``name`` in ``[-bound, bound]^dims``."""
    if name not in FUNCTIONS:
        raise ValueError(f"unknown benchmark function {name!r}; choose from {sorted(FUNCTIONS)}")
    ones = torch.ones(dims, dtype=dtype, device=device)
    return FunctionProblem(name, -bound * ones, bound * ones)


@dataclass(frozen=True)
class PathProblem:
    """One planning frame: the engine's path fitness (length + α·Q^β) in the planner's search box."""

    tensors: PathTensors
    lower: torch.Tensor  # (D,) x block then y block, as the planner's
    upper: torch.Tensor  # (D,)
    alpha: float
    beta: float
    radius: float
    fresh_prior: np.ndarray | None = None  # (W, 2) on a map: where a fresh plan's PI starts (the planner's)

    def evaluate_contacts(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Fitness and contact count, both ``(G, N)``, of positions ``(D, G, N)``."""
        return path_problem.evaluate(x, self.tensors, self.alpha, self.beta, self.radius)

    def evaluate(self, x: torch.Tensor) -> torch.Tensor:
        """Fitness ``(G, N)`` of positions ``(D, G, N)``."""
        return self.evaluate_contacts(x)[0]


def path_problem_for(scene: Scene, start, goal, config: PlannerConfig, capacity: int, device,
                     dtype=torch.float32) -> PathProblem:
    """The path problem the planner solves for one frame (same search box, penalty, edge padding and map).

    On a map (with PI) it also carries the prior of a fresh plan there: the
    grid route around the walls and the movers as they are now, or the
    straight line where the grid has none, as :class:`Planner` starts one.
    """
    st = scene.to_tensors(capacity, device, dtype, grid_samples=config.grid_samples, grid_capacity=config.grid_capacity)
    as_t = lambda p: torch.as_tensor(p, dtype=dtype, device=device)  # noqa: E731
    tensors = PathTensors(as_t(start), as_t(goal), st.edges)
    w, b = config.waypoints, scene.bounds
    lower = as_t([b.xmin] * w + [b.ymin] * w)
    upper = as_t([b.xmax] * w + [b.ymax] * w)
    fresh = None
    if scene.grid is not None and config.use_pi:
        fresh = route(scene.grid, start, goal, scene.robot_radius, w, scene.bounding_circles()[:, :3])
        fresh = path_problem.straight_waypoints(start, goal, w) if fresh is None else fresh
    return PathProblem(tensors, lower, upper, config.alpha, config.beta, scene.robot_radius, fresh)


def scenario_frames(scenario, count: int, config: PlannerConfig, device, dtype=torch.float32,
                    step: int = 1, robot_radius: float = 0.0) -> list[PathProblem]:
    """Frames 0, step, 2·step, ... (``count`` of them) of ``scenario`` (a name, a path or a loaded one) as
    path problems with one edge capacity.

    Obstacles (and the map's walls) are grown by ``robot_radius``.
    """
    scenario = scenario if isinstance(scenario, scenario_io.Scenario) else scenario_io.load(scenario)
    frames = stepped_frames(scenario, count, robot_radius, step=step)
    capacity = config.edge_capacity or edge_capacity_for(max(scene.num_edges for scene, _, _ in frames))
    return [path_problem_for(scene, s, g, config, capacity, device, dtype) for scene, s, g in frames]
