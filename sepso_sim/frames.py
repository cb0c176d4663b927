"""A scenario stepped frame by frame into (scene, start, goal) triples.

Stepping is deterministic, so every planner given the same scenario and
count sees exactly the same frames (the benchmarks' and the evolver's episodes).
"""

from __future__ import annotations

from .dynamic_scene import DynamicScene
from .scenario import Scenario


def stepped_frames(scenario: Scenario, count: int, robot_radius: float = 0.0, step: int = 1) -> list[tuple]:
    """Frames 0, step, 2·step, ... (``count`` of them) of ``scenario`` as (scene, start, goal).

    Obstacles are inflated by ``robot_radius``.
    """
    sim = DynamicScene(scenario)
    frames = []
    for _ in range(count):
        start, goal = sim.start_goal()
        frames.append((sim.planning_scene(robot_radius), start, goal))
        for _ in range(step):
            sim.step()
    return frames
