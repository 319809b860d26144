"""Shared helpers of the localization experiments E1-E5 (SPEC 8): configurations, noisy
measurements, exact-set boxes by gridding, summaries. Bounds in degrees are formatted as
JSON keys with one decimal ("0.5", "1.0", ..., "2.5")."""

from __future__ import annotations

import math
from collections.abc import Sequence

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


def grid_exact_box(
    lm: np.ndarray,
    meas: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    eps: float,
    n: int = 80,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Bounding box of the grid points (n x n over [lo, hi]) of the exact feasible set of
    absolute-bound visual angles: |wrap(theta_ij(p) - meas_ij)| <= eps for every pair (triu
    order). The pairs filter the points one after the other. None when no point is feasible."""
    xs = np.linspace(lo[0], hi[0], n)
    ys = np.linspace(lo[1], hi[1], n)
    x, y = np.meshgrid(xs, ys)
    pts = np.stack([x.ravel(), y.ravel()], axis=1)
    b = np.arctan2(lm[:, 1][:, None] - pts[:, 1][None, :], lm[:, 0][:, None] - pts[:, 0][None, :])
    i, j = pairs(len(lm))
    idx = np.arange(len(pts))
    for k in range(len(i)):
        d = wrap(b[j[k], idx] - b[i[k], idx] - meas[k])
        idx = idx[np.abs(d) <= eps]
        if idx.size == 0:
            return None
    inside = pts[idx]
    return inside.min(axis=0), inside.max(axis=0)


def mean(xs: Sequence[float]) -> float:
    return float(np.mean(xs)) if len(xs) else float("nan")
