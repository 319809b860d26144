"""Guaranteed time to contact from a tracked image contour (SPEC section 7).

A planar object's outline is a closed uniform B-spline; its affine shape space Q (6 parameters)
and the rates Q_dot form the state (12 components, or 8 without translation for an approach
along the optical axis). A set-membership filter (parallelotopes or boxes) tracks the state from
contour points with bounded errors; at each frame Theorem 6.1 turns the bounding box of the set
into guaranteed bounds on the time to contact tau = 2 A / A_dot (A the contour's area). When the
motion model is wrong (a bad guess ``tau0_guess`` of the uniform-approach model), the feasible set
eventually becomes empty: the tracker reports the frame ("model invalidated at frame k").

- :class:`ContourTracker`: ``step(points)`` or ``step_frame(image)`` -> :class:`TtcEstimate`
  ``(tau_min, tau_nominal, tau_max, volume, consistent)``.
- :class:`KalmanTracker`: the Kalman baseline of SPEC 7.4 with the same interface (its bounds are
  confidence bounds, not guarantees).
- :func:`tau_bounds`: Theorem 6.1 on any box of states.
- :class:`ShapeSpace`: S (6.17), H, W, M, area and area rate (6.20)-(6.21), the edge search.
- :class:`ApproachScene`: synthetic frames of a textured planar object approached by a camera;
  its :attr:`~ApproachScene.scene_bounds` are the :class:`SceneBounds` it satisfies.
- :class:`SceneBounds`: the stated scene bounds of the certified edge bound (intensity ranges of
  background and object, pixel noise, contour tolerance).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from .._core import ApproachScene, Box, Parallelotope, SceneBounds, ShapeSpace
from .._core import ContourTracker as _ContourTracker
from .._core import KalmanTracker as _KalmanTracker
from .._core import chi2_quantile as chi2_quantile
from .._core import tau_bounds as _tau_bounds

__all__ = [
    "ApproachScene",
    "ContourTracker",
    "KalmanTracker",
    "SceneBounds",
    "ShapeSpace",
    "TauBounds",
    "TtcEstimate",
    "chi2_quantile",
    "ellipse_outline",
    "tau_bounds",
]

ArrayLike = npt.ArrayLike


class TtcEstimate(NamedTuple):
    """What a frame yields (unpacks as the 5-tuple).

    ``tau_min <= tau <= tau_max`` is guaranteed for :class:`ContourTracker` whenever the noise
    and model bounds hold. ``tau_max`` is ``inf`` when the area rate can vanish on the set; then
    the guarantee reads "not approaching, or tau >= tau_min". After the model has been
    invalidated, ``consistent`` is False, the tau fields are NaN (no set: no value) and the volume
    is 0.
    """

    tau_min: float
    tau_nominal: float
    tau_max: float
    volume: float
    consistent: bool


class TauBounds(NamedTuple):
    """Theorem 6.1 on a box: bounds, tau at the centre, and whether A_dot can vanish."""

    tau_min: float
    tau_nominal: float
    tau_max: float
    rate_can_vanish: bool


def tau_bounds(box: Box, area_form: ArrayLike) -> TauBounds:
    """Theorem 6.1: bounds on tau = 2 A / A_dot over the box of states ``[Q; Q_dot]``.

    ``area_form`` is K (p x p, zero diagonal) with A = Q' K Q, e.g. ``ShapeSpace.area_form``
    (p = 6) or its lower-right 4 x 4 block (8-state layout); the box has dimension 2p. The
    extremes are taken over the vertices of the box (Gray-code enumeration of the coordinates tau
    depends on) and rounded outward.
    """
    return TauBounds(*_tau_bounds(box, area_form))


def ellipse_outline(
    m: int = 8, rx: float = 1.0, ry: float = 0.7, wobble: float = 0.15, phase: float = 0.3
) -> np.ndarray:
    """Control points (m, 2) of a smooth, slightly irregular closed outline (a test object)."""
    th = 2 * np.pi * np.arange(m) / m
    r = 1.0 + wobble * np.sin(3 * th + phase)
    return np.column_stack([rx * r * np.cos(th), ry * r * np.sin(th)])


class _TrackerBase:
    _inner: Any

    def step(self, points: ArrayLike, params: ArrayLike | None = None) -> TtcEstimate:
        """One frame of contour points ``(l, 2)`` at the curve parameters ``params`` (default:
        ``l`` evenly spaced parameters over ``[0, m)``), each coordinate within ``eps_v``."""
        return TtcEstimate(*self._inner.step(points, params))

    def step_frame(
        self,
        image: ArrayLike,
        params: ArrayLike | None = None,
        edge_bound: float | None = None,
        max_window: float = 40.0,
        min_contrast: float = 0.05,
        scene: SceneBounds | None = None,
    ) -> TtcEstimate:
        """One frame from a grayscale image ``(H, W)``: edges are searched along the normals of
        the predicted contour at ``params`` (default ``4 m`` evenly spaced), in windows set by
        the predicted set, and used as normal measurements.

        With ``scene`` (:class:`SceneBounds`) each edge is certified: the search proves, from
        the pixels, the predicted set and the stated scene bounds, an interval along the normal
        that contains the true crossing, and bounds the tangential slip of the parameter; edges
        whose certificate fails are dropped. This is the guaranteed mode's bound (a
        :class:`ContourTracker` with ``model_error="bounded"`` requires ``scene`` or an explicit
        ``edge_bound``). ``edge_bound`` (pixels) is the former stated bound, an assumption; the
        default where no ``scene`` is needed is 1 px. The edges used are in :attr:`last_edges`.
        """
        return TtcEstimate(
            *self._inner.step_frame(image, params, edge_bound, max_window, min_contrast, scene)
        )

    def run(self, frames: Sequence[ArrayLike]) -> list[TtcEstimate]:
        """:meth:`step` over a sequence of point arrays."""
        return [self.step(f) for f in frames]

    @property
    def last_edges(self) -> np.ndarray:
        """Edges of the last :meth:`step_frame`: rows ``(u, x, y, nx, ny, offset, strength, lo,
        hi, slip)``: the strongest step ``(x, y)`` at ``offset`` along the normal from the
        predicted point, and the interval ``[lo, hi]`` of offsets of the true crossing (certified
        with ``scene``, ``offset +- edge_bound`` otherwise) widened by ``slip`` for the curve
        point at the same parameter."""
        return self._inner.last_edges

    @property
    def frame_count(self) -> int:
        return int(self._inner.frame_count)


class ContourTracker(_TrackerBase):
    """The guaranteed contour tracker (SPEC 7.2-7.3).

    ``template_control_points`` ``(m, 2)``: the contour at t = 0 (the first frame). ``model``:
    ``"uniform"`` (6.13, needs ``tau0_guess`` in seconds) or ``"random_walk"`` (6.12).
    ``delta``: sampling period (s). ``eps_w``: bound on the acceleration noise of each shape
    component (scalar or length p = 6 / 4). ``eps_v``: bound on each coordinate of a measured
    point. ``state``: ``"12"`` or ``"8"`` (no translation). ``shape``: ``"parallelotope"`` or
    ``"box"``. The prior at frame 0 is the box ``initial_center +- initial_half_widths`` (default:
    the template, rates ``1 / tau0_guess`` on the scale components; widths 2 image units for the
    translation, 0.05 for the linear part, half the template radius per second for the
    translation rate and 0.05 / s for the other rates).

    ``model_error`` (uniform model only): ``"bounded"`` (the default, the guaranteed mode) bounds
    the remainder of the linearized model over the current set at every step and adds it to the
    process noise, so the tau bounds hold whenever the stated physical bounds hold: the object
    is planar and approached at constant speed (its linear shape part scales with one image
    scale), up to an extra acceleration ``eps_w`` per shape component (0: an exact uniform
    approach); the time to contact at frame 0 lies in ``tau0_range`` (s); and it stays at least
    ``min_tau`` (s, > delta; default ``2 delta``) at every frame. Data that contradict these
    empty the set (``consistent`` False, :attr:`invalidated_at`). The guess ``tau0_guess`` then
    only sets the prior. ``"none"``: the plain linearized model (6.13) of the method, where
    ``eps_w`` must also cover the linearization error, which nothing bounds (a wrong guess can
    give a confident, wrong interval for a frame or two before the set empties).
    """

    def __init__(
        self,
        template_control_points: ArrayLike,
        degree: int = 3,
        model: str = "uniform",
        tau0_guess: float | None = None,
        *,
        delta: float,
        eps_w: float | ArrayLike,
        eps_v: float,
        state: str = "12",
        shape: str = "parallelotope",
        initial_center: ArrayLike | None = None,
        initial_half_widths: ArrayLike | None = None,
        model_error: str = "bounded",
        tau0_range: tuple[float, float] = (0.0, float("inf")),
        min_tau: float | None = None,
    ) -> None:
        self._inner = _ContourTracker(
            template_control_points,
            degree,
            model,
            tau0_guess,
            delta=delta,
            eps_w=eps_w,
            eps_v=eps_v,
            state=str(state),
            shape=shape,
            initial_center=initial_center,
            initial_half_widths=initial_half_widths,
            model_error=model_error,
            tau0_range=(float(tau0_range[0]), float(tau0_range[1])),
            min_tau=None if min_tau is None else float(min_tau),
        )

    @property
    def set(self) -> Box | Parallelotope:
        """R(k|k) (the last consistent set once invalidated)."""
        return self._inner.set

    @property
    def invalidated_at(self) -> int | None:
        """The frame whose measurements emptied the feasible set (model invalidated), or None."""
        return self._inner.invalidated_at

    @property
    def shape_space(self) -> ShapeSpace:
        return self._inner.shape_space

    def transition(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, G) of the next prediction (linearized about the current centre)."""
        return self._inner.transition()


