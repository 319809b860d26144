"""The team's filter inputs on a common step grid (``smest mrclam --team``): every robot's
odometry integrated over each grid interval, its measurements snapped to the nearest grid time
with soundly widened bounds (:func:`widen_for_lag`), bounds calibrated leave-one-out
(:mod:`smest.apps.mrclam.calibration`). The design is in :mod:`smest.apps.mrclam.team`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from smest.datasets import mrclam as loader

from .calibration import ODO_C, RANGE_R0, leave_one_out
from .common import body_displacements, compass_readings, world_steps, wrap_angle


@dataclass
class TeamLog:
    """Filter inputs of the whole team on the common grid (robot ``numbers[i]`` is index i)."""

    numbers: list[int]
    times: np.ndarray  # (K,) grid times (epoch s)
    u: np.ndarray  # (n, K, 2) world displacement centres (u[:, 0] = 0)
    eps: np.ndarray  # (n, K, 2) per-axis bounds
    step: np.ndarray  # (J,) grid step of each measurement
    observer: np.ndarray  # (J,) robot index
    target: np.ndarray  # (J,) feature index: robots 0..n, landmarks n..n+m
    ranges: np.ndarray
    bearings: np.ndarray  # absolute (simulated compass)
    eps_range: np.ndarray
    eps_bearing: np.ndarray
    path: np.ndarray  # (n, K, 2) true positions at the grid times, world frame
    landmarks: np.ndarray  # (m, 2) true landmarks, world frame
    calibration: dict[str, Any]
    sighting_within: float
    subjects: list[int]  # landmark subject numbers (feature n + h is subjects[h])


def grid(ds: loader.Dataset, numbers: list[int], period: float, steps: int | None) -> np.ndarray:
    """The common step times: every ``period`` s from the first to the last measurement of any
    robot (the first ``steps`` of them)."""
    t = np.concatenate([ds.robots[n].measurements[:, 0] for n in numbers])
    if t.size == 0:
        raise ValueError("no measurement in the data set")
    k = int(np.floor((t.max() - t.min()) / period)) + 1
    if steps is not None:
        k = min(k, steps)
    return t.min() + period * np.arange(max(k, 1))


def widen_for_lag(
    ranges: np.ndarray, eps_range: np.ndarray, eps_bearing: np.ndarray, delta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of a range-and-bearing measurement used after its targets' offset moved by at
    most ``delta``: if ``|range - |q|| <= eps_range`` and the bearing of ``q`` is within
    ``eps_bearing``, then for every ``|d| <= delta`` the offset ``q + d`` satisfies the
    returned bounds ``eps_range + delta`` (triangle inequality) and ``eps_bearing +
    asin(delta / (range - eps_range))`` (the angle ``d`` can turn a vector of length at least
    ``range - eps_range > delta``); pi where ``range - eps_range <= delta``. Rounded up by a
    relative 1e-12."""
    inner = ranges - eps_range
    ok = inner > delta
    turn = np.arcsin(np.clip(delta / np.where(ok, inner, 1.0), 0.0, 1.0))
    eb = np.where(ok, np.minimum((eps_bearing + turn) * (1 + 1e-12), np.pi), np.pi)
    return (eps_range + delta) * (1 + 1e-12), eb


