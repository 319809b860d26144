"""Type stubs of the compiled core ``smest._core`` (checked by ``mypy.stubtest``)."""

from collections.abc import Sequence
from typing import Any, Literal, TypeAlias, final

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

__all__ = [
    # -- exceptions --
    "EmptySetError",
    "InternalError",
    "InvalidInputError",
    "MapInconsistencyError",
    "NegativeBoundError",
    "NonFiniteError",
    "NumericalOverflowError",
    "ShapeError",
    "SingularMatrixError",
    "SmestError",
    "SolverError",
    # -- sets and the filter --
    "BatchHull",
    "Box",
    "ConstrainedZonotope",
    "LinearSetFilter",
    "Parallelotope",
    "Strip",
    "Zonotope",
    "__version__",
    "_restore_box",
    "_restore_filter",
    "_restore_parallelotope",
    "batch_hull",
    "sum_parallelograms",
    # -- localization --
    "HeadingInterval",
    "PoseEstimator",
    "VisualAngleLocalizer",
    "ExactRegion",
    "exact_region",
    # -- slam --
    "Slam",
    "_restore_slam",
    "PoseSlam",
    "TeamPoseSlam",
    "_restore_pose_slam",
    "_restore_team_pose_slam",
    "velocity_displacement",
    "world_displacement",
    "world_displacements",
    # -- fusion --
    "FusionResult",
    "TeamSlam",
    "_restore_team",
    "contains_up_to_translation",
    "fuse_map_bounds",
    "self_centred_map",
    # -- ttc --
    "ApproachScene",
    "ContourTracker",
    "KalmanTracker",
    "SceneBounds",
    "ShapeSpace",
    "chi2_quantile",
    "tau_bounds",
    # -- end of feature names --
]

__version__: str

_ArrayLike: TypeAlias = npt.ArrayLike
_FloatArray: TypeAlias = npt.NDArray[np.float64]

@disjoint_base
class SmestError(Exception):
    """Base class of every error raised by smest."""

    def __new__(cls, *_args: object) -> SmestError: ...

class InvalidInputError(SmestError, ValueError):
    """An argument is invalid; the message names the argument."""

class ShapeError(InvalidInputError):
    """An argument has the wrong shape, length or dimension, is not numeric, or is not one of
    the accepted options (e.g. an unknown ``shape`` string)."""

class NonFiniteError(InvalidInputError):
    """An argument holds NaN or an infinite value."""

class NegativeBoundError(InvalidInputError):
    """A bound or half-width is negative (or a lower bound exceeds an upper bound)."""

class SingularMatrixError(InvalidInputError):
    """A matrix that must be nonsingular is singular (e.g. a degenerate shape to tighten)."""

@disjoint_base
class EmptySetError(SmestError):
    """The intersection is empty: the data contradict the noise bounds or the model.

    Attributes:
        measurement: index of the scalar measurement (strip) that emptied the set, or None.
        step: index of the filter step at which it happened, or None.
    """

    measurement: int | None
    step: int | None
    def __new__(
        cls, message: object, measurement: int | None = None, step: int | None = None
    ) -> EmptySetError: ...
    def __init__(
        self, message: object, measurement: int | None = None, step: int | None = None
    ) -> None: ...
    def __reduce__(self) -> tuple[type[EmptySetError], tuple[str, int | None, int | None]]: ...

@disjoint_base
class MapInconsistencyError(EmptySetError):
    """Two maps (or a chain of maps) cannot both contain the truth up to a translation.

    Attributes:
        features: the feature pair ``(j, k)``, ``j < k``, whose offset bounds contradict.
        axis: 0 (x) or 1 (y).
        gap: by how much the offset bounds contradict (map units, > 0).
    """

    @property
    def features(self) -> tuple[int, int]: ...
    @property
    def axis(self) -> int: ...
    @property
    def gap(self) -> float: ...
    def __new__(
        cls, message: object, features: tuple[int, int], axis: int, gap: float
    ) -> MapInconsistencyError: ...
    def __init__(
        self, message: object, features: tuple[int, int], axis: int, gap: float
    ) -> None: ...
    def __reduce__(  # type: ignore[override]
        self,
    ) -> tuple[type[MapInconsistencyError], tuple[str, tuple[int, int], int, float]]: ...

class NumericalOverflowError(SmestError, ArithmeticError):
    """A result would overflow double precision (inputs of extreme magnitude)."""

