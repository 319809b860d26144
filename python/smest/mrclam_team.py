"""``smest mrclam --team``: the five robots of a MRCLAM data set in the team filter (SPEC 6.1,
boxes, robust mode) beside each robot alone (box SM-SLAM, SPEC 5) on the same inputs.

Compass mode as in the single-robot command (:mod:`smest.mrclam`): the heading is SIMULATED
(ground-truth heading + uniform noise within ``±--compass-deg``), everything else is real.

Design (also in the README, section "MRCLAM with the whole team"):

- **Common step grid.** The team filter steps all robots together, so the run uses one grid
  of period ``--period`` s (default 0.25 s, about the rate of each robot's measurements) from
  the first to the last measurement of any robot. Each robot's odometry commands are
  integrated over every grid interval (as in :mod:`smest.mrclam`). A measurement taken at
  ``t`` is used at the nearest grid time ``T`` (``|T - t| <= period / 2``); the robots moved
  meanwhile, so its bounds are widened soundly: with ``delta`` the motion of the observer
  plus (for a robot sighting) that of the target over ``|T - t|``, ``delta = s_max |T - t|``,
  the range bound grows by ``delta`` and the bearing bound by ``asin(delta / (range -
  eps_range))`` (pi when the range interval reaches ``delta``). ``s_max`` is the largest
  ground-truth speed of the calibration robots (over windows of ``period / 2``), times 1.2.
- **Calibration, leave-one-out.** Robot i's bounds (odometry ``c + a dt + b |d|`` per axis,
  fitted on the grid; range ``r0 + r1 r``; bearing) are fitted on the ground truth of the four
  *other* robots (as ``--calibrate-on others`` of the single-robot command), the range and
  bearing bounds on their landmark measurements. Robot sightings use the same bounds (their
  errors are checked and reported, ``robot_sighting_within_bounds_share``). A calibration,
  not a guarantee.
- **Frame.** Robot 1's position at the first grid time is the origin; axes are the world's
  (the compass fixes rotation). ``--init starts`` (default): every robot starts as the point
  of its known start position in that frame (the ground truth at the first grid time: the
  only use of the other robots' truth as input, stated in the output), as each single robot
  starts at its own known start. ``--init links``: only robot 1 is known; the others become
  known when a measurement links them (sighting a bounded landmark or being sighted). The
  fusion initialization of SPEC 6.1 is not used: the robots' first measurements are up to
  11 s apart while they move, so their self-centred maps describe different instants, and a
  gross outlier among them makes the fusion fail (``MapInconsistencyError``) rather than flag.
- **Scoring.** Through the known start positions, no translation left: team sets against the
  truth minus robot 1's start, robot i alone against the truth minus its own start. Areas are
  translation invariant, so uncertainties compare across the frames.

Report (``--json FILE``), keys (uncertainties = sums of box areas, m^2):

- ``robots`` (the robot numbers), ``steps``, ``period_s``, ``init``, ``compass_deg``;
- ``team``: ``robot_inside_share`` {robot: share of the steps where that robot's set is known
  that hold its true position}, ``landmarks_inside_share`` (final bounded landmark sets that
  hold the landmark), ``landmarks_bounded``, ``outliers`` (count), ``outliers_by_stage``,
  ``outlier_list`` (each flagged measurement: ``t_s``, ``observer``, ``target``, ``range_m``,
  ``stage``),
  ``us_per_step`` (time of one ``TeamSlam.step``), ``mean_robot_uncertainty_m2``,
  ``final_robot_uncertainty_m2``, ``final_landmark_uncertainty_m2``;
- ``alone``: {robot: the same keys for that robot alone (``robot_inside_share`` a number,
  ``landmark_uncertainty`` over its own bounded landmarks)};
- ``robot_uncertainty_reduction_pct``: 100 (1 - team / sum of alone) of the total robot
  uncertainty averaged over the steps where every robot is known in both;
  ``landmark_uncertainty_reduction_pct``: 100 (1 - team / alone) of the final landmark totals
  over the ``landmarks_compared`` landmarks bounded by the team and by some robot alone, the
  alone total taking for each landmark the mean area over the robots that bounded it
  (``..._vs_best_pct``: the smallest such area);
- ``robot_sightings``, ``robot_sighting_within_bounds_share``, ``calibration`` (per robot);
- ``series``: ``t`` (s from the first grid time), ``team_robot_m2``, ``alone_robot_m2`` (sum),
  ``team_landmark_m2``, ``alone_landmark_m2`` {robot: ...}, every ``--series-every`` steps.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._core import Slam, TeamSlam, world_displacements
from .datasets import mrclam as loader
from .mrclam import (
    DELAY,
    ODO_C,
    RANGE_R0,
    _measurement_errors,
    _odometry_errors,
    _wrap,
    integrate_commands,
)

SPEED_MARGIN = 1.2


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


def fit_odometry(parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]], quantile: float):
    """Per axis ``eps_i = c + a_i dt + b_i |d|`` covering the ``quantile`` share of the steps
    ``parts`` ((|d|, |error|, dt) per robot), the least mean bound (as mrclam.calibrate)."""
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


def fit_measurements(parts: list[tuple[np.ndarray, ...]], quantile: float) -> tuple[float, float]:
    """Range ``r0 + r1 r`` and bearing bounds at ``quantile`` (as mrclam.calibrate)."""
    rr = np.concatenate([p[0] for p in parts])
    er = np.concatenate([p[1] for p in parts])
    eb = np.concatenate([p[2] for p in parts])
    if rr.size == 0:
        raise ValueError("calibration: no landmark measurement on the calibration robots")
    r1 = float(np.quantile(np.maximum(0.0, er - RANGE_R0) / np.maximum(rr, 1e-3), quantile))
    return r1, float(np.quantile(eb, quantile))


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


def max_speed(ds: loader.Dataset, robots: list[int], window: float) -> float:
    s = 0.0
    for n in robots:
        g = ds.robots[n].groundtruth
        t = np.arange(g[0, 0], g[-1, 0] - window, window / 2)
        p = ds.robots[n].pose_at(t)[:, :2]
        q = ds.robots[n].pose_at(t + window)[:, :2]
        s = max(s, float(np.max(np.hypot(*(q - p).T)) / window))
    return s * SPEED_MARGIN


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
    numbers = sorted(ds.robots)
    n = len(numbers)
    lm_subjects = sorted(ds.landmarks)
    feature = {s: i for i, s in enumerate(numbers)}
    feature.update({s: n + h for h, s in enumerate(lm_subjects)})
    times = grid(ds, numbers, period, steps)
    k_steps = len(times)
    u = np.zeros((n, k_steps, 2))
    eps = np.zeros((n, k_steps, 2))
    path = np.zeros((n, k_steps, 2))
    cols: dict[str, list[np.ndarray]] = {c: [] for c in ("k", "o", "f", "r", "b", "er", "eb")}
    cal_out: dict[str, Any] = {}
    within = []
    odo_err = {x: _odometry_errors(ds.robots[x], times) for x in numbers}
    meas_err = {x: _measurement_errors(ds, ds.robots[x]) for x in numbers}
    speeds = {x: max_speed(ds, [x], period / 2) for x in numbers}
    for i, num in enumerate(numbers):
        r = ds.robots[num]
        others = [x for x in numbers if x != num]
        if k_steps > 1:
            a, b = fit_odometry([odo_err[x] for x in others], odo_quantile)
        else:
            a, b = np.zeros(2), np.zeros(2)
        r1, eps_b = fit_measurements([meas_err[x] for x in others], quantile)
        speed = max(speeds[x] for x in others)
        cal_out[str(num)] = {
            "calibrated_on": others,
            "odo_c_m": ODO_C,
            "odo_a_m_per_s": a.tolist(),
            "odo_b": b.tolist(),
            "range_r0_m": RANGE_R0,
            "range_r1": r1,
            "bearing_rad": eps_b,
            "max_speed_m_per_s": speed,
        }
        poses = r.pose_at(times)
        path[i] = poses[:, :2]
        heading = poses[:, 2] + rng.uniform(-1, 1, k_steps) * compass * (1 - 1e-9)
        body = np.zeros((k_steps, 2))
        for k in range(1, k_steps):
            body[k], _ = integrate_commands(r.odometry, times[k - 1], times[k], DELAY)
        dist = np.hypot(body[:, 0], body[:, 1])
        eps_body = ODO_C + a[None, :] * period + b[None, :] * dist[:, None]
        eps_body[0] = 0.0
        start_heading = np.concatenate([heading[:1], heading[:-1]])
        uc, gens = world_displacements(body, eps_body, start_heading, compass)
        u[i] = uc
        eps[i] = np.abs(gens).sum(axis=2)
        # Measurements within the grid, snapped to the nearest grid time.
        m = r.measurements
        keep = np.isin(m[:, 1].astype(int), list(feature)) & (m[:, 1].astype(int) != num)
        m = m[keep & (m[:, 0] <= times[-1] + period / 2)]
        k_of = np.clip(np.rint((m[:, 0] - times[0]) / period).astype(int), 0, k_steps - 1)
        lag = np.abs(times[k_of] - m[:, 0])
        is_robot = np.isin(m[:, 1].astype(int), numbers)
        delta = speed * lag * np.where(is_robot, 2.0, 1.0)
        true_heading = r.pose_at(m[:, 0])[:, 2]
        comp = true_heading + rng.uniform(-1, 1, len(m)) * compass * (1 - 1e-9)
        er = RANGE_R0 + r1 * m[:, 2]
        er_w, eb = widen_for_lag(m[:, 2], er, np.full(len(m), eps_b + compass), delta)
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
            db = np.abs(_wrap(m[is_robot, 3] - (np.arctan2(off[:, 1], off[:, 0]) - p[:, 2])))
            within.append((dr <= er[is_robot]) & (db <= eps_b))
        cols["k"].append(k_of)
        cols["o"].append(np.full(len(m), i))
        cols["f"].append(np.array([feature[int(s)] for s in m[:, 1]], dtype=np.int64))
        cols["r"].append(m[:, 2])
        cols["b"].append(m[:, 3] + comp)
        cols["er"].append(er_w)
        cols["eb"].append(eb)
    cat = {c: np.concatenate(v) if v else np.zeros(0) for c, v in cols.items()}
    order = np.argsort(cat["k"], kind="stable")
    w = np.concatenate(within) if within else np.zeros(0, dtype=bool)
    return TeamLog(
        numbers=numbers,
        times=times,
        u=u,
        eps=eps,
        step=cat["k"][order].astype(np.int64),
        observer=cat["o"][order].astype(np.int64),
        target=cat["f"][order].astype(np.int64),
        ranges=cat["r"][order],
        bearings=cat["b"][order],
        eps_range=cat["er"][order],
        eps_bearing=cat["eb"][order],
        path=path,
        landmarks=np.array([ds.landmarks[s] for s in lm_subjects]).reshape(-1, 2),
        calibration=cal_out,
        sighting_within=float(np.mean(w)) if w.size else float("nan"),
        subjects=lm_subjects,
    )


def _areas(bounds: np.ndarray) -> np.ndarray:
    """Box areas of (k, 2, 2) bounds; NaN for unknown sets."""
    w = bounds[:, :, 1] - bounds[:, :, 0]
    a = w[:, 0] * w[:, 1]
    return np.where(np.isfinite(a), a, np.nan)


def _inside(bounds: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(k,) True / False for known sets holding ``truth`` (k, 2); NaN-bounds give False."""
    return np.all((bounds[:, :, 0] <= truth) & (truth <= bounds[:, :, 1]), axis=1)


