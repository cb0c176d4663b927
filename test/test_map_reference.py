"""The map benchmarks' reference is a lower bound of the optimum, and a close one."""

import numpy as np
import pytest

from sepso_planner.engine.grid_map import GridMap
from benchlib.map_reference import MapReference
from benchlib.visibility_graph import shortest_path

RADIUS = 0.08
BAR = [(0.9, 0.5), (1.1, 0.5), (1.1, 1.5), (0.9, 1.5)]  # the occupied cells below, as one exact rectangle


def bar_map() -> GridMap:
    """A 2 m square map at 5 cm with one wall of cells between x 0.9-1.1 and y 0.5-1.5."""
    values = np.zeros((40, 40), dtype=np.int8)  # (rows from the bottom, columns)
    values[10:30, 18:22] = 100
    return GridMap.from_values(values.reshape(-1), 40, 40, 0.05, (0.0, 0.0, 0.0))


def test_the_reference_is_below_the_exact_optimum_and_within_one_and_a_half_centimetres_of_it():
    reference = MapReference(bar_map(), RADIUS)
    lower = reference.shortest((0.4, 1.0), (1.6, 1.0))
    upper = shortest_path([BAR], (0.4, 1.0), (1.6, 1.0), RADIUS)  # circumscribed round corners: never shorter
    assert lower.length <= upper.length < lower.length + 0.015


def test_movers_lengthen_the_reference_and_an_enclosed_goal_has_none():
    reference = MapReference(bar_map(), RADIUS)
    free = reference.shortest((0.4, 1.0), (1.6, 1.0)).length
    over_the_top = reference.shortest((0.4, 1.0), (1.6, 1.0), discs=[((1.0, 0.3), 0.25)]).length  # the low way shut
    assert over_the_top >= free
    around = reference.shortest((0.4, 1.0), (1.6, 1.0), polygons=[[(0.5, 0.9), (0.6, 0.9), (0.6, 1.1), (0.5, 1.1)]])
    assert around.length > free
    assert reference.shortest((0.4, 1.0), (1.0, 1.0)) is None  # inside the wall


def test_a_tolerance_beyond_the_radius_is_refused():
    with pytest.raises(ValueError, match="tol"):
        MapReference(bar_map(), RADIUS, tol=RADIUS)
