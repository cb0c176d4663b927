"""Shipped and random scenarios: the promised sizes, a free start and goal, bouncing motion, clear errors.

Geometry is checked with shapely, independently of the engine's own tests.
"""

import copy
import math

import numpy as np
import pytest
import yaml
from shapely.geometry import Point, Polygon

from sepso_sim import scenario
from sepso_sim.dynamic_scene import DynamicScene
from sepso_sim.random_scene import random_scenario

# name: (least moving, least static, least and most map side in metres, top speed m/s)
SHIPPED = {
    "paper": (6, 2, 3.66, 3.66, 0.07),
    "crowded": (30, 0, 2.0, 6.0, 0.1),
    "nonconvex": (3, 4, 3.0, 10.0, 0.1),
    "large": (50, 40, 50.0, 200.0, 0.5),
}
STEPS = 200
CHECK_EVERY = 5  # frames; DynamicScene.obstacles() re-validates each polygon (~20 ms a frame for 'large')


def moving(s):
    return [o for o in s.obstacles if not o.static]


def polygons(s):
    return [Polygon(o.polygon) for o in s.obstacles]


def assert_frame_zero_is_clear(s):
    """No two obstacles overlap, start and goal lie outside every obstacle, polygons are valid."""
    shapes = polygons(s)
    assert all(p.is_valid and p.area > 0 for p in shapes)
    for i, p in enumerate(shapes):
        assert not p.intersects(Point(s.start.position)), f"start inside {s.obstacles[i].id}"
        assert not p.intersects(Point(s.goal.position)), f"goal inside {s.obstacles[i].id}"
        overlapping = [s.obstacles[j].id for j in range(i) if p.intersects(shapes[j])]
        assert not overlapping, f"{s.obstacles[i].id} overlaps {overlapping}"


def is_convex(p: Polygon) -> bool:
    return p.convex_hull.area - p.area < 1e-6 * p.area


# --- shipped scenarios -------------------------------------------------------


def test_every_shipped_scenario_is_listed_here():
    on_maps = {"depot", "warehouse"}  # test_map_scenarios.py checks these
    assert sorted(p.stem for p in scenario.SCENARIO_DIR.glob("*.yaml")) == sorted(set(SHIPPED) | on_maps)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenario_has_the_promised_counts_map_and_speeds(name):
    least_moving, least_static, least_side, most_side, top_speed = SHIPPED[name]
    s = scenario.load(name)
    assert s.name == name
    assert len(moving(s)) >= least_moving and len(s.obstacles) - len(moving(s)) >= least_static
    assert s.map.xmax - s.map.xmin == s.map.ymax - s.map.ymin
    assert least_side <= s.map.xmax - s.map.xmin <= most_side
    assert max(math.hypot(*o.velocity) for o in moving(s)) <= top_speed + 1e-9


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenario_is_clear_at_frame_zero(name):
    assert_frame_zero_is_clear(scenario.load(name))


def test_large_has_at_least_a_hundred_obstacles_on_fifty_metres():
    s = scenario.load("large")
    assert len(s.obstacles) >= 100 and s.map.xmax - s.map.xmin >= 50.0


def test_nonconvex_has_non_convex_static_obstacles_across_the_straight_line():
    s = scenario.load("nonconvex")
    static = [Polygon(o.polygon) for o in s.obstacles if o.static]
    assert sum(not is_convex(p) for p in static) >= 4
    u_trap = Polygon(next(o.polygon for o in s.obstacles if o.id == "u_trap"))
    assert u_trap.intersects(Polygon([s.start.position, s.goal.position, s.goal.position]).buffer(1e-6))


@pytest.mark.parametrize("name", SHIPPED)
def test_obstacles_bounce_and_stay_within_the_limits_for_200_steps(name):
    s = scenario.load(name)
    sim = DynamicScene(s)
    lo, hi = np.array(s.obstacle_limits.lower), np.array(s.obstacle_limits.upper)
    v0 = np.array([o.velocity for o in s.obstacles])  # (O, 2)
    slack = np.abs(v0) * s.frame_dt + 1e-9  # (O, 2): a vertex may cross by one step before it turns
    static = [o for o in s.obstacles if o.static]
    flipped = np.zeros(len(s.obstacles), dtype=bool)
    for _ in range(STEPS):
        sim.step()
        if sim.frame % CHECK_EVERY:
            continue
        now = sim.obstacles()
        for o, ds in zip(now, slack):
            xy = np.array(o.polygon)  # (V, 2)
            assert (xy >= lo - ds).all() and (xy <= hi + ds).all(), f"{o.id} left the limits at frame {sim.frame}"
        v = np.array([o.velocity for o in now])  # (O, 2)
        np.testing.assert_allclose(np.abs(v), np.abs(v0))  # bouncing flips a component, keeps the speed
        flipped |= (np.sign(v) != np.sign(v0)).any(axis=1)
    assert [o.polygon for o in now if o.static] == [o.polygon for o in static]
    assert flipped.sum() >= len(moving(s)) // 2, f"only {flipped.sum()} of {len(moving(s))} bounced"
    sim.planning_scene(robot_radius=0.05)  # still a valid engine scene


@pytest.mark.parametrize("name", SHIPPED)
def test_to_yaml_reads_back_the_same_scenario(name):
    s = scenario.load(name)
    assert scenario.parse(yaml.safe_load(scenario.to_yaml(s, "a comment")), "x.yaml") == s


# --- random scenarios --------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [dict(seed=0), dict(seed=1, n_moving=30, n_static=5, size_m=3.0, max_speed=0.05, coverage=0.3),
     dict(seed=2, n_moving=0, n_static=20, size_m=20.0, nonconvex_share=1.0)],
    ids=["defaults", "crowded", "static-nonconvex"],
)
def test_random_scenario_is_clear_and_keeps_its_promises(kwargs):
    s = random_scenario(**kwargs)
    args = {"n_moving": 8, "n_static": 4, "size_m": 4.0, "max_speed": 0.1, **kwargs}
    assert (len(moving(s)), len(s.obstacles) - len(moving(s))) == (args["n_moving"], args["n_static"])
    assert s.map == s.obstacle_limits == s.search_bounds and s.map.xmax == args["size_m"]
    assert_frame_zero_is_clear(s)
    assert all(s.map.contains(x, y) for o in s.obstacles for x, y in o.polygon)
    assert all(math.hypot(*o.velocity) <= args["max_speed"] + 1e-4 for o in s.obstacles)
    assert all(o.velocity == (0.0, 0.0) for o in s.obstacles if o.static)


def test_random_scenario_mixes_convex_and_non_convex_shapes():
    shapes = polygons(random_scenario(4, n_moving=20, n_static=20, size_m=10.0))
    assert 0 < sum(not is_convex(p) for p in shapes) < len(shapes)
    assert all(is_convex(p) for p in polygons(random_scenario(4, nonconvex_share=0.0)))


def test_same_seed_same_scenario_other_seed_other_scenario():
    assert random_scenario(7, 10, 5, 6.0, 0.2) == random_scenario(7, 10, 5, 6.0, 0.2)
    assert random_scenario(7, 10, 5, 6.0, 0.2).obstacles != random_scenario(8, 10, 5, 6.0, 0.2).obstacles


def test_random_scenario_survives_yaml_and_steps():
    s = random_scenario(9, n_moving=5, n_static=2)
    text = scenario.to_yaml(s)
    assert scenario.parse(yaml.safe_load(text), "random.yaml") == s
    sim = DynamicScene(s)
    for _ in range(10):
        sim.step()
    assert len(sim.planning_scene().obstacles) == 7


@pytest.mark.parametrize(
    "kwargs, reason",
    [(dict(n_moving=-1), "counts"), (dict(size_m=0.0), "size_m"), (dict(max_speed=math.nan), "max_speed"),
     (dict(coverage=0.9), "coverage"), (dict(nonconvex_share=2.0), "nonconvex_share"),
     (dict(n_moving=1, n_static=0, coverage=0.5), "no room for obstacle 0")],
    ids=["negative-count", "empty-map", "nan-speed", "coverage", "share", "overfull"],
)
def test_random_scenario_refuses_bad_arguments(kwargs, reason):
    with pytest.raises(ValueError, match=reason):
        random_scenario(0, **kwargs)


