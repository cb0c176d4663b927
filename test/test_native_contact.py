"""The native contact kernel counts exactly what the tensor expression counts, skipping only what cannot touch.

Every case compares the two on the same tensors: scenario scenes with discs
and a robot radius, paths that graze vertices and run along edges, rows that
form no polygon, path counts that are not a multiple of the kernel's eight
lanes, and padding.  Then the planner's compiled step, which runs the kernel,
against the uncompiled expression, and the switch that turns the kernel off.
"""

import os
import subprocess
import sys

import pytest
import torch

from sepso_planner.engine import native_contact
from sepso_planner.engine.exported import ExportOnFirstCall
from sepso_planner.engine import geometry
from sepso_planner.engine.geometry import CONTACT_TOLERANCE, Edges, contact_count_expression, contact_count_lanes
from sepso_planner.engine.scene import Bounds, Disc, Obstacle, Scene
from sepso_sim import scenario as scenario_io
from sepso_sim.frames import stepped_frames

pytestmark = pytest.mark.skipif(not native_contact.AVAILABLE, reason="no C compiler: the kernel is not built")


def native(px, py, edges: Edges, radius: float) -> torch.Tensor:
    return native_contact.contact_count(px, py, edges.c, edges.d, edges.reach, edges.valid,
                                        torch.tensor(radius), CONTACT_TOLERANCE)


def swarm_paths(start, goal, paths: int, points: int, spread: float, seed: int):
    """``paths`` noisy polylines ``(P, B)`` from ``start`` to ``goal``, as a swarm around a prior looks."""
    g = torch.Generator().manual_seed(seed)
    frac = torch.linspace(0.0, 1.0, points)[:, None, None]
    s, e = torch.tensor(start, dtype=torch.float32), torch.tensor(goal, dtype=torch.float32)
    pts = s + frac * (e - s) + spread * torch.randn(points, paths, 2, generator=g)
    pts[0], pts[-1] = s, e
    return pts[..., 0].contiguous(), pts[..., 1].contiguous()


@pytest.mark.parametrize("name, capacity", [("paper", 32), ("crowded", 256), ("nonconvex", 64)])
@pytest.mark.parametrize("radius", [0.0, 0.05])
def test_counts_equal_the_expression_on_scenario_frames(name, capacity, radius):
    scene, start, goal = stepped_frames(scenario_io.load(name), 3)[2]
    edges = scene.to_tensors(capacity, "cpu").edges
    for seed, spread in enumerate((0.05, 0.3, 1.0)):
        px, py = swarm_paths(start, goal, 1003, 10, spread, seed)  # 1003: a partial group of lanes at the end
        expected = contact_count_expression(px, py, edges, radius)
        assert len(expected.unique()) > 2  # paths that meet the rows to different degrees
        assert torch.equal(native(px, py, edges, radius), expected)


@pytest.mark.parametrize("threads", [2, 3, 8])
def test_counts_do_not_depend_on_the_thread_count(threads):
    """The kernel shares its groups of eight paths among torch's threads; each count is still its own."""
    scene, start, goal = stepped_frames(scenario_io.load("crowded"), 2)[1]
    edges = scene.to_tensors(256, "cpu").edges
    px, py = swarm_paths(start, goal, 4099, 10, 0.5, seed=7)  # 512 groups of eight and three paths left over
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(threads)
        shared = native(px, py, edges, 0.05)
    finally:
        torch.set_num_threads(before)
    assert torch.equal(shared, contact_count_expression(px, py, edges, 0.05))


