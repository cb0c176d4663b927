"""JSON text <-> ``ObstacleArray``, with every check the format promises.

``decode`` reads untrusted text: whatever is wrong with it, the only exception
is ``ObstacleMessageError`` naming the field and the reason, and what it
returns converts to an engine ``Scene``.  ``encode`` makes the same checks
before writing, so its output always decodes.
"""

from __future__ import annotations

import json
import math
import re
import reprlib
from dataclasses import dataclass, replace

from sepso_planner.engine import scene

from .convert import to_engine_disc, to_engine_obstacle
from .types import (
    NANOSECONDS_PER_SECOND, DiscMsg, Header, ObstacleArray, ObstacleMessageError, ObstacleMsg, Stamp, TooManyEdges,
)

SCHEMA_NAME = "sepso_msgs_json/ObstacleArray"
VERSION = 2  # what encode writes
VERSIONS = (1, 2)  # what decode reads: 1 has polygons only, 2 adds discs

MAX_DOCUMENT_BYTES = 1 << 20  # 1 MiB of UTF-8: a few thousand obstacles, far below DDS limits
MAX_OBSTACLES = scene.MAX_OBSTACLES
MAX_VERTICES = scene.MAX_VERTICES
MAX_COORDINATE = scene.MAX_COORDINATE  # |coordinate| in m and |velocity| in m/s
MAX_NAME_LENGTH = 128  # ids and frame ids
MAX_SEC = 2**31 - 1  # builtin_interfaces/Time.sec is an int32

NAME_CHARACTERS = "letters, digits and _ . : / -"
_NOT_A_NAME_CHARACTER = re.compile(r"[^A-Za-z0-9_.:/-]")  # the schema's pattern too

ROOT_FIELDS = {1: ("schema", "version", "header", "obstacles"), 2: ("schema", "version", "header", "obstacles", "discs")}
HEADER_FIELDS = ("stamp", "frame_id")
STAMP_FIELDS = ("sec", "nanosec")
OBSTACLE_FIELDS = ("id", "polygon", "velocity", "static")
DISC_FIELDS = ("id", "center", "radius", "velocity", "static")

_short = reprlib.repr  # bounded, for values quoted in messages
_COMPACT = (",", ":")


def decode(text: str | bytes, expected_frame: str | None = None, max_edges: int | None = None) -> ObstacleArray:
    """The obstacle array in ``text``; with ``expected_frame``, its frame must be that one.

    Version 1 and 2 documents are read; a version 1 document has no discs.
    With ``max_edges``, a document whose polygons have more vertices (plus
    one per disc) in all raises ``TooManyEdges`` once its header is checked,
    before its obstacles are: refusing a heavy document costs a count, not
    thousands of checks.  The count is taken on the text first
    (:func:`_rows_in_text`), so a heavy document is refused without parsing
    it at all (parsing 4096 triangles alone takes some 30 ms).
    """
    if max_edges is not None and isinstance(text, (str, bytes)):
        _refuse_heavy_text(text, max_edges)
    doc = _identified(_load(text))
    _fields(doc, "", ROOT_FIELDS[doc["version"]])
    header = _read_header(doc["header"])
    if expected_frame is not None and header.frame_id != expected_frame:
        raise ObstacleMessageError("header.frame_id", f"frame {header.frame_id!r} is not the expected {expected_frame!r}")
    discs = doc.get("discs", [])
    if max_edges is not None and (edges := _edge_count(doc["obstacles"], discs)) > max_edges:
        raise TooManyEdges(header, edges, max_edges)
    obstacles = _read_obstacles(doc["obstacles"])
    return ObstacleArray(header, obstacles, _read_discs(discs, {o.id: f"obstacles[{i}]" for i, o in enumerate(obstacles)}))


_HEADER_KEY = re.compile(r'"header"\s*:\s*')


