#!/usr/bin/env python3
"""Hyper-parameter sets on held-out seeds of the paper scene: see sepso_planner/benchmarks/compare_hyperparams.py."""

import sys

from sepso_planner.benchmarks.compare_hyperparams import main

if __name__ == "__main__":
    sys.exit(main())
