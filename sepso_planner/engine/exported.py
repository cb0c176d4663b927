"""Engine functions compiled by AOTInductor for fixed inputs, called with as little Python as a call can have.

A ``torch.compile``'d step spends about 200 us of Python a call on this CPU
(dynamo's guards and frame, AOTAutograd's wrappers, inductor's Python
wrapper), against about 300 us of kernels: a paper-scene step took 0.61x
the time as an AOTInductor package run directly (median of interleaved
rounds, one thread).  :class:`Exported` is such a package for exactly one
kind of input: the nesting of tuples and named tuples, the numbers in it,
and each tensor's shape, strides, dtype and device (its *signature*), and
torch's thread count, which inductor's CPU code is compiled for.  A call
flattens its inputs, refuses another signature with :data:`REFUSED`, runs
the package on the tensors and rebuilds the nested output.  The functions
must be pure (they are: the planner's iteration, kernel and polish), as the
package may neither see nor make aliases between inputs and outputs.

:class:`ExportOnFirstCall` compiles one such package per signature as it meets
them (the in-process engine) and keeps it on disk for the next process, as
inductor's own cache does for ``torch.compile``; :func:`export` makes one for
given inputs and saves it with its signature (the engine store's builder),
and :func:`load` reads it back.
"""

from __future__ import annotations

import hashlib
import pickle
import shutil
import sys
import tempfile
import threading
import warnings
from pathlib import Path
from typing import Any, Callable

import torch

from . import disk_cache, native_contact
from .compiling import FUSION_OPTIONS

REFUSED = "exported function refused its inputs"  # the start of the RuntimeError an Exported raises for other inputs
TENSOR = "tensor"  # a tensor's place in a structure
PACKAGE = "function.pt2"  # a stored package's file in its folder
PACKAGES_KEPT = 64  # packages of in-process engines kept on disk, the least recently used going first


def flatten(obj: Any, tensors: list) -> Any:
    """The structure of ``obj`` (tuples and named tuples of tensors, numbers, strings and None), appending its tensors.

    A number stays in the structure with its type, so 1, 1.0 and True are
    different signatures, as they are different programs once compiled.
    """
    if isinstance(obj, torch.Tensor):
        tensors.append(obj)
        return TENSOR
    if isinstance(obj, tuple):
        return type(obj), tuple(flatten(item, tensors) for item in obj)
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return type(obj), obj
    raise TypeError(f"cannot export an input or output of type {type(obj).__name__}")


def unflatten(structure: Any, tensors) -> Any:
    """The nested value of ``structure`` with its tensors taken in order from the iterator ``tensors``."""
    if structure == TENSOR:
        return next(tensors)
    kind, content = structure
    if issubclass(kind, tuple):
        items = [unflatten(item, tensors) for item in content]
        return kind(*items) if hasattr(kind, "_fields") else kind(items)
    return content


def tensor_meta(tensors) -> tuple:
    """What a compiled package assumes of each tensor: shape, strides, dtype and device."""
    return tuple([(t.shape, t.stride(), t.dtype, t.device) for t in tensors])


def signature(args: tuple, kwargs: dict) -> tuple[tuple, list]:
    """The signature of a call (see the module docstring) and its tensors in order."""
    tensors: list = []
    structure = flatten((args, tuple(sorted(kwargs.items()))), tensors)
    return (structure, tensor_meta(tensors), torch.get_num_threads()), tensors


class _Flat(torch.nn.Module):
    """``fn`` as a module of the call's tensors alone, its other inputs fixed, returning its output's tensors."""

    def __init__(self, fn: Callable, structure: Any):
        super().__init__()
        self.fn, self.structure = fn, structure

    def forward(self, *tensors):
        args, kwargs = unflatten(self.structure, iter(tensors))
        out: list = []
        flatten(self.fn(*args, **dict(kwargs)), out)
        return tuple(out)


def _noting(fn: Callable, notes: list) -> Callable:
    """``fn`` that appends its output's structure to ``notes`` (export traces a copy of the module, so a
    module attribute set while tracing is lost; a function is shared by the copy)."""
    def noted(*args, **kwargs):
        out = fn(*args, **kwargs)
        notes.append(flatten(out, []))
        return out
    return noted


class Exported:
    """One AOTInductor package of a function and the signature it was compiled for (see the module docstring)."""

    def __init__(self, runner, key: tuple, out_structure: Any):
        self.runner, self.key, self.out_structure = runner, key, out_structure

    def __call__(self, *args, **kwargs):
        key, tensors = signature(args, kwargs)
        if key != self.key:
            raise RuntimeError(f"{REFUSED}: {_difference(key, self.key)}")
        return self.run(tensors)

    def run(self, tensors: list):
        """The output for the tensors of a call whose signature is this package's (unchecked)."""
        return unflatten(self.out_structure, iter(self.runner.run(tensors)))


