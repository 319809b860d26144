"""Plots of set-membership SLAM: landmark sets, robot path and sets, sizes versus time."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .._core import Parallelotope


def _polygon(center: np.ndarray, gens: np.ndarray) -> np.ndarray:
    from . import set_polygon

    return set_polygon(Parallelotope(np.asarray(center), np.asarray(gens)))


def draw_map(
    ax: Any,
    landmarks: Mapping[str, np.ndarray],
    truth: np.ndarray | None = None,
    **style: Any,
) -> None:
    """Draw the bounded landmark sets of ``Slam.landmarks`` (and the true landmarks)."""
    from matplotlib.patches import Polygon

    style.setdefault("fill", False)
    b = np.asarray(landmarks["bounded"], dtype=bool)
    for i in np.flatnonzero(b):
        poly = _polygon(landmarks["center"][i], landmarks["generators"][i])
        ax.add_patch(Polygon(poly, closed=True, **style))
    if truth is not None and len(truth):
        ax.plot(truth[:, 0], truth[:, 1], "k*", markersize=7, label="true landmarks")


def draw_path(
    ax: Any,
    trace: Mapping[str, np.ndarray],
    truth: np.ndarray | None = None,
    every: int = 10,
    color: str = "C0",
    label: str = "",
) -> None:
    """The robot's set centres (and every ``every``-th robot set) from ``Slam.run``'s trace."""
    from matplotlib.patches import Polygon

    c = np.asarray(trace["center"])
    ax.plot(c[:, 0], c[:, 1], "-", color=color, linewidth=1, label=f"{label} centre".strip())
    for k in range(0, len(c), max(1, every)):
        poly = _polygon(c[k], trace["generators"][k])
        ax.add_patch(Polygon(poly, closed=True, fill=False, edgecolor=color, linewidth=0.8))
    if truth is not None:
        ax.plot(truth[:, 0], truth[:, 1], "--", color="0.4", linewidth=1, label="true path")


def _truth_and_labels(
    ax: Any,
    landmarks_truth: np.ndarray,
    path_truth: np.ndarray,
    title: str,
    path_label: str,
    path_width: float,
) -> None:
    """The true landmarks (stars) and path (dashed) on a map axis, equal scale, axis labels in
    the start frame, ``title`` and the legend."""
    ax.plot(landmarks_truth[:, 0], landmarks_truth[:, 1], "k*", markersize=7, label="landmarks")
    ax.plot(
        path_truth[:, 0],
        path_truth[:, 1],
        "--",
        color="0.4",
        linewidth=path_width,
        label=path_label,
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x (m, start frame)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)


def slam_figure(
    runs: Sequence[Any],
    landmarks_truth: np.ndarray,
    path_truth: np.ndarray,
    title: str = "Set-membership SLAM",
) -> Any:
    """Map and path (left) and robot / landmark areas versus time (right) for runs of
    :func:`smest.slam.run_scenario` (one per set class)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, axa) = plt.subplots(1, 2, figsize=(13, 6))
    colors = {"box": "C1", "parallelotope": "C0"}
    for r in runs:
        col = colors.get(r.shape, "C2")
        draw_map(ax, r.slam.landmarks, edgecolor=col, linewidth=1.2)
        draw_path(ax, r.trace, every=10, color=col, label=r.shape)
    _truth_and_labels(
        ax,
        landmarks_truth,
        path_truth,
        f"{title}: final landmark sets, robot path and sets every 10 steps",
        path_label="true path",
        path_width=1,
    )
    for r in runs:
        col = colors.get(r.shape, "C2")
        ks = np.arange(1, len(r.robot_area) + 1)
        axa.semilogy(ks, r.robot_area, "-", color=col, label=f"robot area, {r.shape}")
        if len(r.landmark_area) == len(ks):
            lab = f"mean landmark area, {r.shape}"
            axa.semilogy(ks, r.landmark_area, ":", color=col, label=lab)
    axa.set_xlabel("step k")
    axa.set_ylabel("area (m$^2$)")
    axa.set_title("Set sizes versus time")
    axa.legend(fontsize=8)
    fig.tight_layout()
    return fig


def map_figure(
    slam_landmarks: Mapping[str, np.ndarray],
    landmarks_truth: np.ndarray,
    path_truth: np.ndarray,
    trace: Mapping[str, np.ndarray],
    title: str,
    ekf_path: np.ndarray | None = None,
) -> Any:
    """A real-data map: landmark sets, the robot set centres and the true path (and an EKF
    path when given)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 7))
    draw_map(ax, slam_landmarks, edgecolor="C0", linewidth=1.2)
    draw_path(ax, trace, every=max(1, len(trace["center"]) // 30), color="C0", label="SM-SLAM")
    if ekf_path is not None:
        ax.plot(ekf_path[:, 0], ekf_path[:, 1], "-", color="C3", linewidth=0.8, label="EKF")
    _truth_and_labels(ax, landmarks_truth, path_truth, title, path_label="truth", path_width=0.8)
    fig.tight_layout()
    return fig