def _slices(step: np.ndarray, k_steps: int) -> np.ndarray:
    return np.searchsorted(step, np.arange(k_steps + 1))


def run_team(log: TeamLog, init: str = "starts", robust: bool = True) -> dict[str, Any]:
    """The team filter on the log: per-step robot bounds (K, n, 2, 2), landmark totals, timing."""
    n, k_steps, m = len(log.numbers), len(log.times), log.landmarks.shape[0]
    origin = log.path[0, 0]
    start = log.path[:, 0] - origin
    if init == "starts":
        robots = np.repeat(start[:, :, None], 2, axis=2)
    elif init == "links":
        robots = np.full((n, 2, 2), np.nan)
        robots[0] = 0.0
    else:
        raise ValueError(f"unknown init {init!r} (starts or links)")
    team = TeamSlam(n, m, robots=robots, robust=robust)
    sl = _slices(log.step, k_steps)
    hist = np.empty((k_steps, n, 2, 2))
    lm_total = np.empty(k_steps)
    lm_count = np.empty(k_steps, dtype=np.int64)
    spent = 0.0
    for k in range(k_steps):
        a, b = sl[k], sl[k + 1]
        t0 = time.perf_counter()
        team.step(
            log.u[:, k],
            log.eps[:, k],
            log.observer[a:b],
            log.target[a:b],
            log.ranges[a:b],
            log.bearings[a:b],
            log.eps_range[a:b],
            log.eps_bearing[a:b],
        )
        spent += time.perf_counter() - t0
        hist[k] = team.robots
        la = _areas(team.landmarks)
        lm_total[k] = np.nansum(la)
        lm_count[k] = int(np.isfinite(la).sum())
    truth = np.transpose(log.path - origin, (1, 0, 2))  # (K, n, 2)
    known: np.ndarray = np.all(np.isfinite(hist), axis=(2, 3))
    inside = np.stack([_inside(hist[:, i], truth[:, i]) for i in range(n)], axis=1)
    lm = team.landmarks
    bounded = np.isfinite(lm).all(axis=(1, 2))
    lm_in = _inside(lm[bounded], (log.landmarks - origin)[bounded])
    areas = np.stack([_areas(hist[:, i]) for i in range(n)], axis=1)
    stages: dict[str, int] = {}
    flagged = []
    for update, index, observer, target, stage in team.outliers:
        stages[stage] = stages.get(stage, 0) + 1
        j = int(sl[update] + index)  # one update per grid step
        flagged.append(
            {
                "t_s": float(log.times[update] - log.times[0]),
                "observer": log.numbers[observer],
                "target": _feature_name(log, target),
                "range_m": float(log.ranges[j]),
                "stage": stage,
            }
        )
    robot_total = np.where(known.all(axis=1), np.nansum(areas, axis=1), np.nan)
    return {
        "filter": team,
        "history": hist,
        "robot_total": robot_total,
        "landmark_total": lm_total,
        "landmark_count": lm_count,
        "report": {
            "robot_inside_share": {
                str(num): float(np.mean(inside[known[:, i], i])) if known[:, i].any() else None
                for i, num in enumerate(log.numbers)
            },
            "robot_mean_area_m2": {
                str(num): _nanmean(areas[:, i]) for i, num in enumerate(log.numbers)
            },
            "robot_known_steps": {
                str(num): int(known[:, i].sum()) for i, num in enumerate(log.numbers)
            },
            "landmarks_inside_share": float(np.mean(lm_in)) if lm_in.size else None,
            "landmarks_bounded": int(bounded.sum()),
            "outliers": len(team.outliers),
            "outliers_by_stage": stages,
            "outlier_list": flagged,
            "us_per_step": spent / k_steps * 1e6,
            "mean_robot_uncertainty_m2": _nanmean(robot_total),
            "final_robot_uncertainty_m2": _finite_or_none(robot_total[-1]),
            "final_landmark_uncertainty_m2": float(lm_total[-1]),
        },
    }