def export(fn: Callable, args: tuple, kwargs: dict, path: Path | str) -> Exported:
    """``fn`` compiled for exactly these inputs into the package ``path`` (its signature beside it, ``.sig``); loaded."""
    key, tensors = signature(args, kwargs)
    notes: list = []
    with warnings.catch_warnings():  # torch's own use of its deprecated LeafSpec while exporting: not ours to act on
        warnings.filterwarnings("ignore", message=".*LeafSpec.*", category=FutureWarning)
        program = torch.export.export(_Flat(_noting(fn, notes), key[0]), tuple(tensors), strict=False)
        torch._inductor.aoti_compile_and_package(program, package_path=str(path), inductor_configs=dict(FUSION_OPTIONS))
    Path(f"{path}.sig").write_bytes(pickle.dumps((key, notes[-1])))
    return load(path)


def load(path: Path | str) -> Exported:
    """The package :func:`export` saved at ``path``."""
    key, out_structure = pickle.loads(Path(f"{path}.sig").read_bytes())
    return Exported(_load_package(path).loader, key, out_structure)


_LOADING = threading.Lock()  # one package extracted and loaded at a time, so each knows its own folder


def _load_package(path: Path | str):
    """``aoti_load_package(path)``, leaving no extracted copy of the package behind in the temp folder.

    The loader extracts the package into a fresh ``aotinductor_*`` folder and
    ``dlopen``s its library from there; it removes the folder when it is
    destroyed, which a process that ends with ``os._exit`` (the nodes do, see
    ``nodes.spin``) or a kill never does: 2.7 MB left in ``/tmp`` per engine
    function and process.  A loaded library needs no file, so the folders that
    this load mapped (read from ``/proc/self/maps``) are removed at once.
    """
    with _LOADING:
        before = _mapped_extractions()
        loaded = torch._inductor.aoti_load_package(str(path))
        for folder in _mapped_extractions() - before:
            shutil.rmtree(folder, ignore_errors=True)
    return loaded


def _mapped_extractions() -> set[Path]:
    """The ``aotinductor_*`` folders of the libraries this process has mapped (none where there is no /proc)."""
    try:
        lines = Path("/proc/self/maps").read_text().splitlines()
    except OSError:
        return set()
    folders = set()
    for fields in (line.split(maxsplit=5) for line in lines):
        parts = Path(fields[5]).parts if len(fields) == 6 else ()  # the mapped file's path, when there is one
        folders.update(Path(*parts[: i + 1]) for i, part in enumerate(parts) if part.startswith("aotinductor_"))
    return folders


class ExportOnFirstCall:
    """``fn``, compiled into a package of its own for each signature it is called with, at its first such call.

    A package is kept under ``root`` (default ``$XDG_CACHE_HOME/sepso_planner/packages``), named by the
    function, the signature and what else it was compiled with (:func:`package_name`), so a later process
    with the same code loads it instead of compiling it again.
    """

    def __init__(self, fn: Callable, root: Path | str | None = None):
        self.fn = fn
        self.root = Path(root) if root else disk_cache.cache_root("packages")
        self.variants: dict[tuple, Exported] = {}
        self.stored: list[Path] = []  # each variant's package file, in the order they were met

    def __call__(self, *args, **kwargs):
        key, tensors = signature(args, kwargs)
        variant = self.variants.get(key)
        if variant is None:
            variant = self.variants[key] = self._package(key, args, kwargs)
        return variant.run(tensors)

    def _package(self, key: tuple, args: tuple, kwargs: dict) -> Exported:
        """The stored package for ``key``, else one compiled now and stored."""
        name = package_name(self.fn, key)
        stored = self.root / name / PACKAGE
        if Path(f"{stored}.sig").is_file():
            disk_cache.touch(stored.parent)
            made = load(stored)
        else:
            try:
                with disk_cache.writing(self.root, name) as folder:
                    made = export(self.fn, args, kwargs, folder / PACKAGE)
            except OSError as exc:  # a read-only or full cache: compile anyway, for this process only
                warnings.warn(f"cannot keep a compiled package under {self.root} ({exc}); compiling it for this "
                              "process only", RuntimeWarning, stacklevel=3)
                with tempfile.TemporaryDirectory(prefix="sepso-package-") as tmp:
                    return export(self.fn, args, kwargs, Path(tmp) / PACKAGE)
            disk_cache.prune(self.root, PACKAGES_KEPT)
        self.stored.append(stored)
        return made


def toolchain() -> dict:
    """What compiled code depends on besides its own inputs: torch, Python, the engine sources (the fusion
    options among them), the CPU and whether the native kernel is in use (code compiled with it calls it).
    Part of every package's name and every engine store key."""
    return dict(torch=torch.__version__, python=sys.version, sources=disk_cache.sources_digest(),
                machine=disk_cache.machine_signature(), native_contact=native_contact.AVAILABLE)


def package_name(fn: Callable, key: tuple) -> str:
    """A package's folder name: a digest of the function, its signature and the :func:`toolchain`."""
    made_with = (fn.__module__, fn.__qualname__, key, sorted(toolchain().items()))
    return hashlib.sha256(repr(made_with).encode()).hexdigest()[:24]


def _difference(got: tuple, expected: tuple) -> str:
    """Which part of a signature differs, in words (a refusal's reason)."""
    parts = ("the nesting or the numbers", "a tensor's shape, strides, dtype or device", "the thread count")
    return "; ".join(f"{name} differ" for name, a, b in zip(parts, got, expected) if a != b)
