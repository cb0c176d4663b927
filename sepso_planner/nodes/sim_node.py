"""``sim``: publishes a moving scenario (obstacles, start, goal) frame by frame.

Topics (relative, so they follow the node's namespace and remappings):
  out ``obstacles`` (std_msgs/String, sepso_msgs_json ObstacleArray),
      ``obstacle_markers`` (visualization_msgs/MarkerArray, while subscribed),
      ``start``, ``goal`` (geometry_msgs/PoseStamped),
      ``map`` (nav_msgs/OccupancyGrid, transient-local, once per scenario that has an occupancy map);
  in  (only with ``lockstep`` or ``follow_plan``)
      ``plan`` (nav_msgs/Path): in lockstep mode the next frame waits for it,
      with ``follow_plan`` the start drives along it;
      ``plan_status``: in lockstep a frame the planner answered without a path
      (start in collision, no free path, ...) advances too, so it never stalls.
All messages of one frame carry the same stamp.  Each frame advances the
scene by ``time_scale / rate_hz`` seconds.
"""

from __future__ import annotations

import numpy as np
from nav_msgs.msg import OccupancyGrid, Path
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray

import sepso_msgs_json
from sepso_sim import scenario as scenario_io
from sepso_sim.dynamic_scene import DynamicScene
from sepso_sim.follow import advance_along

from . import plan_report
from .conversions import occupancy_grid, path_points, pose_stamped, stamp_tuple
from .markers import obstacle_markers
from .parameters import NamesUndeclared, ParamSpec, accept, check_frame_id, declare, refuse, values_after
from .qos import MAP_QOS, STATE_QOS
from .spin import run_node

PARAMS = (
    ParamSpec("scenario", "paper", "Scenario name (config/scenarios/<name>.yaml) or path to a scenario YAML file"),
    ParamSpec("rate_hz", 10.0, "Frames published per second (wall clock)", (0.1, 1000.0)),
    ParamSpec("time_scale", 1.0, "Scene seconds per wall second; each frame advances time_scale / rate_hz s", (0.0, 1000.0)),
    ParamSpec("seed", 0, "Seed of random scenarios (scenario 'random')", (0, 2**31 - 1)),
    ParamSpec("random_discs", 0, "Walkers (discs of 0.25 m, published as discs) in random scenarios", (0, 256)),
    ParamSpec("frame_id", "map", "Frame of every published message"),
    ParamSpec("lockstep", False, "Advance one frame only after a plan for the current frame arrives on 'plan'"),
    ParamSpec("lockstep_timeout_s", 5.0, "In lockstep, advance anyway after this long without a plan, once a first plan came (0: never)", (0.0, 3600.0)),
    ParamSpec("follow_plan", False, "Closed loop: the start drives along the latest plan instead of its scripted motion"),
    ParamSpec("robot_speed", 0.2, "Speed of the start along the plan when follow_plan is on, m/s", (0.0, 10.0)),
    ParamSpec("wait_for_subscribers", 0, "Hold a scenario's first frame until obstacles, start and goal each have this many subscribers (0: publish at once)", (0, 64)),
)