@pytest.mark.parametrize("predicted", [False, True])
def test_a_path_counts_the_same_whichever_paths_share_its_call(predicted):
    """The kernel packs the segments that meet an obstacle from any groups of eight; a count stays the path's own.

    The same paths in another order, and a few of them alone (a call of one path), count as in the full call.
    """
    scene, start, goal = stepped_frames(scenario_io.load("crowded"), 3)[2]
    tensors = scene.to_tensors(256, "cpu", moving_only=predicted)
    px, py = swarm_paths(start, goal, 515, 10, 0.4, seed=11)
    if predicted:
        t = geometry.arrival_times(px, py, 0.3).clamp_max(4.0)  # the times as the prediction clamps them
        count = lambda x, y, tt: native_contact.predicted_contact_count(  # noqa: E731
            x, y, tt, tensors.edges.c, tensors.edges.d, tensors.edges.reach, tensors.edges.valid, tensors.edge_v,
            torch.tensor(0.05), torch.tensor(0.02), torch.tensor(4.0), torch.tensor(1.5), CONTACT_TOLERANCE)
    else:
        t = torch.zeros_like(px)
        count = lambda x, y, tt: native(x, y, tensors.edges, 0.05)  # noqa: E731
    together = count(px, py, t)
    assert len(together.unique()) > 2
    order = torch.randperm(px.shape[1], generator=torch.Generator().manual_seed(3))
    assert torch.equal(count(px[:, order].contiguous(), py[:, order].contiguous(), t[:, order].contiguous()),
                       together[order])
    for b in order[:24].tolist():
        assert torch.equal(count(px[:, b:b + 1].contiguous(), py[:, b:b + 1].contiguous(), t[:, b:b + 1].contiguous()),
                           together[b:b + 1])


def test_a_forked_child_counts_on_threads_of_its_own():
    """The kernel keeps its threads between calls; a child forked from a process that used them has none."""
    code = (
        "import os, torch; from sepso_planner.engine import native_contact as n;"
        "torch.set_num_threads(2); px = torch.rand(10, 4096); py = torch.rand(10, 4096);"
        "rows = (torch.tensor([[0.2, 0.2], [0.6, 0.2]]), torch.tensor([[0.6, 0.2], [0.2, 0.2]]),"
        " torch.zeros(2), torch.ones(2, dtype=torch.bool), torch.tensor(0.05), 1e-5);"
        "first = n.contact_count(px, py, *rows); pid = os.fork();"
        "same = pid != 0 or torch.equal(n.contact_count(px, py, *rows), first);"
        "os._exit(0 if same else 3) if pid == 0 else None;"
        "print(os.waitpid(pid, 0)[1] == 0, int(first.sum()) > 0)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.split() == ["True", "True"]


def test_discs_and_grazing_paths_count_as_the_expression_does():
    square = Obstacle("box", ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)))
    scene = Scene((square,), Bounds(-5, -5, 5, 5), discs=(Disc("person", (-1.0, 0.5), 0.3),))
    edges = scene.to_tensors(16, "cpu").edges
    # Through a vertex, along an edge, a waypoint on an edge, tangent to the disc, and just clear of both.
    ends = [((0.0, 0.0), (3.0, 3.0)), ((0.0, 1.0), (3.0, 1.0)), ((1.5, 0.0), (1.5, 1.0)), ((-2.0, 0.8), (0.0, 0.8)),
            ((0.0, 2.0 + 2e-5), (3.0, 2.0 + 2e-5)), ((-2.0, 0.8 + 1e-4), (0.0, 0.8 + 1e-4))]
    px = torch.tensor([[a[0] for a, _ in ends], [b[0] for _, b in ends]])
    py = torch.tensor([[a[1] for a, _ in ends], [b[1] for _, b in ends]])
    for radius in (0.0, 1e-5, 0.1):
        expected = contact_count_expression(px, py, edges, radius)
        assert torch.equal(native(px, py, edges, radius), expected), radius
    touching = contact_count_expression(px, py, edges, 0.0)
    assert (touching[:4] > 0).all() and (touching[4:] == 0).all()  # the cases are what they say


def test_rows_that_close_no_polygon_are_counted_row_by_row():
    """Open chains' winding terms need not cancel: the kernel must not skip them as a polygon's."""
    c = torch.tensor([[0.0, 0.0], [5.0, 5.0], [5.0, 6.0], [9.0, 9.0]])
    d = torch.tensor([[0.0, 1.0], [5.0, 6.0], [4.0, 6.0], [9.0, 9.0]])  # an edge, an open chain of two, padding
    edges = Edges(c, d, torch.tensor([True, True, True, False]), torch.zeros(4))
    px, py = swarm_paths((-3.0, 0.5), (-2.0, 5.5), 64, 6, 0.2, seed=3)  # left of every edge: winding terms only
    expected = contact_count_expression(px, py, edges, 0.0)
    assert (expected != 0).all()
    assert torch.equal(native(px, py, edges, 0.0), expected)


@pytest.mark.parametrize("radius, speed, horizon, spread, near", [(0.05, 0.3, 4.0, 0.02, 0.0), (0.0, 0.5, 2.0, 0.0, 0.0),
                                                                   (0.05, 0.8, 1.5, 0.05, 0.0), (0.05, 0.3, 4.0, 0.02, 1.5)])
def test_predicted_counts_equal_the_expression(monkeypatch, radius, speed, horizon, spread, near):
    """Each row's obstacle moving at its own velocity up to the horizon, the clearance growing, near contacts twice."""
    scene, start, goal = stepped_frames(scenario_io.load("crowded"), 3)[2]
    moving = scene.to_tensors(256, "cpu", moving_only=True)
    as_t = torch.tensor
    for seed, paths_spread in enumerate((0.05, 0.3)):
        px, py = swarm_paths(start, goal, 1003, 10, paths_spread, seed)
        args = (px, py, moving.edges, moving.edge_v, as_t(radius), as_t(speed), as_t(horizon), as_t(spread),
                as_t(near))
        monkeypatch.setattr(native_contact, "AVAILABLE", False)
        expected = geometry.predicted_contact_count_lanes(*args)
        monkeypatch.setattr(native_contact, "AVAILABLE", True)
        assert len(expected.unique()) > 2
        assert torch.equal(geometry.predicted_contact_count_lanes(*args), expected)


def test_the_compiled_count_runs_the_kernel_and_agrees():
    scene, start, goal = stepped_frames(scenario_io.load("crowded"), 1)[0]
    edges = scene.to_tensors(256, "cpu").edges
    px, py = swarm_paths(start, goal, 1360, 10, 0.3, seed=7)
    assert native_contact.applies(px, 256)
    compiled = ExportOnFirstCall(contact_count_lanes)
    assert torch.equal(compiled(px, py, edges, 0.05), contact_count_expression(px, py, edges, 0.05))


def test_small_compiled_calls_stay_with_the_fused_expression_and_eager_ones_take_the_kernel(monkeypatch):
    """A polish round's 300 three-point paths stay fused when compiled; eagerly (a plan's check of its
    start and goal) the kernel is cheaper than the expression at any size."""
    scene, start, goal = stepped_frames(scenario_io.load("paper"), 1)[0]
    edges = scene.to_tensors(32, "cpu").edges
    px, py = swarm_paths(start, goal, 300, 3, 0.5, seed=2)
    loaded, calls = native_contact.library(), []
    monkeypatch.setattr(native_contact, "_kernel", lambda: calls.append(1) or loaded)
    expected = contact_count_expression(px, py, edges, 0.0)
    assert torch.equal(ExportOnFirstCall(contact_count_lanes)(px, py, edges, 0.0), expected) and calls == []
    assert torch.equal(contact_count_lanes(px, py, edges, 0.0), expected) and calls == [1]
    assert not native_contact.applies(px.double(), 32)


def test_the_environment_switch_turns_the_kernel_off():
    code = ("from sepso_planner.engine import native_contact as n, geometry as g; import torch;"
            "print(n.AVAILABLE, n.applies(torch.zeros(10, 1360), 32))")
    env = dict(os.environ, **{native_contact.ENV_SWITCH: "0"})
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_a_function_compiled_with_the_kernel_says_why_it_cannot_run_without_it(monkeypatch):
    monkeypatch.setattr(native_contact, "library", lambda: None)
    px = torch.zeros(2, 8)
    edges = Edges(torch.zeros(1, 2), torch.ones(1, 2), torch.ones(1, dtype=torch.bool), torch.zeros(1))
    with pytest.raises(RuntimeError, match=native_contact.ENV_SWITCH):
        native(px, px, edges, 0.0)
