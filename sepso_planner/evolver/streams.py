"""The evolver's random streams: every draw comes from a fresh generator seeded from a few numbers.

A generator is seeded from (run seed, evolution, stream, *calls) and never
carried over from one use to the next, so what a piece of work draws
depends only on those numbers: a run resumed from a checkpoint draws what
the uninterrupted run would have, and a chunk of candidates draws the same
wherever it runs (:mod:`.chunks`).
"""

from __future__ import annotations

import numpy as np
import torch

LOWER_STREAM, UPPER_STREAM, INIT_STREAM, SELECT_STREAM = 0, 1, 2, 3


def generator(seed: int, evolution: int, stream: int, *calls: int, device="cpu") -> torch.Generator:
    """A fresh generator for one evolution's stream (and ``calls`` within it), seeded from those numbers."""
    state = np.random.SeedSequence([seed, evolution, stream, *calls]).generate_state(1, np.uint64)[0]
    gen = torch.Generator(device=device)
    gen.manual_seed(int(state))
    return gen
