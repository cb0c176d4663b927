"""Polishing of candidate answers: shortcut over their own points, then corner tightening.

The swarm's paths zig-zag (each waypoint is a random search variable), and a
raw path in the best homotopy class can look longer than a tight one in a
worse class.  :func:`polish` takes a batch of candidate paths, makes each as
short as its own geometry allows, and reports the exact contact count of the
result, so the caller can pick the shortest free one.  Everything is tensor
code with static shapes: one ``torch.compile`` of :func:`polish` runs it as
one call on CPU or CUDA.

Two steps, each never lengthening a path:

* **Shortcut** (string pulling): among a path's points, every straight chord
  that is collision-free is a legal shortcut; the shortest chain of chords
  (consecutive segments always allowed) is found by a dynamic programme over
  the ``P`` points, and the skipped points are laid evenly along the chord
  that skips them, so the point count stays ``P``.
* **Tightening** (an elastic band): every interior point moves towards the
  chord between its neighbours by the largest step of ``1, 1/2, 1/4, ...``
  whose two segments stay free.  Points of one parity move together (their
  neighbours are fixed), then the other parity; ``rounds`` times.  By
  convexity of ``|a - p| + |p - b|`` each move keeps or shortens the path.

Moves and chords are checked with ``radius + margin`` so the answer keeps a
small clearance that float round-off elsewhere (shapely, float64) cannot eat.

With moving-obstacle prediction the polish also keeps ``Q_p`` (where a robot
driving the path would meet the movers) from rising: a tightening move is
made if the path with that point moved alone (by its largest free step)
meets the movers no more often, and a shortcut or a whole parity sweep that
would raise ``Q_p`` is undone for that candidate.  A polished candidate is
then never longer and never predicted to meet more movers than it was raw.
(Before this guard the polish knew only where the movers are now: a tight
path grazed a mover's predicted track, lost to its own zig-zagging raw
version, and the robot drove the zig-zags: 242 of 456 closed-loop answers
in bounce mode, seeds 0-9, were raw.)
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from .geometry import Edges, contact_count_lanes, path_length_lanes, to_lanes
from .path_problem import Prediction, predicted_contacts

# Clearance (metres) kept by every shortcut and move on top of the robot radius.
POLISH_MARGIN = 1e-4


class Polished(NamedTuple):
    """Polished candidates and their exact check at the robot radius."""

    paths: torch.Tensor  # (C, P, 2)
    counts: torch.Tensor  # (C,) contact counts; 0 means collision-free
    lengths: torch.Tensor  # (C,)


class TimingGuard(NamedTuple):
    """Keeps the polish from raising ``Q_p``: the movers' prediction and the robot radius it is judged at."""

    prediction: Prediction
    radius: float

    def contacts(self, paths: torch.Tensor) -> torch.Tensor:
        """``Q_p`` ``(...,)`` of paths ``(..., P, 2)``."""
        return _per_path(lambda px, py: predicted_contacts(px, py, self.prediction, self.radius), paths)

    def no_worse(self, before: torch.Tensor, after: torch.Tensor, q_before: torch.Tensor):
        """Each candidate's ``after`` ``(C, P, 2)`` where it meets the movers no more often than ``before``, else
        ``before``; and the ``Q_p`` ``(C,)`` of what is kept (carried on, so no sweep counts a path twice)."""
        q_after = self.contacts(after)  # (C,)
        kept = q_after <= q_before
        return torch.where(kept[:, None, None], after, before), torch.where(kept, q_after, q_before)

    def single_moves(self, paths: torch.Tensor, first: int, moved: torch.Tensor, q_before: torch.Tensor) -> torch.Tensor:
        """For moves ``moved`` ``(C, M, 2)`` of the points ``first, first + 2, ...`` of paths ``(C, P, 2)``:
        whether each, made alone, leaves its path's ``Q_p`` no higher, ``(C, M)``."""
        c, m, _ = moved.shape
        p = paths.shape[1]
        which = torch.arange(p, device=paths.device)[None, :] == (first + 2 * torch.arange(m, device=paths.device))[:, None]  # (M, P)
        alone = torch.where(which[None, :, :, None], moved[:, :, None, :], paths[:, None])  # (C, M, P, 2)
        return self.contacts(alone) <= q_before[:, None]


