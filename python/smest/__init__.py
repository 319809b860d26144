"""smest — guaranteed (set-membership) state estimation for mobile robots.

Noise is only known to be bounded; every estimate is a set guaranteed to contain the true
state whenever the noise respects its bounds. The sets and kernels live in a Rust core
(``smest._core``); this package is its public Python face.

Sets: :class:`Box`, :class:`Parallelotope`, :class:`Zonotope`, :class:`ConstrainedZonotope`,
:class:`Strip`.
Estimation: :class:`LinearSetFilter` (SPEC 2: prediction (2.20), correction (2.21)) and its
exact batch reference :func:`batch_hull` (the certified interval hull of the feasible set, by LP).
SLAM: :class:`Slam` (SPEC 5, boxes and parallelograms, with a compass), :class:`PoseSlam`
(SE(2): heading as a state, no compass), :class:`TeamPoseSlam` (a team without compass or
known starts) and the odometry helpers
:func:`world_displacement`, :func:`world_displacements`, :func:`velocity_displacement`.
Localization (SPEC 3-4): :class:`VisualAngleLocalizer` (visual angles), :class:`PoseEstimator`
(relative bearings, heading as a :class:`HeadingInterval`).
Kernels: methods of the sets, plus :func:`sum_parallelograms` (Theorem 3.1).
Time to contact (SPEC 7): the subpackage :mod:`smest.ttc`.
Map fusion and cooperative mapping (SPEC 6): :func:`fuse_maps`, :class:`TeamSlam`.
Errors: :class:`SmestError` and its subclasses (see :mod:`smest._errors`).
"""

from . import _errors
from ._core import (
    BatchHull,
    Box,
    ConstrainedZonotope,
    LinearSetFilter,
    Parallelotope,
    Strip,
    Zonotope,
    __version__,
    batch_hull,
    sum_parallelograms,
)
from ._errors import *  # noqa: F403  (the exception classes, named in _errors.__all__)
from .fusion import (
    FusionResult,
    TeamSlam,
    contains_up_to_translation,
    fuse_maps,
)
from .localization import HeadingInterval, PoseEstimator, VisualAngleLocalizer
from .slam import (
    PoseSlam,
    Slam,
    TeamPoseSlam,
    velocity_displacement,
    world_displacement,
    world_displacements,
)

__all__ = [
    "Box",
    "Parallelotope",
    "Zonotope",
    "ConstrainedZonotope",
    "Strip",
    "LinearSetFilter",
    "sum_parallelograms",
    # -- batch reference --
    "batch_hull",
    "BatchHull",
    # -- localization --
    "VisualAngleLocalizer",
    "PoseEstimator",
    "HeadingInterval",
    # -- slam --
    "Slam",
    "PoseSlam",
    "TeamPoseSlam",
    "world_displacement",
    "world_displacements",
    "velocity_displacement",
    # -- fusion --
    "fuse_maps",
    "FusionResult",
    "TeamSlam",
    "contains_up_to_translation",
    # -- end of feature names --
    "__version__",
]
__all__ += _errors.__all__
