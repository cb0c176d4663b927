"""The obstacle message: round trips, one named error per defect, schema agreement, and fuzzing.

Whatever text arrives, ``decode`` returns an array that converts to a Scene or
raises ``ObstacleMessageError`` naming the field; the shipped JSON Schema
accepts and refuses the same documents wherever JSON Schema can say so.
"""

import ast
import copy
import json
import math
from pathlib import Path

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sepso_msgs_json as msgs
from sepso_msgs_json import codec
from sepso_planner.engine.scene import MAX_COORDINATE, Bounds, Obstacle, Scene

PACKAGE = Path(msgs.__file__).parent
SCHEMA = json.loads(msgs.schema_path(1).read_text())  # the documents below are version 1; test_msgs_json_v2 has 2
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)
WORLD = Bounds(-MAX_COORDINATE, -MAX_COORDINATE, MAX_COORDINATE, MAX_COORDINATE)
DELETE = object()

BASE = {
    "schema": "sepso_msgs_json/ObstacleArray",
    "version": 1,
    "header": {"stamp": {"sec": 12, "nanosec": 500_000_000}, "frame_id": "map"},
    "obstacles": [
        {"id": "dyn_0", "polygon": [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]],
         "velocity": [0.03, -0.02], "static": False},
        {"id": "sta_1", "polygon": [[4.0, 4.0], [6.0, 4.0], [6.0, 4.5], [4.5, 4.5], [4.5, 6.0], [4.0, 6.0]],
         "velocity": [0.0, 0.0], "static": True},
    ],
}


def variant(path: str, value=DELETE) -> str:
    """The base document as text, with the value at ``path`` (``obstacles.0.id``) replaced or deleted."""
    root = copy.deepcopy(BASE)
    *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
    node = root
    for p in parents:
        node = node[p]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return json.dumps(root, allow_nan=True)


def circle(n: int, r: float = 1.0) -> list:
    return [[5 + r * math.cos(2 * math.pi * k / n), 5 + r * math.sin(2 * math.pi * k / n)] for k in range(n)]


def triangles(n: int) -> list:
    return [{"id": f"t{i}", "polygon": [[i, 0], [i + 1, 0], [i, 1]], "velocity": [0, 0], "static": False}
            for i in range(n)]


BASE_TEXT = json.dumps(BASE)

