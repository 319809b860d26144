"""One MRCLAM robot: compass-mode set-membership SLAM (SPEC 5) beside EKF-SLAM on the same
inputs (``smest mrclam --robot N``).

:func:`build_log` turns a robot's data into filter inputs in the SLAM frame (the robot's start,
SPEC 5.3, with the compass's world axes) with the bounds of a
:class:`~smest.apps.mrclam.calibration.Calibration`; :func:`run_slam` and :func:`run_ekf` run
the two filters and score them against the ground truth moved into that frame (truth - start
position). The report keys are :data:`REPORT_KEYS`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from smest import Parallelotope, Slam
from smest.baselines import EkfSlam
from smest.datasets import mrclam as loader

from .calibration import Calibration
from .common import body_displacements, compass_readings, step_times, world_steps

REPORT_KEYS = (
    "robot_inside_share",
    "landmarks_inside_share",
    "outliers",
    "mean_robot_area_m2",
    "mean_landmark_area_m2",
    "us_per_step",
)


@dataclass
class Log:
    """A robot's log as filter inputs (SLAM frame) and the truth to score them."""

    times: np.ndarray
    u: np.ndarray  # (K, 2) displacement set centres
    generators: np.ndarray  # (K, 2, 2)
    steps: np.ndarray
    ids: np.ndarray
    ranges: np.ndarray
    bearings: np.ndarray  # absolute (compass) bearings
    eps_range: np.ndarray
    eps_bearing: np.ndarray
    path: np.ndarray  # (K, 2) true positions at the step times, SLAM frame
    landmarks: np.ndarray  # (m, 2) true landmarks, SLAM frame
    subjects: list[int]

    @property
    def measurements(self) -> tuple[np.ndarray, ...]:
        """The measurement columns as the filters' ``run`` takes them: steps, ids, ranges,
        bearings, eps_range, eps_bearing."""
        return (self.steps, self.ids, self.ranges, self.bearings, self.eps_range, self.eps_bearing)


def build_log(
    ds: loader.Dataset,
    number: int,
    cal: Calibration,
    *,
    steps: int | None,
    compass: float,
    rng: np.random.Generator,
) -> Log:
    """The filter inputs of robot ``number``: steps at its landmark-measurement times (first
    ``steps`` of them), compass = true heading + U(-compass, compass)."""
    r = ds.robots[number]
    subjects = sorted(ds.landmarks)
    index = {s: i for i, s in enumerate(subjects)}
    lm = r.landmark_measurements(ds.landmarks)
    if lm.shape[0] == 0:
        raise ValueError(f"robot {number} has no landmark measurement")
    times = step_times(lm[:, 0])
    if steps is not None:
        times = times[: max(1, steps)]
    lm = lm[lm[:, 0] <= times[-1]]
    poses = r.pose_at(times)
    heading = compass_readings(poses[:, 2], compass, rng)
    body = body_displacements(r.odometry, times)
    dts = np.concatenate([[0.0], np.diff(times)])
    dist = np.hypot(body[:, 0], body[:, 1])
    eps_body = np.stack(
        [cal.odo_c_m + np.array(cal.odo_a_m_per_s)[i] * dts + cal.odo_b[i] * dist for i in (0, 1)],
        axis=1,
    )
    u, gens = world_steps(body, eps_body, heading, compass)
    step_of = np.searchsorted(times, lm[:, 0])
    ids = np.array([index[int(s)] for s in lm[:, 1]], dtype=np.int64)
    eps_r = cal.range_r0_m + cal.range_r1 * lm[:, 2]
    start = poses[0, :2]
    return Log(
        times=times,
        u=u,
        generators=gens,
        steps=step_of,
        ids=ids,
        ranges=lm[:, 2].copy(),
        bearings=lm[:, 3] + heading[step_of],
        eps_range=eps_r,
        eps_bearing=np.full(lm.shape[0], cal.bearing_rad + compass),
        path=poses[:, :2] - start,
        landmarks=np.array([ds.landmarks[s] for s in subjects]) - start,
        subjects=subjects,
    )


def run_slam(log: Log, shape: str, robust: bool = True) -> tuple[dict[str, Any], Slam, dict]:
    """Set-membership SLAM on the log; the report (REPORT_KEYS), the filter and its trace."""
    m = log.landmarks.shape[0]
    slam = Slam(shape=shape, n_landmarks=m, robust=robust)
    t0 = time.perf_counter()
    trace = slam.run(log.u, None, *log.measurements, generators=log.generators)
    us = (time.perf_counter() - t0) / len(log.times) * 1e6
    inside = [
        bool(Parallelotope(trace["center"][k], trace["generators"][k]).contains(log.path[k]))
        for k in range(len(log.times))
    ]
    lm = slam.landmarks
    b = np.flatnonzero(lm["bounded"])
    lm_in = [bool(slam.landmark(int(i)).contains(log.landmarks[i])) for i in b]  # type: ignore[union-attr]
    report = {
        "robot_inside_share": float(np.mean(inside)),
        "landmarks_inside_share": float(np.mean(lm_in)) if len(b) else float("nan"),
        "outliers": len(slam.outliers),
        "mean_robot_area_m2": float(np.mean(trace["area"])),
        "mean_landmark_area_m2": float(np.mean(lm["area"][b])) if len(b) else float("nan"),
        "us_per_step": us,
    }
    return report, slam, trace


def run_ekf(log: Log, gate: float = 0.999) -> tuple[dict[str, Any], EkfSlam, dict]:
    """EKF-SLAM on the same inputs (bounds as uniform noise, chi-square gate)."""
    m = log.landmarks.shape[0]
    ekf = EkfSlam(m, gate=gate)
    covs = np.einsum("kij,klj->kil", log.generators, log.generators) / 3.0
    out = ekf.run(log.u, covs, *log.measurements)
    inside = [
        EkfSlam.inside(out["center"][k], out["cov"][k], log.path[k]) for k in range(len(log.times))
    ]
    b = np.flatnonzero(ekf.bounded)
    report = {
        "robot_inside_share": float(np.mean(inside)),
        "landmarks_inside_share": (
            float(np.mean([ekf.landmark_inside(int(i), log.landmarks[i]) for i in b]))
            if len(b)
            else float("nan")
        ),
        "outliers": len(ekf.outliers),
        "mean_robot_area_m2": float(np.mean([EkfSlam.ellipse_area(c) for c in out["cov"]])),
        "mean_landmark_area_m2": (
            float(np.mean([EkfSlam.ellipse_area(ekf.landmark_cov(int(i))) for i in b]))
            if len(b)
            else float("nan")
        ),
        "us_per_step": float(np.mean(out["seconds"]) * 1e6),
    }
    return report, ekf, out
