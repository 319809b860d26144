"""``smest mrclam --team``: the five robots of a MRCLAM data set in the team filter (SPEC 6.1,
boxes, robust mode) beside each robot alone (box SM-SLAM, SPEC 5) on the same inputs.

Compass mode as in the single-robot command (:mod:`smest.apps.mrclam.single`): the heading is
SIMULATED (ground-truth heading + uniform noise within ``±--compass-deg``), everything else is
real.

Design (also in the README, section "MRCLAM with the whole team"):

- **Common step grid** (:mod:`smest.apps.mrclam.team_log`). The team filter steps all robots
  together, so the run uses one grid of period ``--period`` s (default 0.25 s, about the rate
  of each robot's measurements) from the first to the last measurement of any robot. Each
  robot's odometry commands are integrated over every grid interval. A measurement taken at
  ``t`` is used at the nearest grid time ``T`` (``|T - t| <= period / 2``); the robots moved
  meanwhile, so its bounds are widened soundly: with ``delta`` the motion of the observer
  plus (for a robot sighting) that of the target over ``|T - t|``, ``delta = s_max |T - t|``,
  the range bound grows by ``delta`` and the bearing bound by ``asin(delta / (range -
  eps_range))`` (pi when the range interval reaches ``delta``). ``s_max`` is the largest
  ground-truth speed of the calibration robots (over windows of ``period / 2``), times 1.2.
- **Calibration, leave-one-out** (:func:`smest.apps.mrclam.calibration.leave_one_out`). Robot
  i's bounds (odometry ``c + a dt + b |d|`` per axis, fitted on the grid; range ``r0 + r1 r``;
  bearing) are fitted on the ground truth of the four *other* robots (as ``--calibrate-on
  others`` of the single-robot command), the range and bearing bounds on their landmark
  measurements. Robot sightings use the same bounds (their errors are checked and reported,
  ``robot_sighting_within_bounds_share``). A calibration, not a guarantee.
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

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from smest import Slam, TeamSlam

from .team_log import TeamLog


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


def _run_on_grid(
    slices: np.ndarray,
    step: Callable[[int, int, int], None],
    record: Callable[[], tuple[np.ndarray, float, int]],
    shape: tuple[int, ...],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Run ``step(k, a, b)`` for every grid step k (its measurements are ``a:b``; only these
    calls are timed), then ``record()``: the robot bounds (of ``shape``), the total area and the
    count of the bounded landmarks. Returns their histories and the microseconds per step."""
    k_steps = len(slices) - 1
    hist = np.empty((k_steps, *shape))
    lm_total = np.empty(k_steps)
    lm_count = np.empty(k_steps, dtype=np.int64)
    spent = 0.0
    for k in range(k_steps):
        t0 = time.perf_counter()
        step(k, int(slices[k]), int(slices[k + 1]))
        spent += time.perf_counter() - t0
        hist[k], lm_total[k], lm_count[k] = record()
    return hist, lm_total, lm_count, spent / k_steps * 1e6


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

    def step(k: int, a: int, b: int) -> None:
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

    def record() -> tuple[np.ndarray, float, int]:
        la = _areas(team.landmarks)
        return team.robots, float(np.nansum(la)), int(np.isfinite(la).sum())

    hist, lm_total, lm_count, us = _run_on_grid(sl, step, record, (n, 2, 2))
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
            "us_per_step": us,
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

    def advance(k: int, a: int, c: int) -> None:
        slam.predict(log.u[i, k], log.eps[i, k])
        if c > a:
            slam.update(ids[a:c], r[a:c], b[a:c], er[a:c], eb[a:c])

    def record() -> tuple[np.ndarray, float, int]:
        rob = slam.robot
        lmk = slam.landmarks
        bd = np.asarray(lmk["bounded"], dtype=bool)
        bounds = np.stack([rob.lower, rob.upper], axis=1)
        return bounds, float(np.sum(np.asarray(lmk["area"])[bd])), int(bd.sum())

    hist, lm_total, lm_count, us = _run_on_grid(sl, advance, record, (2, 2))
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
            "us_per_step": us,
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
