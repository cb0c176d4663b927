#!/usr/bin/env python3
"""Scaling benchmark (plan time vs obstacles, waypoints, particles): see sepso_planner/benchmarks/scaling.py."""

import sys

from sepso_planner.benchmarks.scaling import main

if __name__ == "__main__":
    sys.exit(main())
