"""Plot helpers (matplotlib) for sets in the plane and projections of sets in R^n."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._core import Box, Parallelotope, Zonotope


def set_polygon(s: Box | Parallelotope | Zonotope, dims: tuple[int, int] = (0, 1)) -> np.ndarray:
    """Vertices (k, 2), counter-clockwise, of the projection of `s` on the coordinates `dims`.

    The projection of a box, parallelotope or zonotope is a zonotope in the plane; its polygon is
    exact.
    """
    i, j = dims
    if isinstance(s, Box):
        gens = np.diag(s.half_widths)[[i, j], :]
    else:
        gens = np.asarray(s.generators)[[i, j], :]
    center = np.asarray(s.center)[[i, j]]
    return np.asarray(Zonotope(center, gens).vertices())


def draw_set(
    ax: Any, s: Box | Parallelotope | Zonotope, dims: tuple[int, int] = (0, 1), **style: Any
) -> Any:
    """Draw the projection of `s` on `dims` as a closed polygon on the matplotlib axes `ax`."""
    from matplotlib.patches import Polygon

    style.setdefault("fill", False)
    patch = Polygon(set_polygon(s, dims), closed=True, **style)
    ax.add_patch(patch)
    return patch
