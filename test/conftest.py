"""Session-wide test set-up."""

import gc


def pytest_sessionfinish(session, exitstatus):
    """Collect every reference cycle, frozen ones included, before the interpreter tears the modules down.

    Python tears modules down without a last full collection, and the planner
    nodes freeze the heap after each engine build (frozen objects are never
    collected), so OMPL's bindings (the quality benchmark's RRT* peer) found
    instances of theirs alive at exit and printed pages of ``nanobind: leaked ...``.
    """
    gc.unfreeze()
    gc.collect()
