"""Movers that may turn before the next plan: the drive until then keeps clear of wherever they could be.

The staircase over the turn's cone is checked against a dense-sample oracle
(it never misses a meeting the cone allows, and over-reaches by at most a
third of the drive's growth), then the planner is checked to keep its first
stretch clear of a mover that could turn into it, which the prediction alone
does not see.
"""

import numpy as np
import pytest
import torch
from shapely.geometry import Point, Polygon

from sepso_planner.engine import hyperparams
from sepso_planner.engine.config import PlannerConfig
from sepso_planner.engine.geometry import (TURN_PIECES, arc_lengths, points_along, to_lanes,
                                           turn_contact_count_lanes)
from sepso_planner.engine.path_problem import TURN_WEIGHT, Prediction, predicted_contacts
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Bounds, Obstacle, Scene

BOUNDS = Bounds(0.0, 0.0, 4.0, 4.0)
SPEED = 0.3


def moving_rows(obstacles, radius=0.0):
    return Scene(tuple(obstacles), BOUNDS, radius).to_tensors(16, "cpu", torch.float64, moving_only=True)


def lanes(*paths):
    return to_lanes(torch.tensor(np.asarray(paths), dtype=torch.float64))


def turn_count(path, obstacles, radius=0.0, turn_speed=0.3, replan_s=0.5):
    px, py = lanes(path)
    return float(turn_contact_count_lanes(px, py, moving_rows(obstacles).edges, radius, SPEED, turn_speed,
                                          replan_s)[0])


def closest_margin(path, obstacle, turn_speed, replan_s, extra_s=0.0, samples=2000):
    """Min over the drive's first ``replan_s`` s of distance to ``obstacle`` now less ``turn_speed·(t + extra_s)``."""
    path = np.asarray(path, dtype=np.float64)
    ends = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    times = np.linspace(0.0, min(replan_s, ends[-1] / SPEED), samples)
    xs, ys = np.interp(times * SPEED, ends, path[:, 0]), np.interp(times * SPEED, ends, path[:, 1])
    poly = Polygon(obstacle.polygon)
    return min(Point(x, y).distance(poly) - turn_speed * (t + extra_s) for x, y, t in zip(xs, ys, times))


def test_points_along_a_path_are_at_their_arc_lengths_and_stop_at_its_end():
    px, py = lanes([(0.0, 0.0), (0.1, 0.0), (0.1, 0.0), (0.1, 0.3)])  # a corner after 0.1 m, a repeated point
    lengths = torch.tensor([[0.0], [0.05], [0.1], [0.25], [9.0]], dtype=torch.float64)
    x, y = points_along(px, py, arc_lengths(px, py), lengths)
    np.testing.assert_allclose(torch.stack([x[:, 0], y[:, 0]], 1), [[0.0, 0.0], [0.05, 0.0], [0.1, 0.0],
                                                                    [0.1, 0.15], [0.1, 0.3]], atol=1e-12)


def test_a_mover_beside_the_first_stretch_counts_only_if_it_could_turn_into_it_before_the_next_plan():
    beside = Obstacle("box", [(0.55, 2.06), (0.65, 2.06), (0.65, 2.2), (0.55, 2.2)], velocity=(0.0, 0.1))
    path = [(0.5, 2.0), (3.5, 2.0)]  # at x 0.55-0.65 between 0.17 and 0.5 s, 6 cm from it
    assert turn_count(path, [beside]) > 0  # by then it could be 5-15 cm from where it is now
    assert turn_count(path, [beside], turn_speed=0.1) == 0  # 1.7-5 cm: not enough
    assert turn_count(path, [beside], replan_s=0.1) == 0  # the next plan comes before the robot gets there
    further = Obstacle("box", [(1.0, 2.06), (1.1, 2.06), (1.1, 2.2), (1.0, 2.2)], velocity=(0.0, 0.1))
    assert turn_count(path, [further]) == 0  # beside the path after the next plan: the prediction's business


