"""``smest mrclam score``: score an ``estimate`` npz against the MRCLAM ground truth, beside an
SE(2) EKF-SLAM baseline run on the same inputs.

This step READS GROUND TRUTH (``RobotN_Groundtruth.dat``, ``Landmark_Groundtruth.dat``), as
scoring must. The truth is moved into the estimate's start frame: with (p0, theta0) the true pose
at ``t[0]``, a position p becomes ``R(-theta0) (p - p0)`` and a heading ``theta - theta0``
(unwrapped along the log).

Scores (report keys): ``position_inside`` (share of steps whose true position is inside the
estimate's position box; for a parallelotope run the box is its bounding box, and
``robot_area`` is the set's own area), ``heading_inside`` (true relative heading inside
``[heading_lower, heading_upper]`` modulo 2 pi), ``landmarks_inside`` (share of the final landmark
sets containing their landmark), ``mean_robot_area_m2``, ``mean_landmark_area_m2`` (final map),
``mean_heading_width_rad``, ``outliers``, ``recoveries``, ``seconds``. The ``ekf`` entry holds the
same keys for :class:`smest.baselines.ekf_se2.EkfSe2Slam` on the same steps, odometry,
measurements and bounds (errors taken as uniform within the bounds): the truth inside its 99%
ellipses / 99% heading intervals, the mean areas of its 99% ellipses. ``area_ratio_robot`` and
``area_ratio_landmarks`` are the set-membership mean areas over the EKF's.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from smest.baselines.ekf_se2 import EkfSe2Slam, normal_quantile
from smest.datasets import mrclam as loader

from .estimate import EstimateInputs, load_estimates, prepare
from .pose_calibration import Calibration

__all__ = [
    "score",
    "run_ekf",
    "truth_in_start_frame",
    "truth_in_frame",
    "true_pose",
    "in_box",
    "in_interval_mod",
    "figure",
    "SCORE_KEYS",
]

SCORE_KEYS = (
    "position_inside",
    "heading_inside",
    "landmarks_inside",
    "mean_robot_area_m2",
    "mean_landmark_area_m2",
    "mean_heading_width_rad",
    "outliers",
    "seconds",
)
PROB = 0.99


def truth_in_start_frame(
    ds: loader.Dataset, robot: int, t: np.ndarray, subjects: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True positions (K, 2), relative headings (K,) unwrapped, and landmarks (M, 2) in the start
    frame of ``t[0]``. READS GROUND TRUTH."""
    return truth_in_frame(ds, robot, t, subjects, true_pose(ds, robot, float(t[0])))


def true_pose(ds: loader.Dataset, robot: int, t: float) -> tuple[float, float, float]:
    """The true pose (x, y, theta) of ``robot`` at time ``t``. READS GROUND TRUTH."""
    gt = ds.robots[robot].groundtruth
    th = float(np.interp(t, gt[:, 0], np.unwrap(gt[:, 3])))
    return float(np.interp(t, gt[:, 0], gt[:, 1])), float(np.interp(t, gt[:, 0], gt[:, 2])), th


