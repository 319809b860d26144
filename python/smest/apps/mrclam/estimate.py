"""``smest mrclam estimate``: heading-state set-membership SLAM on one MRCLAM robot, blind.

Reads only ``Barcodes.dat``, ``RobotN_Odometry.dat``, ``RobotN_Measurement.dat``
(:func:`smest.datasets.mrclam.read_inputs`) and a calibration file (``smest mrclam calibrate``): it
never opens a ground-truth file, and runs on a folder that holds none. No compass, no true start,
no true speed: the frame is the robot's own start pose (origin at its position at ``t[0]``, x
along its heading at ``t[0]``), known exactly by definition, and everything else comes from the
odometry commands and the range-bearing measurements through :class:`smest.PoseSlam`.

The output (``.npz``), in that start frame: ``t`` (K,) step times (Unix s); ``robot_lower``,
``robot_upper`` (K, 2) the bounding box of the position set after each step; ``robot_area``
(K,) the area of the set itself; ``heading_lower``, ``heading_upper`` (K,) rad relative to the
start heading, not wrapped; ``landmark_subjects`` (M,) MRCLAM subject numbers; ``landmark_lower``,
``landmark_upper`` (M, 2), ``landmark_area`` (M,) the final map; ``outliers`` (number rejected).
Also ``recoveries`` (number), ``robot`` (number), ``shape``, ``seconds`` (filter time) and
``calibration`` (the calibration JSON, so that scoring rebuilds the same inputs).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from smest.datasets.mrclam import read_inputs

from .pose_calibration import Calibration, measurement_bounds, odometry_bounds, scaled_commands
from .pose_inputs import Steps, build_steps

__all__ = [
    "FilterOptions",
    "EstimateInputs",
    "prepare",
    "estimate",
    "pose_slam",
    "save",
    "NPZ_KEYS",
]

NPZ_KEYS = (
    "t",
    "robot_lower",
    "robot_upper",
    "robot_area",
    "heading_lower",
    "heading_upper",
    "landmark_subjects",
    "landmark_lower",
    "landmark_upper",
    "landmark_area",
    "outliers",
)


@dataclass
class FilterOptions:
    """The :class:`smest.PoseSlam` settings of a run (defaults: the leave-one-out choice)."""

    shape: str = "box"
    outliers: str = "reject"
    q: float = 0.0
    passes: int = 3
    recovery: bool = True
    recovery_inflation: float = 0.5
    recovery_heading_inflation: float = 0.2
    cells: bool = False
    pairs: bool = False
    #: Give the calibration's turn windows to the filter (``PoseSlam(turn_windows=...)``).
    turn_windows: bool = True


def pose_slam(opts: FilterOptions, cal: Calibration) -> Any:
    """The :class:`smest.PoseSlam` of ``opts``, with the calibration's turn windows when
    ``opts.turn_windows``."""
    from smest import PoseSlam

    kw = asdict(opts)
    use = kw.pop("turn_windows")
    windows = np.asarray(cal.turn_windows, dtype=np.float64).reshape(-1, 3)
    return PoseSlam(**kw, turn_windows=windows if use and len(windows) else None)


@dataclass
class EstimateInputs:
    """The filter inputs of one robot: steps, bounds, landmark indices and their subjects, the
    ranges given to the filter (centres of the calibrated intervals) and their bounds."""

    robot: int
    steps: Steps
    eps_motion: np.ndarray
    ids: np.ndarray
    subjects: np.ndarray
    ranges: np.ndarray
    eps_range: np.ndarray
    eps_bearing: np.ndarray


def prepare(
    data: str | Path, robot: int, cal: Calibration, steps: int | None = None
) -> EstimateInputs:
    """The inputs of robot ``robot`` (no ground truth read), first ``steps`` steps if given."""
    inp = read_inputs(data, robot)
    inp = replace(inp, odometry=scaled_commands(cal, inp.odometry))
    st = build_steps(inp, cal.delay_s, cal.merge_s, cal.max_step_s, steps)
    subjects = np.unique(st.subject)
    ids = np.searchsorted(subjects, st.subject).astype(np.int64)
    ranges, eps_r, eps_b = measurement_bounds(cal, st.range)
    return EstimateInputs(
        robot, st, odometry_bounds(cal, st.motion), ids, subjects, ranges, eps_r, eps_b
    )


def estimate(x: EstimateInputs, cal: Calibration, opts: FilterOptions) -> dict[str, Any]:
    """Run :class:`smest.PoseSlam` on ``x``; the npz content (module documentation)."""
    slam = pose_slam(opts, cal)
    st = x.steps
    t0 = time.perf_counter()
    out = slam.run(
        st.motion,
        x.eps_motion,
        st.step,
        x.ids,
        x.ranges,
        st.bearing,
        x.eps_range,
        x.eps_bearing,
    )
    seconds = time.perf_counter() - t0
    lids = np.asarray(out["landmark_ids"], dtype=np.int64)
    res = {
        "t": st.times,
        "robot_lower": np.asarray(out["robot_lower"]),
        "robot_upper": np.asarray(out["robot_upper"]),
        "robot_area": np.asarray(out["robot_area"]),
        "heading_lower": np.asarray(out["heading_lower"]),
        "heading_upper": np.asarray(out["heading_upper"]),
        "landmark_subjects": x.subjects[lids],
        "landmark_lower": np.asarray(out["landmark_lower"]).reshape(-1, 2),
        "landmark_upper": np.asarray(out["landmark_upper"]).reshape(-1, 2),
        "landmark_area": np.asarray(out["landmark_area"]),
        "outliers": np.int64(_count(out["outliers"])),
        "turn_window_conflicts": np.int64(slam.turn_window_conflicts),
        "recoveries": np.int64(_count(out["recoveries"])),
        "robot": np.int64(x.robot),
        "shape": np.str_(opts.shape),
        "seconds": np.float64(seconds),
        "calibration": np.str_(json.dumps(asdict(cal))),
        "options": np.str_(json.dumps(asdict(opts))),
    }
    return res


def _count(v: Any) -> int:
    return len(v) if hasattr(v, "__len__") else int(v)


def save(path: str | Path, res: dict[str, Any]) -> None:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("wb") as fh:
        np.savez(fh, **res)


def load_estimates(path: str | Path) -> dict[str, Any]:
    """Read an ``estimate`` npz back (ValueError when a key is missing)."""
    with np.load(path, allow_pickle=False) as z:
        res = {k: z[k] for k in z.files}
    missing = [k for k in (*NPZ_KEYS, "robot", "calibration") if k not in res]
    if missing:
        raise ValueError(f"{path}: not a smest mrclam estimate (missing {missing})")
    return res
