"""The planning engine: scene, exact geometry, grouped swarm, fitness, planner, hyper-parameters.

Plain torch + numpy. It imports nothing else of the project (no rclpy, no
message codec, no sim); everything else is built on it.
"""
