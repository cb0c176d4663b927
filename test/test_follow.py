"""A robot following a plan advances along it by the distance it drives."""

import numpy as np
import pytest

from sepso_sim.follow import advance_along, driven_along, remaining_after

L_PATH = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])


@pytest.mark.parametrize(
    "distance, expected",
    [(0.0, (0.0, 0.0)), (0.5, (0.5, 0.0)), (1.0, (1.0, 0.0)), (2.0, (1.0, 1.0)), (3.0, (1.0, 2.0)), (9.0, (1.0, 2.0))],
)
def test_advance_along_an_l_shaped_path(distance, expected):
    np.testing.assert_allclose(advance_along(L_PATH, distance), expected)


def test_the_driven_part_keeps_the_corner_and_meets_what_remains():
    driven, ahead = driven_along(L_PATH, 2.0), remaining_after(L_PATH, 2.0)
    np.testing.assert_allclose(driven, [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])  # the corner, not the shortcut
    np.testing.assert_allclose(ahead, [[1.0, 1.0], [1.0, 2.0]])
    np.testing.assert_allclose(np.linalg.norm(np.diff(driven, axis=0), axis=1).sum(), 2.0)
    np.testing.assert_allclose(driven_along(L_PATH, 0.5), [[0.0, 0.0], [0.5, 0.0]])


def test_repeated_points_do_not_stop_the_robot():
    path = np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]])
    np.testing.assert_allclose(advance_along(path, 1.5), (1.5, 0.0))


def test_single_point_path_stays_put():
    np.testing.assert_allclose(advance_along(np.array([[3.0, 4.0]]), 1.0), (3.0, 4.0))


def test_random_velocity_changes_are_seeded_and_keep_static_obstacles_still():
    from sepso_sim import scenario
    from sepso_sim.dynamic_scene import DynamicScene

    def run(seed):
        sim = DynamicScene(scenario.load("paper"), velocity_change_rate=0.5, seed=seed)
        for _ in range(40):
            sim.step()
        return sim.obstacles()

    a, b, c = run(1), run(1), run(2)
    assert a == b and a != c
    paper = scenario.load("paper")
    for before, after in zip(paper.obstacles, a):
        if before.static:
            assert after.polygon == before.polygon
        else:
            assert np.hypot(*after.velocity) <= 0.05 * np.sqrt(2) + 1e-12
    constant = DynamicScene(paper)
    for _ in range(40):
        constant.step()
    assert [o.velocity for o in constant.obstacles()] != [o.velocity for o in a]


def test_what_remains_starts_at_the_robot_and_keeps_the_points_ahead():
    np.testing.assert_allclose(remaining_after(L_PATH, 0.5), [(0.5, 0.0), (1.0, 0.0), (1.0, 2.0)])
    np.testing.assert_allclose(remaining_after(L_PATH, 2.0), [(1.0, 1.0), (1.0, 2.0)])
    np.testing.assert_allclose(remaining_after(L_PATH, 9.0), [(1.0, 2.0)])
