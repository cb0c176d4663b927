#!/usr/bin/env python3
"""Closed-loop arrival and collisions of a robot following the plan: see sepso_planner/benchmarks/closed_loop.py."""

import sys

from sepso_planner.benchmarks.closed_loop import main

if __name__ == "__main__":
    sys.exit(main())