def run_alone(log: TeamLog, i: int, robust: bool = True) -> dict[str, Any]:
    """Robot index i alone: box SM-SLAM on its odometry and landmark measurements of the log
    (the same grid, bounds and snapped measurements), in its own start frame."""
    n, k_steps, m = len(log.numbers), len(log.times), log.landmarks.shape[0]
    sel = (log.observer == i) & (log.target >= n)
    step, ids = log.step[sel], log.target[sel] - n
    r, b, er, eb = log.ranges[sel], log.bearings[sel], log.eps_range[sel], log.eps_bearing[sel]
    sl = _slices(step, k_steps)
    slam = Slam(shape="box", n_landmarks=m, robust=robust)
    hist = np.empty((k_steps, 2, 2))
    lm_total = np.empty(k_steps)
    lm_count = np.empty(k_steps, dtype=np.int64)
    spent = 0.0
    for k in range(k_steps):
        a, c = sl[k], sl[k + 1]
        t0 = time.perf_counter()
        slam.predict(log.u[i, k], log.eps[i, k])
        if c > a:
            slam.update(ids[a:c], r[a:c], b[a:c], er[a:c], eb[a:c])
        spent += time.perf_counter() - t0
        rob = slam.robot
        hist[k, :, 0], hist[k, :, 1] = rob.lower, rob.upper
        lmk = slam.landmarks
        bd = np.asarray(lmk["bounded"], dtype=bool)
        lm_total[k] = float(np.sum(np.asarray(lmk["area"])[bd]))
        lm_count[k] = int(bd.sum())
    origin = log.path[i, 0]
    inside = _inside(hist, log.path[i] - origin)
    lmk = slam.landmarks
    bd = np.flatnonzero(lmk["bounded"])
    lm_in = [bool(slam.landmark(int(h)).contains(log.landmarks[h] - origin)) for h in bd]  # type: ignore[union-attr]
    area = _areas(hist)
    return {
        "filter": slam,
        "history": hist,
        "robot_area": area,
        "landmark_total": lm_total,
        "landmark_count": lm_count,
        "landmark_areas": np.where(
            np.asarray(lmk["bounded"], bool), np.asarray(lmk["area"]), np.nan
        ),
        "report": {
            "robot_inside_share": float(np.mean(inside)),
            "landmarks_inside_share": float(np.mean(lm_in)) if lm_in else None,
            "landmarks_bounded": len(bd),
            "outliers": len(slam.outliers),
            "us_per_step": spent / k_steps * 1e6,
            "mean_robot_uncertainty_m2": _nanmean(area),
            "final_robot_uncertainty_m2": float(area[-1]),
            "final_landmark_uncertainty_m2": float(lm_total[-1]),
        },
    }


