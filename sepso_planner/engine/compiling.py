"""How the package compiles its tensor functions: static shapes, one graph, fused as far as it goes.

:func:`compile_static` is ``torch.compile`` (the evolver's batched episodes);
the planner's engines are AOTInductor packages of the same functions with
the same options (:mod:`sepso_planner.engine.exported`).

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
RECOMPILE_LIMIT = 64  # compiled variants per function a process may need (dynamo's default, 8, then runs eager)


def compile_static(fn):
    """``fn`` compiled for fixed shapes as one graph (no silent fallback to eager), with ``FUSION_OPTIONS``."""
    torch._dynamo.config.recompile_limit = max(torch._dynamo.config.recompile_limit, RECOMPILE_LIMIT)
    return torch.compile(fn, dynamic=False, fullgraph=True, options=FUSION_OPTIONS)