# (id, text, field, reason): every way a document can be wrong, each named.
REJECTED = [
    ("not-json", "{", "", "not JSON"),
    ("truncated", BASE_TEXT[:-7], "", "not JSON"),
    ("not-an-object", "[1, 2]", "", "expected an object, got array"),
    ("wrong-schema", variant("schema", "std_msgs/String"), "schema", "expected 'sepso_msgs_json/ObstacleArray'"),
    ("no-schema", variant("schema"), "schema", "missing"),
    ("unknown-version", variant("version", 3), "version", "unsupported version 3"),
    ("version-as-text", variant("version", "1"), "version", "expected an integer, got string"),
    ("missing-velocity", variant("obstacles.0.velocity"), "obstacles[0].velocity", "missing"),
    ("missing-nanosec", variant("header.stamp.nanosec"), "header.stamp.nanosec", "missing"),
    ("unknown-field", variant("header.seq", 3), "header.seq", "unknown field"),
    ("unknown-obstacle-field", variant("obstacles.1.colour", "red"), "obstacles[1].colour", "unknown field"),
    ("header-not-object", variant("header", "map"), "header", "expected an object, got string"),
    ("obstacles-not-array", variant("obstacles", {}), "obstacles", "expected an array, got object"),
    ("vertex-not-pair", variant("obstacles.0.polygon.1", "x"), "obstacles[0].polygon[1]", "expected [x, y]"),
    ("vertex-three-items", variant("obstacles.0.polygon.1", [1, 2, 3]), "obstacles[0].polygon[1]", "3 items"),
    ("coordinate-text", variant("obstacles.0.polygon.1.0", "2"), "obstacles[0].polygon[1][0]", "expected a number"),
    ("coordinate-null", variant("obstacles.0.polygon.1.0", None), "obstacles[0].polygon[1][0]", "got null"),
    ("nan-literal", variant("obstacles.0.polygon.2.1", math.nan), "obstacles[0].polygon[2][1]", "non-finite"),
    ("infinity-literal", variant("obstacles.0.velocity.0", -math.inf), "obstacles[0].velocity[0]", "non-finite"),
    ("overflowing-float", BASE_TEXT.replace("0.03", "1e999"), "obstacles[0].velocity[0]", "non-finite"),
    ("huge-integer", variant("obstacles.0.polygon.0.0", 10**400), "obstacles[0].polygon[0][0]", "beyond"),
    ("coordinate-too-far", variant("obstacles.0.polygon.0.0", 100000.5), "obstacles[0].polygon[0][0]", "beyond"),
    ("bool-as-number", variant("obstacles.0.velocity.1", True), "obstacles[0].velocity[1]", "got boolean"),
    ("bool-as-integer", variant("header.stamp.sec", False), "header.stamp.sec", "got boolean"),
    ("two-vertices", variant("obstacles.0.polygon", [[0, 0], [1, 0]]), "obstacles[0].polygon", "at least 3"),
    ("257-vertices", variant("obstacles.0.polygon", circle(257)), "obstacles[0].polygon", "at most 256"),
    ("4097-obstacles", variant("obstacles", triangles(4097)), "obstacles", "at most 4096"),
    ("empty-id", variant("obstacles.0.id", ""), "obstacles[0].id", "empty"),
    ("id-with-space", variant("obstacles.0.id", "dyn 0"), "obstacles[0].id", "contains ' '"),
    ("id-with-newline", variant("obstacles.0.id", "dyn_0\n"), "obstacles[0].id", "contains '\\n'"),
    ("id-too-long", variant("obstacles.0.id", "a" * 129), "obstacles[0].id", "longer than 128"),
    ("id-number", variant("obstacles.0.id", 7), "obstacles[0].id", "expected a string"),
    ("static-as-text", variant("obstacles.0.static", "false"), "obstacles[0].static", "expected true or false"),
    ("static-moving", variant("obstacles.1.velocity", [0.1, 0]), "obstacles[1].velocity", "static obstacle"),
    ("negative-sec", variant("header.stamp.sec", -1), "header.stamp.sec", "outside [0, 2147483647]"),
    ("sec-past-int32", variant("header.stamp.sec", 2**31), "header.stamp.sec", "outside"),
    ("nanosec-one-second", variant("header.stamp.nanosec", 10**9), "header.stamp.nanosec", "outside"),
    ("fractional-nanosec", variant("header.stamp.nanosec", 1.5), "header.stamp.nanosec", "expected an integer"),
    ("empty-frame", variant("header.frame_id", ""), "header.frame_id", "empty"),
]

# Checks JSON Schema cannot state: the schema accepts these, decode refuses them.
PYTHON_ONLY = [
    ("oversized", BASE_TEXT + " " * codec.MAX_DOCUMENT_BYTES, "", "at most 1048576"),
    ("repeated-key", BASE_TEXT.replace('"version": 1', '"version": 2, "version": 1'), "", "repeated"),
    ("duplicate-id", variant("obstacles.1.id", "dyn_0"), "obstacles[1].id", "duplicate id 'dyn_0'"),
    ("zero-area", variant("obstacles.0.polygon", [[0, 0], [1, 1], [2, 2]]), "obstacles[0].polygon", "zero area"),
    ("bow-tie", variant("obstacles.0.polygon", [[0, 0], [4, 2], [4, 0], [0, 3]]), "obstacles[0].polygon",
     "not a simple polygon"),
    ("other-frame", variant("header.frame_id", "odom"), "header.frame_id", "not the expected 'map'"),
]

ACCEPTED = [
    ("base", BASE_TEXT),
    ("closed-ring", variant("obstacles.0.polygon", [[0, 0], [1, 0], [0, 1], [0, 0]])),  # the repeat is merged
    ("no-obstacles", variant("obstacles", [])),
    ("256-vertices", variant("obstacles.0.polygon", circle(256))),
    ("integer-coordinates", variant("obstacles.0.polygon", [[0, 0], [3, 0], [0, 3]])),
    ("coordinate-limits", variant("obstacles.0.polygon", [[-1e5, -1e5], [1e5, -1e5], [0, 100000]])),
    ("whole-float-stamp", variant("header.stamp", {"sec": 3.0, "nanosec": 0})),
    ("stamp-limits", variant("header.stamp", {"sec": 2**31 - 1, "nanosec": 999_999_999})),
    ("version-as-float", variant("version", 1.0)),
    ("negative-zero-static", variant("obstacles.1.velocity", [-0.0, 0])),
    ("id-characters", variant("obstacles.0.id", "ns/crate-7.a:b_C")),
    ("exactly-1-MiB", BASE_TEXT + " " * (codec.MAX_DOCUMENT_BYTES - len(BASE_TEXT))),
    ("non-convex-u", variant("obstacles.0.polygon", [[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]])),
]


