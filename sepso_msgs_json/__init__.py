"""sepso_msgs_json: moving polygon and disc obstacles as JSON in a ``std_msgs/String``.

common_interfaces has no message for moving polygons or discs, so they travel
as one JSON document (metres, metres per second)::

    {"schema": "sepso_msgs_json/ObstacleArray", "version": 2,
     "header": {"stamp": {"sec": 12, "nanosec": 500000000}, "frame_id": "map"},
     "obstacles": [{"id": "dyn_0", "polygon": [[1.6, 1.42], [1.44, 1.98], [2.39, 1.69]],
                    "velocity": [0.03, 0.02], "static": false}],
     "discs": [{"id": "person_3", "center": [2.5, 1.0], "radius": 0.3,
                "velocity": [-0.4, 0.1], "static": false}]}

Every field is required.  ``polygon`` is a simple polygon (convex or not),
vertices in order, not closed; a disc has a ``radius`` > 0; a ``static``
obstacle or disc has velocity ``[0, 0]``.  Ids are unique across both arrays.

Version policy: ``version`` is an integer and a decoder reads only the
versions it knows (this one: 1 and 2; ``encode`` writes 2).  Version 1 is
version 2 without ``discs``.  Any change of fields, units or meaning makes a
new version and a new schema file.  Documents are strict: an unknown field is
an error, so a newer document can never pass as an older one with parts
silently dropped (a version 1 document with ``discs`` is refused).

Limits (``codec``): at most ``MAX_DOCUMENT_BYTES`` (1 MiB) of UTF-8,
``MAX_OBSTACLES`` (4096) obstacles and discs together, 3 to ``MAX_VERTICES`` (256) vertices,
coordinates and velocity components within ±1e5, ids and frame ids of 1 to 128
letters, digits and ``_ . : / -``, disc radii in (0, 1e5], ``0 <= sec <= 2**31 - 1`` and
``0 <= nanosec < 1e9``.  Polygons must also pass the engine's own obstacle
check (no zero area, no crossing edges), so a decoded array always converts
to a ``Scene``.

The JSON Schemas (``schema_path(version)``) state all of this except what JSON Schema
cannot: the size limit, repeated object keys, NaN/Infinity literals (not JSON
at all), duplicate ids, the joint count of obstacles and discs, polygon
geometry and the expected frame.

No ROS import here: nodes wrap ``encode``'s text in a ``std_msgs/String``.  A
publisher that wants its stamp to mark the moment of publishing checks the
obstacles first (``prepare``) and stamps them after (``encode_prepared``).
"""

from .codec import (
    MAX_DOCUMENT_BYTES, MAX_OBSTACLES, MAX_VERTICES, SCHEMA_NAME, VERSION, VERSIONS, PreparedObstacles, check_frame_id,
    decode, decode_header, encode, encode_prepared, prepare,
)
from .convert import from_obstacles, to_scene
from .schema import schema_path
from .types import DiscMsg, Header, ObstacleArray, ObstacleMessageError, ObstacleMsg, Stamp, TooManyEdges

__all__ = [
    "MAX_DOCUMENT_BYTES",
    "MAX_OBSTACLES",
    "MAX_VERTICES",
    "SCHEMA_NAME",
    "VERSION",
    "VERSIONS",
    "DiscMsg",
    "Header",
    "ObstacleArray",
    "ObstacleMessageError",
    "ObstacleMsg",
    "PreparedObstacles",
    "Stamp",
    "TooManyEdges",
    "check_frame_id",
    "decode",
    "decode_header",
    "encode",
    "encode_prepared",
    "from_obstacles",
    "prepare",
    "schema_path",
    "to_scene",
]
