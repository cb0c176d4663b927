"""The simulator reproduces the paper's first 100 frames, the planner's main test fixture."""

import json
from pathlib import Path

import numpy as np

from sepso_sim import scenario
from sepso_sim.dynamic_scene import DynamicScene

FIXTURE = Path(__file__).parent / "fixtures" / "paper_100frames.json"


def test_paper_scenario_reproduces_the_authors_100_frames():
    frames = json.loads(FIXTURE.read_text())["frames"]
    sim = DynamicScene(scenario.load("paper"))
    for expected in frames:
        start, goal = sim.start_goal()
        np.testing.assert_allclose(np.array(start) * 100, expected["start"], atol=1e-9)
        np.testing.assert_allclose(np.array(goal) * 100, expected["target"], atol=1e-9)
        polygons = np.array([o.polygon for o in sim.obstacles()]) * 100  # (O, 4, 2) in cm
        np.testing.assert_allclose(polygons, expected["obs_polys"], atol=1e-9, err_msg=f"frame {expected['frame']}")
        sim.step()


def test_paper_scenario_has_six_moving_and_two_static_obstacles():
    obstacles = scenario.load("paper").obstacles
    assert [o.static for o in obstacles].count(False) == 6 and [o.static for o in obstacles].count(True) == 2