def ids(cases):
    return [c[0] for c in cases]


def schema_accepts(text: str) -> bool:
    """The verdict of strict JSON (no NaN/Infinity) plus the shipped schema."""
    try:
        doc = json.loads(text, parse_constant=_refuse_constant)
    except (ValueError, RecursionError):
        return False
    try:
        VALIDATOR.validate(doc)  # jsonschema.validate without re-checking the schema every time
    except jsonschema.ValidationError:
        return False
    return True


def _refuse_constant(name):
    raise ValueError(f"{name} is not JSON")


# --- round trips -------------------------------------------------------------


def sample_array() -> msgs.ObstacleArray:
    return msgs.decode(BASE_TEXT)


def test_encode_then_decode_gives_the_same_array():
    array = sample_array()
    assert msgs.decode(msgs.encode(array)) == array
    assert msgs.decode(msgs.encode(array).encode("ascii")) == array


def test_decoded_values_are_typed_tuples_in_metres():
    array = sample_array()
    assert array.header == msgs.Header(msgs.Stamp(12, 500_000_000), "map")
    assert array.obstacles[0] == msgs.ObstacleMsg("dyn_0", ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)),
                                                  (0.03, -0.02), False)
    assert array.header.stamp.to_seconds() == 12.5


def test_engine_obstacles_survive_the_wire_and_become_the_same_scene():
    obstacles = (Obstacle("a", ((0, 0), (1, 0), (0, 1)), (0.1, 0.2)),
                 Obstacle("b", ((3, 3), (4, 3), (4, 4)), static=True))
    text = msgs.encode(msgs.from_obstacles(obstacles, msgs.Stamp.from_seconds(3.25), "map"))
    scene = msgs.to_scene(msgs.decode(text, expected_frame="map"), (0, 0, 5, 5), 0.1)
    assert scene == Scene(obstacles, Bounds(0, 0, 5, 5), 0.1)


def test_stamp_from_seconds_rounds_to_the_nanosecond():
    assert msgs.Stamp.from_seconds(1.5) == msgs.Stamp(1, 500_000_000)
    assert msgs.Stamp.from_seconds(2.9999999999) == msgs.Stamp(3, 0)


def test_encode_is_compact_ascii():
    text = msgs.encode(msgs.decode(variant("obstacles.0.id", "x")))
    assert text.isascii() and ", " not in text and len(text) < len(BASE_TEXT)


def test_encode_refuses_what_decode_would_refuse():
    bad = msgs.ObstacleMsg("a", ((0.0, 0.0), (math.nan, 0.0), (0.0, 1.0)), (0.0, 0.0), False)
    with pytest.raises(msgs.ObstacleMessageError) as err:
        msgs.encode(msgs.ObstacleArray(msgs.Header(msgs.Stamp(0, 0), "map"), (bad,)))
    assert err.value.field == "obstacles[0].polygon[1][0]"


def test_obstacles_prepared_before_their_stamp_encode_to_the_same_document():
    array = sample_array()
    prepared = msgs.prepare(array.obstacles)
    assert msgs.encode_prepared(array.header, prepared) == msgs.encode(array)
    later = msgs.Header(msgs.Stamp(13, 0), "map")  # one preparation, any stamp
    assert msgs.decode(msgs.encode_prepared(later, prepared)) == msgs.ObstacleArray(later, array.obstacles)