class KalmanTracker(_TrackerBase):
    """The Kalman baseline (SPEC 7.4) on the same model and measurements.

    ``matching``: ``"inner"`` (the 99% ellipsoid of each noise is inscribed in its box) or
    ``"equal_volume"`` (same axis ratios and volume as the box). ``confidence``: level of the
    reported bounds (the box around the state's confidence ellipsoid, then Theorem 6.1), e.g. 0.99
    or 0.999. ``consistent`` is the innovation gate at that level. Not guaranteed.
    """

    def __init__(
        self,
        template_control_points: ArrayLike,
        degree: int = 3,
        model: str = "uniform",
        tau0_guess: float | None = None,
        *,
        delta: float,
        eps_w: float | ArrayLike,
        eps_v: float,
        state: str = "12",
        matching: str = "inner",
        confidence: float = 0.99,
        initial_center: ArrayLike | None = None,
        initial_half_widths: ArrayLike | None = None,
    ) -> None:
        self._inner = _KalmanTracker(
            template_control_points,
            degree,
            model,
            tau0_guess,
            delta=delta,
            eps_w=eps_w,
            eps_v=eps_v,
            state=str(state),
            matching=matching,
            confidence=confidence,
            initial_center=initial_center,
            initial_half_widths=initial_half_widths,
        )

    @property
    def mean(self) -> np.ndarray:
        return self._inner.mean

    @property
    def covariance(self) -> np.ndarray:
        return self._inner.covariance

    def confidence_box(self) -> Box:
        return self._inner.confidence_box()
