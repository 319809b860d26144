"""Exception classes of smest.

Every error smest raises derives from :class:`SmestError`. Bad input derives from
:class:`InvalidInputError`, which is also a :class:`ValueError`. An empty set (data that
contradict the bounds or the model) raises :class:`EmptySetError`, unless the call was asked
for a non-raising result (``raise_on_empty=False``).
"""

from __future__ import annotations

__all__ = [
    "SmestError",
    "InvalidInputError",
    "ShapeError",
    "NonFiniteError",
    "NegativeBoundError",
    "SingularMatrixError",
    "EmptySetError",
    "NumericalOverflowError",
    "SolverError",
    "InternalError",
]


class SmestError(Exception):
    """Base class of every error raised by smest."""


class InvalidInputError(SmestError, ValueError):
    """An argument is invalid; the message names the argument."""


class ShapeError(InvalidInputError):
    """An argument has the wrong shape, length or dimension, or is not numeric."""


class NonFiniteError(InvalidInputError):
    """An argument holds NaN or an infinite value."""


class NegativeBoundError(InvalidInputError):
    """A bound or half-width is negative (or a lower bound exceeds an upper bound)."""


class SingularMatrixError(InvalidInputError):
    """A matrix that must be nonsingular is singular (e.g. a degenerate shape to tighten)."""


class EmptySetError(SmestError):
    """The intersection is empty: the data contradict the noise bounds or the model.

    Attributes:
        measurement: index of the scalar measurement (strip) that emptied the set, or None.
        step: index of the filter step at which it happened, or None.
    """

    measurement: int | None
    step: int | None

    def __init__(self, message: str, measurement: int | None = None, step: int | None = None):
        super().__init__(message)
        self.measurement = measurement
        self.step = step

    def __reduce__(self):  # keep the attributes through pickling (multiprocessing)
        return (type(self), (str(self), self.measurement, self.step))


class NumericalOverflowError(SmestError, ArithmeticError):
    """A result would overflow double precision (inputs of extreme magnitude)."""


class SolverError(SmestError):
    """An LP solver returned a status other than solved."""


class InternalError(SmestError):
    """A bug in smest (a Rust panic caught at the boundary). Please report it."""
