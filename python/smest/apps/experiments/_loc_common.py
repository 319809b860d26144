"""Shared helpers of the localization experiments E1-E5 (SPEC 8): configurations, noisy
measurements, summaries. Bounds in degrees are formatted as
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


def mean(xs: Sequence[float]) -> float:
    return float(np.mean(xs)) if len(xs) else float("nan")
