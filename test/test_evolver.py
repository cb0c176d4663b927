"""The evolver's engine: batched lower swarms equal lone runs, the upper swarm improves, episodes match the planner."""

import math

import numpy as np
import pytest
import torch

from sepso_planner.engine import hyperparams, swarm
from sepso_planner.engine.config import MAP_WAYPOINTS, ROBOT_RADIUS_M, PlannerConfig
from sepso_planner.engine.hyperparams import HyperParams
from sepso_planner.engine.planner import Planner
from sepso_sim.frames import stepped_frames
from sepso_sim import scenario as scenario_io
from sepso_planner.evolver import lower, problems
from sepso_planner.evolver.backends import LocalBackend
from sepso_planner.evolver.chunks import Evaluator
from sepso_planner.evolver.objectives import EpisodeObjective, LFVObjective
from sepso_planner.evolver.upper import SEARCH_BOUNDS, UpperSwarm, search_box
from sepso_planner.evolver.workflow import Workflow, generator

@pytest.fixture(autouse=True, scope="module")
def one_thread():
    """Small tensors: torch's thread pool only adds wake-up latency on a shared 2-core machine."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


PAPER_DTPSO = hyperparams.load(hyperparams.shipped("paper_dtpso")).table
PAPER_PATH = hyperparams.load(hyperparams.shipped("paper_sepso_path")).table


def random_tables(seed, h, g):
    lo, hi = (t.numpy().reshape(g, 6) for t in search_box(g))
    return np.random.default_rng(seed).uniform(lo, hi, size=(h, g, 6))


def lone_engine_run(problem, table, k, repeats, iterations, n, seed):
    """Candidate ``table`` ``(G, 6)``, repeat k, run with the engine's own swarm on the matching draws."""
    gen = torch.Generator().manual_seed(seed)
    g, d = table.shape[0], problem.lower.shape[0]
    lo, hi = problem.lower, problem.upper
    params = swarm.group_params(HyperParams(table), lo, hi)
    x = lo[:, None, None] + (hi - lo)[:, None, None] * torch.rand((d, repeats, g, n), generator=gen)[:, k]
    v = (2 * torch.rand((d, repeats, g, n), generator=gen)[:, k] - 1) * params.v_max * 0.5
    state = swarm.init_state(x, v)
    for it in range(iterations):
        r = torch.rand((3, 1, repeats, g, n), generator=gen)[:, :, k]
        state = swarm.update_bests(state, problem.evaluate(state.x))
        state = swarm.move(state, params, swarm.inertia(params, it, iterations), r, lo, hi)
    return state


def test_batched_lower_swarm_equals_lone_engine_runs_on_the_same_draws():
    problem = problems.benchmark("rastrigin", dims=5)
    tables, repeats, iterations, n = random_tables(1, 3, 4), 2, 12, 6
    batched = lower.run(problem, tables, repeats, iterations, n, torch.Generator().manual_seed(7))  # (H, K)
    assert batched.shape == (3, repeats)
    for h in range(3):
        alone = lower.run(problem, tables[h:h + 1], repeats, iterations, n, torch.Generator().manual_seed(7))
        torch.testing.assert_close(alone[0], batched[h])
        for k in range(repeats):
            engine = lone_engine_run(problem, tables[h], k, repeats, iterations, n, 7)
            torch.testing.assert_close(engine.tbest_f, batched[h, k])


def test_each_member_keeps_its_own_team_best():
    x = torch.zeros(1, 4, 2)  # (D, B·G, N): two members of two groups
    state = lower.init_members(x, torch.zeros_like(x), members=2)
    fitness = torch.tensor([[5.0, 4.0], [3.0, 9.0], [1.0, 8.0], [7.0, 2.0]])
    state = lower.update_bests(state._replace(x=torch.arange(8.0).view(1, 4, 2)), fitness, members=2)
    assert state.tbest_f.tolist() == [3.0, 1.0]
    assert state.tbest_index.tolist() == [2, 0]  # g·N + n inside each member
    assert state.tbest_x[0, :, 0].tolist() == [2.0, 2.0, 4.0, 4.0]


