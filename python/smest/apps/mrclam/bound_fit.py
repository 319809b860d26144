"""The least-mean bound fits of the MRCLAM calibrations: for every slope b on a grid, the
smallest intercept covering the wanted share of the errors, and the (a, b) pair with the least
mean bound. Used by :mod:`.pose_calibration` (odometry, range) and :mod:`.turn_windows`."""

from __future__ import annotations

import numpy as np

__all__ = ["SLOPES", "least_mean_cover", "least_mean_side_bound"]

#: Slopes tried for b.
SLOPES = np.round(np.arange(0.0, 1.5001, 0.01), 2)


def least_mean_cover(
    se: np.ndarray, sx: np.ndarray, q: float, xm: float, scale: float = 1.0
) -> tuple[float, float]:
    """(a, b) with ``|error| se <= scale a + b sx`` for the ``q`` share
    (``a = quantile(max(0, se - b sx), q) / scale``), the b of :data:`SLOPES` with the least
    mean bound ``a + b xm``."""
    best = None
    for b in SLOPES:
        a = float(np.quantile(np.maximum(0.0, se - b * sx), q)) / scale
        mean = a + b * xm
        if best is None or mean < best[0] - 1e-15:
            best = (mean, a, float(b))
    assert best is not None
    return best[1], best[2]


def least_mean_side_bound(err: np.ndarray, x: np.ndarray, q: float) -> tuple[float, float]:
    """(a, b) with ``err <= a + b x`` for the ``q`` share and the least mean ``a + b x``
    (signed ``err``; ``a`` may be negative, ``b >= 0``)."""
    best = None
    xm = float(np.mean(x))
    for b in SLOPES:
        a = float(np.quantile(err - b * x, q))
        if best is None or a + b * xm < best[0] - 1e-15:
            best = (a + b * xm, a, float(b))
    assert best is not None
    return best[1], best[2]