def _rows_in_text(text: str | bytes) -> int:
    """The edge rows a document would have if it is valid, counted on its text without parsing it.

    In a valid document no string holds ``[`` or ``"`` (names cannot), so
    every ``[`` opens an array: the root's ``obstacles`` (and, from version 2,
    ``discs``), per polygon its own, its vertices' and its velocity's, per
    disc its centre's and its velocity's.  Every ``"polygon"``, ``"center"``
    and ``"discs"`` is a key.  So rows = vertices + discs = ``[``s - 1 -
    ``"discs"`` - 2·polygons - discs, exactly, for a valid document; for an
    invalid one the number means nothing, and the document is refused either way.
    """
    count = (lambda needle: text.count(needle.encode())) if isinstance(text, bytes) else text.count
    polygons, discs = count('"polygon"'), count('"center"')
    return count("[") - 1 - count('"discs"') - 2 * polygons - discs


def _refuse_heavy_text(text: str | bytes, max_edges: int) -> None:
    """``TooManyEdges`` before parsing when the text holds more rows than ``max_edges``, under its checked header.

    UTF-8 bytes are counted as they are; only a document being refused is decoded, to read its header.
    """
    _check_size(len(text))
    rows = _rows_in_text(text)
    if rows <= max_edges:
        return
    if isinstance(text, bytes):
        text = text.decode("utf-8", errors="replace")
    found = _HEADER_KEY.search(text)
    if found is None:
        raise ObstacleMessageError("header", "missing")
    try:
        value, _ = json.JSONDecoder(object_pairs_hook=_unique_keys).raw_decode(text, found.end())
    except ValueError as exc:
        raise ObstacleMessageError("header", f"not JSON: {exc}") from None
    raise TooManyEdges(_read_header(value), rows, max_edges)


def _edge_count(obstacles, discs) -> int:
    """Vertices of every polygon-shaped item (a polygon has as many edges as vertices), plus one per disc."""
    polygons = obstacles if isinstance(obstacles, list) else []
    rows = sum(len(o["polygon"]) for o in polygons if isinstance(o, dict) and isinstance(o.get("polygon"), list))
    return rows + (len(discs) if isinstance(discs, list) else 0)


def decode_header(text: str | bytes) -> Header:
    """Only the header of the obstacle array in ``text``, its obstacles left unchecked.

    For observers that file a message by its stamp now and may ``decode`` it
    later: the schema, version and header get every check ``decode`` makes.
    """
    doc = _identified(_load(text))
    if "header" not in doc:
        raise ObstacleMessageError("header", "missing")
    return _read_header(doc["header"])


@dataclass(frozen=True)
class PreparedObstacles:
    """Obstacles checked and serialised once, waiting for the header that stamps them."""

    obstacles: tuple[ObstacleMsg, ...]
    discs: tuple[DiscMsg, ...]
    json: str  # the document's "obstacles" and "discs" members


def prepare(obstacles: tuple[ObstacleMsg, ...], discs: tuple[DiscMsg, ...] = ()) -> PreparedObstacles:
    """Check ``obstacles`` and ``discs`` as ``decode`` would and serialise them; raises ``ObstacleMessageError``.

    A publisher can do this before it takes the stamp, so the stamp marks the
    moment the message goes out rather than the start of the checks.
    """
    items, disc_items = [_obstacle_document(o) for o in obstacles], [_disc_document(d) for d in discs]
    _read_discs(disc_items, {o.id: f"obstacles[{i}]" for i, o in enumerate(_read_obstacles(items))})
    members = f'"obstacles":{_dumps(items)},"discs":{_dumps(disc_items)}'
    return PreparedObstacles(tuple(obstacles), tuple(discs), members)


def encode_prepared(header: Header, prepared: PreparedObstacles) -> str:
    """The document of ``prepared`` under ``header``: the same text ``encode`` gives for that array."""
    header_doc = _header_document(header)
    _read_header(header_doc)
    text = (f'{{"schema":{json.dumps(SCHEMA_NAME)},"version":{VERSION},'
            f'"header":{_dumps(header_doc)},{prepared.json}}}')
    _check_size(len(text))
    return text