def _per_path(measure, paths: torch.Tensor) -> torch.Tensor:
    """``measure(px, py)`` of lane coordinates ``(Q, B)`` -> ``(B,)``, applied to paths ``(..., Q, 2)``: ``(...,)``."""
    px, py = to_lanes(paths.reshape(-1, paths.shape[-2], 2))  # (Q, B)
    return measure(px, py).view(paths.shape[:-2])


def _count(paths: torch.Tensor, edges, radius: float, kernel) -> torch.Tensor:
    """Contact counts ``(...,)`` of paths ``(..., Q, 2)``."""
    return _per_path(lambda px, py: kernel(px, py, edges, radius), paths)


def shortcut(paths: torch.Tensor, edges, radius: float, kernel=contact_count_lanes) -> torch.Tensor:
    """String-pull each path ``(C, P, 2)`` over its own points (see the module docstring)."""
    c, p, _ = paths.shape
    i, j = torch.triu_indices(p, p, 1, device=paths.device)  # (K,) chord ends, i < j
    chords = torch.stack([paths[:, i], paths[:, j]], dim=2)  # (C, K, 2, 2)
    legal = (_count(chords, edges, radius, kernel) == 0) | (j == i + 1)  # (C, K)
    span = (paths[:, j] - paths[:, i]).norm(dim=-1)  # (C, K)
    cost = torch.full((c, p, p), float("inf"), dtype=paths.dtype, device=paths.device)
    cost[:, i, j] = torch.where(legal, span, torch.full_like(span, float("inf")))  # (C, P, P)
    dist = [torch.zeros(c, dtype=paths.dtype, device=paths.device)]  # dist[j]: (C,)
    parent = [torch.zeros(c, dtype=torch.long, device=paths.device)]
    for k in range(1, p):
        via = torch.stack(dist, dim=1) + cost[:, :k, k]  # (C, k)
        best, arg = via.min(dim=1)
        dist.append(best)
        parent.append(arg)
    parents = torch.stack(parent, dim=1)  # (C, P)
    on_chain = torch.zeros(c, p, dtype=torch.bool, device=paths.device)
    node = torch.full((c,), p - 1, dtype=torch.long, device=paths.device)
    rows = torch.arange(c, device=paths.device)
    for _ in range(p):  # backtrack from the goal; the start is its own parent
        on_chain[rows, node] = True
        node = parents[rows, node]
    return _along_chords(paths, on_chain)


def _along_chords(paths: torch.Tensor, on_chain: torch.Tensor) -> torch.Tensor:
    """Keep the chain points ``on_chain`` ``(C, P)``; lay each skipped point on its chord by index."""
    c, p, _ = paths.shape
    idx = torch.arange(p, device=paths.device).expand(c, p)  # (C, P)
    prev = torch.where(on_chain, idx, torch.zeros_like(idx)).cummax(dim=1).values  # last chain point <= i
    big = torch.full_like(idx, p - 1)
    nxt = torch.where(on_chain, idx, big).flip(1).cummin(dim=1).values.flip(1)  # first chain point >= i
    gap = (nxt - prev).clamp_min(1)
    frac = ((idx - prev) / gap).to(paths.dtype)[..., None]  # (C, P, 1)
    a = torch.gather(paths, 1, prev[..., None].expand(c, p, 2))
    b = torch.gather(paths, 1, nxt[..., None].expand(c, p, 2))
    return a + frac * (b - a)