class SolverError(SmestError):
    """An LP solver returned a status other than solved."""

class InternalError(SmestError):
    """A bug in smest (a Rust panic caught at the boundary). Please report it."""

@final
class Box:
    def __new__(cls, lower: _ArrayLike, upper: _ArrayLike) -> Box: ...
    @staticmethod
    def from_center(center: _ArrayLike, half_widths: _ArrayLike) -> Box: ...
    @property
    def dim(self) -> int: ...
    @property
    def center(self) -> _FloatArray: ...
    @property
    def half_widths(self) -> _FloatArray: ...
    @property
    def lower(self) -> _FloatArray: ...
    @property
    def upper(self) -> _FloatArray: ...
    @property
    def volume(self) -> float: ...
    def contains(self, points: _ArrayLike) -> Any: ...
    def bounding_box(self) -> Box: ...
    def vertices(self) -> _FloatArray: ...
    def to_parallelotope(self) -> Parallelotope: ...
    def time_update(
        self, A: _ArrayLike, drift: _ArrayLike | None = None, noise: _ArrayLike | None = None
    ) -> Box: ...
    def intersect_strip(self, strip: Strip, raise_on_empty: bool | None = None) -> Box | None: ...
    def intersect(self, other: Box, raise_on_empty: bool | None = None) -> Box | None: ...
    def minkowski_sum(self, other: Box) -> Box: ...
    def linear_map(self, A: _ArrayLike, drift: _ArrayLike | None = None) -> Parallelotope: ...
    def __reduce__(self) -> tuple[Any, tuple[_FloatArray, _FloatArray]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...

@final
class Parallelotope:
    def __new__(cls, center: _ArrayLike, generators: _ArrayLike) -> Parallelotope: ...
    @staticmethod
    def from_box(b: Box) -> Parallelotope: ...
    @property
    def dim(self) -> int: ...
    @property
    def center(self) -> _FloatArray: ...
    @property
    def generators(self) -> _FloatArray: ...
    @property
    def lower(self) -> _FloatArray: ...
    @property
    def upper(self) -> _FloatArray: ...
    @property
    def volume(self) -> float: ...
    @property
    def is_degenerate(self) -> bool: ...
    def strip_form(self) -> tuple[_FloatArray, _FloatArray] | None: ...
    def strips(self) -> list[Strip]: ...
    def contains(self, points: _ArrayLike) -> Any: ...
    def bounding_box(self) -> Box: ...
    def vertices(self) -> _FloatArray: ...
    def time_update(
        self, A: _ArrayLike, drift: _ArrayLike | None = None, noise: _ArrayLike | None = None
    ) -> Parallelotope: ...
    def absorb(self, segment: _ArrayLike) -> Parallelotope: ...
    def intersect_strip(
        self, strip: Strip, raise_on_empty: bool | None = None
    ) -> Parallelotope | None: ...
    def intersect(
        self, other: Parallelotope | Box, raise_on_empty: bool | None = None
    ) -> Parallelotope | None: ...
    def tighten(self, points: _ArrayLike) -> Parallelotope: ...
    def minkowski_sum(self, other: Parallelotope | Box) -> Parallelotope: ...
    def linear_map(self, A: _ArrayLike, drift: _ArrayLike | None = None) -> Parallelotope: ...
    def __reduce__(self) -> tuple[Any, tuple[_FloatArray, _FloatArray, _FloatArray | None]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...

@final
class Zonotope:
    def __new__(cls, center: _ArrayLike, generators: _ArrayLike) -> Zonotope: ...
    @property
    def dim(self) -> int: ...
    @property
    def center(self) -> _FloatArray: ...
    @property
    def generators(self) -> _FloatArray: ...
    @property
    def lower(self) -> _FloatArray: ...
    @property
    def upper(self) -> _FloatArray: ...
    @property
    def volume(self) -> float: ...
    def contains(self, points: _ArrayLike) -> Any: ...
    def bounding_box(self) -> Box: ...
    def vertices(self) -> _FloatArray: ...
    def to_parallelotope(self) -> Parallelotope: ...
    def __reduce__(self) -> tuple[Any, tuple[_FloatArray, _FloatArray]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...

@final
class ConstrainedZonotope:
    def __new__(
        cls, center: _ArrayLike, generators: _ArrayLike, A: _ArrayLike, b: _ArrayLike
    ) -> ConstrainedZonotope: ...
    @property
    def dim(self) -> int: ...
    @property
    def center(self) -> _FloatArray: ...
    @property
    def generators(self) -> _FloatArray: ...
    @property
    def A(self) -> _FloatArray: ...
    @property
    def b(self) -> _FloatArray: ...
    def contains(self, points: _ArrayLike) -> Any: ...
    def bounding_box(self) -> Box: ...
    def propagated_hull(self) -> Box: ...
    def __reduce__(
        self,
    ) -> tuple[Any, tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...

_FilterSet: TypeAlias = Box | Parallelotope | Zonotope | ConstrainedZonotope
_FilterShape: TypeAlias = Literal["box", "parallelotope", "zonotope", "constrained_zonotope"]

@final
class Strip:
    def __new__(
        cls, normal: _ArrayLike, value: float, half_width: float | None = None
    ) -> Strip: ...
    @staticmethod
    def from_measurement(c: _ArrayLike, y: float, eps: float) -> Strip: ...
    @property
    def normal(self) -> _FloatArray: ...
    @property
    def value(self) -> float: ...
    @property
    def half_width(self) -> float: ...
    @property
    def dim(self) -> int: ...
    def contains(self, points: _ArrayLike) -> Any: ...
    def __reduce__(self) -> tuple[Any, tuple[_FloatArray, float, float]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...

@final
class BatchHull:
    @property
    def steps(self) -> npt.NDArray[np.int64]: ...
    @property
    def lower(self) -> _FloatArray: ...
    @property
    def upper(self) -> _FloatArray: ...
    @property
    def inner_lower(self) -> _FloatArray: ...
    @property
    def inner_upper(self) -> _FloatArray: ...
    @property
    def fallbacks(self) -> int: ...

def batch_hull(
    A: _ArrayLike,
    B: _ArrayLike | None,
    G: _ArrayLike,
    C: _ArrayLike,
    eps_w: _ArrayLike,
    eps_v: _ArrayLike,
    initial: Box | Parallelotope,
    U: _ArrayLike | None,
    Y: _ArrayLike,
    steps: Sequence[int] | npt.NDArray[np.integer[Any]] | None = None,
) -> BatchHull: ...

@final
class LinearSetFilter:
    def __new__(
        cls,
        A: _ArrayLike,
        B: _ArrayLike | None,
        G: _ArrayLike,
        C: _ArrayLike,
        eps_w: _ArrayLike,
        eps_v: _ArrayLike,
        initial: _FilterSet,
        shape: Literal["box", "parallelotope", "parallelogram", "zonotope", "constrained_zonotope"]
        | None = None,
        passes: int | None = None,
        order: int | None = None,
        constraints: int | None = None,
    ) -> LinearSetFilter: ...
    def predict(
        self,
        u: _ArrayLike | None = None,
        *,
        A: _ArrayLike | None = None,
        B: _ArrayLike | None = None,
        G: _ArrayLike | None = None,
        eps_w: _ArrayLike | None = None,
    ) -> None: ...
    def update(
        self,
        y: _ArrayLike,
        *,
        C: _ArrayLike | None = None,
        eps_v: _ArrayLike | None = None,
        raise_on_empty: bool | None = None,
    ) -> bool: ...
    def step(
        self, u: _ArrayLike | None, y: _ArrayLike, raise_on_empty: bool | None = None
    ) -> bool: ...
    def run(self, U: _ArrayLike | None, Y: _ArrayLike) -> list[_FilterSet]: ...
    def run_arrays(
        self, U: _ArrayLike | None, Y: _ArrayLike
    ) -> tuple[_FloatArray, _FloatArray]: ...
    @property
    def set(self) -> _FilterSet: ...
    @property
    def center(self) -> _FloatArray: ...
    @property
    def shape(self) -> _FilterShape: ...
    @property
    def order(self) -> int: ...
    @property
    def constraints(self) -> int: ...
    @property
    def passes(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def dim(self) -> int: ...
    @property
    def A(self) -> _FloatArray: ...
    @property
    def B(self) -> _FloatArray: ...
    @property
    def G(self) -> _FloatArray: ...
    @property
    def C(self) -> _FloatArray: ...
    @property
    def eps_w(self) -> _FloatArray: ...
    @property
    def eps_v(self) -> _FloatArray: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

def sum_parallelograms(p: Parallelotope | Box, q: Parallelotope | Box) -> Parallelotope: ...
def _restore_box(center: _ArrayLike, half_widths: _ArrayLike) -> Box: ...
def _restore_parallelotope(
    center: _ArrayLike, generators: _ArrayLike, strips: _ArrayLike | None = None
) -> Parallelotope: ...
def _restore_filter(
    A: _ArrayLike,
    B: _ArrayLike,
    G: _ArrayLike,
    C: _ArrayLike,
    eps_w: _ArrayLike,
    eps_v: _ArrayLike,
    set: _FilterSet,
    passes: int,
    step: int,
    order: int,
    constraints: int,
) -> LinearSetFilter: ...

# -- localization --

_Outlier: TypeAlias = tuple[int, int, int | None]

@final
class VisualAngleLocalizer:
    def __new__(
        cls,
        landmarks: _ArrayLike,
        prior: Box,
        shape: str | None = None,
        robust: bool | None = None,
        passes: int | None = None,
    ) -> VisualAngleLocalizer: ...
    def predict(self, u: _ArrayLike, eps_w: _ArrayLike | float) -> None: ...
    def update(
        self,
        i: _ArrayLike | int,
        j: _ArrayLike | int,
        angles: _ArrayLike | float,
        eps: _ArrayLike | float,
        relative: bool | None = None,
    ) -> None: ...
    def update_bearings(self, bearings: _ArrayLike, eps: _ArrayLike | float) -> None: ...
    @property
    def set(self) -> Box | Parallelotope: ...
    @property
    def center(self) -> _FloatArray: ...
    @property
    def area(self) -> float: ...
    def bounding_box(self) -> Box: ...
    @property
    def landmarks(self) -> _FloatArray: ...
    @property
    def shape(self) -> Literal["box", "parallelotope"]: ...
    @property
    def robust(self) -> bool: ...
    @property
    def steps(self) -> int: ...
    @property
    def outliers(self) -> list[_Outlier]: ...

@final
class HeadingInterval:
    def __new__(cls, lower: float, upper: float) -> HeadingInterval: ...
    @staticmethod
    def full() -> HeadingInterval: ...
    @staticmethod
    def unwrapped(lower: float, upper: float) -> HeadingInterval: ...
    @property
    def is_unwrapped(self) -> bool: ...
    @property
    def lower(self) -> float: ...
    @property
    def upper(self) -> float: ...
    @property
    def center(self) -> float: ...
    @property
    def centre(self) -> float:
        """Deprecated alias of ``center`` (emits a DeprecationWarning)."""
    @property
    def width(self) -> float: ...
    @property
    def is_full(self) -> bool: ...
    def contains(self, angle: float) -> bool: ...

@final
class ExactRegion:
    @property
    def outer(self) -> Box | None: ...
    @property
    def inner(self) -> Box | None: ...
    @property
    def cells_inside(self) -> int: ...
    @property
    def cells_undecided(self) -> int: ...
    @property
    def cells_examined(self) -> int: ...
    @property
    def depth_reached(self) -> int: ...

def exact_region(
    landmarks: _ArrayLike,
    i: _ArrayLike,
    j: _ArrayLike,
    angles: _ArrayLike,
    eps: _ArrayLike | float,
    prior: Box,
    relative: bool | None = None,
    depth: int | None = None,
    max_cells: int | None = None,
) -> ExactRegion: ...

@final
class PoseEstimator:
    def __new__(
        cls,
        landmarks: _ArrayLike,
        prior_position: Box,
        prior_heading: HeadingInterval | _ArrayLike | None = None,
        robust: bool | None = None,
    ) -> PoseEstimator: ...
    def predict(self, u: _ArrayLike, eps: _ArrayLike | float) -> None: ...
    def update(
        self,
        bearings: _ArrayLike,
        eps: _ArrayLike | float,
        refine: Literal["lp", "sequential"] | None = "sequential",
        max_iter: int | None = None,
        min_gain: float | None = None,
    ) -> None: ...
    @property
    def position(self) -> Box: ...
    @property
    def heading(self) -> HeadingInterval: ...
    @property
    def center(self) -> _FloatArray: ...
    @property
    def iterations(self) -> int: ...
    @property
    def landmarks(self) -> _FloatArray: ...
    @property
    def robust(self) -> bool: ...
    @property
    def steps(self) -> int: ...
    @property
    def outliers(self) -> list[_Outlier]: ...

# -- slam --

@final
class Slam:
    def __new__(
        cls,
        shape: str | None = None,
        n_landmarks: int | None = None,
        landmark_priors: Box | Parallelotope | Sequence[Box | Parallelotope | None] | None = None,
        robust: bool | None = None,
        nearest: int | None = None,
        start: Box | Parallelotope | None = None,
        method: str | None = None,
        contract: bool | None = None,
    ) -> Slam: ...
    def predict(self, u: _ArrayLike, eps_u: _ArrayLike) -> None: ...
    def predict_set(self, displacement: Box | Parallelotope) -> None: ...
    def update(
        self,
        ids: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike,
        eps_bearing: _ArrayLike,
    ) -> int: ...
    def run(
        self,
        u: _ArrayLike,
        eps_u: _ArrayLike | None,
        steps: _ArrayLike,
        ids: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike,
        eps_bearing: _ArrayLike,
        *,
        generators: _ArrayLike | None = None,
    ) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def robot(self) -> Box | Parallelotope: ...
    def landmark(self, i: int) -> Box | Parallelotope | None: ...
    @property
    def landmarks(self) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def outliers(self) -> list[dict[str, Any]]: ...
    @property
    def shape(self) -> Literal["box", "parallelotope"]: ...
    @property
    def n_landmarks(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def robust(self) -> bool: ...
    @property
    def nearest(self) -> int | None: ...
    @property
    def method(self) -> str: ...
    @property
    def contract(self) -> bool: ...
    def __copy__(self) -> Slam: ...
    def __deepcopy__(self, _memo: Any) -> Slam: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

def _restore_slam(
    shape: str,
    step: int,
    robust: bool,
    nearest: int | None,
    growable: bool,
    robot: Sequence[float],
    bounded: Sequence[bool],
    landmarks: Sequence[Sequence[float]],
    outliers: Sequence[Sequence[int]],
    default_prior: Sequence[float] | None,
    method: str | None = None,
    contract: bool = False,
) -> Slam: ...

@final
class PoseSlam:
    def __new__(
        cls,
        shape: str | None = None,
        landmark_prior: Box | Parallelotope | None = None,
        outliers: str | None = None,
        q: float | None = None,
        passes: int | None = None,
        recovery: bool | None = None,
        recovery_inflation: float | None = None,
        recovery_heading_inflation: float | None = None,
        start: Box | Parallelotope | None = None,
        start_heading: _ArrayLike | None = None,
        cells: bool | None = None,
        pairs: bool | None = None,
        turn_windows: _ArrayLike | None = None,
    ) -> PoseSlam: ...
    def predict(
        self,
        forward: float,
        lateral: float,
        turn: float,
        eps_forward: float,
        eps_lateral: float,
        eps_turn: float,
    ) -> None: ...
    def update(
        self,
        ids: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike | float,
        eps_bearing: _ArrayLike | float,
    ) -> bool: ...
    def set_landmark(self, id: int, set: Box | Parallelotope) -> None: ...
    def run(
        self,
        odometry: _ArrayLike,
        odometry_bounds: _ArrayLike,
        meas_step: _ArrayLike,
        meas_id: _ArrayLike,
        meas_range: _ArrayLike,
        meas_bearing: _ArrayLike,
        eps_range: _ArrayLike,
        eps_bearing: _ArrayLike,
    ) -> dict[str, Any]: ...
    @property
    def position(self) -> Box | Parallelotope: ...
    @property
    def heading(self) -> HeadingInterval: ...
    def landmark(self, id: int) -> Box | Parallelotope | None: ...
    @property
    def landmarks(self) -> dict[int, Box | Parallelotope]: ...
    @property
    def outliers(self) -> list[dict[str, Any]]: ...
    @property
    def recoveries(self) -> list[dict[str, Any]]: ...
    @property
    def step_count(self) -> int: ...
    @property
    def shape(self) -> Literal["box", "parallelotope"]: ...
    @property
    def options(self) -> dict[str, Any]: ...
    @property
    def turn_windows(self) -> npt.NDArray[np.float64]: ...
    @property
    def turn_window_conflicts(self) -> int: ...
    def __copy__(self) -> PoseSlam: ...
    def __deepcopy__(self, _memo: Any) -> PoseSlam: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

def _restore_pose_slam(
    shape: str,
    options: tuple[str, float, int, bool, float, float, bool, bool],
    step: int,
    robot: Sequence[float],
    heading: tuple[float, float],
    bounded: Sequence[bool],
    landmarks: Sequence[float],
    prior: Sequence[float] | None,
    outliers: Sequence[tuple[int, int, int, int]],
    recoveries: Sequence[tuple[int, int, float, float, bool]],
    ids: Sequence[int],
    turn_windows: Sequence[tuple[int, float, float]],
    turn_history: Sequence[tuple[float, float, float, float]],
    turn_sum: tuple[float, float, int],
) -> PoseSlam: ...

@final
class TeamPoseSlam:
    def __new__(
        cls,
        n_robots: int,
        shape: str | None = None,
        landmark_prior: Box | Parallelotope | None = None,
        outliers: str | None = None,
        q: float | None = None,
        passes: int | None = None,
        recovery: bool | None = None,
        recovery_inflation: float | None = None,
        recovery_heading_inflation: float | None = None,
        cells: bool | None = None,
        pairs: bool | None = None,
    ) -> TeamPoseSlam: ...
    def predict(
        self,
        robot: int,
        forward: float,
        lateral: float,
        turn: float,
        eps_forward: float,
        eps_lateral: float,
        eps_turn: float,
    ) -> None: ...
    def update(
        self,
        observers: _ArrayLike,
        targets: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike | float,
        eps_bearing: _ArrayLike | float,
    ) -> int: ...
    def run(
        self,
        robot_step: _ArrayLike,
        robot: _ArrayLike,
        odometry: _ArrayLike,
        odometry_bounds: _ArrayLike,
        meas_step: _ArrayLike,
        observers: _ArrayLike,
        targets: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike | float,
        eps_bearing: _ArrayLike | float,
        steps: int,
    ) -> dict[str, Any]: ...
    def is_known(self, i: int) -> bool: ...
    def position(self, i: int) -> Box | Parallelotope | None: ...
    def heading(self, i: int) -> HeadingInterval | None: ...
    def landmark(self, h: int) -> Box | Parallelotope | None: ...
    @property
    def landmarks(self) -> dict[int, Box | Parallelotope]: ...
    @property
    def n_robots(self) -> int: ...
    @property
    def updates(self) -> int: ...
    @property
    def unlinked(self) -> int: ...
    @property
    def shape(self) -> Literal["box", "parallelotope"]: ...
    @property
    def links(self) -> list[dict[str, Any]]: ...
    @property
    def outliers(self) -> list[dict[str, Any]]: ...
    @property
    def recoveries(self) -> list[dict[str, Any]]: ...
    def __copy__(self) -> TeamPoseSlam: ...
    def __deepcopy__(self, _memo: Any) -> TeamPoseSlam: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

def _restore_team_pose_slam(
    shape: str,
    options: tuple[str, float, int, bool, float, float, bool, bool],
    robots: Sequence[
        tuple[
            int,
            Sequence[float],
            tuple[float, float],
            Sequence[float] | None,
            Sequence[tuple[int, int, int, int]],
            Sequence[tuple[int, int, float, float, bool]],
        ]
    ],
    known: Sequence[bool],
    bounded: Sequence[bool],
    landmarks: Sequence[float],
    prior: Sequence[float] | None,
    counts: tuple[int, int],
    links: Sequence[tuple[int, int, str, int, int]],
    outliers: Sequence[tuple[int, int, int, int, int]],
    recoveries: Sequence[tuple[int, int, tuple[int, int, float, float, bool]]],
) -> TeamPoseSlam: ...
def world_displacement(
    body: _ArrayLike, eps_body: _ArrayLike, heading: float, eps_heading: float
) -> Parallelotope: ...
def world_displacements(
    body: _ArrayLike, eps_body: _ArrayLike, heading: _ArrayLike, eps_heading: _ArrayLike
) -> tuple[_FloatArray, npt.NDArray[np.float64]]: ...
def velocity_displacement(
    v: float,
    omega: float,
    dt: float,
    eps_v: float,
    eps_omega: float,
    heading: float,
    eps_heading: float,
) -> Parallelotope: ...

# -- fusion --

@final
class FusionResult:
    @property
    def bounds(self) -> _FloatArray: ...
    @property
    def lower(self) -> _FloatArray: ...
    @property
    def upper(self) -> _FloatArray: ...
    @property
    def known(self) -> npt.NDArray[np.bool_]: ...
    @property
    def areas(self) -> _FloatArray: ...
    @property
    def n_features(self) -> int: ...
    @property
    def anchors(self) -> tuple[int | None, int | None]: ...
    @property
    def input_uncertainty(self) -> _FloatArray: ...
    @property
    def fused_uncertainty(self) -> float: ...
    @property
    def average_input_uncertainty(self) -> float: ...
    @property
    def best_input_uncertainty(self) -> float: ...
    @property
    def reduction_vs_average_pct(self) -> float: ...
    @property
    def reduction_vs_best_pct(self) -> float: ...
    def feature(self, j: int) -> Box | None: ...
    def contains(self, truth: _ArrayLike) -> bool: ...
    def translation_to(self, truth: _ArrayLike) -> _FloatArray | None: ...

@final
class TeamSlam:
    def __new__(
        cls,
        n_robots: int,
        n_landmarks: int,
        robots: _ArrayLike | None = None,
        landmarks: _ArrayLike | None = None,
        robust: bool | None = None,
    ) -> TeamSlam: ...
    @property
    def n_robots(self) -> int: ...
    @property
    def n_landmarks(self) -> int: ...
    @property
    def robust(self) -> bool: ...
    @robust.setter
    def robust(self, value: bool) -> None: ...
    @property
    def updates(self) -> int: ...
    @property
    def robots(self) -> _FloatArray: ...
    @property
    def landmarks(self) -> _FloatArray: ...
    @property
    def outliers(self) -> list[tuple[int, int, int, int, str]]: ...
    @property
    def robot_uncertainty(self) -> float: ...
    @property
    def landmark_uncertainty(self) -> float: ...
    def robot(self, i: int) -> Box | None: ...
    def landmark(self, h: int) -> Box | None: ...
    def map_bounds(self) -> _FloatArray: ...
    def predict(self, robot: int, u: _ArrayLike, eps_u: _ArrayLike) -> None: ...
    def update(
        self,
        robot: int,
        targets: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike,
        eps_bearing: _ArrayLike,
    ) -> int: ...
    def step(
        self,
        u: _ArrayLike,
        eps_u: _ArrayLike,
        observers: _ArrayLike,
        targets: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike,
        eps_bearing: _ArrayLike,
    ) -> int: ...
    def initialize(
        self,
        observers: _ArrayLike,
        targets: _ArrayLike,
        ranges: _ArrayLike,
        bearings: _ArrayLike,
        eps_range: _ArrayLike,
        eps_bearing: _ArrayLike,
    ) -> FusionResult: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

def _restore_team(
    robots: _ArrayLike,
    landmarks: _ArrayLike,
    robust: bool,
    updates: int,
    outliers: list[tuple[int, int, int, int, str]],
) -> TeamSlam: ...
def fuse_map_bounds(maps: _ArrayLike, method: str | None = None) -> FusionResult: ...
def contains_up_to_translation(bounds: _ArrayLike, truth: _ArrayLike) -> bool: ...
def self_centred_map(
    n_robots: int,
    n_landmarks: int,
    observer: int,
    targets: _ArrayLike,
    ranges: _ArrayLike,
    bearings: _ArrayLike,
    eps_range: _ArrayLike,
    eps_bearing: _ArrayLike,
) -> _FloatArray: ...

# -- ttc --

_Estimate: TypeAlias = tuple[float, float, float, float, bool]

@final
class ShapeSpace:
    def __new__(cls, template_control_points: _ArrayLike, degree: int = 3) -> ShapeSpace: ...
    @property
    def degree(self) -> int: ...
    @property
    def count(self) -> int: ...
    @property
    def reference(self) -> _FloatArray: ...
    @property
    def area_matrix(self) -> _FloatArray: ...
    @property
    def metric(self) -> _FloatArray: ...
    @property
    def W(self) -> _FloatArray: ...
    @property
    def M(self) -> _FloatArray: ...
    @property
    def area_form(self) -> _FloatArray: ...
    @property
    def template_area(self) -> float: ...
    def control_points(self, Q: _ArrayLike) -> _FloatArray: ...
    def shape_of(self, points: _ArrayLike) -> _FloatArray: ...
    def area(self, Q: _ArrayLike) -> float: ...
    def area_rate(self, Q: _ArrayLike, Q_dot: _ArrayLike) -> float: ...
    def evaluate(self, Q: _ArrayLike, u: _ArrayLike) -> _FloatArray: ...
    def measure_edges(
        self,
        image: _ArrayLike,
        Q: _ArrayLike,
        params: _ArrayLike,
        windows: _ArrayLike,
        edge_bound: float = 1.0,
        max_window: float = 40.0,
        min_contrast: float = 0.05,
    ) -> _FloatArray: ...

@final
class ContourTracker:
    def __new__(
        cls,
        template_control_points: _ArrayLike,
        degree: int = 3,
        model: str = "uniform",
        tau0_guess: float | None = None,
        *,
        delta: float,
        eps_w: float | _ArrayLike,
        eps_v: float,
        state: str = "12",
        shape: str = "parallelotope",
        initial_center: _ArrayLike | None = None,
        initial_half_widths: _ArrayLike | None = None,
        model_error: str = "bounded",
        tau0_range: tuple[float, float] = ...,
        min_tau: float | None = None,
    ) -> ContourTracker: ...
    def step(self, points: _ArrayLike, params: _ArrayLike | None = None) -> _Estimate: ...
    def step_frame(
        self,
        image: _ArrayLike,
        params: _ArrayLike | None = None,
        edge_bound: float | None = None,
        max_window: float = 40.0,
        min_contrast: float = 0.05,
        scene: SceneBounds | None = None,
    ) -> _Estimate: ...
    @property
    def set(self) -> Box | Parallelotope: ...
    @property
    def invalidated_at(self) -> int | None: ...
    @property
    def frame_count(self) -> int: ...
    @property
    def last_edges(self) -> _FloatArray: ...
    @property
    def shape_space(self) -> ShapeSpace: ...
    def transition(self) -> tuple[_FloatArray, _FloatArray]: ...

@final
class KalmanTracker:
    def __new__(
        cls,
        template_control_points: _ArrayLike,
        degree: int = 3,
        model: str = "uniform",
        tau0_guess: float | None = None,
        *,
        delta: float,
        eps_w: float | _ArrayLike,
        eps_v: float,
        state: str = "12",
        matching: str = "inner",
        confidence: float = 0.99,
        initial_center: _ArrayLike | None = None,
        initial_half_widths: _ArrayLike | None = None,
    ) -> KalmanTracker: ...
    def step(self, points: _ArrayLike, params: _ArrayLike | None = None) -> _Estimate: ...
    def step_frame(
        self,
        image: _ArrayLike,
        params: _ArrayLike | None = None,
        edge_bound: float | None = None,
        max_window: float = 40.0,
        min_contrast: float = 0.05,
        scene: SceneBounds | None = None,
    ) -> _Estimate: ...
    @property
    def mean(self) -> _FloatArray: ...
    @property
    def covariance(self) -> _FloatArray: ...
    def confidence_box(self) -> Box: ...
    @property
    def frame_count(self) -> int: ...
    @property
    def last_edges(self) -> _FloatArray: ...

@final
class ApproachScene:
    def __new__(
        cls,
        outline: _ArrayLike,
        width: int = 640,
        height: int = 480,
        focal: float = 500.0,
        distance: float = 10.0,
        tau0: float = 12.5,
        degree: int = 3,
        target: tuple[float, float] = ...,
        noise: float = 0.0,
    ) -> ApproachScene: ...
    def render(self, t: float, seed: int = 0) -> _FloatArray: ...
    def contour_control_points(self, t: float) -> _FloatArray: ...
    def true_tau(self, t: float) -> float: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def scene_bounds(self) -> SceneBounds: ...

@final
class SceneBounds:
    def __new__(
        cls,
        background: tuple[float, float],
        object: tuple[float, float],
        noise: float = 0.0,
        contour_tolerance: float = 0.0,
    ) -> SceneBounds: ...
    @property
    def background(self) -> tuple[float, float]: ...
    @property
    def object(self) -> tuple[float, float]: ...
    @property
    def noise(self) -> float: ...
    @property
    def contour_tolerance(self) -> float: ...

def tau_bounds(b: Box, area_form: _ArrayLike) -> tuple[float, float, float, bool]: ...
def chi2_quantile(dof: int, prob: float) -> float: ...

# -- end of feature stubs --
