"""Plot helpers for visual-angle localization and pose estimation (SPEC 3-4).

Figures in the style of the method's: landmarks as triangles, the thickened rings C_ij as
shaded regions, the estimated sets as polygons and the true position as a cross.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._core import Box, Parallelotope
from . import draw_set


def draw_landmarks(ax: Any, landmarks: np.ndarray, labels: bool = True, **style: Any) -> Any:
    """Landmarks (m, 2) as black triangles, optionally numbered."""
    lm = np.asarray(landmarks, dtype=float)
    style.setdefault("marker", "^")
    style.setdefault("color", "k")
    style.setdefault("linestyle", "none")
    (line,) = ax.plot(lm[:, 0], lm[:, 1], **style)
    if labels:
        for k, (x, y) in enumerate(lm):
            ax.annotate(str(k), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    return line


def draw_truth(ax: Any, p: Sequence[float] | np.ndarray, **style: Any) -> Any:
    """The true position as a red cross."""
    style.setdefault("marker", "x")
    style.setdefault("color", "r")
    style.setdefault("markersize", 9)
    (line,) = ax.plot([p[0]], [p[1]], linestyle="none", **style)
    return line


def visual_angle_grid(
    li: Sequence[float], lj: Sequence[float], xs: np.ndarray, ys: np.ndarray
) -> np.ndarray:
    """theta_ij on the grid xs x ys (shape (len(ys), len(xs)))."""
    x, y = np.meshgrid(xs, ys)
    a = np.arctan2(lj[1] - y, lj[0] - x) - np.arctan2(li[1] - y, li[0] - x)
    return (a + np.pi) % (2 * np.pi) - np.pi


def draw_ring(
    ax: Any,
    li: Sequence[float],
    lj: Sequence[float],
    angle: float,
    eps: float,
    extent: tuple[float, float, float, float] = (-10, 10, -10, 10),
    resolution: int = 400,
    **style: Any,
) -> Any:
    """Shade the thickened ring {p : |wrap(theta_ij(p) - angle)| <= eps} within `extent`."""
    xs = np.linspace(extent[0], extent[1], resolution)
    ys = np.linspace(extent[2], extent[3], resolution)
    th = visual_angle_grid(li, lj, xs, ys)
    inside = np.abs((th - angle + np.pi) % (2 * np.pi) - np.pi) <= eps
    style.setdefault("colors", ["#4c72b0"])
    style.setdefault("alpha", 0.25)
    return ax.contourf(xs, ys, inside.astype(float), levels=[0.5, 1.5], **style)


def localization_figure(
    landmarks: np.ndarray,
    sets: Mapping[str, Box | Parallelotope],
    truth: Sequence[float] | np.ndarray | None = None,
    rings: Sequence[tuple[int, int, float, float]] = (),
    extent: tuple[float, float, float, float] = (-10, 10, -10, 10),
    title: str = "",
) -> Any:
    """A figure with the landmarks, optional rings (i, j, angle, eps), the sets and the truth."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    lm = np.asarray(landmarks, dtype=float)
    for i, j, a, e in rings:
        draw_ring(ax, lm[i], lm[j], a, e, extent)
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]
    for k, (name, s) in enumerate(sets.items()):
        draw_set(ax, s, edgecolor=colors[k % len(colors)], label=name, linewidth=1.5)
    draw_landmarks(ax, lm)
    if truth is not None:
        draw_truth(ax, truth, label="truth")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def series_figure(
    x: Sequence[float],
    series: Mapping[str, Sequence[float]],
    xlabel: str,
    ylabel: str,
    title: str = "",
    logy: bool = False,
) -> Any:
    """Curves y(x) for each named series (error / area versus bound or time)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, ys in series.items():
        ax.plot(x, ys, marker="o", markersize=3, label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if logy:
        ax.set_yscale("log")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