# --- malformed files ---------------------------------------------------------

PAPER = yaml.safe_load((scenario.SCENARIO_DIR / "paper.yaml").read_text())


def edited(path: str, value) -> dict:
    """The paper scenario with the value at ``path`` (``obstacles.0.static``) replaced; ``...`` deletes it."""
    doc = copy.deepcopy(PAPER)
    *parents, last = [int(p) if p.isdigit() else p for p in ("scenario." + path).split(".")]
    node = doc
    for p in parents:
        node = node[p]
    if value is ...:
        del node[last]
    else:
        node[last] = value
    return doc


MALFORMED = [
    ("no-map", edited("map", ...), "scenario.map", "missing"),
    ("typo", edited("obstacle_limit", {"xmin": 0, "ymin": 0, "xmax": 1, "ymax": 1}), "scenario",
     "unknown field obstacle_limit"),
    ("empty-map", edited("map", {"xmin": 1, "ymin": 0, "xmax": 0, "ymax": 1}), "scenario.map", "empty rectangle"),
    ("map-missing-key", edited("map.ymax", ...), "scenario.map", "missing ymax"),
    ("bool-bound", edited("map.xmin", True), "scenario.map.xmin", "expected a number"),
    ("vertex-not-pair", edited("obstacles.0.polygon.1", [1.0]), "scenario.obstacles[0].polygon[1]", "expected [x, y]"),
    ("coordinate-text", edited("obstacles.0.polygon.1.0", "1.5"), "scenario.obstacles[0].polygon[1][0]",
     "expected a number"),
    ("nan-velocity", edited("obstacles.2.velocity.1", math.nan), "scenario.obstacles[2].velocity[1]", "non-finite"),
    ("bow-tie", edited("obstacles.0.polygon", [[1, 1], [2, 1.5], [2, 1], [1, 1.8]]), "scenario.obstacles[0]",
     "not a simple polygon"),
    ("static-text", edited("obstacles.6.static", "false"), "scenario.obstacles[6].static", "expected true or false"),
    ("no-id", edited("obstacles.1.id", ...), "scenario.obstacles[1]", "missing id"),
    ("duplicate-id", edited("obstacles.1.id", "dyn_0"), "scenario.obstacles", "duplicate ids ['dyn_0']"),
    ("outside-limits", edited("obstacles.0.polygon", [[0.1, 1], [0.3, 1], [0.3, 1.2]]), "scenario.obstacles[0]",
     "starts outside obstacle_limits"),
    ("start-outside", edited("start.position", [9.0, 9.0]), "scenario.start.position", "outside search_bounds"),
    ("start-list", edited("start", [0.2, 0.2]), "scenario.start", "expected {position"),
    ("zero-frame-dt", edited("frame_dt", 0), "scenario.frame_dt", "must be > 0"),
    ("list-frame-dt", edited("frame_dt", [1.0]), "scenario.frame_dt", "expected a number"),
    ("obstacles-mapping", edited("obstacles", {}), "scenario.obstacles", "expected a list"),
]


@pytest.mark.parametrize("name, doc, field, reason", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_scenario_file_names_file_field_and_problem(tmp_path, name, doc, field, reason):
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ValueError) as err:
        scenario.load(path)
    assert str(err.value).startswith(f"{path}: {field}"), str(err.value)
    assert reason in str(err.value), str(err.value)


@pytest.mark.parametrize(
    "text, reason",
    [("scenario: [unclosed", "cannot read scenario"), ("- 1\n- 2\n", "top-level 'scenario' mapping")],
    ids=["yaml-syntax", "not-a-mapping"],
)
def test_unreadable_scenario_file_names_the_file(tmp_path, text, reason):
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=reason) as err:
        scenario.load(path)
    assert str(path) in str(err.value)


def test_unknown_shipped_name_is_a_value_error():
    with pytest.raises(ValueError, match="no shipped scenario named 'nowhere'"):
        scenario.load("nowhere")
