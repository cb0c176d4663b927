"""Where the message's JSON Schema lives: the source tree, or the installed share directory.

The schema file is for other languages and tools; this package validates with
``codec``, and a test keeps the two in agreement.
"""

from __future__ import annotations

from pathlib import Path

from sepso_planner.engine.shipped import shipped_file

from .codec import VERSION, VERSIONS


def schema_path(version: int = VERSION) -> Path:
    """Path of ``config/schema/obstacle_array.v<version>.schema.json`` (source tree first, then the install)."""
    if version not in VERSIONS:
        raise ValueError(f"no schema for version {version!r}; versions are {VERSIONS}")
    return shipped_file("schema", f"obstacle_array.v{version}.schema.json", what="message schema")