@pytest.mark.parametrize("seed", range(6))
def test_the_staircase_never_misses_a_meeting_the_turn_allows_and_overreaches_by_at_most_a_piece(seed):
    rng = np.random.default_rng(seed)
    turn_speed, replan_s = 0.3, 0.5
    for _ in range(12):
        c = rng.uniform(0.3, 0.9, 2)
        box = Obstacle("box", [tuple(c + d) for d in ((0, 0), (0.08, 0), (0.08, 0.08), (0, 0.08))], velocity=(0.1, 0.0))
        path = np.vstack([(0.5, 0.5), rng.uniform(0.3, 0.9, (2, 2)), (3.5, 3.5)])
        counted = turn_count(path, [box], turn_speed=turn_speed, replan_s=replan_s) > 0
        exact = closest_margin(path, box, turn_speed, replan_s)
        widest = closest_margin(path, box, turn_speed, replan_s, extra_s=replan_s / TURN_PIECES)
        if exact < -1e-3:
            assert counted, (seed, c, path)
        if widest > 1e-3:
            assert not counted, (seed, c, path)


def turn_planner(turn_speed: float) -> Planner:
    cfg = PlannerConfig(groups=8, particles=40, compile=False, seed=3, prediction_horizon_s=4.0, robot_speed=SPEED,
                        prediction_turn_speed=turn_speed, prediction_replan_s=0.5)
    return Planner(cfg, hyperparams.load(hyperparams.shipped("paper_sepso_path")))


def test_the_plan_keeps_its_first_stretch_clear_of_where_a_mover_could_turn():
    beside = Obstacle("box", [(0.55, 2.06), (0.75, 2.06), (0.75, 2.26), (0.55, 2.26)], velocity=(0.0, 0.1))
    scene = Scene((beside,), BOUNDS, 0.02)
    straight = turn_planner(0.0).plan(scene, (0.5, 2.0), (3.5, 2.0))
    assert straight.collision_free and straight.predicted_contacts == 0  # moving away: no predicted meeting
    assert closest_margin(straight.waypoints, beside, 0.3, 0.5) < 0.02  # but a turn now could meet it
    wary = turn_planner(0.3).plan(scene, (0.5, 2.0), (3.5, 2.0))
    assert wary.collision_free and wary.predicted_contacts == 0
    assert closest_margin(wary.waypoints, beside, 0.3, 0.5) > 0.02  # clear of the turn's reach, radius and all


def test_turn_contacts_weigh_in_q_p_only_when_the_turns_are_on():
    beside = Obstacle("box", [(0.55, 2.06), (0.65, 2.06), (0.65, 2.2), (0.55, 2.2)], velocity=(0.0, 0.1))
    rows = moving_rows([beside])
    px, py = lanes([(0.5, 2.0), (3.5, 2.0)])
    base = Prediction(rows.edges, rows.edge_v, speed=SPEED, horizon=4.0, weight=0.3)
    with_turns = base._replace(turn_speed=0.3, replan_s=0.5)
    turns = turn_contact_count_lanes(px, py, rows.edges, 0.0, SPEED, 0.3, 0.5)
    assert float(predicted_contacts(px, py, base, 0.0)[0]) == 0
    assert float(predicted_contacts(px, py, with_turns, 0.0)[0]) == TURN_WEIGHT * float(turns[0]) > 0


def test_turn_settings_are_validated_and_need_prediction():
    for name in ("prediction_turn_speed", "prediction_replan_s"):
        with pytest.raises(ValueError, match=name):
            PlannerConfig(**{name: -0.1})
    assert PlannerConfig(prediction_horizon_s=4.0, prediction_turn_speed=0.2, prediction_replan_s=0.5).turns
    assert not PlannerConfig(prediction_horizon_s=0.0, prediction_turn_speed=0.2, prediction_replan_s=0.5).turns
    assert not PlannerConfig(prediction_horizon_s=4.0, prediction_turn_speed=0.2).turns
