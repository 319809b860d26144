"""Localization in a known map from visual angles (SPEC 3) and pose estimation (SPEC 4).

- :class:`VisualAngleLocalizer`: boxes (Theorem 3.2) or parallelograms (Lemma 3.3 and the
  reshaping strip (3.24)), motion (3.1), strict or robust (outlier-skipping) mode.
- :class:`PoseEstimator`: pose box R_l x R_o, heading interval (3.32) as a
  :class:`HeadingInterval`, refinement (3.34)-(3.37) by LP or sequential wedges.

Plot helpers: :mod:`smest.plot.localization`. Experiments: ``smest reproduce E1`` ... ``E5``.
"""

from __future__ import annotations

from ._core import HeadingInterval, PoseEstimator, VisualAngleLocalizer

__all__ = ["HeadingInterval", "PoseEstimator", "VisualAngleLocalizer"]