def _tighten_parity(paths: torch.Tensor, first: int, steps: torch.Tensor, edges, radius: float, kernel,
                    guard: TimingGuard | None = None, q: torch.Tensor | None = None):
    """Move the interior points ``first, first + 2, ...`` of ``paths`` ``(C, P, 2)`` towards their chords.

    Returns the moved paths and their ``Q_p`` ``(C,)``: with a ``guard``, ``q`` is the paths' ``Q_p``
    on entry; without one it is None and stays None.
    """
    p = paths.shape[1]
    mid, prev, nxt = paths[:, first : p - 1 : 2], paths[:, first - 1 : p - 2 : 2], paths[:, first + 1 :: 2]  # (C, M, 2)
    chord = nxt - prev
    along = ((mid - prev) * chord).sum(-1, keepdim=True) / (chord * chord).sum(-1, keepdim=True).clamp_min(1e-12)
    pull = prev + along.clamp(0.0, 1.0) * chord - mid  # (C, M, 2) to the nearest chord point
    moved = mid + steps[:, None, None, None] * pull  # (S, C, M, 2)
    s, c, m, _ = moved.shape

    def lanes(axis):
        """The (prev, moved, next) triples' ``axis`` coordinate, lane layout ``(3, S·C·M)``."""
        ends = prev[..., axis].reshape(1, c * m).expand(s, -1), nxt[..., axis].reshape(1, c * m).expand(s, -1)
        return torch.stack([ends[0], moved[..., axis].reshape(s, c * m), ends[1]]).reshape(3, s * c * m)

    free = (kernel(lanes(0), lanes(1), edges, radius) == 0).view(s, c, m)  # (S, C, M)
    step = torch.where(free, steps[:, None, None], torch.zeros_like(steps[:, None, None])).amax(0)  # (C, M)
    if guard is not None:  # the largest free step of each point, unless alone it would meet the movers more
        kept = guard.single_moves(paths, first, mid + step[..., None] * pull, q)  # (C, M)
        step = torch.where(kept, step, torch.zeros_like(step))
    out = paths.clone()
    out[:, first : p - 1 : 2] = mid + step[..., None] * pull
    return (out, q) if guard is None else guard.no_worse(paths, out, q)


def tighten(paths: torch.Tensor, edges, radius: float, rounds: int, steps: int = 8, kernel=contact_count_lanes,
            guard: TimingGuard | None = None, q: torch.Tensor | None = None):
    """``rounds`` elastic-band sweeps over the interior points of ``paths`` ``(C, P, 2)`` (``q``: their ``Q_p``, with a guard)."""
    sizes = 0.5 ** torch.arange(steps, dtype=paths.dtype, device=paths.device)  # (S,) 1, 1/2, ...
    for _ in range(rounds):
        for first in (1, 2):
            paths, q = _tighten_parity(paths, first, sizes, edges, radius, kernel, guard, q)
    return paths


def polish(paths: torch.Tensor, edges: Edges, radius: float, rounds: int, kernel=contact_count_lanes,
           prediction: Prediction | None = None) -> Polished:
    """Shortcut then tighten candidates ``(C, P, 2)``; their exact counts at ``radius`` and lengths.

    A candidate's polished path is free wherever its own segments were, so a
    free candidate stays free; the returned counts are the exact check of
    what is returned, never of an earlier stage.  With ``prediction`` no
    step raises a candidate's ``Q_p`` (see the module docstring).
    """
    safe = radius + POLISH_MARGIN
    guard = None if prediction is None else TimingGuard(prediction, radius)
    cut, q = shortcut(paths, edges, safe, kernel), None
    if guard is not None:
        cut, q = guard.no_worse(paths, cut, guard.contacts(paths))
    out = tighten(cut, edges, safe, rounds, kernel=kernel, guard=guard, q=q)
    counts = _count(out[:, None], edges, radius, kernel)[:, 0]  # (C,)
    lanes = out.transpose(0, 1)  # (P, C, 2)
    return Polished(out, counts, path_length_lanes(lanes[..., 0], lanes[..., 1]))
