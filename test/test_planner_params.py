"""The planner node's parameter table maps onto the engine and refuses bad values with the engine's reason."""

import pytest

from sepso_planner.nodes import planner_params

DEFAULTS = {spec.name: spec.default for spec in planner_params.PARAMS}


def test_the_defaults_configure_the_paper_planner_without_prediction():
    cfg = planner_params.engine_config(DEFAULTS)
    assert (cfg.groups, cfg.particles, cfg.waypoints) == (8, 170, 8)
    assert not cfg.predicts


def test_prediction_parameters_reach_the_engine_and_rebuild_it():
    cfg = planner_params.engine_config({**DEFAULTS, "prediction_horizon_s": 4.0, "robot_speed": 0.5})
    assert cfg.predicts and cfg.prediction_horizon_s == 4.0 and cfg.robot_speed == 0.5
    assert {"prediction_horizon_s", "prediction_weight", "robot_speed", "prediction_spread"} <= planner_params.REBUILD


@pytest.mark.parametrize("name, value", [("robot_speed", 0.0), ("prediction_horizon_s", -1.0), ("prediction_spread", -0.1)])
def test_bad_prediction_values_are_refused_with_a_reason(name, value):
    with pytest.raises(ValueError, match=name):
        planner_params.validate({**DEFAULTS, name: value})


def test_the_time_budget_reaches_the_engine_without_a_rebuild_and_is_bounded():
    assert planner_params.engine_config({**DEFAULTS, "time_budget_s": 0.05}).time_budget_s == 0.05
    assert "time_budget_s" not in planner_params.REBUILD
    with pytest.raises(ValueError, match="time_budget_s"):
        planner_params.validate({**DEFAULTS, "time_budget_s": -0.01})
