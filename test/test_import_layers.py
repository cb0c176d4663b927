"""Imports run one way: engine <- messages, sim <- nodes, evolver <- demo <- bench.

Read with ``ast`` from the source tree, so a module that is never imported by a
test is checked too, and lazy imports inside functions count like top-level ones.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("sepso_planner", "sepso_sim", "sepso_msgs_json")

# Each unit and its layer; a module may import its own unit and units of lower layers.
LAYERS = {
    "sepso_planner": 0,  # the root package: only the version
    "sepso_planner.engine": 0,
    "sepso_msgs_json": 1,
    "sepso_sim": 1,
    "sepso_planner.nodes": 2,
    "sepso_planner.evolver": 2,
    "sepso_planner.demo": 3,
}
# What the engine may import besides itself and the standard library.
ENGINE_THIRD_PARTY = {"numpy", "torch", "yaml", "scipy", "ament_index_python"}  # scipy: the map's distance transform


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def unit_of(module: str) -> str:
    """The longest unit name that ``module`` lies in."""
    return max((u for u in LAYERS if module == u or module.startswith(u + ".")), key=len)


def imports_of(path: Path, module: str | None = None) -> set[str]:
    """Absolute names of every module ``path`` (module ``module``) imports, relative imports resolved."""
    package = (module or module_name(path)).split(".")
    if path.name != "__init__.py":
        package.pop()
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            names.add(target)
            names.update(f"{target}.{a.name}" for a in node.names)  # `from pkg import module`
    return names


def sources():
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def project_imports(path: Path, module: str | None = None) -> set[str]:
    found = {n for n in imports_of(path, module) if n.split(".")[0] in PACKAGES}
    # `from sepso_planner.engine import scene` adds both names; keep only real modules.
    return {n for n in found if (ROOT / n.replace(".", "/")).with_suffix(".py").is_file()
            or (ROOT / n.replace(".", "/") / "__init__.py").is_file()}


def violations(path: Path, module: str | None = None) -> list[str]:
    """Every project import of ``path`` that goes sideways or up the layers."""
    module = module or module_name(path)
    unit = unit_of(module)
    found = []
    for target in sorted(project_imports(path, module)):
        other = unit_of(target)
        if other != unit and LAYERS[other] >= LAYERS[unit]:
            found.append(f"{module} ({unit}, layer {LAYERS[unit]}) imports {target} ({other}, layer {LAYERS[other]})")
    return found


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_run_down_the_layers(path):
    assert violations(path) == []


def test_engine_imports_only_torch_numpy_yaml_scipy():
    for path in (ROOT / "sepso_planner" / "engine").rglob("*.py"):
        for name in imports_of(path):
            top = name.split(".")[0]
            if top in PACKAGES:
                assert name.startswith("sepso_planner.engine"), f"{path.name} imports {name}"
            else:
                assert top in sys.stdlib_module_names or top in ENGINE_THIRD_PARTY, f"{path.name} imports {name}"


def test_root_package_imports_nothing_of_the_project():
    assert project_imports(ROOT / "sepso_planner" / "__init__.py") == set()


def test_nothing_installed_imports_the_benchmarks():
    bench_modules = {p.stem for p in (ROOT / "bench").rglob("*.py")} | {"benchlib"}
    for path in sources():
        tops = {n.split(".")[0] for n in imports_of(path)}
        assert not tops & bench_modules, f"{path.relative_to(ROOT)} imports {tops & bench_modules}"
        assert "ompl" not in tops, f"{path.relative_to(ROOT)} imports ompl, a benchmark-only library"


def test_layer_check_sees_a_violation(tmp_path):
    """The check itself: an engine module importing the sim or, relatively, a node is caught."""
    fake = tmp_path / "x.py"
    fake.write_text("from sepso_sim import scenario\n\ndef f():\n    from ..nodes import spin\n")
    targets = {line.split(" imports ")[1].split(" (")[0] for line in violations(fake, "sepso_planner.engine.x")}
    assert {"sepso_planner.nodes.spin", "sepso_sim.scenario"} <= targets


def test_only_the_ray_backend_imports_ray():
    """Ray is a dependency of the evolver's Ray backend alone: the engine, the nodes and the local evolver never import it."""
    backend = ROOT / "sepso_planner" / "evolver" / "ray_backend.py"
    for path in sources():
        if path != backend:
            assert "ray" not in {n.split(".")[0] for n in imports_of(path)}, f"{path.relative_to(ROOT)} imports ray"
    assert "ray" in imports_of(backend)


def test_the_planner_node_and_a_local_evolve_run_load_no_ray(tmp_path):
    """At run time too: the node module and a whole local evolver run leave ray out of sys.modules."""
    code = (
        "import sys\n"
        "import sepso_planner.nodes.planner_node\n"
        "from sepso_planner.evolver import cli\n"
        "assert cli.main(['--problem', 'sphere', '--dims', '2', '--particles', '2', '--iterations', '2', '--evolutions', '1',"
        " '--candidates-per-group', '1', '--no-compile', '--out', 'x.yaml', '--log-dir', 'log']) == 0\n"
        "print(sorted(m for m in sys.modules if m == 'ray' or m.startswith('ray.')))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
