"""The planner node's parameter table maps onto the engine and refuses bad values with the engine's reason."""

import pytest

from sepso_planner.nodes import planner_params

DEFAULTS = {spec.name: spec.default for spec in planner_params.PARAMS}


def test_the_defaults_are_a_robots_and_paper_yaml_gives_the_papers():
    """Clearance and prediction as the closed-loop benchmark ran them; config/paper.yaml takes both away."""
    import yaml

    from sepso_planner.demo.processes import paper_parameters

    cfg = planner_params.engine_config(DEFAULTS)
    assert (cfg.groups, cfg.particles, cfg.waypoints) == (8, 170, 8)
    assert cfg.predicts and (cfg.prediction_horizon_s, cfg.prediction_spread, cfg.prediction_near_s) == (4.0, 0.05, 1.5)
    assert cfg.turns and (cfg.prediction_turn_speed, cfg.prediction_replan_s) == (0.1, 0.1)
    assert DEFAULTS["robot_radius"] == 0.08
    paper = {**DEFAULTS, **paper_parameters()}
    planner_params.validate(paper)
    assert not planner_params.engine_config(paper).predicts and paper["robot_radius"] == 0.0
    assert set(paper_parameters()) <= set(DEFAULTS)


def test_prediction_parameters_reach_the_engine_and_only_switching_it_on_or_off_rebuilds():
    off = {**DEFAULTS, "prediction_horizon_s": 0.0}
    on = {**DEFAULTS, "prediction_horizon_s": 4.0, "robot_speed": 0.5}
    cfg = planner_params.engine_config(on)
    assert cfg.predicts and cfg.prediction_horizon_s == 4.0 and cfg.robot_speed == 0.5
    assert planner_params.needs_rebuild(off, on) and planner_params.needs_rebuild(on, off)
    for name, value in [("prediction_horizon_s", 2.0), ("prediction_weight", 1.0), ("robot_speed", 0.2),
                        ("prediction_spread", 0.1), ("prediction_near_s", 0.5), ("prediction_turn_speed", 0.5),
                        ("prediction_replan_s", 0.2), ("alpha", 0.5), ("seed", 7),
                        ("hyperparams_file", "evolved_path"), ("torch_threads", 2)]:
        assert not planner_params.needs_rebuild(on, {**on, name: value}), name


def test_switching_the_turns_on_or_off_rebuilds_and_waits_for_it():
    for name in ("prediction_turn_speed", "prediction_replan_s"):
        off = {**DEFAULTS, name: 0.0}
        assert not planner_params.engine_config(off).turns
        assert planner_params.needs_rebuild(DEFAULTS, off) and planner_params.needs_rebuild(off, DEFAULTS)
    built = planner_params.engine_config({**DEFAULTS, "prediction_turn_speed": 0.0})
    cfg = planner_params.applied_config(built, {**DEFAULTS, "prediction_turn_speed": 0.3})
    assert not cfg.turns  # the built engine has no turn term: the new value waits for the rebuilt one
    no_prediction = {**DEFAULTS, "prediction_horizon_s": 0.0}
    assert not planner_params.needs_rebuild(no_prediction, {**no_prediction, "prediction_turn_speed": 0.0})


@pytest.mark.parametrize("name, value", [("particles", 20), ("waypoints", 6), ("refine_rounds", 2), ("robot_radius", 0.1),
                                         ("edge_capacities", [64]), ("compile", False)])
def test_what_is_compiled_into_the_engine_rebuilds_it(name, value):
    assert planner_params.needs_rebuild(DEFAULTS, {**DEFAULTS, name: value})


def test_an_engine_takes_new_values_but_keeps_what_it_was_compiled_with():
    built = planner_params.engine_config({**DEFAULTS, "prediction_horizon_s": 0.0}, 256)
    changed = {**DEFAULTS, "particles": 20, "alpha": 0.6, "prediction_horizon_s": 3.0, "delta": 0.2}
    cfg = planner_params.applied_config(built, changed)
    assert (cfg.particles, cfg.edge_capacity, cfg.predicts) == (170, 256, False)  # compiled: they wait for a rebuild
    assert (cfg.alpha, cfg.delta) == (0.6, 0.2)


@pytest.mark.parametrize("value", [[], [0], [32, 2**21]])
def test_bad_edge_capacities_are_refused(value):
    with pytest.raises(ValueError, match="edge_capacities"):
        planner_params.validate({**DEFAULTS, "edge_capacities": value})


@pytest.mark.parametrize("name, value", [("robot_speed", 0.0), ("prediction_horizon_s", -1.0), ("prediction_spread", -0.1),
                                         ("prediction_near_s", -0.5), ("prediction_turn_speed", -0.1),
                                         ("prediction_replan_s", 61.0)])
def test_bad_prediction_values_are_refused_with_a_reason(name, value):
    with pytest.raises(ValueError, match=name):
        planner_params.validate({**DEFAULTS, name: value})


def test_the_time_budget_reaches_the_engine_without_a_rebuild_and_is_bounded():
    assert planner_params.engine_config({**DEFAULTS, "time_budget_s": 0.05}).time_budget_s == 0.05
    assert "time_budget_s" not in planner_params.REBUILD
    with pytest.raises(ValueError, match="time_budget_s"):
        planner_params.validate({**DEFAULTS, "time_budget_s": -0.01})
