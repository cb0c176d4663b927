"""Walking discs in the simulator: random scenes place them clear, they bounce off the limits, files keep them."""

import numpy as np
import pytest
import yaml
from shapely.geometry import Point, Polygon

from sepso_sim import scenario as scenario_io
from sepso_sim.dynamic_scene import DynamicScene
from sepso_sim.random_scene import random_scenario


def test_discs_leave_the_polygons_of_a_seed_as_they_were():
    plain, walked = random_scenario(7), random_scenario(7, n_discs=4)
    assert walked.obstacles == plain.obstacles and plain.discs == ()
    assert [d.id for d in walked.discs] == [f"walker_{k}" for k in range(4)]
    assert all(d.radius == 0.25 and not d.static and np.hypot(*d.velocity) <= 0.1 for d in walked.discs)


@pytest.mark.parametrize("seed", range(4))
def test_random_discs_start_clear_of_polygons_each_other_start_and_goal(seed):
    s = random_scenario(seed, n_discs=6)
    shapes = [Polygon(o.polygon) for o in s.obstacles]
    for i, d in enumerate(s.discs):
        here = Point(d.center)
        assert all(here.distance(p) > d.radius for p in shapes)
        assert all(here.distance(Point(e.center)) > d.radius + e.radius for e in s.discs[:i])
        assert min(here.distance(Point(s.start.position)), here.distance(Point(s.goal.position))) > d.radius
        assert s.obstacle_limits.contains(d.center[0] - d.radius, d.center[1] - d.radius)
        assert s.obstacle_limits.contains(d.center[0] + d.radius, d.center[1] + d.radius)


def test_discs_move_at_their_velocities_and_bounce_inside_the_limits():
    s = random_scenario(1, n_discs=5, max_speed=0.3)
    sim = DynamicScene(s)
    first = sim.discs()
    sim.step(0.5)
    moved = np.array([d.center for d in first]) + 0.5 * np.array([d.velocity for d in first])
    np.testing.assert_allclose([d.center for d in sim.discs()], moved)
    lim, flips = s.obstacle_limits, 0
    for _ in range(400):
        before = [d.velocity for d in sim.discs()]
        sim.step(0.5)
        flips += sum(b != d.velocity for b, d in zip(before, sim.discs()))
        for d in sim.discs():  # out by at most one step past the limit before turning back
            assert lim.xmin - 0.16 <= d.center[0] - d.radius and d.center[0] + d.radius <= lim.xmax + 0.16
    assert flips > 0 and sim.planning_scene(0.1).discs == sim.discs()


def test_velocity_changes_reach_discs_too():
    sim = DynamicScene(random_scenario(2, n_discs=3), velocity_change_rate=1.0, seed=4)
    first = [d.velocity for d in sim.discs()]
    sim.step(1.0)
    assert [d.velocity for d in sim.discs()] != first


def test_a_scenario_file_with_discs_reads_back_equal():
    s = random_scenario(3, n_discs=2)
    text = scenario_io.to_yaml(s)
    assert "discs:" in text and scenario_io.parse(yaml.safe_load(text)) == s


@pytest.mark.parametrize("disc, reason", [
    ({"id": "p", "center": [1, 1]}, "missing radius"),
    ({"id": "p", "center": [1, 1], "radius": 0}, "radius must be > 0"),
    ({"id": "p", "center": [1, 1], "radius": 0.2, "height": 1.8}, "unknown field height"),
    ({"id": "p", "center": [3.9, 1], "radius": 0.2, "velocity": [0.1, 0]}, "starts outside obstacle_limits"),
    ({"id": "box", "center": [1, 1], "radius": 0.2}, "duplicate ids"),
])
def test_bad_discs_in_a_scenario_file_name_the_field(disc, reason):
    doc = yaml.safe_load(scenario_io.to_yaml(random_scenario(0, n_moving=0, n_static=0)))
    doc["scenario"]["obstacles"] = [{"id": "box", "polygon": [[2, 2], [3, 2], [3, 3]]}]
    doc["scenario"]["discs"] = [disc]
    with pytest.raises(ValueError, match=reason):
        scenario_io.parse(doc, "people.yaml")