def encode(array: ObstacleArray) -> str:
    """Compact ASCII JSON (version ``VERSION``) of ``array``; raises ``ObstacleMessageError`` if ``decode`` would refuse it."""
    return encode_prepared(array.header, prepare(array.obstacles, array.discs))


def check_frame_id(frame_id) -> str:
    """``frame_id`` if a message's header may carry it, else ``ObstacleMessageError`` at ``header.frame_id``."""
    return _name(frame_id, "header.frame_id")


def _header_document(header: Header) -> dict:
    return {"stamp": {"sec": header.stamp.sec, "nanosec": header.stamp.nanosec}, "frame_id": header.frame_id}


def _obstacle_document(o: ObstacleMsg) -> dict:
    return {"id": o.id, "polygon": [list(p) for p in o.polygon], "velocity": list(o.velocity), "static": o.static}


def _disc_document(d: DiscMsg) -> dict:
    return {"id": d.id, "center": list(d.center), "radius": d.radius, "velocity": list(d.velocity), "static": d.static}


def _dumps(value) -> str:
    return json.dumps(value, allow_nan=False, separators=_COMPACT)


# --- text to JSON data -------------------------------------------------------


def _load(text) -> object:
    """Parse ``text`` (str, or UTF-8 bytes) as one JSON value, refusing ambiguous objects."""
    if isinstance(text, bytes):
        _check_size(len(text))
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ObstacleMessageError("", f"not UTF-8 text: {exc.reason} at byte {exc.start}") from None
    elif isinstance(text, str):
        _check_size(len(text))  # characters <= bytes: refuses huge text before encoding it
        _check_size(len(text.encode("utf-8", "surrogatepass")))
    else:
        raise ObstacleMessageError("", f"expected str or bytes, got {type(text).__name__}")
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except RecursionError:
        raise ObstacleMessageError("", "not JSON: nested too deeply") from None
    except ObstacleMessageError:
        raise
    except ValueError as exc:  # JSONDecodeError, or an integer with too many digits
        raise ObstacleMessageError("", f"not JSON: {exc}") from None


def _check_size(size: int) -> None:
    if size > MAX_DOCUMENT_BYTES:
        raise ObstacleMessageError("", f"document is {size} bytes, at most {MAX_DOCUMENT_BYTES} are allowed")


def _unique_keys(pairs: list) -> dict:
    """An object from its key/value pairs; a repeated key (read differently by other parsers) is an error."""
    obj = dict(pairs)
    if len(obj) == len(pairs):
        return obj
    seen = set()
    for key, _ in pairs:
        if key in seen:
            raise ObstacleMessageError("", f"key {_short(key)} repeated in an object")
        seen.add(key)


# --- JSON data to typed values ----------------------------------------------


def _identified(doc) -> dict:
    """``doc``, once it is an object naming this schema and version."""
    if not isinstance(doc, dict):
        raise ObstacleMessageError("", f"expected an object, got {_kind(doc)}")
    _check_identity(doc)
    return doc


def _check_identity(doc: dict) -> None:
    """Schema name and version come first: a later version may change every other field."""
    for key in ("schema", "version"):
        if key not in doc:
            raise ObstacleMessageError(key, "missing")
    if doc["schema"] != SCHEMA_NAME:
        raise ObstacleMessageError("schema", f"expected {SCHEMA_NAME!r}, got {_short(doc['schema'])}")
    version = doc["version"]
    _check_number(version, "version", "an integer")
    if version not in VERSIONS:
        readable = " and ".join(map(str, VERSIONS))
        raise ObstacleMessageError("version", f"unsupported version {_short(version)}; this decoder reads {readable}")


