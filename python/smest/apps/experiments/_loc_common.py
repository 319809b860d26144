"""Shared helpers of the localization experiments E1-E5 (SPEC 8): configurations, noisy
measurements, summaries. Bounds in degrees are formatted as
JSON keys with one decimal ("0.5", "1.0", ..., "2.5")."""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Container, Mapping, Sequence
from typing import Any

import numpy as np

ROOM_HALF = 10.0


def wrap(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-pi, pi] (the nearest representative; faster than a modulo)."""
    a = np.asarray(a, dtype=float)
    return a - (2 * math.pi) * np.rint(a / (2 * math.pi))


def key(eps_deg: float) -> str:
    """The JSON key of a bound in degrees: one decimal ("0.5", "1.0", ...)."""
    return f"{eps_deg:.1f}" if round(eps_deg, 1) == eps_deg else f"{eps_deg:g}"


def landmarks(rng: np.random.Generator, m: int, half: float = ROOM_HALF) -> np.ndarray:
    """m landmarks uniform in the square room, at least 1 cm apart."""
    while True:
        lm = rng.uniform(-half, half, (m, 2))
        d = np.linalg.norm(lm[:, None, :] - lm[None, :, :], axis=2) + np.eye(m)
        if d.min() > 0.01:
            return lm


def bearings(lm: np.ndarray, p: np.ndarray, heading: float = 0.0) -> np.ndarray:
    """Bearings of the landmarks from p relative to the heading, wrapped."""
    return wrap(np.arctan2(lm[:, 1] - p[1], lm[:, 0] - p[0]) - heading)


def pairs(m: int) -> tuple[np.ndarray, np.ndarray]:
    return np.triu_indices(m, 1)


def visual_angles(lm: np.ndarray, p: np.ndarray) -> np.ndarray:
    """theta_ij(p) for every pair i < j (triu order)."""
    i, j = pairs(len(lm))
    b = np.arctan2(lm[:, 1] - p[1], lm[:, 0] - p[0])
    return wrap(b[j] - b[i])


def mean(xs: Sequence[float]) -> float:
    return float(np.mean(xs)) if len(xs) else float("nan")


def sweep_figures(
    ctx: Any,
    table: Mapping[str, Any],
    bounds: Sequence[float],
    *,
    bound_key: Callable[[float], str],
    curves: Collection[str],
    metrics: Sequence[tuple[str, str]],
    xlabel: str,
    title: str,
    stem: str,
    log_metrics: Container[str] = (),
    sizes: Sequence[int],
) -> list[Any]:
    """One figure per landmark count m of ``sizes`` and metric ``(name, ylabel)``: a curve per
    entry of ``curves``, ``table[str(m)][bound_key(e)][curve][name]`` versus the bound e of
    ``bounds``, titled ``"{title}: {m} landmarks"``, saved as ``{stem}_{name}_{m}`` through
    ``ctx.save_figure``; the paths written, in order."""
    from smest.plot.localization import series_figure

    paths = []
    for m in sizes:
        for metric, ylabel in metrics:
            series = {c: [table[str(m)][bound_key(e)][c][metric] for e in bounds] for c in curves}
            t = f"{title}: {m} landmarks"
            fig = series_figure(bounds, series, xlabel, ylabel, t, logy=metric in log_metrics)
            paths.append(ctx.save_figure(fig, f"{stem}_{metric}_{m}"))
    return paths