def truth_in_frame(
    ds: loader.Dataset,
    robot: int,
    t: np.ndarray,
    subjects: np.ndarray,
    origin: tuple[float, float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """As :func:`truth_in_start_frame` in the frame of the pose ``origin`` (x0, y0, theta0):
    headings ``theta - theta0`` (unwrapped along ``t``). READS GROUND TRUTH."""
    gt = ds.robots[robot].groundtruth
    th = np.interp(t, gt[:, 0], np.unwrap(gt[:, 3]))
    x = np.interp(t, gt[:, 0], gt[:, 1])
    y = np.interp(t, gt[:, 0], gt[:, 2])
    x0, y0, th0 = origin
    c, s = np.cos(th0), np.sin(th0)
    rot = np.array([[c, s], [-s, c]])
    pos = (np.column_stack([x - x0, y - y0])) @ rot.T
    lm = np.array([ds.landmarks[int(k)] for k in subjects]).reshape(-1, 2)
    lm = (lm - [x0, y0]) @ rot.T
    return pos, th - th0, lm


def in_box(lo: np.ndarray, hi: np.ndarray, p: np.ndarray) -> np.ndarray:
    tol = 1e-9 * (1.0 + np.abs(p))
    return np.all((lo - tol <= p) & (p <= hi + tol), axis=-1)


def in_interval_mod(lo: np.ndarray, hi: np.ndarray, a: np.ndarray) -> np.ndarray:
    """a + 2 pi k in [lo, hi] for some integer k (intervals of width >= 2 pi contain all)."""
    shifted = lo + np.mod(a - lo, 2 * np.pi)
    return (hi - lo >= 2 * np.pi) | (shifted <= hi + 1e-12)


def _nanmean(v: np.ndarray) -> float:
    return float(np.mean(v)) if np.size(v) else float("nan")


def run_ekf(x: EstimateInputs, gate: float = 0.999) -> tuple[dict[str, Any], EkfSe2Slam]:
    """The SE(2) EKF-SLAM on the estimate's inputs: its trace and the filter."""
    ekf = EkfSe2Slam(len(x.subjects), gate=gate)
    st = x.steps
    t0 = time.perf_counter()
    out = ekf.run(
        st.motion, x.eps_motion, st.step, x.ids, x.ranges, st.bearing, x.eps_range, x.eps_bearing
    )
    out["seconds"] = time.perf_counter() - t0
    return out, ekf


def score(
    ds: loader.Dataset, est: dict[str, Any], data: str | Path | None = None, gate: float = 0.999
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The report (module documentation) and the arrays the figure needs. READS GROUND TRUTH."""
    robot = int(est["robot"])
    if robot not in ds.robots:
        raise ValueError(f"no ground truth of robot {robot} in {ds.path}")
    cal = Calibration.from_dict(json.loads(str(est["calibration"])))
    t = np.asarray(est["t"])
    pos, head, lm = truth_in_start_frame(ds, robot, t, est["landmark_subjects"])
    p_in = in_box(est["robot_lower"], est["robot_upper"], pos)
    h_in = in_interval_mod(est["heading_lower"], est["heading_upper"], head)
    l_in = in_box(est["landmark_lower"], est["landmark_upper"], lm)
    sm: dict[str, Any] = {
        "position_inside": float(np.mean(p_in)),
        "heading_inside": float(np.mean(h_in)),
        "landmarks_inside": float(np.mean(l_in)) if len(l_in) else float("nan"),
        "mean_robot_area_m2": float(np.mean(est["robot_area"])),
        "mean_landmark_area_m2": _nanmean(est["landmark_area"]),
        "mean_heading_width_rad": float(np.mean(est["heading_upper"] - est["heading_lower"])),
        "outliers": int(est["outliers"]),
        "recoveries": int(est.get("recoveries", 0)),
        "seconds": float(est.get("seconds", float("nan"))),
        "steps": len(t),
        "first_position_miss": int(np.argmin(p_in)) if not p_in.all() else None,
        "first_heading_miss": int(np.argmin(h_in)) if not h_in.all() else None,
    }
    x = prepare(data if data is not None else ds.path, robot, cal, steps=len(t))
    if len(x.steps.times) != len(t) or not np.allclose(x.steps.times, t):
        raise ValueError("the estimate's steps do not match the data folder and its calibration")
    out, ekf = run_ekf(x, gate)
    areas = np.array([EkfSe2Slam.ellipse_area(c, PROB) for c in out["cov"]])
    e_pin = np.array(
        [EkfSe2Slam.inside(out["mean"][k, :2], out["cov"][k], pos[k], PROB) for k in range(len(t))]
    )
    z = normal_quantile(PROB)
    sig = np.sqrt(np.maximum(out["heading_var"], 0.0))
    dh = (head - out["mean"][:, 2] + np.pi) % (2 * np.pi) - np.pi
    e_hin = np.abs(dh) <= z * sig + 1e-12
    seen = np.flatnonzero(ekf.bounded)
    index = {int(s): i for i, s in enumerate(x.subjects)}
    e_lin, e_la = [], []
    for j, s in enumerate(est["landmark_subjects"]):
        i = index[int(s)]
        if ekf.bounded[i]:
            e_lin.append(EkfSe2Slam.inside(ekf.landmark_mean(i), ekf.landmark_cov(i), lm[j], PROB))
            e_la.append(EkfSe2Slam.ellipse_area(ekf.landmark_cov(i), PROB))
    ek: dict[str, Any] = {
        "position_inside": float(np.mean(e_pin)),
        "heading_inside": float(np.mean(e_hin)),
        "landmarks_inside": float(np.mean(e_lin)) if e_lin else float("nan"),
        "mean_robot_area_m2": float(np.mean(areas)),
        "mean_landmark_area_m2": float(np.mean(e_la)) if e_la else float("nan"),
        "mean_heading_width_rad": float(np.mean(2 * z * sig)),
        "outliers": len(ekf.outliers),
        "seconds": float(out["seconds"]),
        "landmarks_seen": len(seen),
    }
    report = {
        "robot": robot,
        "shape": str(est.get("shape", "box")),
        "calibrated_on": cal.robots,
        "ground_truth": "scoring READ GROUND TRUTH; the estimate did not",
        **sm,
        "area_ratio_robot": sm["mean_robot_area_m2"] / ek["mean_robot_area_m2"],
        "area_ratio_landmarks": sm["mean_landmark_area_m2"] / ek["mean_landmark_area_m2"],
        "ekf": ek,
    }
    arrays = {"pos": pos, "head": head, "lm": lm, "ekf": out, "ekf_area": areas, "ekf_obj": ekf}
    return report, arrays


def figure(est: dict[str, Any], arrays: dict[str, Any], report: dict[str, Any], path: Path) -> Path:
    """Map (truth, set centres, EKF path, final landmark sets) and area / heading width."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.5))
    pos, lm = arrays["pos"], arrays["lm"]
    c = 0.5 * (est["robot_lower"] + est["robot_upper"])
    ax.plot(pos[:, 0], pos[:, 1], "k-", lw=1, label="truth")
    ax.plot(c[:, 0], c[:, 1], "b-", lw=0.8, label="SM set centre")
    ax.plot(arrays["ekf"]["mean"][:, 0], arrays["ekf"]["mean"][:, 1], "r-", lw=0.6, label="EKF")
    for lo, hi in zip(est["landmark_lower"], est["landmark_upper"], strict=True):
        ax.add_patch(Rectangle(lo, *(hi - lo), fill=False, ec="b", lw=0.8))
    ax.plot(lm[:, 0], lm[:, 1], "k+", ms=8, label="true landmarks")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, start frame)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=8)
    tt = est["t"] - est["t"][0]
    ax2.semilogy(tt, np.maximum(est["robot_area"], 1e-6), "b-", lw=0.8, label="SM robot area")
    ax2.semilogy(tt, np.maximum(arrays["ekf_area"], 1e-6), "r-", lw=0.8, label="EKF 99% ellipse")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("area (m²)")
    ax3 = ax2.twinx()
    ax3.plot(tt, est["heading_upper"] - est["heading_lower"], "g-", lw=0.5, label="heading width")
    ax3.set_ylabel("heading width (rad)")
    ax2.legend(loc="upper left", fontsize=8)
    ax3.legend(loc="upper right", fontsize=8)
    fig.suptitle(
        f"MRCLAM robot {report['robot']} ({report['shape']}, no compass, blind): position inside "
        f"{100 * report['position_inside']:.1f}%, heading {100 * report['heading_inside']:.1f}%, "
        f"landmarks {100 * report['landmarks_inside']:.0f}%"
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def score_file(
    data: str | Path, estimates: str | Path, gate: float = 0.999
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Load the data (with ground truth) and the npz, and score; (report, est, arrays)."""
    est = load_estimates(estimates)
    ds = loader.load(data, robots=[int(est["robot"])])
    report, arrays = score(ds, est, data, gate)
    return report, est, arrays