def test_particle_major_fold_keeps_the_engine_bests_ties_included():
    gen = torch.Generator().manual_seed(3)
    d, members, g, n = 3, 2, 3, 4
    x = torch.rand(d, members * g, n, generator=gen)  # (D, B·G, N)
    grouped = lower.init_members(x, torch.zeros_like(x), members)
    lanes = lower.init_lanes(x.permute(2, 0, 1).contiguous(), torch.zeros(n, d, members * g), members)
    for _ in range(3):
        fitness = torch.randint(0, 3, (members * g, n), generator=gen).float()  # many ties
        grouped = lower.update_bests(grouped, fitness, members)
        lanes = lower.fold_lanes(lanes, fitness.T.contiguous(), members)
        x = torch.rand(d, members * g, n, generator=gen)
        grouped, lanes = grouped._replace(x=x), lanes._replace(x=x.permute(2, 0, 1).contiguous())
    assert torch.equal(lanes.pbest_x, grouped.pbest_x.permute(2, 0, 1))
    assert torch.equal(lanes.gbest_x[0], grouped.gbest_x[:, :, 0])
    assert torch.equal(lanes.tbest_x[0], grouped.tbest_x[:, :, 0])
    assert torch.equal(lanes.tbest_index, grouped.tbest_index)
    assert torch.equal(lanes.tbest_f, grouped.tbest_f)


def test_benchmark_functions_are_zero_at_their_minimum():
    for name, fn in problems.FUNCTIONS.items():
        best = torch.ones(30, 1, 1) if name == "rosenbrock" else torch.zeros(30, 1, 1)
        assert float(fn(best)) == pytest.approx(0.0, abs=1e-6), name
        assert float(fn(best + 0.5)) > 0, name


def test_upper_candidates_stay_in_the_search_box_and_start_from_the_given_table():
    upper = UpperSwarm(8, 3, 5, torch.Generator().manual_seed(0), start=PAPER_DTPSO)
    tables = upper.ask()
    assert tables.shape == (24, 8, 6)
    np.testing.assert_allclose(tables[0], PAPER_DTPSO)
    upper.tell(np.arange(24.0), torch.Generator().manual_seed(1))
    moved = upper.ask()
    for i, (lo, hi) in enumerate(SEARCH_BOUNDS.values()):
        assert (moved[:, :, i] >= lo).all() and (moved[:, :, i] <= hi).all()
    table, score = upper.best()
    np.testing.assert_allclose(table, PAPER_DTPSO)
    assert score == 0.0


def test_evolver_improves_the_sphere_score_within_a_few_evolutions():
    objective = LFVObjective(problems.benchmark("sphere", dims=10), particles=5, iterations=60)
    upper = UpperSwarm(8, 2, 6, generator(42, 0, 2))
    workflow = Workflow(upper, Evaluator((objective,), ("sphere",), LocalBackend(), chunks=3), seed=42)
    records = [workflow.step() for _ in range(6)]
    assert records[-1].best_score < 0.5 * records[0].best_score
    assert all(a.best_score >= b.best_score for a, b in zip(records, records[1:]))
    assert records[0].evaluations == 16 * 8 * 5 * 60
    table, score = workflow.select(repeats=3)
    assert any(np.array_equal(table, t) for t in upper.personal_bests()) and np.isfinite(score)


@pytest.fixture(scope="module")
def small_path_config():
    return PlannerConfig(particles=24, max_iterations=20, compile=False, device="cpu", seed=3)


@pytest.fixture(scope="module")
def three_frames(small_path_config):
    return tuple(problems.scenario_frames("paper", 3, small_path_config, "cpu"))


@pytest.mark.parametrize("name, waypoints, radius, step", [("paper", 8, 0.0, 1), ("warehouse", MAP_WAYPOINTS, ROBOT_RADIUS_M, 10)])
def test_one_member_episode_plans_like_the_planner(small_path_config, name, waypoints, radius, step):
    """On a map too: the episode's first frame starts from the planner's grid route (measured, not asserted
    here: from the straight line alone this episode found no free path in 20 iterations)."""
    from sepso_planner.evolver import episode

    config = small_path_config.with_changes(waypoints=waypoints)
    frames = problems.scenario_frames(name, 3, config, "cpu", step=step, robot_radius=radius)
    results = episode.run_episode(frames, PAPER_PATH[None], 1, config, torch.Generator().manual_seed(config.seed))
    planner = Planner(config, HyperParams(PAPER_PATH))
    for (scene, start, goal), mine in zip(stepped_frames(scenario_io.load(name), 3, radius, step=step), results):
        theirs = planner.plan(scene, start, goal)
        assert mine.iterations[0] == theirs.iterations
        assert bool(mine.free[0]) and theirs.collision_free
        assert mine.length[0] == pytest.approx(theirs.length, abs=1e-4)


