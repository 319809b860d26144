"""Exception classes of smest (declared in Rust, ``smest._core``; re-exported here).

Every error smest raises derives from :class:`SmestError`. Bad input derives from
:class:`InvalidInputError`, which is also a :class:`ValueError`. An empty set (data that
contradict the bounds or the model) raises :class:`EmptySetError`, unless the call was asked
for a non-raising result (``raise_on_empty=False``); contradictory maps raise its subclass
:class:`MapInconsistencyError`.
"""

from __future__ import annotations

from ._core import (
    EmptySetError,
    InternalError,
    InvalidInputError,
    MapInconsistencyError,
    NegativeBoundError,
    NonFiniteError,
    NumericalOverflowError,
    ShapeError,
    SingularMatrixError,
    SmestError,
    SolverError,
)

__all__ = [
    "SmestError",
    "InvalidInputError",
    "ShapeError",
    "NonFiniteError",
    "NegativeBoundError",
    "SingularMatrixError",
    "EmptySetError",
    "MapInconsistencyError",
    "NumericalOverflowError",
    "SolverError",
    "InternalError",
]