class SimNode(NamesUndeclared, Node):
    """Steps a :class:`DynamicScene` and publishes each frame."""

    def __init__(self, **kwargs):
        super().__init__("sim", **kwargs)
        self._p = declare(self, PARAMS)
        check_frame_id(self._p["frame_id"])
        self._sim = DynamicScene(self._load(self._p))
        self._latest_plan: np.ndarray | None = None  # (P, 2)
        self._planner_seen = False  # a plan or a final plan_status has arrived
        self._frame_header: Header | None = None
        self._waiting_since = None
        self._pub_obstacles = self.create_publisher(String, "obstacles", STATE_QOS)
        self._pub_markers = self.create_publisher(MarkerArray, "obstacle_markers", STATE_QOS)
        self._pub_start = self.create_publisher(PoseStamped, "start", STATE_QOS)
        self._pub_goal = self.create_publisher(PoseStamped, "goal", STATE_QOS)
        self._pub_map = self.create_publisher(OccupancyGrid, "map", MAP_QOS)
        self._publish_map()
        self._plan_subscriptions = ()
        self._listen_to_planner()
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self._held_logged = False  # the first frame's hold has been logged
        self._timer = self.create_timer(1.0 / self._p["rate_hz"], self._tick)
        self.get_logger().info(
            f"scenario '{self._sim.scenario.name}': {len(self._sim.scenario.obstacles)} obstacles, "
            f"{len(self._sim.scenario.discs)} discs, "
            f"{self._p['rate_hz']} Hz, lockstep={self._p['lockstep']}"
        )

    @property
    def frame(self) -> int:
        return self._sim.frame

    # -- parameters --------------------------------------------------------

    SCENE_PARAMETERS = {"scenario", "seed", "random_discs"}

    @staticmethod
    def _load(p: dict):
        """The scenario the parameters ``p`` name: a shipped one, a file, or a seeded random one."""
        if p["scenario"] == "random":
            from sepso_sim.random_scene import random_scenario

            return random_scenario(p["seed"], n_discs=p["random_discs"])
        return scenario_io.load(p["scenario"])

    def _validate(self, changes: list[Parameter]):
        new = values_after(self, PARAMS, changes)
        try:
            check_frame_id(new["frame_id"])
            if any(p.name in self.SCENE_PARAMETERS for p in changes):
                self._load(new)
        except (ValueError, OSError) as exc:
            return refuse(str(exc))
        return accept()

    def _apply(self, changes: list[Parameter]) -> None:
        self._p = values_after(self, PARAMS, changes)
        names = {p.name for p in changes}
        if names & self.SCENE_PARAMETERS:
            self._sim = DynamicScene(self._load(self._p))
            self._publish_map()
            self._frame_header, self._held_logged = None, False  # a new scenario's first frame is held again
        if "rate_hz" in names:
            self._timer.cancel()
            self._timer = self.create_timer(1.0 / self._p["rate_hz"], self._tick)
        if names & {"lockstep", "follow_plan"}:
            self._listen_to_planner()

    def _listen_to_planner(self) -> None:
        """Subscribe to ``plan`` and ``plan_status`` only while lockstep or follow_plan reads them.

        A free-running sim ignores the planner; subscribed anyway, every plan
        would still be delivered to it, costing the planner's publish and this
        process CPU time on the cores the planner runs on.
        """
        wanted = self._p["lockstep"] or self._p["follow_plan"]
        if wanted and not self._plan_subscriptions:
            self._plan_subscriptions = (
                self.create_subscription(Path, "plan", self._on_plan, STATE_QOS),
                self.create_subscription(String, "plan_status", self._on_plan_status, STATE_QOS),
            )
        elif not wanted and self._plan_subscriptions:
            for subscription in self._plan_subscriptions:
                self.destroy_subscription(subscription)
            self._plan_subscriptions = ()

    # -- frames ------------------------------------------------------------

    def _tick(self) -> None:
        """Free-running: advance and publish.  Lockstep: republish while waiting, advance on timeout."""
        if self._frame_header is None:
            if self._subscribers_missing():
                return
            self._publish_frame()
        elif not self._p["lockstep"]:
            self._advance()
        elif self._lockstep_timed_out():
            self.get_logger().warning(f"no plan for frame {self.frame} within the lockstep timeout; advancing")
            self._advance()
        else:
            self._publish_frame(self._frame_header)

    def _subscribers_missing(self) -> bool:
        """Whether the first frame is held: a recorder that asked for ``wait_for_subscribers`` must see it.

        A lockstep planner may answer the first frame within a frame period, before a recorder started
        beside it has matched the sim; the recorded run then lacks its first frames."""
        wanted = self._p["wait_for_subscribers"]
        counts = [pub.get_subscription_count() for pub in (self._pub_obstacles, self._pub_start, self._pub_goal)]
        if min(counts) >= wanted:
            return False
        if not self._held_logged:
            self._held_logged = True
            self.get_logger().info(f"holding the first frame until obstacles, start and goal have {wanted} "
                                   f"subscribers each (now {counts})")
        return True

    def _lockstep_timed_out(self) -> bool:
        """Only once a planner has answered: before that the first frame waits for it however long."""
        timeout = self._p["lockstep_timeout_s"]
        if not self._planner_seen:
            return False
        waited = (self.get_clock().now() - self._waiting_since).nanoseconds * 1e-9
        return timeout > 0 and waited > timeout

    def _on_plan(self, msg: Path) -> None:
        self._latest_plan = path_points(msg)
        self._planner_seen = True
        current = self._frame_header
        if self._p["lockstep"] and current is not None and stamp_tuple(msg.header.stamp) == stamp_tuple(current.stamp):
            self._advance()

    def _on_plan_status(self, msg: String) -> None:
        """A frame the planner answered without a path (e.g. start in collision) closes the frame too."""
        try:
            doc = plan_report.parse(msg.data)
        except ValueError:
            return
        stamp, current = doc.get("frame_stamp"), self._frame_header
        if not (self._p["lockstep"] and current is not None and stamp and plan_report.is_final(doc)):
            return
        if plan_report.awaits_input(doc):  # a map or pose still on its way: the frame is shown again until planned
            return
        if not doc.get("path_published", False) and (stamp["sec"], stamp["nanosec"]) == stamp_tuple(current.stamp):
            self._planner_seen = True
            self._advance()

    def _advance(self) -> None:
        dt = self._p["time_scale"] / self._p["rate_hz"]
        start_before = self._sim.start.p.copy()
        self._sim.step(dt)
        if self._p["follow_plan"] and self._latest_plan is not None and len(self._latest_plan) > 1:
            path = np.vstack([start_before, self._latest_plan[1:]])
            self._sim.start.p = advance_along(path, self._p["robot_speed"] * dt)
        self._publish_frame()

    def _publish_frame(self, header: Header | None = None) -> None:
        """Publish the current frame; a new frame gets a new stamp, a republished one keeps its own.

        The obstacles are checked and serialised first and the stamp taken
        after, so a frame's stamp marks the moment it goes out: latency measured
        from it is the planner's and the middleware's, not this encoder's.
        Every message is built before any goes out, so no subscriber woken by
        the first one competes with this process for the cores while it still
        works on the frame.  What a planner needs goes out back to back, start
        and goal first and the obstacles it plans on last.  The markers come
        after, and only when something (RViz) subscribes: they are pure
        display, and building them costs about as much as the obstacle checks.
        """
        prepared = sepso_msgs_json.prepare(*self._obstacle_msgs())
        if header is None:
            header = Header(stamp=self.get_clock().now().to_msg(), frame_id=self._p["frame_id"])
            self._frame_header = header
            self._waiting_since = self.get_clock().now()
        (sx, sy), (gx, gy) = self._sim.start_goal()
        json_header = sepso_msgs_json.Header(sepso_msgs_json.Stamp(*stamp_tuple(header.stamp)), header.frame_id)
        obstacles = String(data=sepso_msgs_json.encode_prepared(json_header, prepared))
        self._pub_start.publish(pose_stamped(sx, sy, header))
        self._pub_goal.publish(pose_stamped(gx, gy, header))
        self._pub_obstacles.publish(obstacles)
        if self._pub_markers.get_subscription_count() > 0:
            self._pub_markers.publish(obstacle_markers(prepared.obstacles, header, prepared.discs))

    def _publish_map(self) -> None:
        """The scenario's occupancy map, latched (transient-local) as map_server publishes it; nothing without one."""
        ov = self._sim.scenario.occupancy
        if ov is None:
            return
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=self._p["frame_id"])
        self._pub_map.publish(occupancy_grid(ov.values, ov.width, ov.height, ov.resolution, ov.origin, header))
        self.get_logger().info(f"published the map {self._sim.scenario.occupancy_map!r}: {ov.width} x {ov.height} cells")

    def _obstacle_msgs(self) -> tuple[tuple[sepso_msgs_json.ObstacleMsg, ...], tuple[sepso_msgs_json.DiscMsg, ...]]:
        """The current polygons and discs as messages; ``prepare`` checks each, so they are not checked here first."""
        return (tuple(sepso_msgs_json.ObstacleMsg(*state) for state in self._sim.obstacle_states()),
                tuple(sepso_msgs_json.DiscMsg(*state) for state in self._sim.disc_states()))


def main(args: list[str] | None = None) -> int:
    return run_node(SimNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
