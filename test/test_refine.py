"""Polishing never makes a free path longer or colliding, and it does pull zig-zags tight."""

import numpy as np
import torch
from shapely.geometry import LineString, Polygon

from sepso_planner.engine.refine import polish
from sepso_planner.engine.scene import Bounds, Obstacle, Scene

BOUNDS = Bounds(0.0, 0.0, 4.0, 4.0)
BOX = ((1.5, 1.5), (2.5, 1.5), (2.5, 2.5), (1.5, 2.5))
WALL = ((1.8, 0.0), (2.2, 0.0), (2.2, 3.0), (1.8, 3.0))


def run(paths, polygons, radius=0.0, rounds=8):
    scene = Scene(tuple(Obstacle(f"o{i}", p) for i, p in enumerate(polygons)), BOUNDS, radius)
    t = scene.to_tensors(16, "cpu")
    return polish(torch.tensor(np.asarray(paths), dtype=torch.float32), t.edges, radius, rounds)


def length(path):
    return float(np.linalg.norm(np.diff(np.asarray(path, dtype=np.float64), axis=0), axis=1).sum())


def shapely_free(path, polygons, radius):
    line = LineString(np.asarray(path, dtype=np.float64))
    return all(line.distance(Polygon(p)) > radius for p in polygons)


def zigzag_around_wall(rng, points=10):
    """A free path up the left of the wall, over its top and down the right, with random wiggle."""
    corners = np.array([(1.0, 0.5), (1.2, 3.4), (2.8, 3.4), (3.0, 0.5)])
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(corners, axis=0).T))]
    t = np.linspace(0.0, arc[-1], points)
    path = np.stack([np.interp(t, arc, corners[:, 0]), np.interp(t, arc, corners[:, 1])], axis=1)
    path[1:-1] += rng.uniform(-0.05, 0.05, size=(points - 2, 2))
    return path


def test_a_zigzag_in_free_space_becomes_the_straight_line():
    rng = np.random.default_rng(0)
    line = np.linspace((0.5, 0.5), (3.5, 1.0), 10)
    line[1:-1] += rng.uniform(-0.3, 0.3, size=(8, 2))
    done = run([line], [])
    assert done.counts.tolist() == [0.0]
    assert abs(float(done.lengths[0]) - np.hypot(3.0, 0.5)) < 1e-4


def test_polish_never_lengthens_and_stays_free_by_shapely():
    rng = np.random.default_rng(1)
    paths = [zigzag_around_wall(rng) for _ in range(6)]
    for radius in (0.0, 0.05):
        assert all(shapely_free(p, [WALL], radius) for p in paths)
        done = run(paths, [WALL], radius)
        for before, after, count, reported in zip(paths, done.paths.numpy(), done.counts.tolist(), done.lengths.tolist()):
            assert count == 0 and shapely_free(after, [WALL], radius)
            assert length(after) <= length(before) + 1e-5
            assert abs(reported - length(after)) < 1e-4
            np.testing.assert_allclose(after[[0, -1]], before[[0, -1]], atol=1e-6)


def test_tightening_pulls_the_path_onto_the_corners_it_wraps():
    rng = np.random.default_rng(2)
    path = zigzag_around_wall(rng)
    shortcut_only = float(run([path], [WALL], 0.0, rounds=0).lengths[0])
    tight = float(run([path], [WALL], 0.0).lengths[0])
    # The taut path: start -> wall's top-left corner -> top-right corner -> goal.
    taut = length([(1.0, 0.5), (1.8, 3.0), (2.2, 3.0), (3.0, 0.5)])
    assert taut < tight < shortcut_only - 0.05
    assert tight < taut + 0.1


def test_a_colliding_candidate_is_reported_as_colliding():
    through = np.linspace((1.0, 2.0), (3.0, 2.0), 10)  # straight through the box
    done = run([through], [BOX])
    assert done.counts.tolist()[0] > 0


def test_with_prediction_the_polish_never_tightens_a_detour_into_a_movers_way():
    """A detour over a box that will cross the straight line: polished without the prediction it becomes the
    straight line and meets the box; with it, it stays a detour that meets nothing, and is no longer than raw."""
    from sepso_planner.engine.geometry import to_lanes
    from sepso_planner.engine.path_problem import Prediction, predicted_contacts

    rising = Obstacle("rising", ((1.8, -2.2), (2.2, -2.2), (2.2, -1.8), (1.8, -1.8)), velocity=(0.0, 0.3))
    scene = Scene((rising,), Bounds(0.0, -3.0, 4.0, 3.0), 0.05)
    moving = scene.to_tensors(16, "cpu", moving_only=True)
    prediction = Prediction(moving.edges, moving.edge_v, speed=0.3, horizon=30.0, weight=0.3)
    detour = np.stack([np.linspace(0.0, 4.0, 10), 1.0 - np.abs(np.linspace(-1.0, 1.0, 10))], axis=1)  # (10, 2) peak (2, 1)
    detour[1:-1, 1] += np.random.default_rng(0).uniform(-0.05, 0.05, size=8)  # the swarm's wiggle
    raw = torch.tensor(detour, dtype=torch.float32)[None]

    def meets(paths):
        px, py = to_lanes(paths)
        return predicted_contacts(px, py, prediction, 0.05)

    edges = scene.to_tensors(16, "cpu").edges
    blind = polish(raw, edges, 0.05, rounds=4)
    aware = polish(raw, edges, 0.05, rounds=4, prediction=prediction)
    assert meets(raw)[0] == 0 and meets(blind.paths)[0] > 0  # the blind polish pulls it onto the box's way
    assert meets(aware.paths)[0] == 0 and aware.counts[0] == 0
    assert float(aware.lengths[0]) <= length(detour) + 1e-5
    assert float(aware.lengths[0]) < length(detour) - 0.05  # the wiggle is still pulled out
