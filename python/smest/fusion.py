"""Set-valued map fusion (SPEC 6.2) and cooperative localization and mapping (SPEC 6.1).

:func:`fuse_maps` fuses k box maps of the same N features (robots first, then landmarks), each
in its own translated frame with a shared compass direction, by the two linear programs
(5.5)-(5.7) (solved with clarabel in the Rust core). The result (:class:`FusionResult`) holds
the fused map and the statistics of SPEC 6.2: the total uncertainty (sum of the feature-box
areas) of every input and of the fused map, and the percentage reductions against the average
and against the best input.

Map format: an array (N, 2, 2) — feature, axis (x, y), (lower, upper). A NaN or infinite bound
means "no information on that side"; a feature a map did not see has all four bounds NaN (or
-inf/+inf) and gives no constraint. The fused map places only the features related to its
anchor (the first feature some map bounds) through the maps; the others come back unbounded.

Guarantee: if every input map contains the true configuration up to a translation, the fused
map does too (:func:`contains_up_to_translation`). Maps that contradict each other raise
:class:`MapInconsistencyError` (an :class:`~smest.EmptySetError`) naming the feature pair.

:class:`TeamSlam` is the team filter (steps 1-4 of SPEC 6.1) with boxes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ._core import (
    Box,
    FusionResult,
    TeamSlam,
    contains_up_to_translation,
    fuse_map_bounds,
    self_centred_map,
)
from ._errors import MapInconsistencyError, ShapeError

__all__ = [
    "FusionResult",
    "MapInconsistencyError",
    "TeamSlam",
    "contains_up_to_translation",
    "fuse_maps",
    "map_bounds",
    "quadratic_range_interval",
    "self_centred_map",
]


def map_bounds(m: Any) -> np.ndarray:
    """One map as an array (N, 2, 2) (feature, axis, lower/upper), NaN bounds left as they are.

    Accepts an array-like (N, 2, 2); a sequence of 2-D :class:`~smest.Box` or None (not seen);
    or an object with a ``bounds`` attribute (a :class:`FusionResult`) or a ``map_bounds()``
    method (a :class:`TeamSlam`).
    """
    if isinstance(m, FusionResult):
        return np.asarray(m.bounds, dtype=np.float64)
    if isinstance(m, TeamSlam):
        return np.asarray(m.map_bounds(), dtype=np.float64)
    if isinstance(m, Sequence) and not isinstance(m, np.ndarray | str):
        if all(f is None or isinstance(f, Box) for f in m):
            out = np.full((len(m), 2, 2), np.nan)
            for j, f in enumerate(m):
                if f is not None:
                    if f.dim != 2:
                        raise ShapeError(f"map feature {j}: expected a 2-D Box, got {f.dim}-D")
                    out[j, :, 0] = f.lower
                    out[j, :, 1] = f.upper
            return out
    if hasattr(m, "bounds") and not isinstance(m, np.ndarray):
        return np.asarray(m.bounds, dtype=np.float64)
    try:
        a = np.asarray(m, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ShapeError(f"map: expected an array (N, 2, 2) or a list of boxes: {e}") from None
    if a.ndim != 3 or a.shape[1:] != (2, 2):
        raise ShapeError(f"map: expected shape (N, 2, 2), got {a.shape}")
    return a


def fuse_maps(maps: Any, method: str = "clarabel") -> FusionResult:
    """Fuse box maps of the same N features by the LP of SPEC 6.2 (5.5)-(5.7).

    Args:
        maps: an array (k, N, 2, 2) — map, feature, axis, (lower, upper) — or a sequence of k
            maps in any format :func:`map_bounds` accepts. NaN / infinite bounds = no
            information (a feature not seen by that map has all four NaN).
        method: how the LP is solved: ``"clarabel"`` (interior point, SPEC 6.2; a central
            optimum) or ``"assignment"`` (exact, through the LP's dual, an assignment problem
            solved by Kuhn-Munkres in O(N^3); a vertex optimum, much faster for large N). Both
            reach the same optimal width sum; the area statistics may differ.

    Returns:
        A :class:`FusionResult`: ``bounds`` (N, 2, 2) of the fused map (in the frame where the
        anchor's lower bound is 0), ``known``, ``areas``, ``input_uncertainty`` (k,),
        ``fused_uncertainty``, ``average_input_uncertainty``, ``best_input_uncertainty``,
        ``reduction_vs_average_pct``, ``reduction_vs_best_pct``; ``contains(truth)`` checks a
        configuration up to a translation.

    Raises:
        MapInconsistencyError: the maps contradict each other (``.features``, ``.axis``).
        ShapeError, NonFiniteError, NegativeBoundError, InvalidInputError: bad input.
        SolverError: clarabel did not solve an LP (never a silently wrong map).

    Cost: O(k N^2 + N^3) plus two sparse LPs with 2N variables and N^2 + 1 rows.
    """
    stack: Any
    if isinstance(maps, np.ndarray) and maps.ndim == 4:
        stack = maps
    elif isinstance(maps, Sequence | np.ndarray):
        if len(maps) == 0:
            raise ShapeError("maps: expected at least one map")
        if _is_array4(maps):
            stack = maps
        else:
            parts = [map_bounds(m) for m in maps]
            if len({p.shape for p in parts}) != 1:
                shapes = [p.shape for p in parts]
                raise ShapeError(f"maps: every map needs the same features, got shapes {shapes}")
            stack = np.stack(parts)
    else:
        raise ShapeError("maps: expected an array (k, N, 2, 2) or a sequence of maps")
    return fuse_map_bounds(stack, method)


def _is_array4(x: Any) -> bool:
    try:
        return np.asarray(x, dtype=np.float64).ndim == 4
    except (TypeError, ValueError):
        return False


def quadratic_range_interval(ranges: Any, kappa: float) -> tuple[np.ndarray, np.ndarray]:
    """A guaranteed range interval for a stereo-like sensor with bound ``eps_d = kappa d^2``.

    The bound depends on the unknown true distance d. Every d with ``|D - d| <= kappa d^2`` lies in
    ``[d_min, d_max]`` with ``d_min = (sqrt(1 + 4 kappa D) - 1) / (2 kappa)`` and
    ``d_max = (1 - sqrt(1 - 4 kappa D)) / (2 kappa)`` (valid while ``4 kappa D < 1``); returns the
    centre ``(d_min + d_max) / 2`` and half-width ``(d_max - d_min) / 2`` (rounded outward by a
    relative 1e-12), to pass as ``ranges`` / ``eps_range``. Assumes the true distance is below
    ``1 / (2 kappa)`` (beyond, the model's bound exceeds the distance itself: the sensor's
    reach); ranges with ``4 kappa D >= 1`` have no finite bound: ValueError.
    """
    d = np.asarray(ranges, dtype=np.float64)
    if kappa < 0 or not np.isfinite(kappa):
        raise ValueError("kappa must be a finite non-negative number")
    if not np.isfinite(d).all():
        raise ValueError("ranges must be finite")
    if kappa == 0:
        return d.copy(), np.zeros_like(d)
    disc = 1.0 - 4.0 * kappa * d
    if (disc <= 0).any():
        raise ValueError(f"ranges >= 1 / (4 kappa) = {1 / (4 * kappa):.6g} have no finite bound")
    dd = np.maximum(d, 0.0)
    d_min = np.where(d > 0, 2.0 * dd / (np.sqrt(1.0 + 4.0 * kappa * dd) + 1.0), d)
    d_max = 2.0 * dd / (1.0 + np.sqrt(1.0 - 4.0 * kappa * dd))
    centre = 0.5 * (d_min + d_max)
    half = 0.5 * (d_max - d_min) * (1.0 + 1e-12) + 1e-12 * np.abs(centre)
    return centre, half
