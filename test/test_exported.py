"""AOTInductor packages of engine functions: they compute what the function computes, for the inputs they were built for only."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest
import torch

from sepso_planner.engine import exported
from sepso_planner.engine.exported import REFUSED, ExportOnFirstCall, flatten, unflatten


class Pair(NamedTuple):
    a: torch.Tensor
    b: torch.Tensor
    note: float | None = None


def blend(pair: Pair, scale: float, shift: torch.Tensor) -> tuple[Pair, torch.Tensor]:
    """A pure function of nested inputs with a number in them, returning a named tuple and a tensor."""
    mixed = pair.a * scale + pair.b.sum(dim=0) + shift
    return Pair(mixed, mixed.amax(dim=1), None), (mixed * pair.b[0]).sum()


def inputs(rows: int = 3):
    g = torch.Generator().manual_seed(4)
    return Pair(torch.rand(rows, 5, generator=g), torch.rand(2, 5, generator=g), 0.5), 1.5, torch.rand((), generator=g)


def test_flatten_keeps_the_nesting_and_numbers_and_unflatten_rebuilds_it():
    pair, scale, shift = inputs()
    tensors: list = []
    structure = flatten((pair, scale, shift, None), tensors)
    assert len(tensors) == 3 and tensors[0] is pair.a and tensors[2] is shift
    rebuilt = unflatten(structure, iter(tensors))
    assert type(rebuilt[0]) is Pair and rebuilt[0].note == 0.5 and rebuilt[1] == 1.5 and rebuilt[3] is None
    assert flatten((pair, 1.5), []) != flatten((pair, 1), [])  # a float and an int are different programs
    with pytest.raises(TypeError, match="list"):
        flatten([pair.a], [])


def test_a_saved_package_computes_what_the_function_does_and_refuses_other_inputs(tmp_path):
    args = inputs()
    built = exported.export(blend, args, {}, tmp_path / "blend.pt2")
    loaded = exported.load(tmp_path / "blend.pt2")
    want = blend(*args)
    for package in (built, loaded):
        got = package(*args)
        assert type(got[0]) is Pair and got[0].note is None
        for g, w in zip((got[0].a, got[0].b, got[1]), (want[0].a, want[0].b, want[1])):
            torch.testing.assert_close(g, w)
    pair, scale, shift = args
    for other, reason in (
        ((Pair(torch.rand(4, 5), pair.b, 0.5), scale, shift), "shape"),  # another row count
        ((Pair(torch.rand(5, 3).T, pair.b, 0.5), scale, shift), "shape"),  # the same shape, other strides
        ((pair, 2.0, shift), "numbers"),  # a number is compiled in
        ((pair._replace(note=None), scale, shift), "numbers"),
    ):
        with pytest.raises(RuntimeError, match=f"^{REFUSED}.*{reason}"):
            loaded(*other)


def test_export_on_first_call_builds_one_package_per_signature_and_the_next_process_loads_it(tmp_path, monkeypatch):
    fn = ExportOnFirstCall(blend, tmp_path)
    small, large = inputs(3), inputs(6)
    for args in (small, large, small, large):
        torch.testing.assert_close(fn(*args)[1], blend(*args)[1])
    assert len(fn.variants) == 2 and len(list(tmp_path.iterdir())) == 2  # and no half-written folder
    monkeypatch.setattr(exported, "export", lambda *a: pytest.fail("a stored package was compiled again"))
    again = ExportOnFirstCall(blend, tmp_path)  # as a later process would
    torch.testing.assert_close(again(*large)[0].a, blend(*large)[0].a)
    assert exported.package_name(blend, exported.signature(large, {})[0]) in {p.name for p in tmp_path.iterdir()}


def test_a_cache_that_cannot_be_written_still_gives_a_working_function(tmp_path):
    """A read-only home (a robot's image, say) costs the disk copy, not the compile."""
    blocked = tmp_path / "a_file"
    blocked.write_text("not a folder")
    fn = ExportOnFirstCall(blend, blocked / "packages")
    args = inputs()
    with pytest.warns(RuntimeWarning, match="cannot keep a compiled package"):
        torch.testing.assert_close(fn(*args)[1], blend(*args)[1])
    torch.testing.assert_close(fn(*args)[1], blend(*args)[1])  # the package stays loaded for this process
    assert len(fn.variants) == 1 and fn.stored == []


def test_a_loaded_package_leaves_no_extracted_copy_even_when_the_process_ends_with_os_exit(tmp_path):
    """The nodes end with ``os._exit``, which skips the loader's own clean-up: no 2.7 MB folder per engine in /tmp."""
    exported.export(blend, inputs(), {}, tmp_path / "blend.pt2")
    script = (
        "import os, sys, torch\n"
        "from pathlib import Path\n"
        "sys.path.insert(0, sys.argv[2])\n"
        "from test_exported import blend, inputs\n"
        "from sepso_planner.engine import exported\n"
        "package = exported.load(sys.argv[1])\n"
        "mapped = [line.split(maxsplit=5)[5].strip() for line in open('/proc/self/maps') if 'aotinductor_' in line]\n"
        "print(len(mapped), sum(Path(p.removesuffix(' (deleted)')).exists() for p in mapped))\n"
        "torch.testing.assert_close(package(*inputs())[1], blend(*inputs())[1])  # it runs without its files\n"
        "sys.stdout.flush()\n"
        "os._exit(0)\n"
    )
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path / "blend.pt2"), str(Path(__file__).parent)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    mapped, still_there = map(int, done.stdout.split())
    assert mapped >= 1 and still_there == 0