def test_a_map_episode_routes_the_members_whose_last_answer_is_blocked_or_whose_goal_jumped(small_path_config):
    from sepso_planner.evolver import episode

    config = small_path_config.with_changes(waypoints=MAP_WAYPOINTS)
    frame = problems.scenario_frames("warehouse", 1, config, "cpu", robot_radius=ROBOT_RADIUS_M)[0]
    fresh = torch.as_tensor(frame.fresh_prior.T.reshape(-1), dtype=torch.float32)  # (D,) the frame's route
    straight = episode.straight_prior(frame, MAP_WAYPOINTS, 1)[:, 0]  # through the racks
    prior = torch.stack([fresh, straight], dim=1)  # (D, 2): member 0 free, member 1 blocked
    centre, routed = episode.pi_prior(frame, prior, frame.tensors.goal, config, 2)
    assert routed.tolist() == [False, True]
    torch.testing.assert_close(centre, torch.stack([fresh, fresh], dim=1))
    _, routed = episode.pi_prior(frame, prior, frame.tensors.goal + 1.0, config, 2)  # the goal jumped 1.4 m
    assert routed.tolist() == [True, True]
    centre, routed = episode.pi_prior(frame, None, None, config, 2)  # the first frame
    assert routed.tolist() == [True, True] and torch.equal(centre, torch.stack([fresh, fresh], dim=1))
    batch = lower.Batch(1, 2, config.groups, config.particles)
    params = lower.member_params(PAPER_PATH[None], 2, frame.lower, frame.upper)
    x, _ = episode.initial_swarm(torch.Generator().manual_seed(0), batch, params, frame, prior,
                                 config, torch.tensor([False, True]))
    g = config.groups
    torch.testing.assert_close(x[:, g + 1, 0], straight)  # the routed member keeps the straight line beside
    assert not torch.equal(x[:, 1, 0], straight)


def test_episode_scores_are_finite_and_punish_a_set_that_never_finds_a_free_path(small_path_config, three_frames):
    frozen = np.tile([[0.0, 0.0, 0.0, 0.0, 0.0, 0.001]], (8, 1))  # particles never move
    objective = EpisodeObjective(three_frames, small_path_config.with_changes(use_pi=False), repeats=1)
    scores, per_frame = objective.evaluate_detailed(np.stack([PAPER_PATH, frozen]), torch.Generator().manual_seed(0))
    assert np.isfinite(scores.scores).all() and scores.evaluations > 0
    assert per_frame["free"][:, 0].all() and not per_frame["free"][:, 1].any()
    assert scores.scores[1] > scores.scores[0] + 3 * objective.no_path_penalty / 4
    assert per_frame["iterations"][:, 1, 0].tolist() == [small_path_config.iteration_budget] * 3


def test_frame_step_keeps_every_nth_frame(small_path_config):
    every = problems.scenario_frames("paper", 5, small_path_config, "cpu")
    stepped = problems.scenario_frames("paper", 3, small_path_config, "cpu", step=2)
    for a, b in zip(stepped, every[::2]):
        torch.testing.assert_close(a.tensors.start, b.tensors.start)
        torch.testing.assert_close(a.tensors.edges.c, b.tensors.edges.c)


def test_geometric_mean_floors_runs_that_underflowed_at_the_optimum():
    from sepso_planner.evolver.objectives import GEOMEAN_FLOOR, geomean

    lfv = torch.tensor([[0.0, 1e4, 1e4, 1e4], [1e-2, 1e-2, 1e-2, 1e-2]], dtype=torch.float64)
    scores = geomean(lfv, dim=1)
    assert scores[1] < scores[0]  # one lucky 0 does not beat four good runs
    assert float(geomean(torch.zeros(3), dim=0)) == pytest.approx(GEOMEAN_FLOOR)
    objective = LFVObjective(problems.benchmark("sphere", dims=2), particles=2, iterations=2, repeats=2,
                             aggregate="geomean")
    two_calls = objective.combine(np.array([[geomean(lfv[1, :2], 0)], [geomean(lfv[1, 2:], 0)]]))
    assert two_calls[0] == pytest.approx(float(scores[1]))  # as if all four repeats ran in one call
