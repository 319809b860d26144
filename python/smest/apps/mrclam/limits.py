"""DIAGNOSTIC ablations of the blind MRCLAM run: what limits the set areas.

This module READS GROUND TRUTH *inside the filter loop* on purpose, in the ablations that say
so (``true_heading``, ``exact_landmarks``): it answers "how small would the sets get if the
heading / the map were known", never an estimate. The bound ablations (``half_turn``, ...)
read no ground truth in the loop but shrink the calibrated bounds below the calibration, so
their sets are not guaranteed; the scores (truth inside) say how often they fail.

Each ablation runs :class:`smest.PoseSlam` step by step on the same inputs as ``estimate``
(``prepare``) and scores as ``score`` does (start frame of ``t[0]``, boxes, heading modulo
2 pi). Used by ``benches/mrclam_limits.py`` (the table in README "MRCLAM without a compass").
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from smest.datasets import mrclam as loader

from .estimate import EstimateInputs, FilterOptions, pose_slam, prepare
from .pose_calibration import Calibration
from .score import in_box, in_interval_mod, truth_in_start_frame

__all__ = ["ABLATIONS", "ablate"]

#: name -> (bound scale [forward, lateral, turn], range scale, bearing scale,
#: true heading given, exact landmarks given). The ones with ``True`` READ GROUND TRUTH.
ABLATIONS: dict[str, tuple[tuple[float, float, float], float, float, bool, bool]] = {
    "blind": ((1.0, 1.0, 1.0), 1.0, 1.0, False, False),
    "half_turn": ((1.0, 1.0, 0.5), 1.0, 1.0, False, False),
    "half_motion": ((0.5, 0.5, 1.0), 1.0, 1.0, False, False),
    "half_range": ((1.0, 1.0, 1.0), 0.5, 1.0, False, False),
    "half_bearing": ((1.0, 1.0, 1.0), 1.0, 0.5, False, False),
    "true_heading": ((1.0, 1.0, 1.0), 1.0, 1.0, True, False),
    "exact_landmarks": ((1.0, 1.0, 1.0), 1.0, 1.0, False, True),
    "true_heading_exact_landmarks": ((1.0, 1.0, 1.0), 1.0, 1.0, True, True),
}

#: Half-width (rad) of the heading interval installed by the ``true_heading`` ablations.
TRUE_HEADING_HALF_WIDTH = 1e-3


def ablate(
    ds: loader.Dataset,
    data: str | Path,
    robot: int,
    cal: Calibration,
    name: str,
    opts: FilterOptions | None = None,
) -> dict[str, Any]:
    """Run ablation ``name`` (:data:`ABLATIONS`) on ``robot``; the scores. DIAGNOSTIC: the
    ground truth is read for scoring and, in the ablations that give it, in the loop."""
    import smest

    motion_scale, r_scale, b_scale, give_heading, give_map = ABLATIONS[name]
    x: EstimateInputs = prepare(data, robot, cal)
    st = x.steps
    pos, head, lm = truth_in_start_frame(ds, robot, st.times, x.subjects)
    eps = x.eps_motion * np.asarray(motion_scale)
    x = replace(x, eps_range=x.eps_range * r_scale, eps_bearing=x.eps_bearing * b_scale)
    slam = pose_slam(opts or FilterOptions(), cal)
    if give_map:
        for i, p in enumerate(lm):
            slam.set_landmark(i, smest.Box(p, p))
    order = np.argsort(st.step, kind="stable")
    bounds = np.searchsorted(st.step[order], np.arange(len(st.times) + 1))
    k_n = len(st.times)
    lo, hi, area = np.zeros((k_n, 2)), np.zeros((k_n, 2)), np.zeros(k_n)
    hlo, hhi = np.zeros(k_n), np.zeros(k_n)
    for k in range(k_n):
        slam.predict(*st.motion[k], *eps[k])
        if give_heading:
            slam = _with_heading(
                slam, head[k] - TRUE_HEADING_HALF_WIDTH, head[k] + TRUE_HEADING_HALF_WIDTH
            )
        j = order[bounds[k] : bounds[k + 1]]
        if len(j):
            slam.update(x.ids[j], x.ranges[j], st.bearing[j], x.eps_range[j], x.eps_bearing[j])
        p = slam.position
        bb = p.bounding_box() if hasattr(p, "bounding_box") else p
        lo[k], hi[k] = bb.lower, bb.upper
        area[k] = p.volume
        h = slam.heading
        hlo[k], hhi[k] = h.lower, h.upper
    lms = slam.landmarks
    ids = sorted(lms)
    l_lo = np.array([lms[i].lower for i in ids]).reshape(-1, 2)
    l_hi = np.array([lms[i].upper for i in ids]).reshape(-1, 2)
    l_area = np.array([lms[i].volume for i in ids])
    return {
        "robot": robot,
        "ablation": name,
        "reads_ground_truth_in_loop": give_heading or give_map,
        "position_inside": float(np.mean(in_box(lo, hi, pos))),
        "heading_inside": float(np.mean(in_interval_mod(hlo, hhi, head))),
        "landmarks_inside": float(np.mean(in_box(l_lo, l_hi, lm[ids]))) if ids else float("nan"),
        "mean_robot_area_m2": float(np.mean(area)),
        "mean_landmark_area_m2": float(np.mean(l_area)) if ids else float("nan"),
        "mean_heading_width_rad": float(np.mean(hhi - hlo)),
        "outliers": len(slam.outliers),
        "recoveries": len(slam.recoveries),
    }


def _with_heading(slam: Any, lower: float, upper: float) -> Any:
    """The same filter with its heading interval replaced (DIAGNOSTIC: by the true heading)."""
    fn, args = slam.__reduce__()
    args = list(args)
    args[4] = (float(lower), float(upper))
    return fn(*args)
