"""SEPSO path planner: DTPSO on the path problem with priori initialisation and auto truncation.

``Planner.plan(scene, start, goal)`` answers one frame.  Between calls it keeps
the previous best path for PI (a fraction γ of every group is seeded around
it; the first call, or one after ``reset()``, seeds around the straight line).
AT stops a plan once the best fitness has varied by less than δ (standard
deviation over the last TW iterations) and the best path is collision-free.
With a time budget the plan also stops once a collision-free path is known
and one more iteration plus the final polish would overrun it (an anytime
planner's deadline: a frame that AT would take 25 iterations to settle no
longer holds up the next one).
Whatever stops it, the answer is the best collision-free path seen, if any,
polished (:mod:`sepso_planner.engine.refine`) together with the group bests: the
shortest polished candidate that passes the exact check is returned.  With
moving-obstacle prediction on, the polish never raises a candidate's
predicted contacts, and the lowest length plus prediction penalty wins.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections import deque
from typing import Callable, NamedTuple

import numpy as np
import torch

from . import native_contact, swarm
from .exported import ExportOnFirstCall
from .config import PlannerConfig
from .geometry import contact_count, contact_count_lanes, points_in_collision, to_lanes
from .grid_route import route, swept
from .hyperparams import HyperParams
from .path_problem import PathTensors, Prediction, evaluate, predicted_contacts, prediction_penalty, straight_waypoints
from .scene import Scene, edge_capacity_for
from .refine import polish
from .status import PlanResult, PlanStatus, StopReason
from .truncation import DeviceTruncation, population_std, unless


AT_READ_EVERY_CUDA = 8  # iterations between host reads of AT's flag on CUDA (the CPU reads every one)
GOAL_JUMP_M = 0.5  # on a map, a goal that moved further than this since the last plan gets a fresh grid route


class FreeBest(NamedTuple):
    """The best collision-free particle seen during one plan."""

    x: torch.Tensor  # (D,)
    f: torch.Tensor  # ()


def _stages(marks: list[tuple[str, float]]) -> dict[str, float]:
    """Seconds of each stage from ``(name, perf_counter at its end)`` marks, the first one the start."""
    return {name: t - before for (_, before), (name, t) in zip(marks, marks[1:])}


def fold_free_best(best: FreeBest, x: torch.Tensor, fitness: torch.Tensor, q: torch.Tensor) -> FreeBest:
    """Keep the better of ``best`` and the fittest particle of ``x`` ``(D, G, N)`` with no contact."""
    d = x.shape[0]
    masked = torch.where(q == 0, fitness, torch.full_like(fitness, math.inf)).reshape(-1)  # (B,)
    idx = masked.argmin().view(1)
    f = masked.index_select(0, idx).view(())
    candidate = x.reshape(d, -1).index_select(1, idx).view(d)
    return FreeBest(torch.where(f < best.f, candidate, best.x), torch.minimum(f, best.f))


def tensor_iteration(state, best, problem, params, w, r, lower, upper, alpha, beta, radius):
    """One DTPSO iteration (Algorithm 1): evaluate, update bests, move every particle."""
    fitness, q = evaluate(state.x, problem, alpha, beta, radius)
    state = swarm.update_bests(state, fitness)
    best = fold_free_best(best, state.x, fitness, q)
    state = swarm.move(state, params, w, r, lower, upper)
    return state, best


class EngineFunctions(NamedTuple):
    """The three tensor functions a plan calls, eager or compiled: the iteration, the exact contact kernel, the polish."""

    step: Callable  # tensor_iteration's signature
    kernel: Callable  # contact_count_lanes's
    polish: Callable  # refine.polish's


EAGER = EngineFunctions(tensor_iteration, contact_count_lanes, polish)


def compiled_fields(device: torch.device) -> tuple[str, ...]:
    """The engine functions that are compiled for ``device``: all three, except the kernel where the native one
    runs (the CPU), as an eager call of a plan's few-point check runs it in about 30 us, a compiled one 150-200."""
    native = native_contact.AVAILABLE and device.type == "cpu"
    return tuple(name for name in EngineFunctions._fields if not (native and name == "kernel"))


