"""Find a file the package ships under ``config/``: in the source tree, else in the ament share.

Scenarios, hyper-parameter sets and the message schema are all looked up here, so a
checkout (editable install, tests) and a colcon install (``share/sepso_planner/config``)
find the same files the same way.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = "sepso_planner"
SOURCE_CONFIG = Path(__file__).resolve().parents[2] / "config"  # <checkout>/config


def config_dirs() -> list[Path]:
    """The ``config`` folders searched, in order: the source tree's, then the install's share."""
    dirs = [SOURCE_CONFIG]
    try:
        from ament_index_python.packages import get_package_share_directory

        dirs.append(Path(get_package_share_directory(PACKAGE)) / "config")
    except Exception:  # noqa: BLE001 - no ament index or no install: source tree only
        pass
    return dirs


def shipped_file(*parts: str, what: str = "file") -> Path:
    """Path of ``config/<parts...>``; ``FileNotFoundError`` naming ``what`` and every place looked in."""
    candidates = [d.joinpath(*parts) for d in config_dirs()]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"no shipped {what} {'/'.join(parts)!r} (looked in {[str(c) for c in candidates]})")
