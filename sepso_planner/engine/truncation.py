"""AT's stopping rule kept on the device, so a plan on CUDA need not read the best fitness every iteration.

The paper's rule: stop once the best fitness has varied by less than δ
(population standard deviation over the last TW iterations), at least
``min_iterations`` have run, and the best path is collision-free.  On the
CPU the planner reads the best fitness back each iteration and tests the
rule on the host; on CUDA that read stalls the device once an iteration.
:class:`DeviceTruncation` keeps the last TW values in a ring on the device
and notes the first iteration at which the rule held, so the planner reads
one flag every k iterations.  The iterations it runs past the stop are not
kept (:func:`unless`), so the answer and the iteration count are the
per-iteration rule's; only the random stream has moved on further.
On the CPU the host's rule takes the spread with :func:`population_std`.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import torch

PAIRWISE_BLOCK = 128  # numpy's PW_BLOCKSIZE: longer sums are split in halves


def population_std(values: Sequence[float]) -> float:
    """``np.std(values)`` of a 1-D float64 sequence, bit for bit, at a sixth of its cost.

    AT tests the spread of the last TW best fitnesses every iteration; on a
    20-value deque ``np.std`` spends about 28 us converting and dispatching,
    this about 5 us.  It sums as numpy's pairwise summation does, so the
    stop iteration (and every figure that depends on it) is unchanged.
    """
    values = list(values)
    n = len(values)
    mean = _pairwise_sum(values) / n
    return math.sqrt(_pairwise_sum([(v - mean) * (v - mean) for v in values]) / n)


def _pairwise_sum(values: list[float]) -> float:
    """The float64 sum in numpy's order: in turn below 8 values, eight running sums up to a block, halves above."""
    n = len(values)
    if n < 8:
        total = -0.0
        for v in values:
            total += v
        return total
    if n > PAIRWISE_BLOCK:
        half = n // 2
        half -= half % 8
        return _pairwise_sum(values[:half]) + _pairwise_sum(values[half:])
    r = values[:8]
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += values[i + j]
        i += 8
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for v in values[i:]:
        total += v
    return total


class DeviceTruncation:
    """The last TW best fitnesses in a ring ``(TW,)`` (float64, as the host rule), the stop flag and its iteration."""

    def __init__(self, window: int, delta: float, min_iterations: int, device: torch.device):
        self._ring = torch.zeros(window, dtype=torch.float64, device=device)  # (TW,)
        self._window, self._delta, self._min_iterations = window, delta, min_iterations
        self._count = 0  # iterations taken (a host integer: no read needed)
        self.stopped = torch.zeros((), dtype=torch.bool, device=device)
        self.stop_iteration = torch.zeros((), dtype=torch.long, device=device)  # iterations run when AT first held

    def update(self, tbest_f: torch.Tensor, free_f: torch.Tensor) -> None:
        """Take one iteration's best fitness and best collision-free fitness (``()`` each); no host read."""
        self._ring[self._count % self._window] = tbest_f.to(torch.float64)
        self._count += 1
        if self._count < self._min_iterations:
            return
        spread = self._ring[: min(self._count, self._window)].std(correction=0)
        holds = (free_f <= tbest_f) & (spread < self._delta)
        self.stop_iteration = torch.where(holds & ~self.stopped, self._count, self.stop_iteration)
        self.stopped = self.stopped | holds


def unless(flag: torch.Tensor, kept: NamedTuple, new: NamedTuple) -> NamedTuple:
    """``kept`` where ``flag`` (a ``()`` bool) is set, else ``new``: tensor by tensor, without a host read."""
    return type(new)(*(torch.where(flag, a, b) for a, b in zip(kept, new)))
