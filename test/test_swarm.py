"""The tensor swarm (DTPSO) does what the paper's per-particle DPPSO equations say."""

import math

import numpy as np
import pytest
import torch

from sepso_planner.engine import dppso, swarm
from sepso_planner.engine.hyperparams import HyperParams
from sepso_planner.engine.path_problem import PathTensors
from sepso_planner.engine.planner import FreeBest, tensor_iteration
from sepso_planner.engine.scene import Bounds, Obstacle, Scene

D, G, N = 4, 3, 5
LOWER = torch.tensor([0.0, -1.0, 0.0, -2.0])
UPPER = torch.tensor([4.0, 3.0, 2.0, 2.0])
HYPER = HyperParams(
    [
        [2.0, 1.0, 1.0, 0.4, 0.2, 0.2],
        [1.0, 1.0, 2.0, 0.7, 0.3, 0.1],
        [1.5, 2.0, 0.5, 0.9, 0.4, 0.6],
    ]
)


def uniform(gen, *shape):
    return torch.rand(shape, generator=gen)


def random_state(seed, d=D, g=G, n=N, lower=LOWER, upper=UPPER, rounds=2):
    """A swarm with random positions and velocities whose bests come from ``rounds`` random fitnesses."""
    gen = torch.Generator().manual_seed(seed)
    span = (upper - lower)[:, None, None]
    state = swarm.init_state(lower[:, None, None] + span * uniform(gen, d, g, n), span * (uniform(gen, d, g, n) - 0.5))
    for _ in range(rounds):
        state = swarm.update_bests(state, uniform(gen, g, n))
        state = state._replace(x=lower[:, None, None] + span * uniform(gen, d, g, n))
    return state, gen


def move_both(state, params, w, r, lower=LOWER, upper=UPPER):
    """One ``swarm.move`` and one ``dppso.move_per_particle`` from the same inputs."""
    moved = swarm.move(state, params, w, r, lower, upper)
    x, v = dppso.move_per_particle(
        state.x.numpy(), state.v.numpy(), state.pbest_x.numpy(), state.gbest_x.numpy(), state.tbest_x.numpy(),
        params.c[:, 0, :, 0].numpy(), w[0, :, 0].numpy(), r[:, 0].numpy(), params.v_max[:, :, 0].numpy(),
        lower.numpy(), upper.numpy(),
    )
    return moved, x, v


