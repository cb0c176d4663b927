"""The scenario parts of a path objective: ``--scenario`` and ``--holdout`` specs, and what each part scores.

A spec is ``NAME_OR_PATH[:key=value]...``: a shipped scenario (``paper``,
``crowded``, ``nonconvex``, ``large``, ``depot``, ``warehouse``) or a
scenario YAML file, with the keys ``frames``, ``step`` (plan every n-th
frame), ``repeats`` (independent lower runs per candidate, each on its own
random numbers) and ``frame`` (the frame ``--objective lfv`` scores); a key
left out takes the command's ``--frames``, ``--frame-step``, ``--repeats``
or ``--frame``.  Two more keys say what is planned: ``waypoints`` and
``radius`` (the robot's, metres).  Left out, a scenario with a map is
planned as the node plans on a map (16 waypoints, the node's 0.08 m
radius) and one without as the paper plans (the config's 8 waypoints, a
point robot).  The text as given is the part's label: its column in the
history and its line in the curve.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from sepso_planner.engine.config import MAP_WAYPOINTS, ROBOT_RADIUS_M, PlannerConfig
from sepso_sim import scenario as scenario_io

from . import problems
from .objectives import EpisodeObjective, LFVObjective

# spec key -> ScenarioSpec field; the command's defaults fill the first four
SPEC_KEYS = {"frames": "frames", "step": "frame_step", "repeats": "repeats", "frame": "frame",
             "waypoints": "waypoints", "radius": "radius"}


@dataclass(frozen=True)
class ScenarioSpec:
    """One part: a scenario, its frames and its repeats."""

    label: str
    name: str
    frames: int = 20
    frame_step: int = 1
    repeats: int = 1
    frame: int = 0
    waypoints: int | None = None  # None: the scenario's kind decides (see the module's doc)
    radius: float | None = None  # metres; None: as waypoints

    def settings(self, objective: str) -> dict:
        """What defines the part for ``objective`` (``episode`` or ``lfv``): the run's settings keep it."""
        keep = ("frame",) if objective == "lfv" else ("frames", "frame_step")
        return {k: v for k, v in asdict(self).items()
                if k in ("label", "name", "repeats", "waypoints", "radius", *keep)}

    def planned_as(self, config: PlannerConfig, on_map: bool) -> tuple[PlannerConfig, float]:
        """The config (``waypoints`` set) and robot radius this part is planned with."""
        waypoints = self.waypoints or (MAP_WAYPOINTS if on_map else config.waypoints)
        radius = self.radius if self.radius is not None else (ROBOT_RADIUS_M if on_map else 0.0)
        return config.with_changes(waypoints=waypoints), radius


def parse_spec(text: str, defaults: dict) -> ScenarioSpec:
    """The part ``text`` names, its unnamed keys from ``defaults`` (field -> value)."""
    name, *pairs = text.split(":")
    values = {k: defaults[k] for k in SPEC_KEYS.values() if k in defaults}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not name or not sep or key not in SPEC_KEYS:
            raise ValueError(f"{text!r}: expected NAME[:key=value]... with keys {', '.join(SPEC_KEYS)}")
        kind, least = (float, 0.0) if key == "radius" else (int, 0 if key == "frame" else 1)
        try:
            number = kind(value)
        except ValueError:
            raise ValueError(f"{text!r}: {key} must be {'a number' if kind is float else 'an integer'}, "
                             f"got {value!r}") from None
        if not number >= least or number == float("inf"):
            raise ValueError(f"{text!r}: {key} must be >= {least} and finite, got {number}")
        values[SPEC_KEYS[key]] = number
    return ScenarioSpec(text, name, **values)


def parse_specs(texts: list[str], defaults: dict) -> tuple[ScenarioSpec, ...]:
    """Every part of ``texts``; two parts may not share a label."""
    specs = tuple(parse_spec(t, defaults) for t in texts)
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"a scenario is named twice: {labels}")
    return specs


def objective_for(spec: ScenarioSpec, objective: str, config: PlannerConfig, device, *, iterations: int,
                  aggregate: str, iteration_weight: float, no_path_penalty: float, compile: bool):
    """The objective that scores candidates on part ``spec`` (``objective``: ``episode`` or ``lfv``)."""
    scenario = scenario_io.load(spec.name)
    config, radius = spec.planned_as(config, scenario.grid is not None)
    if objective == "lfv":
        frame = problems.scenario_frames(scenario, spec.frame + 1, config, device, robot_radius=radius)[spec.frame]
        return LFVObjective(frame, config.particles, iterations, spec.repeats, compile, aggregate)
    frames = tuple(problems.scenario_frames(scenario, spec.frames, config, device, step=spec.frame_step,
                                            robot_radius=radius))
    return EpisodeObjective(frames, config, spec.repeats, iteration_weight, no_path_penalty, compile)
