#!/usr/bin/env python3
"""The paper's benchmark-function experiments: see sepso_planner/benchmarks/benchmark_functions.py."""

import sys

from sepso_planner.benchmarks.benchmark_functions import main

if __name__ == "__main__":
    sys.exit(main())
