"""What the benchmarks in ``bench/`` share: command-line pieces and the peers SEPSO is compared with.

Not installed: the benchmarks run from a checkout (``python bench/<name>.py``, which puts
``bench/`` on ``sys.path``), and benchmark-only libraries (OMPL, shapely's visibility
graph) stay out of the runtime package.
"""