def _read_header(value) -> Header:
    _fields(value, "header", HEADER_FIELDS)
    stamp = _fields(value["stamp"], "header.stamp", STAMP_FIELDS)
    sec = _integer(stamp["sec"], "header.stamp.sec", MAX_SEC)
    nanosec = _integer(stamp["nanosec"], "header.stamp.nanosec", NANOSECONDS_PER_SECOND - 1)
    return Header(Stamp(sec, nanosec), _name(value["frame_id"], "header.frame_id"))


def _read_obstacles(value) -> tuple[ObstacleMsg, ...]:
    _check_list(value, "obstacles", 0, MAX_OBSTACLES, "obstacles")
    first_index: dict[str, int] = {}
    obstacles = []
    for i, item in enumerate(value):
        field = f"obstacles[{i}]"
        obstacle = _read_obstacle(item, field)
        if obstacle.id in first_index:
            raise ObstacleMessageError(
                f"{field}.id", f"duplicate id {obstacle.id!r} (first at obstacles[{first_index[obstacle.id]}])")
        first_index[obstacle.id] = i
        obstacles.append(obstacle)
    return tuple(obstacles)


def _read_discs(value, taken: dict[str, str]) -> tuple[DiscMsg, ...]:
    """The discs of ``value``; ``taken`` maps the ids already used (the polygons') to where they are."""
    _check_list(value, "discs", 0, MAX_OBSTACLES - len(taken), "discs")
    taken = dict(taken)
    discs = []
    for i, item in enumerate(value):
        field = f"discs[{i}]"
        disc = _read_disc(item, field)
        if disc.id in taken:
            raise ObstacleMessageError(f"{field}.id", f"duplicate id {disc.id!r} (first at {taken[disc.id]})")
        taken[disc.id] = field
        discs.append(disc)
    return tuple(discs)


def _read_disc(value, field: str) -> DiscMsg:
    _fields(value, field, DISC_FIELDS)
    radius = value["radius"]
    _check_number(radius, f"{field}.radius", "a number")
    if not 0 < radius <= MAX_COORDINATE:
        raise ObstacleMessageError(f"{field}.radius", f"{_short(radius)} is outside (0, {MAX_COORDINATE:g}]")
    disc = DiscMsg(
        id=_name(value["id"], f"{field}.id"),
        center=_vector(value["center"], f"{field}.center"),
        radius=float(radius),
        velocity=_vector(value["velocity"], f"{field}.velocity"),
        static=_boolean(value["static"], f"{field}.static"),
    )
    if disc.static and disc.velocity != (0.0, 0.0):
        raise ObstacleMessageError(f"{field}.velocity", "a static disc must have velocity [0, 0]")
    return replace(disc, engine=to_engine_disc(disc, field))


def _read_obstacle(value, field: str) -> ObstacleMsg:
    _fields(value, field, OBSTACLE_FIELDS)
    obstacle = ObstacleMsg(
        id=_name(value["id"], f"{field}.id"),
        polygon=_polygon(value["polygon"], f"{field}.polygon"),
        velocity=_vector(value["velocity"], f"{field}.velocity"),
        static=_boolean(value["static"], f"{field}.static"),
    )
    if obstacle.static and obstacle.velocity != (0.0, 0.0):
        raise ObstacleMessageError(f"{field}.velocity", "a static obstacle must have velocity [0, 0]")
    return replace(obstacle, engine=to_engine_obstacle(obstacle, f"{field}.polygon"))  # zero area, crossing edges


# --- single values -----------------------------------------------------------


def _fields(value, field: str, names: tuple[str, ...]) -> dict:
    """``value`` as an object with exactly the fields ``names``."""
    if not isinstance(value, dict):
        raise ObstacleMessageError(field, f"expected an object, got {_kind(value)}")
    for name in names:
        if name not in value:
            raise ObstacleMessageError(_join(field, name), "missing")
    for name in value:
        if name not in names:
            raise ObstacleMessageError(_join(field, name), f"unknown field; allowed are {', '.join(names)}")
    return value


