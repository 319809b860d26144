"""The figure of ``smest mrclam --team``: the team's map (landmark boxes, true landmarks, true
paths, final robot boxes) and the total robot and landmark uncertainty over time, team vs
each robot alone."""

from __future__ import annotations

from typing import Any

import numpy as np


def _rect(ax: Any, b: np.ndarray, **style: Any) -> None:
    from matplotlib.patches import Rectangle

    if not np.isfinite(b).all():
        return
    (x0, x1), (y0, y1) = b
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, **style))


def team_figure(log: Any, team: dict[str, Any], alone: list[dict[str, Any]], rep: dict) -> Any:
    """A matplotlib Figure (Agg) with the map (left) and the uncertainty curves (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.8))
    origin = log.path[0, 0]
    colors = plt.get_cmap("tab10")
    for b in team["filter"].landmarks:
        _rect(ax, b, edgecolor="0.45", linewidth=0.9)
    lm = log.landmarks - origin
    ax.plot(lm[:, 0], lm[:, 1], "k*", markersize=7, label="true landmarks")
    final = team["history"][-1]
    for i, num in enumerate(log.numbers):
        p = log.path[i] - origin
        c = colors(i)
        ax.plot(p[:, 0], p[:, 1], "-", color=c, linewidth=0.7, label=f"robot {num} (truth)")
        _rect(ax, final[i], edgecolor=c, linewidth=1.5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m), robot 1's start frame")
    ax.set_ylabel("y (m)")
    ax.set_title("team map: landmark boxes (grey), final robot boxes")
    ax.legend(fontsize=7, loc="best")
    t = log.times - log.times[0]
    bx.semilogy(t, team["robot_total"], color="tab:blue", label="robots, team")
    alone_robot = np.sum([a["robot_area"] for a in alone], axis=0)
    bx.semilogy(t, alone_robot, color="tab:blue", linestyle="--", label="robots, sum alone")
    bx.semilogy(t, team["landmark_total"], color="tab:red", label="landmarks, team")
    for i, a in enumerate(alone):
        bx.semilogy(
            t,
            a["landmark_total"],
            color="tab:red",
            linestyle=":",
            linewidth=0.8,
            label="landmarks, each robot alone" if i == 0 else None,
        )
    bx.set_ylim(bottom=1e-2)
    bx.set_xlabel("time (s)")
    bx.set_ylabel("total uncertainty (sum of box areas, m$^2$)")
    red = rep.get("robot_uncertainty_reduction_pct")
    bx.set_title(
        "total uncertainty, team vs alone"
        + ("" if red is None else f" (robots: {red:.0f}% lower on average)")
    )
    bx.legend(fontsize=7)
    fig.suptitle("MRCLAM, all robots: team filter vs each robot alone (simulated compass)")
    fig.tight_layout()
    return fig
