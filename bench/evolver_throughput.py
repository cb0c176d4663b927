#!/usr/bin/env python3
"""Batched evolver against one candidate at a time: see sepso_planner/benchmarks/evolver_throughput.py."""

import sys

from sepso_planner.benchmarks.evolver_throughput import main

if __name__ == "__main__":
    sys.exit(main())
