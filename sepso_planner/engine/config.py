"""Planner configuration: swarm sizes, PI/AT settings, penalty, device.

Units: the paper states α = 30 and δ = 10 in centimetres on its 366 cm map.
Fitness is a length (path length + α·Q^β with Q a count), so expressing the
map in metres divides every fitness by 100; with α = 0.30 m and δ = 0.10 m the
same map in metres makes exactly the same comparisons and truncation
decisions as the paper's centimetre version.  ``pi_interval`` and the
velocity limits are fractions of the search range, so they need no scaling.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import torch

DEVICES = ("auto", "cpu", "cuda")
MAP_WAYPOINTS = 16  # W on a map: a path through a building bends more often than one across the paper's 3.66 m
ROBOT_RADIUS_M = 0.08  # the node's default clearance: a 5 cm robot with a 3 cm margin
# The fields the compiled functions are traced with (shapes, the polish's candidates and rounds, the map's
# samples): a new value is a new compiled engine.  So are the device and prediction switched on or off.
COMPILED_FIELDS = ("groups", "particles", "waypoints", "refine_rounds", "polish_group_bests", "edge_capacity",
                   "grid_samples", "grid_capacity")


def prediction_switches(horizon_s: float, turn_speed: float, replan_s: float) -> tuple[bool, bool]:
    """What of the prediction an engine compiles in: whether it is on, and whether it counts turns."""
    predicts = horizon_s > 0.0
    return predicts, predicts and turn_speed > 0.0 and replan_s > 0.0


@dataclass(frozen=True)
class PlannerConfig:
    """Everything that shapes a plan except the scene and the hyper-parameters."""

    groups: int = 8  # G
    particles: int = 170  # N per group
    waypoints: int = 8  # W free waypoints between start and goal
    max_iterations: int | None = None  # None: 50 with AT, 30 without (the paper's)
    gamma: float = 0.25  # PI: fraction of each group seeded around the prior path
    pi_interval: float = 0.5  # PI: seed half-width, fraction of range / (W + 1)
    truncation_window: int = 20  # AT: TW
    delta: float = 0.10  # AT: std threshold on the best fitness, metres
    min_iterations: int = 5  # AT never stops before this many (0.2·TW + 1 as in the authors' code)
    at_read_every: int = 0  # host reads of AT's test every k iterations, tested on the device between (0: CUDA 8, CPU 1)
    time_budget_s: float = 0.0  # stop once a free path is known and this long has passed (0: off, the paper's)
    max_plan_time_s: float = 0.0  # give up after this long without a free path (0: off, the paper's)
    alpha: float = 0.30  # penalty weight, metres
    beta: float = 4.0  # penalty exponent
    use_pi: bool = True
    use_at: bool = True
    shortcut: bool = True  # polish the answer: shortcut, then tighten (off: the paper's raw output)
    refine_rounds: int = 4  # tightening sweeps of the polish (0: shortcut only; 8 shortened paths by 0.01 %)
    polish_group_bests: bool = True  # also polish each group's best and return the shortest free result
    prediction_horizon_s: float = 0.0  # moving-obstacle prediction horizon, seconds (0: off)
    prediction_weight: float = 0.30  # α_p of the prediction penalty α_p·Q_p^β, metres
    robot_speed: float = 0.3  # m/s along the path, to time where the robot meets moving obstacles
    prediction_spread: float = 0.0  # m/s: predicted clearance grows by this per second (velocity changes)
    prediction_near_s: float = 0.0  # s: a predicted contact this soon counts twice in Q_p (imminent; 0: off)
    prediction_turn_speed: float = 0.0  # m/s: movers may turn at up to this, unseen until the next plan (0: off)
    prediction_replan_s: float = 0.0  # s: until the next plan, what a turn has to reach the robot in (0: off)
    device: str = "auto"
    seed: int = 0
    compile: bool = True  # torch.compile the iteration (start-up cost, then fast)
    edge_capacity: int | None = None  # padded obstacle edges; None: power of two >= scene
    grid_samples: int = 16  # clearance samples per path segment on a map (sepso_planner.engine.grid_map)
    grid_capacity: int | None = None  # map cells padded to; None: power of two >= the map's

    def __post_init__(self):
        for name in ("groups", "particles", "waypoints", "truncation_window", "min_iterations", "grid_samples"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if self.max_iterations is not None and (not isinstance(self.max_iterations, int) or self.max_iterations < 1):
            raise ValueError(f"max_iterations must be a positive integer or None, got {self.max_iterations!r}")
        if isinstance(self.at_read_every, bool) or not isinstance(self.at_read_every, int) or self.at_read_every < 0:
            raise ValueError(f"at_read_every must be a non-negative integer, got {self.at_read_every!r}")
        if isinstance(self.refine_rounds, bool) or not isinstance(self.refine_rounds, int) or self.refine_rounds < 0:
            raise ValueError(f"refine_rounds must be a non-negative integer, got {self.refine_rounds!r}")
        for name in ("edge_capacity", "grid_capacity"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
                raise ValueError(f"{name} must be a positive integer or None, got {value!r}")
        _check_range("gamma", self.gamma, 0.0, 1.0)
        _check_range("pi_interval", self.pi_interval, 0.0, 10.0)
        _check_range("delta", self.delta, 0.0, math.inf)
        _check_range("time_budget_s", self.time_budget_s, 0.0, 3600.0)
        _check_range("max_plan_time_s", self.max_plan_time_s, 0.0, 3600.0)
        _check_range("alpha", self.alpha, 0.0, math.inf)
        _check_range("beta", self.beta, 0.0, 16.0)
        _check_range("prediction_horizon_s", self.prediction_horizon_s, 0.0, 600.0)
        _check_range("prediction_weight", self.prediction_weight, 0.0, math.inf)
        _check_range("robot_speed", self.robot_speed, 1e-3, 100.0)
        _check_range("prediction_spread", self.prediction_spread, 0.0, 100.0)
        _check_range("prediction_near_s", self.prediction_near_s, 0.0, 600.0)
        _check_range("prediction_turn_speed", self.prediction_turn_speed, 0.0, 100.0)
        _check_range("prediction_replan_s", self.prediction_replan_s, 0.0, 60.0)
        if self.device not in DEVICES and not self.device.startswith("cuda:"):
            raise ValueError(f"device must be one of {DEVICES} or 'cuda:N', got {self.device!r}")
        if self.device.startswith("cuda") and not torch.cuda.is_available():
            raise ValueError(f"device {self.device!r} requested but CUDA is not available")

    @property
    def iteration_budget(self) -> int:
        """The maximum iterations per plan (T in the inertia schedule)."""
        if self.max_iterations is not None:
            return self.max_iterations
        return 50 if self.use_at else 30

    @property
    def predicts(self) -> bool:
        """Whether the fitness has the moving-obstacle prediction term."""
        return prediction_switches(self.prediction_horizon_s, self.prediction_turn_speed, self.prediction_replan_s)[0]

    @property
    def turns(self) -> bool:
        """Whether the prediction term also counts where the movers could be if they turned now (compiled in)."""
        return prediction_switches(self.prediction_horizon_s, self.prediction_turn_speed, self.prediction_replan_s)[1]

    @property
    def dims(self) -> int:
        """D = 2·W: the particle dimension (x block, then y block, as in the paper)."""
        return 2 * self.waypoints

    def torch_device(self) -> torch.device:
        """The device ``auto`` resolves to: CUDA when present, else CPU."""
        if self.device == "auto":
            return torch.device("cuda" if torch.cuda.is_available() else "cpu")
        return torch.device(self.device)

    def with_changes(self, **changes) -> "PlannerConfig":
        """A validated copy with some fields changed."""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return asdict(self)


def _check_range(name: str, value, lo: float, hi: float) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite number in ``[lo, hi]``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{name} must be in [{lo}, {hi}], got {value!r}")
