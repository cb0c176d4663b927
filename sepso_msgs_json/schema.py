"""Where the message's JSON Schema lives: the source tree, or the installed share directory.

The schema file is for other languages and tools; this package validates with
``codec``, and a test keeps the two in agreement.
"""

from __future__ import annotations

from pathlib import Path

from sepso_planner.engine.shipped import shipped_file

from .codec import VERSION

SCHEMA_FILE = f"obstacle_array.v{VERSION}.schema.json"


def schema_path() -> Path:
    """Path of ``config/schema/obstacle_array.v1.schema.json`` (source tree first, then the install)."""
    return shipped_file("schema", SCHEMA_FILE, what="message schema")
