#!/usr/bin/env python3
"""End-to-end latency of sim + planner over DDS: see sepso_planner/benchmarks/graph_latency.py."""

import sys

from sepso_planner.benchmarks.graph_latency import main

if __name__ == "__main__":
    sys.exit(main())