def test_tensor_move_equals_the_per_particle_equations():
    state, gen = random_state(0)
    params = swarm.group_params(HYPER, LOWER, UPPER)
    w, r = swarm.inertia(params, 3, 10), uniform(gen, 3, 1, G, N)
    moved, x, v = move_both(state, params, w, r)
    np.testing.assert_allclose(moved.v.numpy(), v, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(moved.x.numpy(), x, rtol=1e-5, atol=1e-6)
    assert (np.abs(v) == params.v_max.numpy()).any()  # the case exercises velocity clipping too


def unbounded(params):
    return params._replace(v_max=torch.full_like(params.v_max, math.inf))


def test_inertia_alone_scales_the_velocity():
    state, gen = random_state(1)
    params = unbounded(swarm.group_params(HYPER, LOWER, UPPER))._replace(c=torch.zeros(3, 1, G, 1))
    w = torch.tensor([0.9, 0.5, 0.1]).view(1, G, 1)
    big = torch.full((D,), 1e6)
    moved, x, v = move_both(state, params, w, uniform(gen, 3, 1, G, N), -big, big)
    torch.testing.assert_close(moved.v, w * state.v)
    torch.testing.assert_close(moved.x, state.x + w * state.v)
    np.testing.assert_allclose(v, (w * state.v).numpy(), rtol=1e-6)


def test_velocity_is_clipped_to_v_limit_times_the_range():
    state, gen = random_state(2)
    state = state._replace(v=1e3 * (uniform(gen, D, G, N) - 0.5))  # far faster than any limit
    params = swarm.group_params(HYPER, LOWER, UPPER)
    moved = swarm.move(state, params, swarm.inertia(params, 0, 10), uniform(gen, 3, 1, G, N), LOWER, UPPER)
    v_max = torch.tensor(HYPER.column("v_limit"), dtype=torch.float32)[None, :, None] * (UPPER - LOWER)[:, None, None]
    torch.testing.assert_close(moved.v.abs(), v_max.expand(D, G, N))


def test_positions_stay_in_the_box():
    state, gen = random_state(3)
    state = state._replace(v=1e3 * (uniform(gen, D, G, N) - 0.5))
    params = unbounded(swarm.group_params(HYPER, LOWER, UPPER))
    moved = swarm.move(state, params, swarm.inertia(params, 0, 10), uniform(gen, 3, 1, G, N), LOWER, UPPER)
    lo, hi = LOWER[:, None, None], UPPER[:, None, None]
    assert ((moved.x >= lo) & (moved.x <= hi)).all()
    assert ((moved.x == lo) | (moved.x == hi)).all()  # every particle overshot, so every one sits on a face


def test_inertia_decays_linearly_from_w_init_to_w_end():
    params = swarm.group_params(HYPER, LOWER, UPPER)
    budget = 30
    w = torch.stack([swarm.inertia(params, k, budget).view(G) for k in range(budget + 1)])  # (T + 1, G)
    torch.testing.assert_close(w[0], torch.tensor(HYPER.column("w_init"), dtype=torch.float32))
    torch.testing.assert_close(w[-1], torch.tensor(HYPER.column("w_end"), dtype=torch.float32))
    steps = w[1:] - w[:-1]
    expected = torch.tensor((HYPER.column("w_end") - HYPER.column("w_init")) / budget, dtype=torch.float32)
    torch.testing.assert_close(steps, expected.expand_as(steps))


def test_update_bests_keeps_personal_bests_and_picks_group_and_team_bests():
    gen = torch.Generator().manual_seed(4)
    state = swarm.init_state(uniform(gen, D, G, N), torch.zeros(D, G, N))
    history_f, history_x = [], []
    for _ in range(6):
        fitness = uniform(gen, G, N)
        previous = state.pbest_f
        state = swarm.update_bests(state, fitness)
        history_f.append(fitness.numpy())
        history_x.append(state.x.numpy())
        assert (state.pbest_f <= previous).all()  # personal bests never get worse
        state = state._replace(x=uniform(gen, D, G, N))

    f, xs = np.stack(history_f), np.stack(history_x)  # (K, G, N), (K, D, G, N)
    np.testing.assert_array_equal(state.pbest_f.numpy(), f.min(axis=0))
    when = f.argmin(axis=0)  # (G, N) iteration of each personal best
    g_idx, n_idx = np.meshgrid(np.arange(G), np.arange(N), indexing="ij")
    np.testing.assert_array_equal(state.pbest_x.numpy(), xs[when, :, g_idx, n_idx].transpose(2, 0, 1))

    pbest_f, pbest_x = state.pbest_f.numpy(), state.pbest_x.numpy()
    best_n = pbest_f.argmin(axis=1)  # (G,)
    np.testing.assert_array_equal(state.gbest_f.numpy(), pbest_f.min(axis=1))
    np.testing.assert_array_equal(state.gbest_x.numpy()[:, :, 0], pbest_x[:, np.arange(G), best_n])
    flat = int(pbest_f.argmin())
    assert int(state.tbest_index) == flat
    assert float(state.tbest_f) == pbest_f.min()
    np.testing.assert_array_equal(state.tbest_x.numpy()[:, 0, 0], pbest_x[:, flat // N, flat % N])


# -- a whole iteration on a tiny path problem ----------------------------------


def tiny_problem():
    wall = Obstacle("wall", ((1.8, 0.8), (2.2, 0.8), (2.2, 3.2), (1.8, 3.2)))
    ell = Obstacle("ell", ((0.5, 3.0), (1.5, 3.0), (1.5, 3.3), (0.8, 3.3), (0.8, 3.8), (0.5, 3.8)))
    scene = Scene((wall, ell), Bounds(0.0, 0.0, 4.0, 4.0), 0.05)
    t = scene.to_tensors(16, "cpu")
    problem = PathTensors(torch.tensor([0.5, 2.0]), torch.tensor([3.5, 2.0]), t.edges)
    return scene, problem


@pytest.mark.parametrize("warm_iterations", [0, 3])
def test_per_particle_iteration_equals_the_tensor_iteration(warm_iterations):
    scene, problem = tiny_problem()
    dims = 6  # three waypoints
    lower, upper = torch.zeros(dims), torch.full((dims,), 4.0)
    params = swarm.group_params(HYPER, lower, upper)
    gen = torch.Generator().manual_seed(5)
    state = swarm.init_state(4.0 * uniform(gen, dims, G, N), params.v_max * (uniform(gen, dims, G, N) - 0.5))
    best = FreeBest(state.x[:, 0, 0], torch.tensor(math.inf))

    def inputs(k):
        return problem, params, swarm.inertia(params, k, 10), uniform(gen, 3, 1, G, N), lower, upper, 0.30, 4.0, 0.05

    for k in range(warm_iterations):  # start from a swarm that already has bests
        state, best = tensor_iteration(state, best, *inputs(k))
    step = inputs(warm_iterations)
    tensor_state, tensor_best = tensor_iteration(state, best, *step)
    particle_state, particle_best = dppso.per_particle_iteration(state, best, *step)

    for name, expected, got in zip(tensor_state._fields, tensor_state, particle_state):
        assert got.shape == expected.shape and got.dtype == expected.dtype, name
        torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-5, msg=name)
    for expected, got in zip(tensor_best, particle_best):
        assert got.shape == expected.shape and got.dtype == expected.dtype
        torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-5)