def test_prepare_and_encode_prepared_refuse_what_decode_would_refuse():
    crossed = msgs.ObstacleMsg("bow", ((0.0, 0.0), (3.0, 0.0), (0.0, 2.0), (1.0, 3.0)), (0.0, 0.0), False)
    with pytest.raises(msgs.ObstacleMessageError, match="edges cross") as err:
        msgs.prepare((sample_array().obstacles[0], crossed))
    assert err.value.field == "obstacles[1].polygon"
    with pytest.raises(msgs.ObstacleMessageError) as err:
        msgs.encode_prepared(msgs.Header(msgs.Stamp(0, 0), "map frame"), msgs.prepare(()))
    assert err.value.field == "header.frame_id"


def test_to_scene_names_an_obstacle_the_engine_refuses():
    flat = msgs.ObstacleMsg("flat", ((0.0, 0.0), (1.0, 0.0), (2.0, 0.0)), (0.0, 0.0), False)
    with pytest.raises(msgs.ObstacleMessageError, match=r"obstacles\[0\].*zero area"):
        msgs.to_scene(msgs.ObstacleArray(msgs.Header(msgs.Stamp(0, 0), "map"), (flat,)), WORLD, 0.0)


def test_decode_header_reads_the_header_alone_and_leaves_the_obstacles_unchecked():
    assert msgs.decode_header(BASE_TEXT) == sample_array().header
    bad_polygon = variant("obstacles.0.polygon", [[0, 0], [1, 0], [2, 0]])
    assert msgs.decode_header(bad_polygon).stamp == msgs.Stamp(12, 500_000_000)
    with pytest.raises(msgs.ObstacleMessageError, match="zero area"):
        msgs.decode(bad_polygon)


@pytest.mark.parametrize(
    "text, field, reason",
    [("[]", "", "expected an object"), (variant("header", DELETE), "header", "missing"),
     (variant("version", 3), "version", "unsupported version"),
     (variant("header.stamp.nanosec", -1), "header.stamp.nanosec", "outside"), ("{", "", "not JSON")],
    ids=["array", "no-header", "version", "nanosec", "not-json"],
)
def test_decode_header_makes_every_header_check_decode_makes(text, field, reason):
    with pytest.raises(msgs.ObstacleMessageError) as err:
        msgs.decode_header(text)
    assert err.value.field == field and reason in err.value.reason, str(err.value)


# --- errors ------------------------------------------------------------------


@pytest.mark.parametrize("name, text, field, reason", REJECTED + PYTHON_ONLY, ids=ids(REJECTED + PYTHON_ONLY))
def test_each_defect_is_one_error_naming_field_and_reason(name, text, field, reason):
    with pytest.raises(msgs.ObstacleMessageError) as err:
        msgs.decode(text, expected_frame="map")
    assert err.value.field == field, str(err.value)
    assert reason in err.value.reason, str(err.value)
    assert (field or "(document)") in str(err.value) and reason in str(err.value)


@pytest.mark.parametrize(
    "payload, reason",
    [(b"\xff\xfe{}", "not UTF-8"), ("[" * 100_000, "nested too deeply"), ("1" * 5000, "not JSON"),
     (None, "expected str or bytes"), (bytearray(b"{}"), "expected str or bytes")],
    ids=["bad-utf8", "deep-nesting", "long-integer", "none", "bytearray"],
)
def test_hostile_payloads_are_refused_at_the_document(payload, reason):
    with pytest.raises(msgs.ObstacleMessageError, match=reason) as err:
        msgs.decode(payload)
    assert err.value.field == ""


def test_the_most_obstacles_decode():
    """Decode only: the schema's maxItems is compared with MAX_OBSTACLES below, and validating 4096 items is slow."""
    assert len(msgs.decode(variant("obstacles", triangles(msgs.MAX_OBSTACLES))).obstacles) == msgs.MAX_OBSTACLES


def test_the_error_is_a_value_error():
    assert issubclass(msgs.ObstacleMessageError, ValueError)


# --- the schema file agrees with the decoder ---------------------------------


@pytest.mark.parametrize("name, text", ACCEPTED, ids=ids(ACCEPTED))
def test_decoder_and_schema_both_accept(name, text):
    msgs.decode(text, expected_frame="map")
    assert schema_accepts(text)


@pytest.mark.parametrize("name, text, field, reason", REJECTED, ids=ids(REJECTED))
def test_decoder_and_schema_both_refuse(name, text, field, reason):
    with pytest.raises(msgs.ObstacleMessageError):
        msgs.decode(text)
    assert not schema_accepts(text)


