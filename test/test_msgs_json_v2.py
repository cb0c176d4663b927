"""Version 2 of the obstacle message: discs, each defect named, the v2 schema agreeing, version 1 still read."""

import copy
import json

import jsonschema
import numpy as np
import pytest

import sepso_msgs_json as msgs
from sepso_planner.engine.scene import Bounds, Disc, Obstacle

SCHEMA = json.loads(msgs.schema_path(2).read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)
WORLD = Bounds(0.0, 0.0, 10.0, 10.0)

BASE = {
    "schema": "sepso_msgs_json/ObstacleArray",
    "version": 2,
    "header": {"stamp": {"sec": 3, "nanosec": 0}, "frame_id": "map"},
    "obstacles": [{"id": "shelf", "polygon": [[1, 1], [2, 1], [2, 2], [1, 2]], "velocity": [0, 0], "static": True}],
    "discs": [
        {"id": "person_1", "center": [4.0, 5.0], "radius": 0.3, "velocity": [-0.4, 0.1], "static": False},
        {"id": "pillar", "center": [7.0, 7.0], "radius": 0.15, "velocity": [0, 0], "static": True},
    ],
}


def variant(path: str, value=None, delete: bool = False) -> str:
    """The base document as text with the value at ``path`` (``discs.0.radius``) replaced or deleted."""
    root = copy.deepcopy(BASE)
    *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
    node = root
    for p in parents:
        node = node[p]
    if delete:
        del node[last]
    else:
        node[last] = value
    return json.dumps(root)


def schema_accepts(text: str) -> bool:
    try:
        VALIDATOR.validate(json.loads(text))
    except jsonschema.ValidationError:
        return False
    return True


BASE_TEXT = json.dumps(BASE)
V1_TEXT = json.dumps({k: v for k, v in {**BASE, "version": 1}.items() if k != "discs"})

REJECTED = [  # (id, text, field, reason): the decoder and the v2 schema both refuse these
    ("no-discs", variant("discs", delete=True), "discs", "missing"),
    ("discs-not-array", variant("discs", {}), "discs", "expected an array"),
    ("zero-radius", variant("discs.0.radius", 0), "discs[0].radius", "outside (0, 100000]"),
    ("negative-radius", variant("discs.0.radius", -0.2), "discs[0].radius", "outside"),
    ("huge-radius", variant("discs.0.radius", 2e5), "discs[0].radius", "outside"),
    ("radius-text", variant("discs.0.radius", "0.3"), "discs[0].radius", "expected a number"),
    ("no-radius", variant("discs.0.radius", delete=True), "discs[0].radius", "missing"),
    ("bad-center", variant("discs.0.center", [1.0]), "discs[0].center", "expected [x, y]"),
    ("far-center", variant("discs.0.center", [1e6, 0]), "discs[0].center[0]", "beyond"),
    ("static-moving", variant("discs.1.velocity", [0.1, 0]), "discs[1].velocity", "static disc must have velocity"),
    ("unknown-field", variant("discs.0.height", 1.8), "discs[0].height", "unknown field"),
    ("bad-id", variant("discs.0.id", "a person"), "discs[0].id", "contains ' '"),
    ("v1-with-discs", variant("version", 1), "discs", "unknown field"),
]
PYTHON_ONLY = [  # the v2 schema accepts these; the decoder refuses them
    ("id-of-a-polygon", variant("discs.0.id", "shelf"), "discs[0].id", "duplicate id 'shelf' (first at obstacles[0])"),
    ("id-twice", variant("discs.1.id", "person_1"), "discs[1].id", "duplicate id 'person_1' (first at discs[0])"),
]


def test_discs_round_trip_as_version_2():
    array = msgs.decode(BASE_TEXT, expected_frame="map")
    assert array.discs == (msgs.DiscMsg("person_1", (4.0, 5.0), 0.3, (-0.4, 0.1), False),
                           msgs.DiscMsg("pillar", (7.0, 7.0), 0.15, (0.0, 0.0), True))
    text = msgs.encode(array)
    assert json.loads(text)["version"] == msgs.VERSION == 2 and schema_accepts(text)
    assert msgs.decode(text) == array


def test_version_1_documents_are_still_read_and_have_no_discs():
    array = msgs.decode(V1_TEXT)
    assert [o.id for o in array.obstacles] == ["shelf"] and array.discs == ()
    jsonschema.validate(json.loads(V1_TEXT), json.loads(msgs.schema_path(1).read_text()))
    assert json.loads(msgs.encode(array))["version"] == 2  # the encoder writes the current version


def test_the_decoded_discs_become_engine_discs_in_the_scene():
    scene = msgs.to_scene(msgs.decode(BASE_TEXT), WORLD, 0.1)
    assert scene.discs == (Disc("person_1", (4.0, 5.0), 0.3, (-0.4, 0.1)), Disc("pillar", (7.0, 7.0), 0.15, static=True))
    assert scene.num_edges == 4 + 2


def test_from_obstacles_carries_discs():
    walker = Disc("walker", (1.0, 2.0), 0.25, (0.1, 0.0))
    array = msgs.from_obstacles((Obstacle("box", ((5, 5), (6, 5), (6, 6))),), msgs.Stamp(1, 0), "map", (walker,))
    assert msgs.to_scene(msgs.decode(msgs.encode(array)), WORLD, 0.0).discs == (walker,)


