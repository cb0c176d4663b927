"""Scenarios on real maps: shipped depot and warehouse, things that bounce off walls and each other, the sim's map."""

import numpy as np
import pytest
import yaml
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node
from rclpy.parameter import Parameter

from sepso_planner.nodes.qos import MAP_QOS
from sepso_planner.nodes.sim_node import SimNode
from sepso_sim import scenario as scenario_io
from sepso_sim.dynamic_scene import DynamicScene

from ros_graph import Graph

SHIPPED = {"depot": 10, "warehouse": 20}


def bounding_discs(sim: DynamicScene):
    polys = [np.array(o.polygon) for o in sim.obstacles()]
    centres = [p.mean(axis=0) for p in polys] + [np.array(d.center) for d in sim.discs()]
    radii = [np.linalg.norm(p - p.mean(axis=0), axis=1).max() for p in polys] + [d.radius for d in sim.discs()]
    return np.array(centres), np.array(radii)


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_map_scenario_starts_clear_and_far_apart(name):
    s = scenario_io.load(name)
    grid = s.grid
    assert s.occupancy_map == name and len(s.obstacles) + len(s.discs) == SHIPPED[name]
    assert np.linalg.norm(np.subtract(s.goal.position, s.start.position)) >= 10.0
    for p in (s.start.position, s.goal.position):
        assert grid.clearance[grid.cell_of(*p)] > 0.5
    b = s.map
    assert (b.xmin, b.ymin, b.xmax, b.ymax) == (grid.bounds.xmin, grid.bounds.ymin, grid.bounds.xmax, grid.bounds.ymax)


@pytest.mark.parametrize("name", SHIPPED)
def test_moving_things_bounce_off_occupied_cells_and_each_other(name):
    sim = DynamicScene(scenario_io.load(name), velocity_change_rate=0.2, seed=1)
    grid = sim.scenario.grid
    start = bounding_discs(sim)[0]
    for _ in range(300):
        sim.step()
        centres, radii = bounding_discs(sim)
        assert all(grid.clearance[grid.cell_of(*c)] >= r for c, r in zip(centres, radii))
        gap = np.linalg.norm(centres[:, None] - centres[None], axis=-1) - (radii[:, None] + radii[None])
        np.fill_diagonal(gap, np.inf)
        assert (gap >= 0).all()
    assert np.linalg.norm(bounding_discs(sim)[0] - start, axis=1).mean() > 1.0  # they did move


def test_a_scenario_names_an_unknown_map_or_starts_in_a_wall(tmp_path):
    doc = yaml.safe_load(scenario_io.to_yaml(scenario_io.load("depot")))
    with pytest.raises(ValueError, match="occupancy_map"):
        scenario_io.parse({"scenario": {**doc["scenario"], "occupancy_map": "atlantis"}}, "x.yaml")
    grid = scenario_io.load("depot").grid
    row, col = np.argwhere(grid.occupied)[0]
    in_wall = [grid.origin[0] + (col + 0.5) * grid.resolution, grid.origin[1] + (row + 0.5) * grid.resolution]
    wall = {**doc["scenario"], "start": {"position": in_wall}}
    with pytest.raises(ValueError, match="scenario.start.position: on an occupied or unknown map cell"):
        scenario_io.parse({"scenario": wall}, "x.yaml")


def test_the_sim_publishes_the_map_latched_for_a_late_subscriber():
    g = Graph()
    g.add(SimNode(context=g.context, parameter_overrides=[Parameter("scenario", value="depot")]))
    g.spin_for(0.5)
    late = g.add(Node("late", context=g.context))
    maps = []
    late.create_subscription(OccupancyGrid, "map", maps.append, MAP_QOS)
    try:
        assert g.spin_until(lambda: maps, timeout=10.0)
        m = maps[-1]
        assert (m.info.width, m.info.height) == (604, 307) and m.header.frame_id == "map"
        assert m.info.resolution == pytest.approx(0.05) and len(m.data) == 604 * 307
        assert max(m.data) == 100 and min(m.data) == 0
    finally:
        g.close()
