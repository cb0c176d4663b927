"""A robot following a plan advances along it by the distance it drives."""

import numpy as np
import pytest

from sepso_sim.follow import advance_along

L_PATH = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])


@pytest.mark.parametrize(
    "distance, expected",
    [(0.0, (0.0, 0.0)), (0.5, (0.5, 0.0)), (1.0, (1.0, 0.0)), (2.0, (1.0, 1.0)), (3.0, (1.0, 2.0)), (9.0, (1.0, 2.0))],
)
def test_advance_along_an_l_shaped_path(distance, expected):
    np.testing.assert_allclose(advance_along(L_PATH, distance), expected)


def test_repeated_points_do_not_stop_the_robot():
    path = np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]])
    np.testing.assert_allclose(advance_along(path, 1.5), (1.5, 0.0))


def test_single_point_path_stays_put():
    np.testing.assert_allclose(advance_along(np.array([[3.0, 4.0]]), 1.0), (3.0, 4.0))
