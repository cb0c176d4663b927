"""Benchmarks shipped with the package (runnable as console scripts and from ``bench/``)."""
