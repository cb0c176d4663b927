"""What the engine's on-disk caches share: where they live, what makes an entry stale, how one is written and pruned.

Three caches keep compiled code between processes: the native kernel
(:mod:`.native_contact`), the engine store (:mod:`.engine_store`) and the
packages an in-process engine compiles (:mod:`.exported`).  Each lives in a
folder of ``$XDG_CACHE_HOME/sepso_planner`` (``~/.cache`` without it); an
entry is written in a temporary folder and renamed into place, so a process
never reads half of one, and past a limit the least recently used go.
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

ENGINE_SOURCES = Path(__file__).parent
UNCOMPILED_SOURCES = {"engine_store.py", "disk_cache.py"}  # code that changes nothing a cache stores


def cache_root(name: str) -> Path:
    """``$XDG_CACHE_HOME/sepso_planner/<name>`` (``~/.cache`` without it)."""
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "sepso_planner" / name


@functools.cache
def machine_signature() -> str:
    """The machine and its CPU flags: code compiled with ``-march=native`` (the native kernel's, inductor's)
    runs only where those are."""
    flags = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            flags = next((line for line in fh if line.startswith(("flags", "Features"))), "")
    except OSError:
        pass
    return platform.machine() + flags


@functools.cache
def sources_digest() -> str:
    """sha256 of this package's engine sources: code that changes what is compiled makes new entries.

    Read once per process, as the code in use is what was imported: a build
    and the load after it then agree even if the files change between them.
    """
    digest = hashlib.sha256()
    for path in sorted(p for p in ENGINE_SOURCES.glob("*.py") if p.name not in UNCOMPILED_SOURCES):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


@contextmanager
def writing(root: Path, name: str):
    """A new empty folder to fill, renamed to ``root / name`` afterwards (unless another process stored it first:
    theirs is as good); nothing is left behind if the body fails."""
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=root, prefix=".building-") as tmp:
        entry = Path(tmp) / "entry"
        entry.mkdir()
        yield entry
        try:
            entry.rename(root / name)
        except OSError:
            pass


def touch(folder: Path) -> None:
    """Mark ``folder`` recently used (a cache shared read-only is not pruned from here anyway)."""
    try:
        os.utime(folder)
    except OSError:
        pass


def prune(root: Path, keep: int) -> None:
    """Remove the least recently used entries of ``root`` past the ``keep`` newest."""
    entries = sorted((p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")),
                     key=lambda p: p.stat().st_mtime, reverse=True)
    for stale in entries[keep:]:
        shutil.rmtree(stale, ignore_errors=True)
