"""``planner``: SEPSO in a ROS 2 graph, one plan per obstacle frame.

Topics (relative names):
  in  ``obstacles`` (std_msgs/String, sepso_msgs_json ObstacleArray),
      ``map`` (nav_msgs/OccupancyGrid, transient-local; used with ``use_map``),
      ``start``, ``goal`` (geometry_msgs/PoseStamped; remap ``goal:=goal_pose``
      to take RViz's 2D Goal Pose tool);
  out ``plan`` (nav_msgs/Path, stamped with the obstacle frame's stamp),
      ``plan_markers`` (MarkerArray), ``plan_status`` (std_msgs/String JSON,
      see :mod:`.plan_report`), ``/diagnostics`` (DiagnosticArray).
Event-driven by default: each new obstacle frame is planned once its start
and goal of the same stamp are in (or ``sync_timeout_s`` has passed).  Every
subscription keeps depth 1, so a frame that arrives while planning replaces
the one before it: stale frames are skipped, never queued.
"""

from __future__ import annotations

import functools
import gc
from collections import deque

import torch
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.service import Service
from rclpy.timer import Timer
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray
from diagnostic_msgs.msg import DiagnosticArray

import sepso_msgs_json
from sepso_planner.engine.grid_map import GridMap
from sepso_planner.engine.planner import Planner
from sepso_planner.engine.scene import Scene

from . import plan_report
from . import planner_params as pp
from .conversions import path_message, pose_is_finite, pose_xy, pose_yaw, stamp_tuple
from .diagnostics import PlanStatistics, diagnostic_array
from .engine_build import apply_values, build_engine
from .engine_pool import Built, EnginePool
from .map_intake import Intake, MapIntake, MapSettings
from .markers import plan_markers
from .parameters import NamesUndeclared, accept, declare, refuse, values_after
from .plan_report import NodeStatus
from .qos import DIAGNOSTICS_QOS, INPUT_QOS, MAP_QOS, STATE_QOS
from .spin import run_node

# An obstacle frame stamped this much before the newest one is a clock reset (sim or bag restarted),
# not a late frame: it is taken, and the frames after it are compared with it.
CLOCK_RESET_S = 5.0

# A late subscriber to plan_status still learns the node's latest state (e.g. READY).
STATUS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _ros_header(array) -> Header:
    """The ``std_msgs/Header`` (stamp and frame) of a decoded ObstacleArray."""
    header = Header(frame_id=array.header.frame_id)
    header.stamp.sec, header.stamp.nanosec = array.header.stamp.sec, array.header.stamp.nanosec
    return header


class _Refused(Exception):
    """A plan request that gets an empty path; the message says why."""


