"""Find a file the package ships under ``config/``: in the source tree, else in the ament share.

Scenarios, hyper-parameter sets and the message schema are all looked up here, so a
checkout (editable install, tests) and a colcon install (``share/sepso_planner/config``)
find the same files the same way.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

PACKAGE = "sepso_planner"
SOURCE_CONFIG = Path(__file__).resolve().parents[2] / "config"  # <checkout>/config


def config_dirs() -> list[Path]:
    """The ``config`` folders searched, in order: the source tree's, then the install's share."""
    share = install_config(os.environ.get("AMENT_PREFIX_PATH", ""))
    return [SOURCE_CONFIG] if share is None else [SOURCE_CONFIG, share]


@functools.cache
def install_config(ament_prefix_path: str) -> Path | None:
    """The install's ``share/sepso_planner/config`` under ``ament_prefix_path``, or None; looked up once per value.

    The ament index lookup stats every prefix: done on every call it was about
    half of what a parameter change cost the planner node (1-5 ms), since each
    change resolves the hyper-parameter set's path four times.
    """
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(PACKAGE)) / "config"
    except Exception:  # noqa: BLE001 - no ament index or no install: source tree only
        return None


def shipped_file(*parts: str, what: str = "file") -> Path:
    """Path of ``config/<parts...>``; ``FileNotFoundError`` naming ``what`` and every place looked in."""
    candidates = [d.joinpath(*parts) for d in config_dirs()]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"no shipped {what} {'/'.join(parts)!r} (looked in {[str(c) for c in candidates]})")
