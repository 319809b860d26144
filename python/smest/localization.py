"""Localization in a known map from visual angles (SPEC 3) and pose estimation (SPEC 4).

- :class:`VisualAngleLocalizer`: boxes (Theorem 3.2) or parallelograms (Lemma 3.3 and the
  reshaping strip (3.24)), motion (3.1), strict or robust (outlier-skipping) mode.
- :class:`PoseEstimator`: pose box R_l x R_o, heading interval (3.32) as a
  :class:`HeadingInterval`, refinement (3.34)-(3.37) by LP or sequential wedges.
- :func:`exact_region`: certified outer and inner boxes of the exact feasible set of visual
  angles (a quadtree of cells decided by a sound enclosure of the angles), as
  :class:`ExactRegion`; the reference of experiment E1.

Plot helpers: :mod:`smest.plot.localization`. Experiments: ``smest reproduce E1`` ... ``E5``.
"""

from __future__ import annotations

from ._core import (
    ExactRegion,
    HeadingInterval,
    PoseEstimator,
    VisualAngleLocalizer,
    exact_region,
)

__all__ = [
    "ExactRegion",
    "HeadingInterval",
    "PoseEstimator",
    "VisualAngleLocalizer",
    "exact_region",
]
