"""Benchmark frames: a scenario stepped frame by frame into (scene, start, goal) triples.

Stepping is deterministic, so every planner given the same scenario and
count sees exactly the same frames.
"""

from __future__ import annotations

from sepso_sim.dynamic_scene import DynamicScene
from sepso_sim.scenario import Scenario


def stepped_frames(scenario: Scenario, count: int, robot_radius: float = 0.0) -> list[tuple]:
    """The first ``count`` frames of ``scenario`` as (scene, start, goal), obstacles inflated by ``robot_radius``."""
    sim = DynamicScene(scenario)
    frames = []
    for _ in range(count):
        start, goal = sim.start_goal()
        frames.append((sim.planning_scene(robot_radius), start, goal))
        sim.step()
    return frames
