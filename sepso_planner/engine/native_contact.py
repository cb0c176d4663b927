"""The contact count as a native CPU kernel that skips pairs too far apart to touch (``native/contact_count.c``).

Inductor's fused loop for :func:`~sepso_planner.engine.geometry.contact_count_lanes`
(and for the prediction's :func:`~sepso_planner.engine.geometry.predicted_contact_count_lanes`)
tests every (segment, row, path) triple, padding rows included, about 2.2 ns
each: on a crowded scene most of them are segments and rows metres apart.  The
C kernel takes eight paths at a time, skips a polygon whose box, grown by the
clearance and a margin, meets none of the eight segments' boxes, and tests a
row in full only where its own grown box meets one of them (see the C file for
why what it skips is provably 0), with the same float arithmetic as the tensor
expression.  It runs as the custom operators ``sepso::contact_count`` and
``sepso::predicted_contact_count``, so a compiled step calls them like any
kernel, and outside the GIL (ctypes releases it), so the node's other threads
run meanwhile.  A call shares its groups of eight paths among as many threads
as torch's intra-op thread count; the counts do not depend on how many.

The C file is compiled once per machine with the system's C compiler (the
one inductor needs anyway) into ``$XDG_CACHE_HOME/sepso_planner/native``,
keyed by its source, the flags and the CPU, when this module is imported.
Without a compiler, or with ``SEPSO_NATIVE_CONTACT=0`` in the environment,
:data:`AVAILABLE` is False and the tensor expression runs instead, with the
same counts.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import torch

from . import disk_cache

SOURCE = Path(__file__).parent / "native" / "contact_count.c"
# No contraction of a product into an addition: the kernel must round as the tensor expression does.
FLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-fno-math-errno", "-pthread", "-shared", "-fPIC")
MARGIN = 1e-4  # metres per metre of coordinate (plus one): what the boxes grow by beyond the reach
ENV_SWITCH = "SEPSO_NATIVE_CONTACT"


def _compile(compiler: str, target: Path) -> None:
    """Compile :data:`SOURCE` into ``target``, written whole under a temporary name and renamed into place."""
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".building-") as tmp:
        built = Path(tmp) / target.name
        subprocess.run([compiler, *FLAGS, str(SOURCE), "-o", str(built), "-lm"], check=True, capture_output=True,
                       text=True, timeout=120)
        os.replace(built, target)


@functools.cache
def library() -> ctypes.CDLL | None:
    """The compiled kernel, compiled now if this machine has none yet; None where that is off or impossible."""
    if os.environ.get(ENV_SWITCH, "1") == "0":
        return None
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        warnings.warn("no C compiler: the contact count runs as the tensor expression", RuntimeWarning, stacklevel=2)
        return None
    key = hashlib.sha256(SOURCE.read_bytes() + repr(FLAGS).encode() + disk_cache.machine_signature().encode()).hexdigest()[:20]
    target = disk_cache.cache_root("native") / f"contact_count-{key}.so"
    try:
        if not target.is_file():
            _compile(compiler, target)
        lib = ctypes.CDLL(str(target))
    except (OSError, subprocess.SubprocessError) as exc:
        detail = getattr(exc, "stderr", "") or exc
        warnings.warn(f"the native contact kernel did not build ({detail}): the tensor expression runs instead",
                      RuntimeWarning, stacklevel=2)
        return None
    ptr, size, real, count = ctypes.c_void_p, ctypes.c_int64, ctypes.c_float, ctypes.c_int
    lib.sepso_contact_count.argtypes = [ptr, ptr, size, size, ptr, ptr, ptr, ptr, size, real, real, real, count, ptr]
    lib.sepso_predicted_contact_count.argtypes = [ptr, ptr, ptr, size, size, ptr, ptr, ptr, ptr, ptr, size, real,
                                                  real, real, real, real, real, count, ptr]
    for fn in (lib.sepso_contact_count, lib.sepso_predicted_contact_count):
        fn.restype = ctypes.c_int
    return lib


AVAILABLE = library() is not None  # decided at import: a compiled step reads it as a constant


# Compiled calls of fewer (segment, row, path) triples go to the fused expression: the operator's call breaks
# inductor's fusion around it (with every call native, the paper scene's polish took 2.0 ms a plan instead
# of 1.6).  Eager calls have no fusion to lose: they always take the kernel.
MIN_TRIPLES = 100_000


def applies(px, capacity: int) -> bool:
    """Whether paths ``px`` ``(P, B)`` against ``capacity`` rows go to the native kernel: float32 on the CPU, and
    when compiled, at least :data:`MIN_TRIPLES` triples (an eager call of a few points, such as a plan's check of
    its start and goal, costs about 30 us there against 150-200 us as a compiled or eager expression)."""
    if not (AVAILABLE and isinstance(px, torch.Tensor) and px.device.type == "cpu" and px.dtype == torch.float32):
        return False
    return not torch.compiler.is_compiling() or (px.shape[0] - 1) * px.shape[1] * capacity >= MIN_TRIPLES


def _kernel():
    """The loaded library; a function compiled with the operator and run where it is off cannot fall back."""
    lib = library()
    if lib is None:
        raise RuntimeError("the native contact kernel is off or did not build in this process, but a function "
                           f"compiled with it was called (see {ENV_SWITCH} and the engine store's key)")
    return lib


def _counted(done: int, out: torch.Tensor) -> torch.Tensor:
    if done != 0:
        raise MemoryError("the native contact kernel could not allocate its row table")
    return out


# The operators, registered as plain CPU kernels of a library rather than with ``torch.library.custom_op``:
# custom_op's Python wrappers (autograd, aliasing checks) cost about 60 us a call, the kernel's own call
# about 7 us, and a plan calls it once an iteration.
OPERATORS = torch.library.Library("sepso", "DEF")
OPERATORS.define("contact_count(Tensor px, Tensor py, Tensor c, Tensor d, Tensor reach, Tensor valid, Tensor radius, "
                 "float tolerance) -> Tensor")
OPERATORS.define("predicted_contact_count(Tensor px, Tensor py, Tensor t, Tensor c, Tensor d, Tensor reach, "
                 "Tensor valid, Tensor edge_v, Tensor radius, Tensor spread, Tensor horizon, Tensor near, float tolerance) "
                 "-> Tensor")


def _contact_count_cpu(px: torch.Tensor, py: torch.Tensor, c: torch.Tensor, d: torch.Tensor, reach: torch.Tensor,
                       valid: torch.Tensor, radius: torch.Tensor, tolerance: float) -> torch.Tensor:
    """Contact counts ``(B,)`` of paths ``px, py`` ``(P, B)`` against rows ``c -> d`` ``(E, 2)``; see the module docstring.

    ``valid`` is read as bytes (a bool tensor's layout); every tensor is float32 otherwise.
    """
    px, py, c, d, reach, valid = (t.contiguous() for t in (px, py, c, d, reach, valid))
    p, b = px.shape
    out = torch.empty(b, dtype=torch.float32)
    return _counted(_kernel().sepso_contact_count(
        px.data_ptr(), py.data_ptr(), p, b, c.data_ptr(), d.data_ptr(), reach.data_ptr(), valid.data_ptr(),
        c.shape[0], float(radius), tolerance, MARGIN, torch.get_num_threads(), out.data_ptr()), out)


def _predicted_contact_count_cpu(px: torch.Tensor, py: torch.Tensor, t: torch.Tensor, c: torch.Tensor,
                                 d: torch.Tensor, reach: torch.Tensor, valid: torch.Tensor, edge_v: torch.Tensor,
                                 radius: torch.Tensor, spread: torch.Tensor, horizon: torch.Tensor,
                                 near: torch.Tensor, tolerance: float) -> torch.Tensor:
    """The contact count with each row's obstacle moving at ``edge_v`` ``(E, 2)``: the prediction's ``Q_p`` ``(B,)``.

    ``t`` ``(P, B)`` is each point's time, clamped to ``horizon`` (``geometry.arrival_times``); the
    clearance grows by ``spread`` per second; contacts of segments that start before ``near`` s count twice.
    """
    px, py, t, c, d, reach, valid, edge_v = (x.contiguous() for x in (px, py, t, c, d, reach, valid, edge_v))
    p, b = px.shape
    out = torch.empty(b, dtype=torch.float32)
    return _counted(_kernel().sepso_predicted_contact_count(
        px.data_ptr(), py.data_ptr(), t.data_ptr(), p, b, c.data_ptr(), d.data_ptr(), reach.data_ptr(),
        valid.data_ptr(), edge_v.data_ptr(), c.shape[0], float(radius), float(spread), float(horizon),
        float(near), tolerance, MARGIN, torch.get_num_threads(), out.data_ptr()), out)


def _one_count_per_path(px, *_):
    """What either operator returns, for tracing: one count per path ``(B,)``."""
    return px.new_empty(px.shape[1])


OPERATORS.impl("contact_count", _contact_count_cpu, "CPU")
OPERATORS.impl("predicted_contact_count", _predicted_contact_count_cpu, "CPU")
for _name in ("contact_count", "predicted_contact_count"):
    torch.library.register_fake(f"sepso::{_name}", _one_count_per_path, lib=OPERATORS)

contact_count = torch.ops.sepso.contact_count.default
predicted_contact_count = torch.ops.sepso.predicted_contact_count.default
