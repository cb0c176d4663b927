"""The one way the planner compiles its tensor functions: static shapes, one graph, fused as far as it goes.

The contact kernel's per-(segment, edge) terms are one long chain of cheap
element-wise operations.  On CPU, inductor materialises an intermediate of
more than 50 operations (``realize_cpu_opcount_threshold``) or one read by
more than 4 consumers (``realize_reads_threshold``) as a buffer of its own,
which for this kernel means writing and re-reading ``(S, E, B)`` buffers on
every evaluation instead of keeping each pair's terms in registers.  A disc's
per-row clearance pushed the kernel past those limits and made a paper-scene
plan 2.8x slower (8.3 -> 23.2 ms, one thread); with these two limits doubled
it plans in 7.1 ms, and with prediction on in half the time it took before
(``bench/plan_rate.py``; figures in the README).
"""

from __future__ import annotations

import torch

FUSION_OPTIONS = {"realize_opcount_threshold": 100, "realize_reads_threshold": 8}


def compile_static(fn):
    """``fn`` compiled for fixed shapes as one graph (no silent fallback to eager), with ``FUSION_OPTIONS``."""
    return torch.compile(fn, dynamic=False, fullgraph=True, options=FUSION_OPTIONS)


def compile_ahead(fn, args: tuple, kwargs: dict):
    """``fn`` compiled as :func:`compile_static` would, now, for exactly these inputs; savable to a file.

    The result checks its guards on every call and raises ``RuntimeError``
    (:data:`GUARD_FAILED`) for inputs it was not compiled for.
    """
    return compile_static(fn).aot_compile((args, kwargs))


GUARD_FAILED = "GuardManager check failed"  # how an ahead-of-time compiled function refuses other inputs