def _check_list(value, field: str, least: int, most: int, what: str) -> None:
    if not isinstance(value, list):
        raise ObstacleMessageError(field, f"expected an array, got {_kind(value)}")
    if len(value) < least:
        raise ObstacleMessageError(field, f"has {len(value)} {what}, at least {least} are needed")
    if len(value) > most:
        raise ObstacleMessageError(field, f"has {len(value)} {what}, at most {most} are allowed")


def _check_number(value, field: str, expected: str) -> None:
    """A JSON number that is finite: ``bool`` is no number, NaN and Infinity are no JSON."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ObstacleMessageError(field, f"expected {expected}, got {_kind(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ObstacleMessageError(field, f"non-finite number {value}")


def _integer(value, field: str, most: int) -> int:
    """A whole number in ``[0, most]``; ``3.0`` counts, as in JSON Schema."""
    _check_number(value, field, "an integer")
    if isinstance(value, float) and not value.is_integer():
        raise ObstacleMessageError(field, f"expected an integer, got {value}")
    if not 0 <= value <= most:
        raise ObstacleMessageError(field, f"{_short(value)} is outside [0, {most}]")
    return int(value)


def _vector(value, field: str) -> tuple[float, float]:
    """``[x, y]`` of finite numbers within the engine's coordinate range."""
    if not isinstance(value, list) or len(value) != 2:
        got = f"{len(value)} items" if isinstance(value, list) else _kind(value)
        raise ObstacleMessageError(field, f"expected [x, y], got {got}")
    for k, v in enumerate(value):
        _check_number(v, f"{field}[{k}]", "a number")
        if not -MAX_COORDINATE <= v <= MAX_COORDINATE:
            raise ObstacleMessageError(f"{field}[{k}]", f"{_short(v)} is beyond ±{MAX_COORDINATE:g}")
    return float(value[0]), float(value[1])


def _polygon(value, field: str) -> tuple[tuple[float, float], ...]:
    _check_list(value, field, 3, MAX_VERTICES, "vertices")
    if all(_is_plain_vector(p) for p in value):  # the common case, without naming every coordinate
        return tuple((float(x), float(y)) for x, y in value)
    return tuple(_vector(p, f"{field}[{k}]") for k, p in enumerate(value))  # raises, naming the first bad one


def _is_plain_vector(value) -> bool:
    """Whether ``_vector`` accepts ``value`` at a glance: two plain numbers in range (NaN never is)."""
    return type(value) is list and len(value) == 2 and all(
        type(v) in (int, float) and -MAX_COORDINATE <= v <= MAX_COORDINATE for v in value)


def _boolean(value, field: str) -> bool:
    if not isinstance(value, bool):
        raise ObstacleMessageError(field, f"expected true or false, got {_kind(value)}")
    return value


def _name(value, field: str) -> str:
    """An id or frame id: 1 to ``MAX_NAME_LENGTH`` of ``NAME_CHARACTERS``."""
    if not isinstance(value, str):
        raise ObstacleMessageError(field, f"expected a string, got {_kind(value)}")
    if not value:
        raise ObstacleMessageError(field, "empty")
    if len(value) > MAX_NAME_LENGTH:
        raise ObstacleMessageError(field, f"longer than {MAX_NAME_LENGTH} characters")
    bad = _NOT_A_NAME_CHARACTER.search(value)
    if bad:
        raise ObstacleMessageError(field, f"contains {bad.group()!r}; allowed are {NAME_CHARACTERS}")
    return value


def _kind(value) -> str:
    """The JSON type name of ``value``."""
    names = {dict: "object", list: "array", str: "string", bool: "boolean", type(None): "null", int: "number",
             float: "number"}
    return names.get(type(value), type(value).__name__)


def _join(field: str, name: str) -> str:
    name = name if len(name) <= 40 else name[:40] + "..."
    return f"{field}.{name}" if field else name