def build_team_log(
    ds: loader.Dataset,
    *,
    period: float,
    steps: int | None,
    compass: float,
    quantile: float,
    odo_quantile: float,
    rng: np.random.Generator,
) -> TeamLog:
    """The team's filter inputs on the grid of ``period`` s (the first ``steps`` steps), each
    robot's bounds calibrated on the others (:func:`~.calibration.leave_one_out`), compass
    readings simulated from ``rng`` (robot by robot: headings, then measurement bearings)."""
    numbers = sorted(ds.robots)
    n = len(numbers)
    lm_subjects = sorted(ds.landmarks)
    feature = {s: i for i, s in enumerate(numbers)}
    feature.update({s: n + h for h, s in enumerate(lm_subjects)})
    times = grid(ds, numbers, period, steps)
    cal = leave_one_out(ds, numbers, times, period, quantile, odo_quantile)
    u = np.zeros((n, len(times), 2))
    eps = np.zeros((n, len(times), 2))
    path = np.zeros((n, len(times), 2))
    cols: list[list[np.ndarray]] = [[] for _ in range(7)]
    within = []
    for i, num in enumerate(numbers):
        r = ds.robots[num]
        poses = r.pose_at(times)
        path[i] = poses[:, :2]
        heading = compass_readings(poses[:, 2], compass, rng)
        body = body_displacements(r.odometry, times)
        dist = np.hypot(body[:, 0], body[:, 1])
        a, b = np.array(cal[str(num)]["odo_a_m_per_s"]), np.array(cal[str(num)]["odo_b"])
        eps_body = ODO_C + a[None, :] * period + b[None, :] * dist[:, None]
        u[i], gens = world_steps(body, eps_body, heading, compass)
        eps[i] = np.abs(gens).sum(axis=2)
        measured, ok = _snapped_measurements(
            ds, i, numbers, feature, times, period, cal, compass, rng
        )
        for col, x in zip(cols, measured, strict=True):
            col.append(x)
        if ok is not None:
            within.append(ok)
    k, o, f, rr, bb, er, eb = (np.concatenate(v) if v else np.zeros(0) for v in cols)
    order = np.argsort(k, kind="stable")
    w = np.concatenate(within) if within else np.zeros(0, dtype=bool)
    return TeamLog(
        numbers=numbers,
        times=times,
        u=u,
        eps=eps,
        step=k[order].astype(np.int64),
        observer=o[order].astype(np.int64),
        target=f[order].astype(np.int64),
        ranges=rr[order],
        bearings=bb[order],
        eps_range=er[order],
        eps_bearing=eb[order],
        path=path,
        landmarks=np.array([ds.landmarks[s] for s in lm_subjects]).reshape(-1, 2),
        calibration=cal,
        sighting_within=float(np.mean(w)) if w.size else float("nan"),
        subjects=lm_subjects,
    )


def _snapped_measurements(
    ds: loader.Dataset,
    i: int,
    numbers: list[int],
    feature: dict[int, int],
    times: np.ndarray,
    period: float,
    cal: dict[str, Any],
    compass: float,
    rng: np.random.Generator,
) -> tuple[tuple[np.ndarray, ...], np.ndarray | None]:
    """Robot index i's measurements within the grid, snapped to the nearest grid time with
    widened bounds: the columns (step, observer, feature, range, absolute bearing, eps_range,
    eps_bearing), and for its robot sightings whether they are within the calibrated bounds
    (None without any; scoring only)."""
    num = numbers[i]
    r = ds.robots[num]
    c = cal[str(num)]
    r1, eps_b, speed = c["range_r1"], c["bearing_rad"], c["max_speed_m_per_s"]
    m = r.measurements
    keep = np.isin(m[:, 1].astype(int), list(feature)) & (m[:, 1].astype(int) != num)
    m = m[keep & (m[:, 0] <= times[-1] + period / 2)]
    k_of = np.clip(np.rint((m[:, 0] - times[0]) / period).astype(int), 0, len(times) - 1)
    lag = np.abs(times[k_of] - m[:, 0])
    is_robot = np.isin(m[:, 1].astype(int), numbers)
    delta = speed * lag * np.where(is_robot, 2.0, 1.0)
    comp = compass_readings(r.pose_at(m[:, 0])[:, 2], compass, rng)
    er = RANGE_R0 + r1 * m[:, 2]
    er_w, eb = widen_for_lag(m[:, 2], er, np.full(len(m), eps_b + compass), delta)
    within = None
    if is_robot.any():
        p = r.pose_at(m[is_robot, 0])
        q = np.stack(
            [
                ds.robots[int(s)].pose_at(t)[:2]
                for s, t in zip(m[is_robot, 1], m[is_robot, 0], strict=True)
            ]
        )
        off = q - p[:, :2]
        dr = np.abs(np.hypot(*off.T) - m[is_robot, 2])
        db = np.abs(wrap_angle(m[is_robot, 3] - (np.arctan2(off[:, 1], off[:, 0]) - p[:, 2])))
        within = (dr <= er[is_robot]) & (db <= eps_b)
    f = np.array([feature[int(s)] for s in m[:, 1]], dtype=np.int64)
    columns = (k_of, np.full(len(m), i), f, m[:, 2], m[:, 3] + comp, er_w, eb)
    return columns, within
