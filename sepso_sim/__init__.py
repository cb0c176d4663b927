"""sepso_sim: dynamic 2-D scenes for the planner (scenario files and the motion model).

Pure Python and numpy; the ROS 2 simulator node is a thin adapter over it.
"""