@pytest.mark.parametrize("name, text, field, reason", PYTHON_ONLY, ids=ids(PYTHON_ONLY))
def test_checks_json_schema_cannot_state_are_python_only(name, text, field, reason):
    assert schema_accepts(text)


def test_schema_states_the_codec_limits():
    defs = SCHEMA["$defs"]
    assert SCHEMA["properties"]["schema"]["const"] == msgs.SCHEMA_NAME
    assert SCHEMA["properties"]["version"]["const"] == 1 and msgs.VERSIONS == (1, 2)
    assert SCHEMA["properties"]["obstacles"]["maxItems"] == msgs.MAX_OBSTACLES
    assert defs["obstacle"]["properties"]["polygon"]["maxItems"] == msgs.MAX_VERTICES
    coordinate = defs["vector"]["items"]
    assert (coordinate["minimum"], coordinate["maximum"]) == (-codec.MAX_COORDINATE, codec.MAX_COORDINATE)
    assert defs["name"]["maxLength"] == codec.MAX_NAME_LENGTH
    assert defs["name"]["not"]["pattern"] == codec._NOT_A_NAME_CHARACTER.pattern
    assert defs["header"]["properties"]["stamp"]["properties"]["sec"]["maximum"] == codec.MAX_SEC
    assert msgs.schema_path(1).name == "obstacle_array.v1.schema.json"
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


def test_package_never_imports_rclpy():
    for path in PACKAGE.glob("*.py"):
        tree = ast.parse(path.read_text())
        names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        names += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        assert not [n for n in names if n.split(".")[0] == "rclpy"], path


# --- fuzzing -----------------------------------------------------------------

JUNK_SCALARS = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=6) | st.sampled_from(
    [10**400, -(2**63), 1e308, -0.0, 5e-324, "", "dyn_0", "map", 1, 0])
JUNK = st.recursive(JUNK_SCALARS, lambda inner: st.lists(inner, max_size=3)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)


@st.composite
def valid_documents(draw) -> dict:
    """Valid messages: up to 4 regular polygons with unique ids (geometry from one seeded Random, cheap to draw)."""
    rnd = draw(st.randoms(use_true_random=False))
    obstacles = []
    for i in range(rnd.randint(0, 4)):
        k, r, cx, cy = rnd.randint(3, 9), rnd.uniform(0.05, 5), rnd.uniform(-50, 50), rnd.uniform(-50, 50)
        static = rnd.random() < 0.3
        obstacles.append({
            "id": f"{rnd.choice(['dyn', 'sta', 'ns/crate'])}_{i}",
            "polygon": [[cx + r * math.cos(2 * math.pi * j / k), cy + r * math.sin(2 * math.pi * j / k)]
                        for j in range(k)],
            "velocity": [0.0, 0.0] if static else [rnd.uniform(-2, 2), rnd.uniform(-2, 2)],
            "static": static,
        })
    stamp = {"sec": rnd.randint(0, 2**31 - 1), "nanosec": rnd.randint(0, 10**9 - 1)}
    return {**copy.deepcopy(BASE), "header": {"stamp": stamp, "frame_id": "map"}, "obstacles": obstacles}


def pick_slot(draw, doc):
    """A (container, key) in ``doc``, found by a random walk down that stops at each level with chance 1/4."""
    node = doc
    while True:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            return None
        key = draw(st.sampled_from(keys))
        child = node[key]
        if not isinstance(child, (dict, list)) or not child or draw(st.integers(0, 3)) == 0:
            return node, key
        node = child


@st.composite
def mutated_payloads(draw):
    """A valid document with a few values deleted, replaced or added, then maybe damaged as text."""
    doc = draw(valid_documents())
    for _ in range(draw(st.integers(0, 3))):
        slot = pick_slot(draw, doc)
        if slot is None:
            break
        node, key = slot
        action = draw(st.sampled_from(["delete", "replace", "grow"]))
        if action == "delete":
            del node[key]
        elif action == "replace":
            node[key] = draw(JUNK_SCALARS | JUNK)
        elif isinstance(node, list):
            node.insert(key, copy.deepcopy(node[key]))  # a repeated obstacle, vertex or coordinate
        else:
            node[draw(st.text(max_size=6))] = draw(JUNK)
    text = json.dumps(doc, allow_nan=True)
    damage = draw(st.sampled_from(["none", "none", "none", "truncate", "splice", "bytes"]))
    if damage == "truncate":
        return text[: draw(st.integers(0, len(text)))]
    if damage == "splice":
        at = draw(st.integers(0, len(text)))
        return text[:at] + draw(st.text(max_size=4)) + text[at:]
    if damage == "bytes":
        data = bytearray(text.encode())
        for _ in range(draw(st.integers(1, 3))):
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
        return bytes(data)
    return text


