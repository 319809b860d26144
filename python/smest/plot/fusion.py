"""Plot helpers for map fusion and cooperative mapping (E7, E8). matplotlib is imported lazily."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np


def draw_box_map(ax: Any, bounds: Any, shift: Any = (0.0, 0.0), **style: Any) -> list[Any]:
    """Draw every bounded feature box of a map (N, 2, 2) on ``ax``, translated by ``shift``."""
    from matplotlib.patches import Rectangle

    b = np.asarray(bounds, dtype=np.float64)
    s = np.asarray(shift, dtype=np.float64)
    style.setdefault("fill", False)
    patches = []
    for f in b:
        if not np.isfinite(f).all():
            continue
        lo = f[:, 0] + s
        w = f[:, 1] - f[:, 0]
        patches.append(ax.add_patch(Rectangle((lo[0], lo[1]), w[0], w[1], **style)))
    return patches


def _translation(bounds: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """A translation t with truth + t in the map's boxes (midpoint of the feasible one)."""
    with np.errstate(invalid="ignore"):
        lo = np.nanmax(np.where(np.isfinite(bounds[:, :, 0]), bounds[:, :, 0] - truth, -np.inf), 0)
        hi = np.nanmin(np.where(np.isfinite(bounds[:, :, 1]), bounds[:, :, 1] - truth, np.inf), 0)
    return np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)


def fusion_example(
    inputs: Sequence[Any], fused: Any, truth: Any, n_robots: int, title: str = ""
) -> Any:
    """Figure: the input maps and the fused map, all translated onto the true configuration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    truth = np.asarray(truth, dtype=np.float64)
    fig, ax = plt.subplots(figsize=(6.5, 6))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, m in enumerate(inputs):
        shift = -_translation(np.asarray(m, dtype=np.float64), truth)
        draw_box_map(ax, m, shift, ec=colors[i % len(colors)], lw=0.8, alpha=0.7)
        ax.plot([], [], color=colors[i % len(colors)], lw=0.8, label=f"map of robot {i}")
    t = fused.translation_to(truth)
    draw_box_map(ax, fused.bounds, -t if t is not None else np.zeros(2), ec="k", lw=1.8)
    ax.plot([], [], color="k", lw=1.8, label="fused map")
    ax.plot(*truth[:n_robots].T, "k^", ms=6, label="robots (truth)")
    if len(truth) > n_robots:
        ax.plot(*truth[n_robots:].T, "ko", ms=4, mfc="none", label="landmarks (truth)")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def reduction_tables(tables: Mapping[str, Mapping[str, Mapping[str, float]]]) -> Any:
    """Figure: one heat map per table {robots: {landmarks: percentage}} (Tables 7.3-7.4)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tables), figsize=(5.2 * len(tables), 4))
    axes = np.atleast_1d(axes)
    for ax, (name, table) in zip(axes, tables.items(), strict=True):
        rows = sorted(table, key=int)
        cols = sorted(next(iter(table.values())), key=int)
        v = np.array([[table[r][c] for c in cols] for r in rows])
        im = ax.imshow(v, cmap="viridis", origin="lower", aspect="auto")
        for i in range(len(rows)):
            for j in range(len(cols)):
                ax.text(j, i, f"{v[i, j]:.1f}", ha="center", va="center", color="w", fontsize=8)
        ax.set_xticks(range(len(cols)), cols)
        ax.set_yticks(range(len(rows)), rows)
        ax.set_xlabel("landmarks m")
        ax.set_ylabel("robots n")
        ax.set_title(name)
        fig.colorbar(im, ax=ax, label="%")
    fig.tight_layout()
    return fig


def team_uncertainty(
    steps: Sequence[int],
    team: Mapping[str, Sequence[float]],
    alone: Mapping[str, Sequence[Sequence[float]]],
) -> Any:
    """Figure (Figs 7.17-7.18): total robot and landmark uncertainty vs time, team vs alone.

    ``team[kind]`` is one curve, ``alone[kind]`` one curve per robot (kind: "robot",
    "landmark"); the robot panel also shows the sum of the single-robot curves.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, kind in zip(axes, ("robot", "landmark"), strict=True):
        ax.semilogy(steps, team[kind], "k-", lw=2, label="team (CLAM)")
        if kind == "robot":
            # The team total is over all robots: compare with the sum of the single filters.
            total = np.sum(np.asarray(alone[kind], dtype=np.float64), axis=0)
            ax.semilogy(steps, total, "C3-", lw=1.5, label="robots alone (sum)")
        for i, c in enumerate(alone[kind]):
            ax.semilogy(steps, c, "--", lw=1, label=f"robot {i} alone")
        ax.set_xlabel("step")
        ax.set_ylabel(f"total {kind} uncertainty (m$^2$)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def team_map(
    bounds: Any, way: Any, landmarks: Any, truth: Any, n_robots: int, title: str = ""
) -> Any:
    """Figure: the team's final map (fused frame, translated onto the truth) and the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b = np.asarray(bounds, dtype=np.float64)
    x = np.vstack([np.asarray(truth), np.asarray(landmarks)])
    shift = -_translation(np.nan_to_num(b, nan=np.inf), x)
    fig, ax = plt.subplots(figsize=(6.5, 6))
    w = np.asarray(way)
    for i in range(n_robots):
        ax.plot(w[:, i, 0], w[:, i, 1], "-", lw=0.8, alpha=0.6, label=f"robot {i} plan")
    draw_box_map(ax, b[:n_robots], shift, ec="C3", lw=1.2)
    draw_box_map(ax, b[n_robots:], shift, ec="k", lw=1.2)
    ax.plot(*np.asarray(truth).T, "r^", ms=5, label="robots (truth, last step)")
    ax.plot(*np.asarray(landmarks).T, "ko", ms=4, mfc="none", label="landmarks (truth)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or "team map after the last step (boxes)")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig
