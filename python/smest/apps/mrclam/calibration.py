"""The MRCLAM bound calibration: noise bounds fitted against ground truth, because the data set
gives none. It reads ground truth (calibration, not estimation) and is a calibration, not a
guarantee: the bounds hold only as well as the fit generalises.

1. Odometry: commands are integrated as piecewise-constant unicycle motions (exact arcs,
   :func:`~smest.apps.mrclam.common.integrate_commands`), delayed by 0.25 s, over each SLAM
   step, in the body frame at the step's start. Against the ground-truth body-frame
   displacement, each axis i gets the bound ``eps_i = c + a_i dt + b_i |d|`` (c = 5 mm; ``dt``
   the step's duration, ``d`` the odometry displacement): for every ``b_i`` on a grid (0 to 1
   by 0.01) the smallest ``a_i`` that covers the ``odo_quantile`` share of the steps (1.0: every
   step), and the pair with the least mean bound (:func:`fit_odometry`).
2. Range: ``eps_r = r0 + r1 * range`` with r0 = 5 cm and r1 the ``quantile`` (default 0.99)
   quantile of ``(|error| - r0) / range``. Bearing: ``eps_b`` the same quantile of the bearing
   error (:func:`fit_measurements`); the runs add the compass bound, bearings being made absolute
   with the compass reading. Measurements beyond these bounds (about 1 - quantile of them, and
   the gross outliers of the data) are what robust mode must catch.
3. Speed (team runs): the largest ground-truth speed over short windows, times
   :data:`SPEED_MARGIN` (:func:`max_speed`), to widen the bounds of measurements moved in time.

The runs calibrate on the ground truth of the *other* robots of the data set, so that a scored
robot's own ground truth only scores it (``--calibrate-on self`` of the single-robot command
calibrates on the scored robot itself).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from smest.datasets import mrclam as loader

from .common import DELAY, integrate_commands, step_times, wrap_angle

#: Constant part c of the odometry bound (m).
ODO_C = 0.005
#: Constant part r0 of the range bound (m).
RANGE_R0 = 0.05
#: Factor on the largest ground-truth speed (:func:`max_speed`).
SPEED_MARGIN = 1.2

#: Per robot, (|d|, |error| (K, 2), dt) of its odometry steps, as :func:`odometry_errors` gives.
OdometryErrors = tuple[np.ndarray, np.ndarray, np.ndarray]
#: Per robot, (range, |range error|, |bearing error|), as :func:`measurement_errors` gives.
MeasurementErrors = tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass
class Calibration:
    """Bounds fitted against ground truth (:func:`calibrate`)."""

    delay_s: float
    odo_c_m: float
    odo_a_m_per_s: list[float]
    odo_b: list[float]
    range_r0_m: float
    range_r1: float
    bearing_rad: float
    quantile: float
    odo_quantile: float
    robots: list[int]
    steps: int
    measurements: int


def odometry_errors(robot: loader.Robot, times: np.ndarray) -> OdometryErrors:
    """Integrated commands against the ground truth over each step ``times[k]..times[k+1]``:
    the odometry distances |d|, the per-axis body-frame errors (K, 2) and the step durations."""
    d, err, dts = [], [], []
    poses = robot.pose_at(times)
    for k in range(len(times) - 1):
        dk, _ = integrate_commands(robot.odometry, times[k], times[k + 1])
        pa, pb = poses[k], poses[k + 1]
        c, s = np.cos(pa[2]), np.sin(pa[2])
        g = np.array([[c, s], [-s, c]]) @ (pb[:2] - pa[:2])
        d.append(np.hypot(*dk))
        err.append(np.abs(g - dk))
        dts.append(times[k + 1] - times[k])
    return np.array(d), np.array(err).reshape(-1, 2), np.array(dts)


def measurement_errors(ds: loader.Dataset, robot: loader.Robot) -> MeasurementErrors:
    """The robot's landmark ranges and their range and (robot-frame) bearing errors against
    the ground truth."""
    lm = robot.landmark_measurements(ds.landmarks)
    p = robot.pose_at(lm[:, 0])
    pos = np.array([ds.landmarks[int(s)] for s in lm[:, 1]]).reshape(-1, 2)
    q = pos - p[:, :2]
    d = np.hypot(q[:, 0], q[:, 1])
    er = np.abs(lm[:, 2] - d)
    eb = np.abs(wrap_angle(lm[:, 3] - (np.arctan2(q[:, 1], q[:, 0]) - p[:, 2])))
    return lm[:, 2], er, eb


def fit_odometry(parts: list[OdometryErrors], quantile: float) -> tuple[np.ndarray, np.ndarray]:
    """Per axis ``eps_i = c + a_i dt + b_i |d|`` covering the ``quantile`` share of the steps of
    ``parts``, the least mean bound (step 1 of the module documentation): ``(a, b)``."""
    d = np.concatenate([p[0] for p in parts])
    e = np.concatenate([p[1] for p in parts]).reshape(-1, 2)
    dt = np.maximum(np.concatenate([p[2] for p in parts]), 1e-3)
    a_fit, b_fit = [], []
    for i in range(2):
        best = (np.inf, 0.0, 0.0)
        for b in np.linspace(0.0, 1.0, 101):
            a = float(np.quantile(np.maximum(0.0, e[:, i] - ODO_C - b * d) / dt, quantile))
            mean = float(np.mean(ODO_C + a * dt + b * d))
            if mean < best[0]:
                best = (mean, a, float(b))
        a_fit.append(best[1])
        b_fit.append(best[2])
    return np.array(a_fit), np.array(b_fit)


def fit_measurements(parts: list[MeasurementErrors], quantile: float) -> tuple[float, float]:
    """Range ``r0 + r1 r`` and bearing bounds at ``quantile`` (step 2): ``(r1, eps_b)``."""
    rr = np.concatenate([p[0] for p in parts])
    er = np.concatenate([p[1] for p in parts])
    eb = np.concatenate([p[2] for p in parts])
    if rr.size == 0:
        raise ValueError("calibration: no landmark measurement on the calibration robots")
    r1 = float(np.quantile(np.maximum(0.0, er - RANGE_R0) / np.maximum(rr, 1e-3), quantile))
    return r1, float(np.quantile(eb, quantile))


def calibrate(
    ds: loader.Dataset, robots: list[int], quantile: float = 0.99, odo_quantile: float = 1.0
) -> Calibration:
    """Fit the bounds on the ground truth of ``robots`` (steps 1-2), with SLAM steps at the
    times of each robot's landmark measurements (robots with fewer than two are skipped)."""
    odo: list[OdometryErrors] = []
    meas: list[MeasurementErrors] = []
    for n in robots:
        r = ds.robots[n]
        lm = r.landmark_measurements(ds.landmarks)
        if lm.shape[0] < 2:
            continue
        odo.append(odometry_errors(r, step_times(lm[:, 0])))
        meas.append(measurement_errors(ds, r))
    if not odo:
        raise ValueError("calibration: no robot with measurements")
    a, b = fit_odometry(odo, odo_quantile)
    r1, eps_b = fit_measurements(meas, quantile)
    return Calibration(
        delay_s=DELAY,
        odo_c_m=ODO_C,
        odo_a_m_per_s=a.tolist(),
        odo_b=b.tolist(),
        range_r0_m=RANGE_R0,
        range_r1=r1,
        bearing_rad=eps_b,
        quantile=quantile,
        odo_quantile=odo_quantile,
        robots=list(robots),
        steps=sum(int(p[0].shape[0]) for p in odo),
        measurements=sum(int(p[0].shape[0]) for p in meas),
    )


def max_speed(ds: loader.Dataset, robots: list[int], window: float) -> float:
    """The largest ground-truth speed of ``robots`` over windows of ``window`` s (sampled every
    ``window / 2``), times :data:`SPEED_MARGIN` (step 3)."""
    s = 0.0
    for n in robots:
        g = ds.robots[n].groundtruth
        t = np.arange(g[0, 0], g[-1, 0] - window, window / 2)
        p = ds.robots[n].pose_at(t)[:, :2]
        q = ds.robots[n].pose_at(t + window)[:, :2]
        s = max(s, float(np.max(np.hypot(*(q - p).T)) / window))
    return s * SPEED_MARGIN


def leave_one_out(
    ds: loader.Dataset,
    numbers: list[int],
    times: np.ndarray,
    period: float,
    quantile: float,
    odo_quantile: float,
) -> dict[str, dict[str, Any]]:
    """Per robot (keyed by its number as a string), the bounds fitted on the ground truth of the
    *other* robots on the step grid ``times`` (steps 1-3; speeds over windows of ``period / 2``):
    ``calibrated_on``, ``odo_c_m``, ``odo_a_m_per_s``, ``odo_b``, ``range_r0_m``, ``range_r1``,
    ``bearing_rad``, ``max_speed_m_per_s``."""
    odo_err = {x: odometry_errors(ds.robots[x], times) for x in numbers}
    meas_err = {x: measurement_errors(ds, ds.robots[x]) for x in numbers}
    speeds = {x: max_speed(ds, [x], period / 2) for x in numbers}
    out: dict[str, dict[str, Any]] = {}
    for num in numbers:
        others = [x for x in numbers if x != num]
        if len(times) > 1:
            a, b = fit_odometry([odo_err[x] for x in others], odo_quantile)
        else:
            a, b = np.zeros(2), np.zeros(2)
        r1, eps_b = fit_measurements([meas_err[x] for x in others], quantile)
        out[str(num)] = {
            "calibrated_on": others,
            "odo_c_m": ODO_C,
            "odo_a_m_per_s": a.tolist(),
            "odo_b": b.tolist(),
            "range_r0_m": RANGE_R0,
            "range_r1": r1,
            "bearing_rad": eps_b,
            "max_speed_m_per_s": max(speeds[x] for x in others),
        }
    return out