@pytest.mark.parametrize("name, text, field, reason", REJECTED + PYTHON_ONLY, ids=[r[0] for r in REJECTED + PYTHON_ONLY])
def test_each_disc_defect_is_one_error_naming_field_and_reason(name, text, field, reason):
    with pytest.raises(msgs.ObstacleMessageError) as err:
        msgs.decode(text)
    assert err.value.field == field and reason in err.value.reason, str(err.value)


@pytest.mark.parametrize("name, text, field, reason", REJECTED, ids=[r[0] for r in REJECTED])
def test_the_v2_schema_refuses_what_the_decoder_refuses(name, text, field, reason):
    assert not schema_accepts(text) or name == "v1-with-discs"  # v1 is the v1 schema's to refuse
    if name == "v1-with-discs":
        assert not jsonschema.Draft202012Validator(json.loads(msgs.schema_path(1).read_text())).is_valid(json.loads(text))


@pytest.mark.parametrize("name, text, field, reason", PYTHON_ONLY, ids=[r[0] for r in PYTHON_ONLY])
def test_checks_json_schema_cannot_state_are_python_only(name, text, field, reason):
    assert schema_accepts(text)


def test_the_base_document_passes_the_v2_schema_and_the_schema_is_valid():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert schema_accepts(BASE_TEXT)
    assert SCHEMA["properties"]["version"]["const"] == 2 and msgs.schema_path(2).name == "obstacle_array.v2.schema.json"
    assert SCHEMA["$defs"]["disc"]["required"] == ["id", "center", "radius", "velocity", "static"]
    with pytest.raises(ValueError, match="no schema for version 3"):
        msgs.schema_path(3)


def test_discs_count_towards_max_edges():
    msgs.decode(BASE_TEXT, max_edges=6)
    with pytest.raises(msgs.TooManyEdges, match="6 edges") as caught:
        msgs.decode(BASE_TEXT, max_edges=5)
    assert caught.value.edges == 6


def test_obstacles_and_discs_share_the_obstacle_limit():
    doc = copy.deepcopy(BASE)
    doc["discs"] = [{"id": f"p{i}", "center": [5, 5], "radius": 0.1, "velocity": [0, 0], "static": True}
                    for i in range(msgs.MAX_OBSTACLES)]
    with pytest.raises(msgs.ObstacleMessageError, match="at most 4095 are allowed") as err:
        msgs.decode(json.dumps(doc))
    assert err.value.field == "discs"


def test_prepare_checks_discs_before_the_stamp():
    bad = msgs.DiscMsg("p", (1.0, 1.0), -1.0, (0.0, 0.0), False)
    with pytest.raises(msgs.ObstacleMessageError, match=r"discs\[0\].radius"):
        msgs.prepare((), (bad,))


def random_document(rng, version: int) -> tuple[str, int]:
    """A valid document of random polygons (and discs, in version 2) with its true edge rows; spacing varies."""
    obstacles, rows = [], 0
    for i in range(int(rng.integers(0, 6))):
        n = int(rng.integers(3, 9))
        angles = np.sort(rng.uniform(0, 2 * np.pi, n))
        ring = [[round(5 + np.cos(a), 3), round(5 + np.sin(a), 3)] for a in angles]
        obstacles.append({"id": f"o{i}", "polygon": ring, "velocity": [0.1, 0.0], "static": False})
        rows += n
    doc = {"schema": "sepso_msgs_json/ObstacleArray", "version": version, "obstacles": obstacles,
           "header": {"stamp": {"sec": 5, "nanosec": 0}, "frame_id": "map"}}  # the header last, as is allowed
    if version == 2:
        doc["discs"] = [{"id": f"p{k}", "center": [1.0, 1.0 + k], "radius": 0.2, "velocity": [0, 0], "static": True}
                        for k in range(int(rng.integers(0, 4)))]
        rows += len(doc["discs"])
    return json.dumps(doc, indent=int(rng.integers(0, 3)) or None), rows


def test_the_row_count_on_the_text_is_exact_for_valid_documents():
    from sepso_msgs_json import codec

    rng = np.random.default_rng(4)
    for _ in range(200):
        text, rows = random_document(rng, int(rng.integers(1, 3)))
        array = msgs.decode(text)  # valid, and every ring's polygon checks out
        assert codec._rows_in_text(text) == rows == sum(len(o.polygon) for o in array.obstacles) + len(array.discs)
        assert codec._rows_in_text(text.encode()) == rows  # UTF-8 bytes are counted as they are


def test_a_heavy_document_is_refused_from_its_text_without_parsing_it(monkeypatch):
    from sepso_msgs_json import codec

    rng = np.random.default_rng(5)
    text, rows = random_document(rng, 2)
    while rows < 8:
        text, rows = random_document(rng, 2)
    monkeypatch.setattr(codec, "_load", lambda _: pytest.fail("the document was parsed"))
    with pytest.raises(msgs.TooManyEdges) as caught:
        msgs.decode(text, max_edges=rows - 1)
    assert caught.value.edges == rows and caught.value.header.stamp == msgs.Stamp(5, 0)  # the header came last
    monkeypatch.undo()
    assert len(msgs.decode(text, max_edges=rows).obstacles) >= 1  # exactly at the limit: planned
