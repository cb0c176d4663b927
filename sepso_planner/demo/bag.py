"""Record a run as an MCAP bag, rosbag2's default storage in Jazzy, without a ROS install.

The subscriptions take each message as the CDR bytes that came over DDS, so
the bag holds exactly what was published; each channel's schema is the
message definition in ``ros2msg`` form (the type's ``.msg`` text, then every
type it uses after a line of ``=`` and ``MSG: pkg/Type``), read from the
installed message packages.  ``ros2 bag play run.mcap`` replays it into RViz;
Foxglove opens it as it is.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from mcap.writer import Writer
from rclpy.node import Node

from sepso_planner.nodes.qos import MAP_QOS

from .recorder import RECORD_QOS, STATUS_QOS, arrival_ns

# What a demo run publishes, by topic (absolute: the nodes run in the root namespace).
TOPICS = {
    "/obstacles": "std_msgs/msg/String",
    "/start": "geometry_msgs/msg/PoseStamped",
    "/goal": "geometry_msgs/msg/PoseStamped",
    "/plan": "nav_msgs/msg/Path",
    "/plan_status": "std_msgs/msg/String",
    "/plan_markers": "visualization_msgs/msg/MarkerArray",
    "/obstacle_markers": "visualization_msgs/msg/MarkerArray",
    "/map": "nav_msgs/msg/OccupancyGrid",  # on scenarios with an occupancy map, once (latched)
}
BUILTIN_TYPES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
                 "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


def _msg_text(package: str, name: str) -> str:
    return (Path(get_package_share_directory(package)) / "msg" / f"{name}.msg").read_text()


def _used_types(package: str, text: str) -> list[tuple[str, str]]:
    """The (package, name) of every non-builtin field type in a ``.msg`` text, in order of first use."""
    used = []
    for line in text.splitlines():
        fields = line.split("#", 1)[0].split()
        if len(fields) < 2 or "=" in fields[1]:  # blank, comment or constant
            continue
        base = re.sub(r"(\[.*\]|<=\d+)$", "", fields[0])
        if base in BUILTIN_TYPES:
            continue
        parts = base.split("/")
        ref = ("std_msgs", "Header") if base == "Header" else ((parts[0], parts[-1]) if len(parts) > 1 else (package, base))
        if ref not in used:
            used.append(ref)
    return used


def message_definition(type_name: str) -> str:
    """The ``ros2msg`` schema of ``pkg/msg/Type``: its definition, then each type it uses, depth first."""
    package, _, name = type_name.split("/")
    text = _msg_text(package, name)
    parts, seen, todo = [text.rstrip("\n")], {(package, name)}, _used_types(package, text)
    while todo:
        ref = todo.pop(0)
        if ref in seen:
            continue
        seen.add(ref)
        sub = _msg_text(*ref)
        parts.append(f"{SEPARATOR}\nMSG: {ref[0]}/{ref[1]}\n{sub.rstrip(chr(10))}")
        todo.extend(_used_types(ref[0], sub))
    return "\n".join(parts) + "\n"


def message_class(type_name: str):
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


class BagRecorder(Node):
    """Writes every message on ``topics`` to an MCAP file as it arrives; ``close()`` finishes the file."""

    def __init__(self, path: Path, topics: dict[str, str] = TOPICS, name: str = "bag_recorder"):
        super().__init__(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path, self.count = path, 0
        self._file = path.open("wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="ros2", library="sepso_planner demo")
        for topic, type_name in topics.items():
            schema = self._writer.register_schema(name=type_name, encoding="ros2msg",
                                                  data=message_definition(type_name).encode())
            channel = self._writer.register_channel(topic=topic, message_encoding="cdr", schema_id=schema)
            qos = STATUS_QOS if topic == "/plan_status" else MAP_QOS if topic == "/map" else RECORD_QOS
            self.create_subscription(message_class(type_name), topic, self._writing(channel), qos, raw=True)

    def _writing(self, channel: int):
        def write(data: bytes, info) -> None:
            received = arrival_ns(info)
            self._writer.add_message(channel, log_time=received, data=data,
                                     publish_time=info.get("source_timestamp") or received, sequence=self.count)
            self.count += 1

        return write

    def close(self) -> None:
        self._writer.finish()
        self._file.close()
