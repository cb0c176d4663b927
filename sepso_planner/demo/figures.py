"""Headless pictures of a run in the style of the paper's Fig. PP: snapshots (PNG) and an animation (GIF)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from .recorder import FrameRecord  # noqa: E402

ARROW_SECONDS = 10.0  # velocity arrows show 10 s of motion (10 paper frames)


def _velocity_arrow(ax, origin, velocity) -> None:
    """An arrow from ``origin`` to where ``velocity`` takes it in ``ARROW_SECONDS``."""
    (x, y), (vx, vy) = origin, velocity
    ax.annotate("", xy=(x + ARROW_SECONDS * vx, y + ARROW_SECONDS * vy), xytext=(x, y),
                arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.2})


def draw_frame(ax, record: FrameRecord, bounds: Sequence[float], title: str = "", grid=None) -> None:
    """The map (a ``GridMap``, if any), obstacles with velocity arrows, start, goal and the path of one frame on ``ax``."""
    ax.clear()
    xmin, ymin, xmax, ymax = bounds
    if grid is not None:
        g = grid.bounds
        ax.imshow(grid.occupied, origin="lower", extent=(g.xmin, g.xmax, g.ymin, g.ymax), cmap="Greys",
                  interpolation="nearest", vmin=0, vmax=1.25)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    for obs in record.obstacles or ():
        colour = "0.45" if obs.static else "tab:orange"
        ax.add_patch(PolygonPatch(obs.polygon, closed=True, facecolor=colour, edgecolor="k", alpha=0.8))
        if not obs.static:
            cx = sum(p[0] for p in obs.polygon) / len(obs.polygon)
            cy = sum(p[1] for p in obs.polygon) / len(obs.polygon)
            _velocity_arrow(ax, (cx, cy), obs.velocity)
    for disc in record.discs:
        colour = "0.45" if disc.static else "tab:orange"
        ax.add_patch(Circle(disc.center, disc.radius, facecolor=colour, edgecolor="k", alpha=0.8))
        if not disc.static:
            _velocity_arrow(ax, disc.center, disc.velocity)
    if record.path is not None:
        ax.plot(record.path[:, 0], record.path[:, 1], "-o", color="tab:blue", ms=3, lw=1.8)
    if record.start is not None:
        ax.plot(*record.start, "o", color="tab:green", ms=8)
    if record.goal is not None:
        ax.plot(*record.goal, "*", color="tab:red", ms=12)
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def _title(index: int, record: FrameRecord) -> str:
    status = record.status or {}
    length = status.get("length_m")
    length_text = f"{length:.2f} m" if length is not None else "no path"
    return f"frame {index}: {length_text}, {status.get('iterations', 0)} it, {status.get('plan_time_ms', 0):.1f} ms"


def snapshots(records: list[FrameRecord], bounds, path: Path, count: int = 4, grid=None) -> Path:
    """A 1×``count`` strip of evenly spaced frames, written as PNG."""
    picks = sorted({round(i * (len(records) - 1) / max(count - 1, 1)) for i in range(count)})
    fig, axes = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 3.4), squeeze=False)
    for ax, i in zip(axes[0], picks):
        draw_frame(ax, records[i], bounds, _title(i, records[i]), grid)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def animation(records: list[FrameRecord], bounds, path: Path, fps: int = 10, grid=None) -> Path:
    """Every frame of the run as an animated GIF."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    anim = FuncAnimation(fig, lambda i: draw_frame(ax, records[i], bounds, _title(i, records[i]), grid), frames=len(records))
    anim.save(path, writer=PillowWriter(fps=fps), dpi=80)
    plt.close(fig)
    return path
