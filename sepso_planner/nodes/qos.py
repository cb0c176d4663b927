"""QoS profiles shared by the nodes.

Every stream here is *state*, not history: a planner wants the newest
obstacles, start and goal, and a late plan is worth less than the next one.
So each topic keeps only the last message (depth 1) and is reliable, so a
lockstep benchmark never loses the one plan it waits for.  Durability is
volatile: a subscriber that joins late gets the next frame, which in a moving
scene comes within one period anyway (the sim republishes while it waits).
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# What the planner reads: a few deep, so that a burst of bad messages cannot push a good one out
# before it is read; the planner takes the whole queue at once and keeps only the newest good
# message, so the newest still wins and nothing old is planned.  RViz's "2D Goal Pose" tool
# publishes reliable, volatile, depth 10: compatible.
INPUT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=16,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# /diagnostics is an aggregate topic with many publishers; keep a few.
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)

# The map, as map_server and slam_toolbox publish it: one latched message a late subscriber still gets.
MAP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
