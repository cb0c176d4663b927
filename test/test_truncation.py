"""AT's spread on the host: the same float64 value as ``np.std``, so the stop iteration does not move."""

from collections import deque

import numpy as np
import pytest

from sepso_planner.engine.truncation import population_std


@pytest.mark.parametrize("n", [1, 2, 7, 8, 9, 16, 20, 23, 128, 129, 300])
def test_the_spread_equals_numpys_bit_for_bit(n):
    rng = np.random.default_rng(n)
    for _ in range(300):  # fitness-like values: an offset and noise of every scale
        values = (rng.uniform(-10, 10) + rng.random(n) * 10 ** rng.uniform(-9, 3)).tolist()
        assert population_std(values) == np.std(values)


def test_a_window_of_equal_values_has_no_spread():
    window = deque([4.25] * 20, maxlen=20)
    assert population_std(window) == 0.0 == np.std(window)