def _feature_name(log: TeamLog, f: int) -> str:
    n = len(log.numbers)
    return f"robot {log.numbers[f]}" if f < n else f"landmark {log.subjects[f - n]}"


def _nanmean(x: np.ndarray) -> float | None:
    f = np.isfinite(x)
    return float(np.mean(x[f])) if f.any() else None


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def compare(log: TeamLog, team: dict[str, Any], alone: list[dict[str, Any]], every: int) -> dict:
    """The report (keys in the module documentation)."""
    n = len(log.numbers)
    alone_robot = np.sum([a["robot_area"] for a in alone], axis=0)
    both = np.isfinite(team["robot_total"]) & np.isfinite(alone_robot)
    red_r: float | None = None
    if both.any() and np.mean(alone_robot[both]) > 0:
        red_r = 100.0 * (1.0 - np.mean(team["robot_total"][both]) / np.mean(alone_robot[both]))
    lm_team = _areas(team["filter"].landmarks)
    lm_alone = np.array([a["landmark_areas"] for a in alone])  # (n, m), NaN: not bounded
    seen = np.isfinite(lm_alone)
    common = np.isfinite(lm_team) & seen.any(axis=0)
    red_avg: float | None = None
    red_best: float | None = None
    if common.any():
        t_tot = float(np.sum(lm_team[common]))
        avg = np.nanmean(np.where(seen, lm_alone, np.nan)[:, common], axis=0)
        best = np.nanmin(np.where(seen, lm_alone, np.nan)[:, common], axis=0)
        if np.sum(best) > 0:
            red_avg = 100.0 * (1.0 - t_tot / float(np.sum(avg)))
            red_best = 100.0 * (1.0 - t_tot / float(np.sum(best)))
    idx = np.arange(0, len(log.times), max(1, every))
    if idx[-1] != len(log.times) - 1:
        idx = np.append(idx, len(log.times) - 1)

    def ser(x: np.ndarray) -> list[float | None]:
        return [float(v) if np.isfinite(v) else None for v in x[idx]]

    robot_sightings = int(np.sum(log.target < n))
    return {
        "robots": log.numbers,
        "steps": len(log.times),
        "period_s": float(log.times[1] - log.times[0]) if len(log.times) > 1 else None,
        "team": team["report"],
        "alone": {str(num): a["report"] for num, a in zip(log.numbers, alone, strict=True)},
        "robot_uncertainty_reduction_pct": red_r,
        "landmark_uncertainty_reduction_pct": red_avg,
        "landmark_uncertainty_reduction_vs_best_pct": red_best,
        "landmarks_compared": int(common.sum()),
        "robot_sightings": robot_sightings,
        "landmark_measurements": int(len(log.target) - robot_sightings),
        "robot_sighting_within_bounds_share": (
            log.sighting_within if np.isfinite(log.sighting_within) else None
        ),
        "calibration": log.calibration,
        "series": {
            "t": [float(v) for v in (log.times[idx] - log.times[0])],
            "team_robot_m2": ser(team["robot_total"]),
            "alone_robot_m2": ser(alone_robot),
            "team_landmark_m2": ser(team["landmark_total"]),
            "alone_landmark_m2": {
                str(num): ser(a["landmark_total"])
                for num, a in zip(log.numbers, alone, strict=True)
            },
        },
    }


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``--team`` options of ``smest mrclam``."""
    g = p.add_argument_group("team mode (--team)")
    g.add_argument(
        "--period", type=float, default=0.25, help="common step grid period in s (default 0.25)"
    )
    g.add_argument(
        "--init",
        choices=["starts", "links"],
        default="starts",
        help="starts: every robot starts at its known start (robot 1's start is the origin); "
        "links: only robot 1 known, the others once a measurement links them",
    )
    g.add_argument(
        "--series-every", type=int, default=1, help="write every K-th step to the JSON series"
    )


def run_team_command(args: argparse.Namespace) -> int:
    """``smest mrclam --team`` (arguments of :func:`add_arguments` and the single-robot ones)."""
    if args.steps is not None and args.steps < 1:
        raise SystemExit("smest mrclam: --steps must be at least 1")
    if not 0.5 <= args.quantile <= 1.0 or not 0.5 <= args.odo_quantile <= 1.0:
        raise SystemExit("smest mrclam: quantiles must be in [0.5, 1]")
    if not (np.isfinite(args.period) and args.period > 0):
        raise SystemExit("smest mrclam: --period must be positive")
    if args.series_every < 1:
        raise SystemExit("smest mrclam: --series-every must be at least 1")
    if args.shape != "box":
        raise SystemExit("smest mrclam: --team uses boxes (the team filter has no parallelotopes)")
    try:
        ds = loader.load(args.data)
    except (FileNotFoundError, ValueError) as e:
        raise SystemExit(f"smest mrclam: {e}") from None
    if len(ds.robots) < 2:
        raise SystemExit("smest mrclam: --team needs at least two robots in the data")
    compass = float(np.deg2rad(args.compass_deg))
    rng = np.random.default_rng(args.seed)
    try:
        log = build_team_log(
            ds,
            period=args.period,
            steps=args.steps,
            compass=compass,
            quantile=args.quantile,
            odo_quantile=args.odo_quantile,
            rng=rng,
        )
    except ValueError as e:
        raise SystemExit(f"smest mrclam --team: {e}") from None
    team = run_team(log, args.init)
    alone = [run_alone(log, i) for i in range(len(log.numbers))]
    rep = compare(log, team, alone, args.series_every)
    rep["init"] = args.init
    rep["compass_deg"] = float(args.compass_deg)
    print(
        f"smest mrclam --team: robots {log.numbers}, {rep['steps']} steps of {args.period:g} s, "
        f"{rep['landmark_measurements']} landmark measurements, {rep['robot_sightings']} robot "
        "sightings; team filter (boxes, robust) vs each robot alone (box SM-SLAM, robust)"
    )
    print(
        f"  heading: SIMULATED compass = ground-truth heading + uniform noise within "
        f"±{args.compass_deg:g} deg (MRCLAM robots have no compass)"
    )
    print(
        "  bounds: each robot's calibrated on the ground truth of the other robots; "
        f"measurements snapped to the grid with widened bounds; frame: robot {log.numbers[0]}'s "
        + (
            "start, every robot starting at its KNOWN start position (ground truth)"
            if args.init == "starts"
            else "start, the other robots unknown until linked by measurements"
        )
    )
    print("  robot | inside: team | alone | mean robot m2: team | alone | lm inside alone | outl.")
    for num in log.numbers:
        t, a = rep["team"], rep["alone"][str(num)]
        print(
            f"  {num:>5} | {_share(t['robot_inside_share'][str(num)]):>12} | "
            f"{_share(a['robot_inside_share']):>5} | "
            f"{_num(t['robot_mean_area_m2'][str(num)]):>19} | "
            f"{_num(a['mean_robot_uncertainty_m2']):>5} | "
            f"{_share(a['landmarks_inside_share']):>15} | "
            f"{a['outliers']:>5}"
        )
    t = rep["team"]
    print(
        f"  team: landmarks inside {_share(t['landmarks_inside_share'])} of "
        f"{t['landmarks_bounded']} bounded, {t['outliers']} outliers {t['outliers_by_stage']}, "
        f"{t['us_per_step']:.1f} us/step (alone: "
        + ", ".join(f"{rep['alone'][str(x)]['us_per_step']:.1f}" for x in log.numbers)
        + " us/step)"
    )
    print(
        f"  team vs alone: robot uncertainty {_pct(rep['robot_uncertainty_reduction_pct'])} "
        f"lower (mean over steps); final landmark uncertainty "
        f"{_pct(rep['landmark_uncertainty_reduction_pct'])} lower than the average robot alone, "
        f"{_pct(rep['landmark_uncertainty_reduction_vs_best_pct'])} than the best "
        f"({rep['landmarks_compared']} landmarks); robot sightings within the bounds: "
        f"{_share(rep['robot_sighting_within_bounds_share'])}"
    )
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rep, indent=1) + "\n")
        print(f"report: {args.json}")
    if not args.no_plot:
        import matplotlib.pyplot as plt

        from .plot.mrclam_team import team_figure

        args.out.mkdir(parents=True, exist_ok=True)
        fig = team_figure(log, team, alone, rep)
        path = args.out / "mrclam_team.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        print(f"figure: {path}")
    return 0


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{x:.1f} %"


def _share(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.4g}"