RANDOM_PAYLOADS = (st.binary(max_size=64), st.text(max_size=64), JUNK.map(lambda v: json.dumps(v, allow_nan=True)))
# Seven in ten start from a valid message, the rest are noise.
PAYLOADS = st.integers(0, 9).flatmap(lambda k: mutated_payloads() if k < 7 else RANDOM_PAYLOADS[k - 7])


@settings(max_examples=2000, deadline=None, derandomize=True, database=None)
@given(PAYLOADS)
def test_any_payload_decodes_to_a_usable_scene_or_a_message_error(payload):
    try:
        array = msgs.decode(payload)
    except msgs.ObstacleMessageError as err:
        assert isinstance(err.field, str) and err.reason
        return
    scene = msgs.to_scene(array, WORLD, 0.1)
    assert len(scene.obstacles) == len(array.obstacles)
    assert msgs.decode(msgs.encode(array)) == array
    assert VALIDATOR.is_valid(json.loads(payload))


def test_a_decoded_scene_reuses_the_obstacles_decode_checked(monkeypatch):
    box = msgs.ObstacleMsg("box", ((1.0, 1.0), (2.0, 1.0), (2.0, 2.0)), (0.1, 0.0), False)
    text = msgs.encode(msgs.ObstacleArray(msgs.Header(msgs.Stamp(1, 0), "map"), (box,)))
    array = msgs.decode(text)
    checks = []
    monkeypatch.setattr(Obstacle, "__post_init__", lambda self: checks.append(self.id))
    built = msgs.to_scene(array, (0.0, 0.0, 4.0, 4.0), 0.0)
    assert checks == [] and [o.id for o in built.obstacles] == ["box"]
    assert array.obstacles[0] == box  # the kept engine obstacle plays no part in equality


@settings(max_examples=500, deadline=None, derandomize=True, database=None)
@given(st.lists(JUNK_SCALARS | st.floats(-2e5, 2e5), min_size=0, max_size=3) | JUNK)
def test_the_quick_vertex_check_accepts_only_what_the_full_check_accepts(value):
    if codec._is_plain_vector(value):
        assert codec._vector(value, "v") == (float(value[0]), float(value[1]))


def test_repeated_and_twin_vertices_reach_the_engine_merged():
    """A closed ring's repeat and shapely's near-twins are one vertex each in the planning scene."""
    text = variant("obstacles.0.polygon", [[0, 0], [1, 0], [1, 1], [1, 1 + 1e-15], [0, 1], [0, 0]])
    scene = msgs.to_scene(msgs.decode(text), (-5.0, -5.0, 5.0, 5.0), 0.0)
    assert scene.obstacles[0].polygon == ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))


def test_a_document_beyond_max_edges_is_refused_before_its_polygons_are_checked():
    polygons = [[[x, 0], [x + 0.5, 0], [x, 0.5]] for x in range(2000)]
    doc = json.loads(BASE_TEXT)
    doc["obstacles"] = [{"id": f"t{k}", "polygon": p, "velocity": [0, 0], "static": True} for k, p in enumerate(polygons)]
    doc["obstacles"][-1]["polygon"] = [[0, 0], [4, 2], [4, 0], [0, 3]]  # a bow-tie: never looked at
    text = json.dumps(doc)
    with pytest.raises(msgs.TooManyEdges, match=r"6001 edges \(polygon edges and discs\), more than max_edges 1024") as caught:
        msgs.decode(text, max_edges=1024)
    assert caught.value.header == msgs.decode_header(text) and caught.value.edges == 6001
    with pytest.raises(msgs.ObstacleMessageError, match="not a simple polygon"):
        msgs.decode(text, max_edges=10_000)
