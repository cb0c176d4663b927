"""sepso_planner: real-time path planning among moving polygons with SEPSO.

The planning engine (scene, fitness, swarm, planner, hyper-parameters) is plain
torch + numpy and never imports rclpy; the ROS 2 nodes are thin adapters over it.
"""

__version__ = "0.1.0"
