"""``smest mrclam score`` of a team estimate (``estimate --team``), and the comparison with each
robot alone (the single-robot blind ``estimate`` with the same robot's calibration).

This step READS GROUND TRUTH (``RobotN_Groundtruth.dat``, ``Landmark_Groundtruth.dat``). The
truth is moved into the team frame: with (p0, theta0) the true pose of the frame robot at its
first step time, a position p becomes ``R(-theta0) (p - p0)`` and a heading ``theta - theta0``.

Report keys: ``robots``, ``frame_robot``, ``team_steps``, ``seconds`` (filter), ``outliers``,
``recoveries``, ``links`` (the list), ``unlinked``, ``sightings``,
``sightings_within_bounds`` (share of robot sightings whose true range and bearing, observer and
target at their step times, are within the bounds used), ``landmarks_inside`` (bounded final
landmark sets holding their landmark), ``landmarks_bounded``, ``mean_landmark_area_m2`` (over the
bounded ones) and ``per_robot`` {N: ``steps``, ``known_share``, ``first_known_s`` (after the
first team step), ``position_inside``, ``heading_inside`` (over the known steps),
``mean_robot_area_m2``, ``mean_heading_width_rad`` (known steps), ``outliers`` (measurements of
N flagged)}. With ``alone``: ``alone`` {N: the single-robot score keys of :mod:`.score`}.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from smest.datasets import mrclam as loader

from .estimate import FilterOptions, estimate, prepare
from .score import SCORE_KEYS, in_box, in_interval_mod, score, true_pose, truth_in_frame
from .team_blind import prepare_team
from .team_calibration import TeamCalibration, sighting_errors

__all__ = ["score_team", "score_alone", "load_team_estimates", "ALONE_KEYS"]

ALONE_KEYS = (*SCORE_KEYS, "recoveries")


def load_team_estimates(path: str | Path) -> dict[str, Any]:
    """Read an ``estimate --team`` npz back (ValueError when it is not one)."""
    with np.load(path, allow_pickle=False) as z:
        res = {k: z[k] for k in z.files}
    if "team" not in res or "robots" not in res:
        raise ValueError(f"{path}: not a smest mrclam team estimate")
    return res


def score_team(ds: loader.Dataset, est: dict[str, Any], data: str | Path) -> dict[str, Any]:
    """The team report (module documentation). READS GROUND TRUTH."""
    robots = [int(n) for n in est["robots"]]
    missing = [n for n in robots if n not in ds.robots]
    if missing:
        raise ValueError(f"no ground truth of robots {missing} in {ds.path}")
    frame = int(est["frame_robot"])
    t0 = float(est[f"r{frame}_t"][0])
    origin = true_pose(ds, frame, t0)
    subjects = est["landmark_subjects"]
    flagged = est["outliers_by_robot"]
    per: dict[str, Any] = {}
    for i, n in enumerate(robots):
        t = est[f"r{n}_t"]
        known = est[f"r{n}_known"].astype(bool)
        pos, head, _ = truth_in_frame(ds, n, t, subjects[:0], origin)
        lo, hi = est[f"r{n}_robot_lower"][known], est[f"r{n}_robot_upper"][known]
        hlo, hhi = est[f"r{n}_heading_lower"][known], est[f"r{n}_heading_upper"][known]
        k = int(known.sum())
        per[str(n)] = {
            "steps": len(t),
            "known_share": k / len(t),
            "first_known_s": float(t[np.argmax(known)] - t0) if k else None,
            "position_inside": float(np.mean(in_box(lo, hi, pos[known]))) if k else None,
            "heading_inside": float(np.mean(in_interval_mod(hlo, hhi, head[known]))) if k else None,
            "mean_robot_area_m2": float(np.mean(est[f"r{n}_robot_area"][known])) if k else None,
            "mean_heading_width_rad": float(np.mean(hhi - hlo)) if k else None,
            "outliers": int(flagged[i]),
        }
    _, _, lm = truth_in_frame(ds, frame, np.array([t0]), subjects, origin)
    bounded = np.isfinite(est["landmark_area"])
    l_in = in_box(est["landmark_lower"][bounded], est["landmark_upper"][bounded], lm[bounded])
    cal = TeamCalibration.from_dict(json.loads(str(est["calibration"])), robots)
    x = prepare_team(data, robots, cal, steps=int(est["team_steps"]))
    if any(not np.array_equal(x.times[n], est[f"r{n}_t"]) for n in robots):
        raise ValueError("the estimate's steps do not match the data folder and its calibration")
    inside = sighting_errors(ds, x)["inside"]
    return {
        "robots": robots,
        "frame_robot": frame,
        "ground_truth": "scoring READ GROUND TRUTH; the estimate did not",
        "team_steps": x.steps,
        "seconds": float(est["seconds"]),
        "outliers": int(est["outliers"]),
        "recoveries": int(est["recoveries"]),
        "links": json.loads(str(est["links"])),
        "unlinked": int(est["unlinked"]),
        "sightings": int(est["sightings"]),
        "sightings_within_bounds": float(np.mean(inside)) if inside.size else float("nan"),
        "landmarks_inside": float(np.mean(l_in)) if l_in.size else float("nan"),
        "landmarks_bounded": int(bounded.sum()),
        "mean_landmark_area_m2": float(np.mean(est["landmark_area"][bounded]))
        if bounded.any()
        else float("nan"),
        "per_robot": per,
    }


def score_alone(
    ds: loader.Dataset,
    data: str | Path,
    cal: TeamCalibration,
    robots: list[int],
    opts: FilterOptions,
) -> dict[str, Any]:
    """Each robot alone: the single-robot blind estimate (its own start frame, the same
    calibration entry) and its score. READS GROUND TRUTH (the scoring)."""
    out = {}
    for n in robots:
        c = cal.calibrations[n]
        est = estimate(prepare(data, n, c), c, opts)
        rep, _ = score(ds, est, data)
        out[str(n)] = {k: rep[k] for k in ALONE_KEYS}
    return out