def _queued(sub) -> list:
    """The messages waiting in ``sub``'s queue, taken (the executor will not deliver them again)."""
    messages = []
    with sub.handle:
        while (taken := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
            messages.append(taken[0])
    return messages


class PlannerNode(NamesUndeclared, LifecycleNode):
    """Adapter between topics and :class:`sepso_planner.engine.planner.Planner`, a managed node as Nav2's servers are.

    ``configure`` checks the parameters and builds the engines; ``activate``
    opens the inputs, the ``get_plan`` service and the timers and starts
    publishing plans; ``deactivate`` closes them again; ``cleanup`` drops the
    engines.  With ``autostart`` (the default) the node configures and
    activates itself, so a plain ``ros2 run`` plans at once; a configure that
    fails then stops the node with the reason.
    """

    def __init__(self, **kwargs):
        super().__init__("planner", **kwargs)
        self._p = declare(self, pp.PARAMS)
        self._stats = PlanStatistics()
        self._pool: EnginePool | None = None  # configured: the engines
        self._active: list = []  # activated: subscriptions, service and timers, destroyed on deactivate
        self._plan_timer = self._sync_timer = None
        self._forget_inputs()
        self._built: deque[Built] = deque()  # builds the worker finished, for the executor to take
        self._built_guard = self.create_guard_condition(self._take_built)
        self._grid: GridMap | None = None  # the last good map, taken in
        self._map_msg: OccupancyGrid | None = None  # the last map message, to take in again if its settings change
        self._intakes: deque[Intake] = deque()  # maps the intake worker finished, for the executor to take
        self._intake_guard = self.create_guard_condition(self._take_map)
        self._map_intake = MapIntake(self._on_intake)
        self._pub_plan = self.create_lifecycle_publisher(Path, "plan", STATE_QOS)
        self._pub_markers = self.create_lifecycle_publisher(MarkerArray, "plan_markers", STATE_QOS)
        # Status and diagnostics speak in every state: they say what the node is doing, planning or not.
        self._pub_status = self.create_publisher(String, "plan_status", STATUS_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self._configure_error = ""
        if self._p["autostart"]:
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise ValueError(self._configure_error or "configure failed")
            self.trigger_activate()

    def _forget_inputs(self) -> None:
        """No scene, poses or frame history: the state of a node that has not seen any input."""
        self._scene_msg = None  # last good ObstacleArray
        self._scene: Scene | None = None  # it, converted for the current bounds and radius
        self._scene_key = None
        self._pending: Header | None = None  # obstacle frame waiting to be planned
        self._waiting_pose: Header | None = None  # a frame answered NO_START / NO_GOAL, planned once both are in
        self._previous_frame: tuple[int, int] | None = None
        self._newest: tuple[int, int] | None = None  # stamp of the newest obstacle frame taken
        self._answered: tuple[int, int] | None = None  # last frame stamp that got a final status
        self._start: PoseStamped | None = None
        self._goal: PoseStamped | None = None
        self._waiting: Header | None = None  # the newest frame, if it waits for an engine to be built or a map

    # -- life cycle ------------------------------------------------------------

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Check the parameters as a whole and build the engines; on failure stay unconfigured, saying why."""
        try:
            self._p = values_after(self, pp.PARAMS, [])
            pp.validate(self._p)
            build = functools.partial(build_engine, log=self.get_logger().warning)
            self._pool = EnginePool(build, apply_values, self._p, on_built=self._on_built)
            self._status(NodeStatus.WARMING_UP, None, "compiling the planner")
            self._start_engines()
        except Exception as exc:  # noqa: BLE001 - a bad value or a failed build: the transition fails
            self._configure_error = str(exc)
            self.get_logger().error(f"configure failed: {exc}")
            self._status(NodeStatus.UNCONFIGURED, None, f"configure failed: {exc}")
            self._drop_engines()
            return TransitionCallbackReturn.FAILURE
        engine = self._pool.base
        self.get_logger().info(f"configured: {engine.config.groups}x{engine.config.particles} particles on "
                               f"{engine.device}, engines for {self._pool.capacities} edges, "
                               f"warm-up {self._stats.warmup_s:.1f} s")
        self._status(NodeStatus.INACTIVE, None, f"configured on {engine.device} after {self._stats.warmup_s:.1f} s warm-up")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Open the inputs, the service and the timers; publish plans from now on."""
        self._active = [
            self.create_subscription(String, "obstacles", self._on_obstacles, INPUT_QOS),
            self.create_subscription(PoseStamped, "start", self._on_start, INPUT_QOS),
            self.create_subscription(PoseStamped, "goal", self._on_goal, INPUT_QOS),
            self.create_subscription(OccupancyGrid, "map", self._on_map, MAP_QOS),
            self.create_service(GetPlan, "~/get_plan", self._on_get_plan),
            self.create_timer(self._p["diagnostics_period_s"], self._publish_diagnostics),
        ]
        self._obstacles_sub, self._start_sub, self._goal_sub = self._active[:3]
        self._plan_timer = self._make_plan_timer()
        result = super().on_activate(state)
        engine = self._pool.base
        self._status(NodeStatus.READY, None, f"ready on {engine.device} after {self._stats.warmup_s:.1f} s warm-up")
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop planning and publishing: inputs, service and timers go; the engines and the last scene stay."""
        self._close_inputs()
        result = super().on_deactivate(state)
        self._status(NodeStatus.INACTIVE, None, "deactivated: not planning")
        return result

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Drop the engines and everything seen: back to unconfigured."""
        self._drop_engines()
        self._forget_inputs()
        self._status(NodeStatus.UNCONFIGURED, None, "cleaned up")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close_inputs()
        self._drop_engines()
        return TransitionCallbackReturn.SUCCESS

    def _close_inputs(self) -> None:
        for entity in self._active + [t for t in (self._plan_timer, self._sync_timer) if t is not None]:
            if isinstance(entity, Service):
                self.destroy_service(entity)
            elif isinstance(entity, Timer):
                self.destroy_timer(entity)
            else:
                self.destroy_subscription(entity)
        self._active, self._plan_timer, self._sync_timer = [], None, None

    def _drop_engines(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    # -- engine --------------------------------------------------------------

    def _start_engines(self) -> None:
        """Build the ladder of engines before the first plan, saying on plan_status how far it got."""
        self._apply_threads()

        def progress(capacity: int, seconds: float) -> None:
            self._status(NodeStatus.WARMING_UP, None, f"engine for {capacity} edges compiled in {seconds:.1f} s",
                         capacity=capacity, build_s=round(seconds, 3))

        self._stats.warmup_s = self._pool.start(pp.ladder(self._p), progress)
        self._freeze_heap()

    @staticmethod
    def _freeze_heap() -> None:
        """Put what the engines left behind out of the garbage collector's reach.

        torch and a compiled engine leave some 450k objects; a full collection
        walking them pauses the node for about 180 ms, longer than five frames
        at 30 Hz.  Frozen, they are skipped, and the collector still frees what
        frames allocate.  An engine that is replaced is freed by reference counting.
        """
        gc.freeze()

    def _apply_threads(self) -> None:
        if self._p["torch_threads"] > 0:
            torch.set_num_threads(self._p["torch_threads"])

    def _validate(self, changes: list[Parameter]):
        try:
            pp.validate(values_after(self, pp.PARAMS, changes))
        except ValueError as exc:
            return refuse(str(exc))
        return accept()

    def _apply(self, changes: list[Parameter]) -> None:
        """Take validated changes: engines in use take them now, or new ones are built off this thread.

        Unconfigured, there are no engines yet: configure builds them from the values then.
        """
        before, self._p = self._p, values_after(self, pp.PARAMS, changes)
        names = {p.name for p in changes}
        if "torch_threads" in names:
            self._apply_threads()
        if names & pp.MAP_INTAKE and self._map_msg is not None and self._pool is not None:
            self._map_intake.submit(self._map_msg, self._map_settings())  # read the map again with them
        if self._pool is None:
            return
        if pp.needs_rebuild(before, self._p):
            capacities = pp.ladder(self._p)
            if "edge_capacities" not in names:  # keep the capacities scenes needed so far
                capacities = sorted(set(capacities) | set(self._pool.capacities))
            self._pool.rebuild(self._p, capacities)
            self.get_logger().info(f"parameters {sorted(names & pp.REBUILD) or ['prediction on/off']} changed: "
                                   f"building engines for {capacities} edges; the current ones plan meanwhile")
        else:
            self._pool.reconfigure(self._p)
        if "plan_rate_hz" in names and self._active:
            if self._plan_timer is not None:
                self.destroy_timer(self._plan_timer)
            self._plan_timer = self._make_plan_timer()

    def _on_built(self, built: Built) -> None:
        """From the pool's worker thread: note the build and wake the executor (guard conditions are thread-safe)."""
        self._built.append(built)
        self._built_guard.trigger()

    def _take_built(self) -> None:
        """On the executor: report finished builds, freeze the heap, and plan a frame that waited for one."""
        while self._built:
            built = self._built.popleft()
            if built.error:
                self.get_logger().error(f"building the engine for {built.capacity} edges failed: {built.error}")
                self._status(NodeStatus.ENGINE_BUILT, None, f"engine for {built.capacity} edges failed: {built.error}")
                continue
            self._stats.engine_builds += 1
            self.get_logger().info(f"engine for {built.capacity} edges ready after {built.seconds:.1f} s")
            self._status(NodeStatus.ENGINE_BUILT, None, f"engine for {built.capacity} edges ready after {built.seconds:.1f} s",
                         capacity=built.capacity, build_s=round(built.seconds, 3))
        self._freeze_heap()
        self._plan_waiting()

    def _plan_waiting(self) -> None:
        """Plan the frame that waited for an engine or a map, if it is still the newest and the node is active."""
        waiting, self._waiting = self._waiting, None
        self._plan_if_newest(waiting)

    def _plan_if_newest(self, waiting: Header | None) -> None:
        """Plan the frame ``waiting`` (one that waited for an input) if it is still the newest and the node is active."""
        if waiting is not None and self._active and stamp_tuple(waiting.stamp) == self._newest:
            self._plan(waiting)

    # -- the map ---------------------------------------------------------------

    def _on_map(self, msg: OccupancyGrid) -> None:
        """A new map replaces the old one once the intake worker has checked it and built its clearance grid."""
        self._map_msg = msg
        if not self._p["use_map"]:
            self.get_logger().warning("a map arrived on 'map' but use_map is false: it is kept, not used", once=True)
            return
        self._map_intake.submit(msg, self._map_settings())

    def _map_missing(self) -> tuple[NodeStatus, str] | None:
        """Why a frame cannot be planned on the map ``use_map`` asks for (no map yet, or engines still without one)."""
        if not self._p["use_map"]:
            return None
        if self._grid is None:
            return NodeStatus.NO_MAP, "use_map is on and no map has been taken in yet"
        if not self._pool.built_from["use_map"]:
            return NodeStatus.REBUILDING, "use_map was switched on: engines with the map check are being built"
        return None

    def _map_settings(self) -> MapSettings:
        engine = self._pool.base
        return MapSettings(self._p["frame_id"], self._p["map_occupied_threshold"], self._p["map_unknown_is_occupied"],
                           engine.device, engine.config.grid_samples, engine.config.grid_capacity)

    def _on_intake(self, intake: Intake) -> None:
        """From the intake worker: hand the result to the executor."""
        self._intakes.append(intake)
        self._intake_guard.trigger()

    def _take_map(self) -> None:
        """On the executor: use a map taken in, or report why it was refused (the last good one stays)."""
        while self._intakes:
            intake = self._intakes.popleft()
            ms = round(intake.seconds * 1e3, 1)
            self._stats.map_intake_ms = ms
            if intake.error is not None:
                self.get_logger().error(f"map refused after {ms} ms: {intake.error}")
                self._status(NodeStatus.BAD_MAP, None, str(intake.error), field=intake.error.field, intake_ms=ms)
                continue
            self._grid, self._scene = intake.grid, None
            h, w = intake.grid.shape
            self.get_logger().info(f"map {w} x {h} cells at {intake.grid.resolution} m taken in, {ms} ms")
            self._status(NodeStatus.MAP_READY, None, f"map {w} x {h} cells taken in", intake_ms=ms, cells=w * h,
                         bounds=list(intake.grid.bounds.lower + intake.grid.bounds.upper))
        if self._grid is not None:
            self._plan_waiting()

    # -- inputs --------------------------------------------------------------

    def _on_obstacles(self, msg: String) -> None:
        """Take the newest good frame among this message and those queued behind it; refuse the rest.

        The queue is deeper than one so that a flood of bad documents cannot
        push a good frame out before it is read; reading them all here keeps
        the newest-frame-wins rule (older good frames are skipped, not planned).
        Planning per frame, each skipped frame is answered ``SKIPPED``, and so is
        a frame still waiting for its start and goal when a newer one comes.
        """
        good = [array for text in (msg.data, *(m.data for m in _queued(self._obstacles_sub)))
                if (array := self._decoded(text)) is not None]
        if not good:
            return
        newest = good[-1]
        header = _ros_header(newest)
        stamp = self._newest = stamp_tuple(header.stamp)
        self._scene_msg, self._scene = newest, None
        if self._p["plan_rate_hz"] == 0.0:
            skipped = [stamp_tuple(a.header.stamp) for a in good[:-1]]
            if self._pending is not None:
                skipped.insert(0, stamp_tuple(self._pending.stamp))
            for frame in dict.fromkeys(f for f in skipped if f not in (stamp, self._answered)):  # not a repeat
                self._status(NodeStatus.SKIPPED, frame, f"not planned: the frame stamped {stamp} came before its turn")
            self._pending = None
            if stamp != self._answered:
                self._pending = header
                self._try_plan()

    def _decoded(self, text: str):
        """The obstacle array in ``text`` if it is good and not stale; else None, with the refusal on plan_status."""
        try:
            array = sepso_msgs_json.decode(text, expected_frame=self._p["frame_id"], max_edges=self._p["max_edges"])
        except sepso_msgs_json.TooManyEdges as exc:
            stamp = (exc.header.stamp.sec, exc.header.stamp.nanosec)
            self._status(NodeStatus.TOO_MANY_EDGES, stamp, exc.reason, edges=exc.edges)
            return None
        except sepso_msgs_json.ObstacleMessageError as exc:
            self._refuse_obstacles(exc)
            return None
        stamp = (array.header.stamp.sec, array.header.stamp.nanosec)
        if self._is_stale(stamp):
            self._stats.stale_frames += 1
            self._status(NodeStatus.STALE_FRAME, stamp, f"stamped before the newest frame {self._newest}; not planned",
                         stale_frames=self._stats.stale_frames)
            return None
        return array

    def _is_stale(self, stamp: tuple[int, int]) -> bool:
        """Whether an obstacle frame stamped ``stamp`` is older than the newest one taken (a clock reset is not)."""
        if self._newest is None or stamp >= self._newest:
            return False
        behind_s = (self._newest[0] - stamp[0]) + (self._newest[1] - stamp[1]) * 1e-9
        return behind_s <= CLOCK_RESET_S

    def _refuse_obstacles(self, exc: sepso_msgs_json.ObstacleMessageError) -> None:
        """Count and log a bad obstacle message; the last good scene stays in use."""
        self._stats.invalid_messages += 1
        wrong_frame = exc.field == "header.frame_id"
        self.get_logger().warning(f"obstacle message refused ({self._stats.invalid_messages} so far): {exc}",
                                  throttle_duration_sec=5.0)
        code = NodeStatus.WRONG_FRAME if wrong_frame else NodeStatus.INVALID_OBSTACLES
        self._status(code, None, str(exc), invalid_messages=self._stats.invalid_messages)

    def _on_start(self, msg: PoseStamped) -> None:
        self._start = self._newest_pose("start", msg, self._start_sub) or self._start
        self._try_plan()
        self._plan_waiting_pose()

    def _on_goal(self, msg: PoseStamped) -> None:
        self._goal = self._newest_pose("goal", msg, self._goal_sub) or self._goal
        self._try_plan()
        self._plan_waiting_pose()

    def _plan_waiting_pose(self) -> None:
        """Plan the frame answered NO_START or NO_GOAL once both poses are in, if it is still the newest."""
        waiting = self._waiting_pose
        if waiting is None or self._start is None or self._goal is None:
            return
        self._waiting_pose = None
        self._plan_if_newest(waiting)

    def _newest_pose(self, name: str, msg: PoseStamped, sub) -> PoseStamped | None:
        """The newest good pose among ``msg`` and those queued behind it; the others are refused on plan_status."""
        good = None
        for pose in (msg, *_queued(sub)):
            problem = self._pose_problem(name, pose)
            if problem is None:
                good = pose
            else:
                self._refuse_pose(*problem)
        return good

    def _pose_problem(self, name: str, pose: PoseStamped) -> tuple[NodeStatus, str] | None:
        """Why a start or goal cannot be taken (another frame or none, a non-finite value), or None."""
        frame = pose.header.frame_id
        if frame != self._p["frame_id"]:
            where = f"in frame {frame!r}" if frame else "without a frame_id"
            return NodeStatus.WRONG_FRAME, f"{name} {where}, expected '{self._p['frame_id']}'"
        if not pose_is_finite(pose):
            return NodeStatus.INVALID_POSE, f"{name} has a non-finite position or orientation"
        return None

    def _refuse_pose(self, code: NodeStatus, message: str) -> None:
        """Count, log and report a refused start or goal; the last good one stays in use."""
        self._stats.invalid_messages += 1
        self.get_logger().warning(f"refused: {message}", throttle_duration_sec=5.0)
        self._status(code, None, message, invalid_messages=self._stats.invalid_messages)

    def _streaming_behind(self, pose: PoseStamped | None, frame: tuple[int, int]) -> bool:
        """Whether ``pose`` travels with the frames (stamped like the last one) but this frame's has not come yet."""
        if pose is None:
            return self._previous_frame is None
        stamp = stamp_tuple(pose.header.stamp)
        streaming = self._previous_frame is None or stamp >= self._previous_frame
        return streaming and stamp < frame

    def _try_plan(self, force: bool = False) -> None:
        """Plan the pending frame once its start and goal are in, or when ``force`` (sync timeout)."""
        if self._pending is None:
            return
        frame = stamp_tuple(self._pending.stamp)
        waiting = self._streaming_behind(self._start, frame) or self._streaming_behind(self._goal, frame)
        if waiting and not force:
            if self._sync_timer is None:
                self._sync_timer = self.create_timer(self._p["sync_timeout_s"], self._on_sync_timeout)
            return
        header, self._pending = self._pending, None
        self._cancel_sync_timer()
        self._previous_frame = frame
        self._plan(header)

    def _on_sync_timeout(self) -> None:
        self._cancel_sync_timer()
        self._try_plan(force=True)

    def _cancel_sync_timer(self) -> None:
        if self._sync_timer is not None:
            self._sync_timer.cancel()
            self.destroy_timer(self._sync_timer)
            self._sync_timer = None

    def _make_plan_timer(self):
        rate = self._p["plan_rate_hz"]
        return self.create_timer(1.0 / rate, self._on_plan_timer) if rate > 0 else None

    def _on_plan_timer(self) -> None:
        if self._scene_msg is None:
            self._status(NodeStatus.NO_OBSTACLES, None, "no obstacle message received yet")
            return
        self._plan(_ros_header(self._scene_msg))

    # -- planning ------------------------------------------------------------

    def _plan(self, header: Header) -> None:
        """Plan on the latest good scene, start and goal; publish the path (if free) and its status."""
        frame = stamp_tuple(header.stamp)
        if self._start is None or self._goal is None:
            code = NodeStatus.NO_START if self._start is None else NodeStatus.NO_GOAL
            self._answer(code, frame, f"no {code.name[3:].lower()} received yet")
            if self._p["plan_rate_hz"] == 0.0:
                self._waiting_pose = header  # a discovery race can hold the first poses back: planned once they come
            return
        wrong = [f"{name} in {pose.header.frame_id!r}" for name, pose in (("start", self._start), ("goal", self._goal))
                 if pose.header.frame_id != self._p["frame_id"]]
        if wrong:
            self._answer(NodeStatus.WRONG_FRAME, frame, f"{' and '.join(wrong)}, expected '{self._p['frame_id']}'")
            return
        missing = self._map_missing()
        if missing is not None:
            self._answer(missing[0], frame, missing[1])
            self._waiting = header  # planned once the map (NO_MAP) or its engines (REBUILDING) are in
            return
        scene = self._current_scene()
        engine = self._engine_for(scene, header)
        if engine is None:
            return
        result = engine.plan(scene, pose_xy(self._start), pose_xy(self._goal))
        published = result.collision_free
        if published:
            goal_yaw = None if self._p["use_final_approach_orientation"] else pose_yaw(self._goal)
            self._pub_plan.publish(path_message(result.waypoints, header, self._p["path_resolution"], goal_yaw))
            if self._p["publish_markers"] and self._pub_markers.get_subscription_count() > 0:
                self._pub_markers.publish(plan_markers(result.waypoints, header, True))
        self._stats.record(result)
        self._answered = frame
        self._pub_status.publish(String(data=plan_report.result_document(result, frame, published)))

    def _engine_for(self, scene: Scene, header: Header) -> Planner | None:
        """The engine for ``scene``, or None with the frame answered: too many edges, or its engine not built yet."""
        engine, code, message = self._engine_or_why(scene.num_edges)
        if engine is None:
            self._answer(code, stamp_tuple(header.stamp), message)
            self._waiting = header if code == NodeStatus.REBUILDING else None
        return engine

    def _engine_or_why(self, edges: int) -> tuple[Planner | None, NodeStatus | None, str]:
        """The engine for ``edges`` obstacle edges, or None with the status and reason why there is none."""
        if edges > self._p["max_edges"]:
            return None, NodeStatus.TOO_MANY_EDGES, f"{edges} obstacle edges, more than max_edges {self._p['max_edges']}"
        engine = self._pool.engine_for(edges)
        if engine is not None:
            return engine, None, ""
        failure = self._pool.failure(edges)
        if failure:
            return None, NodeStatus.NO_ENGINE, failure
        return None, NodeStatus.REBUILDING, f"{edges} obstacle edges: building an engine for them ({self._pool.building()} queued)"

    # -- plans on request -------------------------------------------------------

    def _on_get_plan(self, request: GetPlan.Request, response: GetPlan.Response) -> GetPlan.Response:
        """``~/get_plan``: one plan on the latest scene, apart from the stream; an empty path says no."""
        header = Header(frame_id=self._p["frame_id"], stamp=self.get_clock().now().to_msg())
        response.plan.header = header
        try:
            response.plan = self._requested_plan(request, header)
        except _Refused as exc:
            self.get_logger().warning(f"get_plan: no path: {exc}")
        return response

    def _requested_plan(self, request: GetPlan.Request, header: Header) -> Path:
        """The path for a GetPlan request; ``_Refused`` with the reason when there is none."""
        if self._scene_msg is None:
            raise _Refused("no obstacle message received yet")
        missing = self._map_missing()
        if missing is not None:
            raise _Refused(missing[1])
        for name, pose in (("start", request.start), ("goal", request.goal)):
            problem = self._pose_problem(name, pose)
            if problem is not None:
                raise _Refused(problem[1])
        scene = self._current_scene()
        engine, _, why = self._engine_or_why(scene.num_edges)
        if engine is None:
            raise _Refused(why)
        goal = engine.nearest_free(scene, pose_xy(request.goal), max(0.0, float(request.tolerance)))
        if goal is None:
            raise _Refused(f"goal {pose_xy(request.goal)} is blocked, and so is every point within {request.tolerance} m")
        with engine.separate_memory():  # the stream's PI path stays the stream's
            result = engine.plan(scene, pose_xy(request.start), goal)
        if not result.collision_free:
            raise _Refused(f"{result.status.name}: {result.message}")
        goal_yaw = None if self._p["use_final_approach_orientation"] else pose_yaw(request.goal)
        return path_message(result.waypoints, header, self._p["path_resolution"], goal_yaw)

    def _current_scene(self) -> Scene:
        """The last good obstacle message as a Scene, converted once per message and parameter set.

        The clearance is the one the engines in use were compiled for: a new
        ``robot_radius`` applies once its engines are built.  With a map (and
        engines built for one), the map is the scene's static part and its
        area the planning bounds.
        """
        grid = self._grid if self._pool.built_from["use_map"] else None
        key = (tuple(self._p["bounds"]), self._pool.built_from["robot_radius"], id(grid))
        if self._scene is None or self._scene_key != key:
            bounds = pp.bounds(self._p) if grid is None else grid.bounds
            self._scene = sepso_msgs_json.to_scene(self._scene_msg, bounds, key[1], grid)
            self._scene_key = key
        return self._scene

    def _answer(self, code: NodeStatus, frame: tuple[int, int], message: str) -> None:
        self._answered = frame
        self._status(code, frame, message)

    def _status(self, code, frame, message: str, **fields) -> None:
        self._pub_status.publish(String(data=plan_report.document(code, frame, message, **fields)))

    def destroy_node(self) -> None:
        """Close inputs, service, timers, the map worker and engines first, then the node itself."""
        self._close_inputs()
        self._map_intake.close()
        self._drop_engines()
        super().destroy_node()

    def _publish_diagnostics(self) -> None:
        self._pub_diag.publish(diagnostic_array(self._stats, self.get_clock().now().to_msg(), self.get_fully_qualified_name()))


def main(args: list[str] | None = None) -> int:
    return run_node(PlannerNode, args, exit_at_once=True)


if __name__ == "__main__":
    raise SystemExit(main())
