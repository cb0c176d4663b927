#!/usr/bin/env python3
"""Plan-rate benchmark on the paper's scene: see sepso_planner/benchmarks/plan_rate.py."""

import sys

from sepso_planner.benchmarks.plan_rate import main

if __name__ == "__main__":
    sys.exit(main())
