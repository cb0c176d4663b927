"""The scenario parts of a path objective: ``--scenario`` and ``--holdout`` specs, and what each part scores.

A spec is ``NAME_OR_PATH[:key=value]...``: a shipped scenario (``paper``,
``crowded``, ``nonconvex``, ``large``, ``depot``, ``warehouse``) or a
scenario YAML file, with the keys ``frames``, ``step`` (plan every n-th
frame), ``repeats`` (independent lower runs per candidate, each on its own
random numbers) and ``frame`` (the frame ``--objective lfv`` scores); a key
left out takes the command's ``--frames``, ``--frame-step``, ``--repeats``
or ``--frame``.  The text as given is the part's label: its column in the
history and its line in the curve.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from sepso_planner.engine.config import PlannerConfig

from . import problems
from .objectives import EpisodeObjective, LFVObjective

# spec key -> ScenarioSpec field
SPEC_KEYS = {"frames": "frames", "step": "frame_step", "repeats": "repeats", "frame": "frame"}


@dataclass(frozen=True)
class ScenarioSpec:
    """One part: a scenario, its frames and its repeats."""

    label: str
    name: str
    frames: int = 20
    frame_step: int = 1
    repeats: int = 1
    frame: int = 0

    def settings(self, objective: str) -> dict:
        """What defines the part for ``objective`` (``episode`` or ``lfv``): the run's settings keep it."""
        keep = ("frame",) if objective == "lfv" else ("frames", "frame_step")
        return {k: v for k, v in asdict(self).items() if k in ("label", "name", "repeats", *keep)}


def parse_spec(text: str, defaults: dict) -> ScenarioSpec:
    """The part ``text`` names, its unnamed keys from ``defaults`` (field -> value)."""
    name, *pairs = text.split(":")
    values = {k: defaults[k] for k in SPEC_KEYS.values()}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not name or not sep or key not in SPEC_KEYS:
            raise ValueError(f"{text!r}: expected NAME[:key=value]... with keys {', '.join(SPEC_KEYS)}")
        try:
            number = int(value)
        except ValueError:
            raise ValueError(f"{text!r}: {key} must be an integer, got {value!r}") from None
        if number < (0 if key == "frame" else 1):
            raise ValueError(f"{text!r}: {key} must be >= {0 if key == 'frame' else 1}, got {number}")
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
    if objective == "lfv":
        frame = problems.scenario_frames(spec.name, spec.frame + 1, config, device)[spec.frame]
        return LFVObjective(frame, config.particles, iterations, spec.repeats, compile, aggregate)
    frames = tuple(problems.scenario_frames(spec.name, spec.frames, config, device, step=spec.frame_step))
    return EpisodeObjective(frames, config, spec.repeats, iteration_weight, no_path_penalty, compile)