def default_functions(config: PlannerConfig, iteration: Callable | None = None) -> EngineFunctions:
    """The functions a planner for ``config`` runs unless given others: compiled in this process when
    ``config.compile`` (those of :func:`compiled_fields`, into AOTInductor packages at their first call of each
    signature: :mod:`.exported`); a custom ``iteration`` runs as given, beside the eager kernel."""
    if not config.compile:
        return EAGER._replace(step=iteration or tensor_iteration)
    compiled = compiled_fields(config.torch_device()) if iteration is None else ("polish",)
    chosen = EngineFunctions(*(ExportOnFirstCall(fn) if name in compiled else fn
                               for name, fn in zip(EngineFunctions._fields, EAGER)))
    return chosen if iteration is None else chosen._replace(step=iteration)


class SearchSetup(NamedTuple):
    """What a plan's search needs that stays put between frames: box ``(D,)``, group parameters, inertias."""

    lower: torch.Tensor  # (D,)
    upper: torch.Tensor  # (D,)
    params: swarm.GroupParams
    inertias: tuple  # iteration_budget tensors (1, G, 1): w at iteration k


class Planner:
    """Stateful planner for a stream of frames (one scene, start and goal per call)."""

    def __init__(self, config: PlannerConfig, hyper: HyperParams, iteration: Callable | None = None,
                 functions: EngineFunctions | None = None):
        """``functions``, if given, are run instead of :func:`default_functions` (say, compiled elsewhere
        ahead of time for this configuration: :mod:`sepso_planner.engine.engine_store`)."""
        if hyper.groups != config.groups:
            raise ValueError(
                f"hyper-parameters have {hyper.groups} groups but the planner is configured for {config.groups}"
            )
        self.config = config
        self.hyper = hyper
        self.device = config.torch_device()
        self.dtype = torch.float32
        self._generator = torch.Generator(device=self.device)
        self._generator.manual_seed(config.seed)
        self.functions = functions or default_functions(config, iteration)
        self._read_every = config.at_read_every or (AT_READ_EVERY_CUDA if self.device.type == "cuda" else 1)
        self._capacity = config.edge_capacity or 0
        self._prior: np.ndarray | None = None  # (W, 2) previous best waypoints
        self._prior_goal: np.ndarray | None = None  # (2,) the goal the previous path led to
        self._routed_for_movers = False  # whether the last plan's route was made because its prior would meet a mover
        self._finish_s = 0.0  # how long the last plan's polish and result took: the time budget reserves it
        self._scalars: dict[str, tuple[float, torch.Tensor]] = {}  # role -> (value, () tensor holding it)
        self._setup: tuple | None = None  # (key, SearchSetup) of the last bounds planned in

    @property
    def capacity(self) -> int:
        """Obstacle edges this engine's tensors are padded to (fixed when ``config.edge_capacity`` is set)."""
        return self._capacity

    def take_memory(self, other: "Planner") -> None:
        """Continue ``other``'s stream: its previous path (PI) and its last finish time (the time budget)."""
        if other.config.waypoints == self.config.waypoints:
            self._prior, self._prior_goal = other._prior, other._prior_goal
        self._finish_s = other._finish_s

    @contextlib.contextmanager
    def separate_memory(self):
        """Plans made inside are a stream of their own (a request apart from the frames, say).

        They start from the straight line, and afterwards the stream's previous
        path, finish time and random numbers are as they were, so its next plan
        is the one it would have made anyway.
        """
        saved = self._prior, self._prior_goal, self._finish_s, self._generator.get_state()
        self._prior = None
        try:
            yield self
        finally:
            self._prior, self._prior_goal, self._finish_s = saved[:3]
            self._generator.set_state(saved[3])

    def blocked(self, scene: Scene, points) -> np.ndarray:
        """For each point ``(K, 2)``: True if it is not finite, outside the bounds, or within the radius of an obstacle.

        Uses the uncompiled check: ``K`` varies, and a compiled kernel would
        compile again for every new count.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        b = scene.bounds
        usable = np.isfinite(pts).all(1) & (pts[:, 0] >= b.xmin) & (pts[:, 0] <= b.xmax) & (pts[:, 1] >= b.ymin) & (pts[:, 1] <= b.ymax)
        tensors = scene.to_tensors(self.config.edge_capacity or edge_capacity_for(scene.num_edges), self.device, self.dtype,
                                   grid_samples=self.config.grid_samples, grid_capacity=self.config.grid_capacity)
        as_t = torch.as_tensor(np.nan_to_num(pts), dtype=self.dtype, device=self.device)
        hits = points_in_collision(as_t, tensors.edges, scene.robot_radius).cpu().numpy()
        return ~usable | hits

    def nearest_free(self, scene: Scene, point, tolerance: float, rings: int = 8, per_ring: int = 32) -> np.ndarray | None:
        """``point`` if it is free, else the nearest free point found within ``tolerance`` metres, else None.

        Candidates lie on ``rings`` circles out to ``tolerance``, ``per_ring``
        to a circle, and are tried nearest first (a goal tolerance, as
        ``nav_msgs/GetPlan`` means it).
        """
        p = np.asarray(point, dtype=np.float64).reshape(2)
        radii = tolerance * np.arange(1, rings + 1) / rings if tolerance > 0 else np.zeros(0)  # (R,)
        angles = 2 * np.pi * np.arange(per_ring) / per_ring  # (A,)
        ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (A, 2)
        candidates = np.concatenate([p[None], (p + radii[:, None, None] * ring[None]).reshape(-1, 2)])  # (1 + R·A, 2)
        free = np.flatnonzero(~self.blocked(scene, candidates))
        return candidates[free[0]] if free.size else None

    def _scalar(self, role: str, value: float) -> torch.Tensor:
        """The () tensor of ``role`` (alpha, beta, the prediction's numbers) holding ``value``, refilled in place.

        torch.compile specialises on Python floats: a new alpha would otherwise
        compile the whole step again.  One tensor per role, as the compiled step
        also guards on which of its inputs are the same tensor.  The robot radius
        stays a float: as a tensor inside the contact kernel it made a plan of
        the paper scene 2.2x slower (10.9 -> 23.9 ms, one thread), so a new
        radius is a new compiled variant (the node builds it off the executor).
        """
        held = self._scalars.get(role)
        if held is None:
            held = (value, torch.tensor(value, dtype=self.dtype, device=self.device))
        elif held[0] != value:
            held = (value, held[1].fill_(value))
        self._scalars[role] = held
        return held[1]

    def reset(self, seed: int | None = None) -> None:
        """Forget the previous path (the next plan seeds PI around the straight line); reseed if ``seed`` is given."""
        self._prior, self._routed_for_movers = None, False
        if seed is not None:
            self._generator.manual_seed(seed)

    def warmup(self, scene: Scene) -> float:
        """Compile and run once on ``scene`` so the first real plan runs at full speed; returns seconds.

        The warm-up plan needs a start and goal that the request check lets
        through, or the iteration is never compiled and the first real plan
        pays for it (0.6-0.8 s on the paper's frame 0): see :meth:`warmup_pair`.
        The random stream is put back, so the plans after it draw what they
        would have drawn without it.
        """
        t0 = time.perf_counter()
        drawn = self._generator.get_state()
        start, goal = self.warmup_pair(scene)
        result = self.plan(scene, start, goal)
        if self.config.shortcut and not result.collision_free:  # compile the polish the plan skipped
            problem = self._problem_tensors(scene, start, goal)
            line = torch.as_tensor(self._prior_vector(start, goal, straight=True), dtype=self.dtype, device=self.device)
            self._polish_best(line.expand(self._candidate_count(), -1), problem, scene.robot_radius)
        self.reset()
        self._generator.set_state(drawn)
        self._finish_s = 0.0  # it timed the polish's compilation, not a plan's finish
        return time.perf_counter() - t0

    def warmup_pair(self, scene: Scene, lattice: int = 9) -> tuple[np.ndarray, np.ndarray]:
        """A start and goal for the warm-up: a quarter in from opposite corners if both are free, else the
        first and last free points of a ``lattice`` x ``lattice`` grid inside the bounds (else the corners anyway)."""
        lower, upper = np.array(scene.bounds.lower), np.array(scene.bounds.upper)
        pair = np.stack([0.75 * lower + 0.25 * upper, 0.25 * lower + 0.75 * upper])  # (2, 2) inside: a map's rim is blocked
        if not self.blocked(scene, pair).any():
            return pair[0], pair[1]
        frac = (np.arange(lattice) + 0.5) / lattice  # (L,)
        u, v = np.meshgrid(frac, frac, indexing="ij")
        points = lower + np.stack([u.ravel(), v.ravel()], axis=1) * (upper - lower)  # (L·L, 2)
        free = points[~self.blocked(scene, points)]
        return (free[0], free[-1]) if len(free) >= 2 else (pair[0], pair[1])

    def plan(self, scene: Scene, start, goal) -> PlanResult:
        """Plan from ``start`` to ``goal`` (metres) through ``scene``.

        The result's ``stages`` times each part: ``check`` (scene tensors and
        the request check), ``route`` (a map's grid route), ``setup`` (search
        box, group parameters, initial swarm), ``iterations`` and ``finish``
        (polish and answer).
        """
        marks = [("start", time.perf_counter())]
        t0 = marks[0][1]
        start = np.asarray(start, dtype=np.float64).reshape(2)
        goal = np.asarray(goal, dtype=np.float64).reshape(2)
        problem = self._problem_tensors(scene, start, goal)
        rejection = self._check_request(scene, problem, start, goal)
        marks.append(("check", time.perf_counter()))
        if rejection is not None:
            return PlanResult(rejection[0], message=rejection[1], elapsed_s=marks[-1][1] - t0, stages=_stages(marks))
        routed = scene.grid is not None and self.config.use_pi and self._route_prior(scene, problem, start, goal)
        self._prior_goal = goal
        marks.append(("route", time.perf_counter()))
        setup = self._setup_for(scene)
        lower, upper, params = setup.lower, setup.upper, setup.params
        state = swarm.init_state(*self._initial_swarm(start, goal, lower, upper, params, routed))
        best = FreeBest(state.x[:, 0, 0].clone(), torch.tensor(math.inf, dtype=self.dtype, device=self.device))
        cfg = self.config
        deadline = t0 + cfg.time_budget_s if cfg.time_budget_s > 0 else math.inf
        give_up = t0 + cfg.max_plan_time_s if cfg.max_plan_time_s > 0 else math.inf
        marks.append(("setup", time.perf_counter()))
        state, best, iterations, reason = self._run(state, best, problem, setup, scene.robot_radius, deadline, give_up)
        marks.append(("iterations", time.perf_counter()))
        result = self._result(state, best, problem, scene, iterations, reason, t0)
        marks.append(("finish", time.perf_counter()))
        self._finish_s = marks[-1][1] - marks[-2][1]
        return dataclasses.replace(result, stages=_stages(marks))

    # -- internals -------------------------------------------------------

    def _problem_tensors(self, scene: Scene, start: np.ndarray, goal: np.ndarray) -> PathTensors:
        capacity = self.config.edge_capacity or max(self._capacity, edge_capacity_for(scene.num_edges))
        self._capacity = capacity
        st = scene.to_tensors(capacity, self.device, self.dtype, grid_samples=self.config.grid_samples,
                              grid_capacity=self.config.grid_capacity)
        as_t = lambda a: torch.as_tensor(np.nan_to_num(a), dtype=self.dtype, device=self.device)  # noqa: E731
        return PathTensors(as_t(start), as_t(goal), st.edges, self._prediction(scene, capacity))

    def _prediction(self, scene: Scene, capacity: int) -> Prediction | None:
        """The moving obstacles and settings of the prediction term, or None when it is off."""
        cfg = self.config
        if not cfg.predicts:
            return None
        mt = scene.to_tensors(capacity, self.device, self.dtype, moving_only=True)
        return Prediction(
            mt.edges, mt.edge_v,
            speed=self._scalar("speed", cfg.robot_speed), horizon=self._scalar("horizon", cfg.prediction_horizon_s),
            weight=self._scalar("weight", cfg.prediction_weight), spread=self._scalar("spread", cfg.prediction_spread),
            near=self._scalar("near", cfg.prediction_near_s),
            turn_speed=self._scalar("turn_speed", cfg.prediction_turn_speed) if cfg.turns else None,
            replan_s=self._scalar("replan_s", cfg.prediction_replan_s) if cfg.turns else None,
        )

    def _check_request(self, scene, problem, start, goal):
        for name, p in (("start", start), ("goal", goal)):
            if not np.all(np.isfinite(p)):
                return PlanStatus.OUT_OF_BOUNDS, f"{name} {p.tolist()} is not finite"
            if not scene.bounds.contains(*p):
                return PlanStatus.OUT_OF_BOUNDS, f"{name} {p.tolist()} is outside the map bounds {scene.bounds}"
        points = torch.stack([problem.start, problem.goal])
        hits = points_in_collision(points, problem.edges, scene.robot_radius, self.functions.kernel).tolist()
        if hits[0]:
            return PlanStatus.START_IN_COLLISION, f"start {start.tolist()} is inside or too close to an obstacle"
        if hits[1]:
            return PlanStatus.GOAL_IN_COLLISION, f"goal {goal.tolist()} is inside or too close to an obstacle"
        return None

    def _route_prior(self, scene: Scene, problem: PathTensors, start: np.ndarray, goal: np.ndarray) -> bool:
        """On a map, make a grid route PI's prior when one is due; whether it did.

        A fresh route (first plan, a goal jump, the last path blocked) keeps
        off the movers as they are now: a track would shut a corridor that a
        mover walks along, where the swarm can dodge it.  A route for a last
        path that would meet a mover keeps off their tracks over the horizon
        (:func:`grid_route.swept`); if none is open, the last path stays.
        """
        reason = self._route_reason(problem, start, goal, scene.robot_radius)
        if reason is None:
            return False
        circles = scene.bounding_circles()  # (M, 5)
        cfg = self.config
        fresh = reason == "fresh"
        keep_off = circles[:, :3] if fresh else swept(circles, cfg.prediction_horizon_s, start, cfg.robot_speed)
        prior = route(scene.grid, start, goal, scene.robot_radius, cfg.waypoints, keep_off)
        if prior is None and not fresh:
            return False
        self._prior = prior
        return True

    def _route_reason(self, problem: PathTensors, start: np.ndarray, goal: np.ndarray, radius: float) -> str | None:
        """``"fresh"``, ``"movers"`` or None: why PI should start from a grid route this frame.

        Fresh when there is no previous path, the goal jumped or the
        previous path is now blocked; movers when (prediction on) it would
        meet a mover within the horizon, as a few iterations a frame rarely
        find the way round a walker crossing it.  A path that still would
        after a route for the movers leaves the next frame to the swarm: a
        mover that no route avoids would otherwise cost a route every frame.
        """
        if self._prior is None or self._prior_goal is None or np.linalg.norm(goal - self._prior_goal) > GOAL_JUMP_M:
            return "fresh"
        path = np.concatenate([start[None], self._prior, goal[None]])  # (W + 2, 2)
        as_t = torch.as_tensor(path, dtype=self.dtype, device=self.device)[None]
        if contact_count(as_t, problem.edges, radius)[0] > 0:  # eager: one path, any edge count
            return "fresh"
        routed_for_movers, self._routed_for_movers = self._routed_for_movers, False
        if routed_for_movers or self._predicted_contacts(path, problem, radius)[0] == 0:
            return None
        self._routed_for_movers = True
        return "movers"

    def _search_box(self, scene: Scene) -> tuple[torch.Tensor, torch.Tensor]:
        """Lower and upper bounds ``(D,)``: the x block then the y block."""
        w, b = self.config.waypoints, scene.bounds
        lower = torch.tensor([b.xmin] * w + [b.ymin] * w, dtype=self.dtype, device=self.device)
        upper = torch.tensor([b.xmax] * w + [b.ymax] * w, dtype=self.dtype, device=self.device)
        return lower, upper

    def _uniform(self, *shape) -> torch.Tensor:
        return torch.rand(shape, generator=self._generator, device=self.device, dtype=self.dtype)

    def _prior_vector(self, start: np.ndarray, goal: np.ndarray, straight: bool = False) -> np.ndarray | None:
        """The PI centre ``(D,)``: the previous best path, else (or if ``straight``) the straight line."""
        if not (self.config.use_pi or straight):
            return None
        w = self.config.waypoints
        prior = None if straight else self._prior
        if prior is None:
            prior = straight_waypoints(start, goal, w)  # (W, 2)
        return np.concatenate([prior[:, 0], prior[:, 1]])

    def _initial_swarm(self, start, goal, lower, upper, params, routed: bool = False):
        """Uniform positions, a fraction γ of each group seeded around the PI centre (a fresh grid route if ``routed``)."""
        cfg = self.config
        d, g, n = cfg.dims, cfg.groups, cfg.particles
        span = (upper - lower)[:, None, None]  # (D, 1, 1)
        x = lower[:, None, None] + span * self._uniform(d, g, n)  # (D, G, N)
        v = (2 * self._uniform(d, g, n) - 1) * params.v_max * 0.5  # (D, G, N)
        centre = self._prior_vector(start, goal)
        seeded = int(round(cfg.gamma * n))
        if centre is not None and seeded > 0:
            c = torch.as_tensor(centre, dtype=self.dtype, device=self.device)[:, None, None]
            half = cfg.pi_interval * span / (cfg.waypoints + 1)
            around = c + half * (2 * self._uniform(d, g, seeded) - 1)  # (D, G, seeded)
            x = torch.cat([around, x[:, :, seeded:]], dim=2)
            x = torch.maximum(torch.minimum(x, upper[:, None, None]), lower[:, None, None])
            x[:, 0, 0] = c[:, 0, 0].clamp(lower, upper)  # the prior path itself competes too
            if routed and g > 1:  # and beside a grid route (a detour by construction), the straight line
                line = self._prior_vector(start, goal, straight=True)
                x[:, 1, 0] = torch.as_tensor(line, dtype=self.dtype, device=self.device).clamp(lower, upper)
        return x, v

    def _setup_for(self, scene: Scene) -> "SearchSetup":
        """The search box, group parameters and inertia schedule for ``scene``'s bounds, built once per bounds.

        They change only with the bounds, the waypoints, the iteration budget
        or the hyper-parameter set (the node swaps the last two in place).
        """
        key = (scene.bounds, self.config.waypoints, self.config.iteration_budget, self.hyper)
        held = self._setup
        if held is None or held[0] != key:
            lower, upper = self._search_box(scene)
            params = swarm.group_params(self.hyper, lower, upper)
            budget = self.config.iteration_budget
            inertias = tuple(swarm.inertia(params, k, budget) for k in range(budget))  # one (1, G, 1) tensor each
            held = (key, SearchSetup(lower, upper, params, inertias))
            self._setup = held
        return held[1]

    def _run(self, state, best, problem, setup: "SearchSetup", radius, deadline: float, give_up: float = math.inf):
        """Iterate until AT, the time budget, the plan time limit or the iteration budget stops it.

        With a free path known, the budget stops the search once another
        iteration (as long as the last one) and the finish (as long as the
        last plan's) would end past ``deadline``, a ``perf_counter`` time.
        Without one, the search gives up once another iteration would end
        past ``give_up``: the answer is then no collision-free path, in time.
        With ``at_read_every`` k > 1 (CUDA's default) AT is tested on the
        device and the host reads back every k iterations, so the time
        limits are tested every k iterations, against another k.
        """
        cfg = self.config
        last = time.perf_counter()
        budget, every = cfg.iteration_budget, self._read_every
        history: deque[float] = deque(maxlen=cfg.truncation_window)
        device_at = DeviceTruncation(cfg.truncation_window, cfg.delta, cfg.min_iterations, self.device) \
            if cfg.use_at and every > 1 else None
        params, lower, upper = setup.params, setup.lower, setup.upper
        for k in range(budget):
            w = setup.inertias[k]
            r = self._uniform(3, 1, cfg.groups, cfg.particles)
            alpha, beta = self._scalar("alpha", cfg.alpha), self._scalar("beta", cfg.beta)
            stepped = self.functions.step(state, best, problem, params, w, r, lower, upper, alpha, beta, radius)
            if device_at is None:
                state, best = stepped
                tbest_f, free_f = torch.stack([state.tbest_f, best.f]).tolist()
                history.append(tbest_f)
                if cfg.use_at and k + 1 >= cfg.min_iterations and free_f <= tbest_f and population_std(history) < cfg.delta:
                    return state, best, k + 1, StopReason.AUTO_TRUNCATION
            else:  # past the stop, the iterations run on but are not kept
                state, best = unless(device_at.stopped, state, stepped[0]), unless(device_at.stopped, best, stepped[1])
                device_at.update(state.tbest_f, best.f)
                if (k + 1) % every and k + 1 < budget:
                    continue
                read = torch.stack([best.f.double(), device_at.stopped.double(), device_at.stop_iteration.double()])
                free_f, stopped, stop_iteration = read.tolist()
                if stopped:
                    return state, best, int(stop_iteration), StopReason.AUTO_TRUNCATION
            now = time.perf_counter()
            next_end = now + (now - last) + self._finish_s  # when another iteration (or k) and the finish would be done
            if free_f < math.inf and next_end >= deadline:
                return state, best, k + 1, StopReason.TIME_BUDGET
            if free_f == math.inf and now + (now - last) >= give_up:
                return state, best, k + 1, StopReason.PLAN_TIME_LIMIT
            last = now
        return state, best, budget, StopReason.MAX_ITERATIONS

    def _result(self, state, best, problem, scene, iterations, reason, t0) -> PlanResult:
        radius = scene.robot_radius
        free = bool(torch.isfinite(best.f))
        x = best.x if free else state.tbest_x.reshape(-1)
        full, picked = None, -1
        if free and self.config.shortcut:
            candidates = torch.cat([best.x[None], state.gbest_x[:, :, 0].T])[: self._candidate_count()]  # (C, D)
            full, picked = self._polish_best(candidates, problem, radius)
        if full is None:  # no polish, or (never seen) no polished candidate passed: the raw path
            full = self._full_path(x[None], problem)[0].cpu().numpy().astype(np.float64)  # (W + 2, 2)
        # float32 search-box clipping can land a hair outside the float64 bounds; the next start must not
        full = np.clip(full, scene.bounds.lower, scene.bounds.upper)
        self._prior = full[1:-1]
        length = float(np.linalg.norm(np.diff(full, axis=0), axis=1).sum())
        predicted, penalty = self._predicted_contacts(full, problem, radius)
        fitness = length + penalty if free else float(state.tbest_f)
        status = PlanStatus.OK if free else PlanStatus.NO_COLLISION_FREE_PATH
        message = "" if free else f"no collision-free path found in {iterations} iterations"
        return PlanResult(
            status=status, waypoints=full, length=length, fitness=fitness, iterations=iterations,
            collision_free=free, stop_reason=reason, predicted_contacts=predicted,
            elapsed_s=time.perf_counter() - t0, message=message, polished_from=picked,
        )

    def _predicted_contacts(self, full: np.ndarray, problem: PathTensors, radius: float) -> tuple[int, float]:
        """``Q_p`` of one path ``(P, 2)`` and its penalty ``α_p·Q_p^β``; ``(0, 0.0)`` without prediction."""
        p = problem.prediction
        if p is None:
            return 0, 0.0
        px, py = to_lanes(torch.as_tensor(full, dtype=self.dtype, device=self.device)[None])  # (P, 1)
        q_p = float(predicted_contacts(px, py, p, radius)[0])
        return int(q_p), self.config.prediction_weight * q_p**self.config.beta

    def _candidate_count(self) -> int:
        """How many paths are polished: the best free one, plus each group's best if configured."""
        return 1 + self.config.groups if self.config.polish_group_bests else 1

    def _full_path(self, x: torch.Tensor, problem: PathTensors) -> torch.Tensor:
        """Particles ``(C, D)`` to full paths ``(C, W + 2, 2)`` with start and goal."""
        c, w = x.shape[0], self.config.waypoints
        ends = problem.start.expand(c, 1, 2), problem.goal.expand(c, 1, 2)
        return torch.cat([ends[0], x.reshape(c, 2, w).transpose(1, 2), ends[1]], dim=1)

    def _polish_best(self, candidates: torch.Tensor, problem: PathTensors, radius: float) -> tuple[np.ndarray | None, int]:
        """The best polished candidate ``(C, D)`` that passes the exact check (None if none does), and its index.

        Best is shortest; with prediction, the lowest length plus prediction
        penalty (the polish never raises a candidate's ``Q_p``, so a polished
        path is never worse than its raw one).  The index comes back in the
        same host read as the path.
        """
        raw = self._full_path(candidates, problem)  # (C, P, 2)
        done = self.functions.polish(raw, problem.edges, radius, self.config.refine_rounds, prediction=problem.prediction)
        paths, counts, scores = done.paths, done.counts, done.lengths  # (C, P, 2), (C,), (C,)
        if problem.prediction is not None:
            px, py = to_lanes(paths)  # (P, C)
            scores = scores + prediction_penalty(px, py, problem.prediction, self._scalar("beta", self.config.beta), radius)
        scores = torch.where(counts == 0, scores, torch.full_like(scores, math.inf))  # (C,)
        pick = scores.argmin().view(1)
        answer = torch.cat([scores.index_select(0, pick), pick.to(scores.dtype), paths.index_select(0, pick).reshape(-1)])
        answer = answer.cpu().numpy().astype(np.float64)
        return (answer[2:].reshape(-1, 2), int(answer[1])) if np.isfinite(answer[0]) else (None, -1)
