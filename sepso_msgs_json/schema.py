"""Where the message's JSON Schema lives: the source tree, or the installed share directory.

The schema file is for other languages and tools; this package validates with
``codec``, and a test keeps the two in agreement.
"""

from __future__ import annotations

from pathlib import Path

from .codec import VERSION

SCHEMA_FILE = f"obstacle_array.v{VERSION}.schema.json"
SOURCE_DIR = Path(__file__).resolve().parent.parent / "config" / "schema"


def schema_path() -> Path:
    """Path of ``config/schema/obstacle_array.v1.schema.json`` (source tree first, then the install)."""
    candidates = [SOURCE_DIR / SCHEMA_FILE]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("sepso_planner")) / "config" / "schema" / SCHEMA_FILE)
    except Exception:  # noqa: BLE001 - no ament index: source tree only
        pass
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError(f"no {SCHEMA_FILE} (looked in {[str(c) for c in candidates]})")
