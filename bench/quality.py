#!/usr/bin/env python3
"""Quality benchmark (SEPSO vs exact optimum vs RRT*): see sepso_planner/benchmarks/quality.py."""

import sys

from sepso_planner.benchmarks.quality import main

if __name__ == "__main__":
    sys.exit(main())
