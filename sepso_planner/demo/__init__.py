"""The demo: sim and planner as two processes on loopback DDS, watched and drawn by a recorder."""
