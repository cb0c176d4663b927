"""``prebuild``: fill the engine store with the engines a planner of given parameters will load.

A node whose engines are not stored compiles them in its own process at
start-up (about 110 s for the paper model's ladder on a 2-core CPU); with
them stored it loads them in about 2 s.  This command builds them ahead of
time, each in a child process as the node builds a rebuild beside planning
(:mod:`sepso_planner.engine.engine_store`), for example while a robot's image
is made or before a demo::

    ros2 run sepso_planner prebuild --params-file planner.yaml --params-file paper.yaml --set particles=180

The parameter files are read as the node reads them (the ``planner``, ``/planner``
or ``/**`` section's ``ros__parameters``, later files and ``--set`` winning),
checked as the node checks them, and one engine per capacity of
``edge_capacities`` is stored under ``engine_store_dir`` with ``torch_threads``
threads.  Engines stored already are left as they are.  Exit code 0 when every
engine is stored, 1 when a build failed, 2 for bad parameters.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import torch
import yaml

from sepso_planner.engine.engine_store import EngineStore, EngineStoreError

from . import planner_params as pp
from .engine_build import warmup_scene

SECTIONS = ("planner", "/planner", "/**")  # the node's name as a params file may spell it


def read_values(params_files: list[Path], sets: list[str]) -> dict:
    """The planner's parameter values: defaults, then each file's section, then ``NAME=VALUE`` items; checked."""
    values = pp.defaults()
    for path in params_files:
        doc = yaml.safe_load(Path(path).read_text()) or {}
        for section in SECTIONS:
            values.update(_known(((doc.get(section) or {}).get("ros__parameters") or {}), f"{path} [{section}]"))
    for item in sets:
        name, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"--set {item!r}: expected NAME=VALUE")
        values.update(_known({name: yaml.safe_load(text)}, "--set"))
    pp.validate(values)
    return values


def _known(params: dict, where: str) -> dict:
    unknown = sorted(set(params) - set(pp.defaults()))
    if unknown:
        raise ValueError(f"{where}: undeclared parameter(s) {unknown}")
    return params


def store_engine(values: dict, capacity: int) -> str:
    """Make sure the engine for ``capacity`` is stored; what was done, as words."""
    config, hyper = pp.engine_config(values, capacity), pp.load_hyper(values)
    scene = warmup_scene(values)
    store = EngineStore(values["engine_store_dir"] or None)
    if store.has(config, scene):
        return "stored already"
    t0 = time.perf_counter()
    store.build(config, hyper, scene)
    return f"built in {time.perf_counter() - t0:.0f} s"


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--params-file", type=Path, action="append", default=[], help="a ROS 2 params file (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="one parameter (repeatable)")
    p.add_argument("--jobs", type=int, default=1, help="engines built at once, one child process each (default 1)")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        values = read_values(args.params_file, args.set)
    except (ValueError, OSError, yaml.YAMLError) as exc:
        print(f"prebuild: {exc}", file=sys.stderr)
        return 2
    if not (values["compile"] and values["prebuilt_engines"]):
        print("prebuild: compile or prebuilt_engines is off: the node loads no stored engines", file=sys.stderr)
        return 2
    if values["torch_threads"] > 0:
        torch.set_num_threads(values["torch_threads"])  # the store keys an engine by the threads it runs with
    capacities = pp.ladder(values)
    failed = 0
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:  # each thread only waits on its child
        for capacity, outcome in zip(capacities, pool.map(lambda cap: _attempt(values, cap), capacities)):
            failed += outcome.startswith("failed")
            print(f"engine for {capacity} edges: {outcome}", flush=True)
    return 1 if failed else 0


def _attempt(values: dict, capacity: int) -> str:
    try:
        return store_engine(values, capacity)
    except EngineStoreError as exc:
        return f"failed: {exc}"


if __name__ == "__main__":
    raise SystemExit(main())
