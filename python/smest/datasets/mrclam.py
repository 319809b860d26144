"""The UTIAS Multi-Robot Cooperative Localization and Mapping dataset (MRCLAM) format.

K. Y. K. Leung, Y. Halpern, T. D. Barfoot, H. H. T. Liu, "The UTIAS Multi-Robot Cooperative
Localization and Mapping Dataset", IJRR 30(8), 2011. smest only reads the files from a folder
the user gives; it never copies them.

Files (``#`` lines are headers; times are Unix epoch seconds):

- ``Barcodes.dat``: ``subject barcode``. Subjects 1-5 are robots, 6-20 landmarks.
  Measurements name *barcodes*: :func:`load` maps them to subjects and drops the few that name
  no subject (counted in :attr:`Robot.unknown_barcodes`).
- ``Landmark_Groundtruth.dat``: ``subject x y sd_x sd_y``.
- ``RobotN_Groundtruth.dat``: ``t x y theta`` (motion capture, about 66 Hz).
- ``RobotN_Odometry.dat``: ``t v omega``, the *commanded* forward and turn velocities.
- ``RobotN_Measurement.dat``: ``t barcode range bearing``; bearings are in the robot frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Dataset", "Robot", "Inputs", "load", "read_inputs", "ROBOT_SUBJECTS"]

#: Subjects that are robots (the others are landmarks).
ROBOT_SUBJECTS = range(1, 6)


@dataclass
class Robot:
    """One robot's logs, time-sorted.

    ``groundtruth`` (n, 4): t, x, y, theta. ``odometry`` (n, 3): t, v, omega (commands).
    ``measurements`` (n, 4): t, subject, range, bearing (robot frame), barcodes already mapped
    to subjects.
    """

    number: int
    groundtruth: np.ndarray
    odometry: np.ndarray
    measurements: np.ndarray
    unknown_barcodes: int = 0

    def pose_at(self, t: np.ndarray | float) -> np.ndarray:
        """Ground-truth pose (x, y, theta) at times ``t``, linearly interpolated (the heading
        through its unwrapped angle). Shape (..., 3)."""
        gt = self.groundtruth
        th = np.unwrap(gt[:, 3])
        x = np.interp(t, gt[:, 0], gt[:, 1])
        y = np.interp(t, gt[:, 0], gt[:, 2])
        a = np.interp(t, gt[:, 0], th)
        return np.stack([x, y, np.angle(np.exp(1j * a))], axis=-1)

    def landmark_measurements(self, landmarks: dict[int, np.ndarray]) -> np.ndarray:
        """The rows of :attr:`measurements` that name a landmark (not another robot)."""
        keep = np.isin(self.measurements[:, 1].astype(int), list(landmarks))
        return self.measurements[keep]


@dataclass
class Dataset:
    """A loaded MRCLAM folder: ``barcodes`` {barcode: subject}, ``landmarks`` {subject: (x, y)},
    ``landmark_sd`` {subject: (sd_x, sd_y)}, ``robots`` {number: Robot}."""

    path: Path
    barcodes: dict[int, int]
    landmarks: dict[int, np.ndarray]
    landmark_sd: dict[int, np.ndarray] = field(default_factory=dict)
    robots: dict[int, Robot] = field(default_factory=dict)


def _table(path: Path, cols: int) -> np.ndarray:
    """A numeric table with ``cols`` columns ('#' comments, any whitespace); (0, cols) if empty."""
    if not path.is_file():
        raise FileNotFoundError(f"MRCLAM file not found: {path}")
    rows = []
    with path.open() as fh:
        for lineno, line in enumerate(fh, 1):
            s = line.split("#", 1)[0].strip()
            if not s:
                continue
            parts = s.split()
            if len(parts) < cols:
                raise ValueError(f"{path}:{lineno}: expected {cols} columns, got {len(parts)}")
            try:
                rows.append([float(v) for v in parts[:cols]])
            except ValueError:
                raise ValueError(f"{path}:{lineno}: not a number in {s!r}") from None
    a = np.array(rows, dtype=np.float64).reshape(-1, cols)
    if not np.isfinite(a).all():
        raise ValueError(f"{path}: non-finite value")
    return a


def _sorted(a: np.ndarray) -> np.ndarray:
    return a[np.argsort(a[:, 0], kind="stable")] if a.shape[0] else a


def load(path: str | Path, robots: list[int] | None = None) -> Dataset:
    """Read an MRCLAM folder (``Barcodes.dat``, ``Landmark_Groundtruth.dat`` and the files of
    each robot present, or only those in ``robots``). Barcodes in measurements are mapped to
    subjects; measurements of unknown barcodes are dropped and counted."""
    root = Path(path)
    if not root.is_dir():
        raise FileNotFoundError(f"MRCLAM folder not found: {root}")
    bc = _table(root / "Barcodes.dat", 2).astype(int)
    barcodes = {int(b): int(s) for s, b in bc}
    lm = _table(root / "Landmark_Groundtruth.dat", 3)
    sd_path = root / "Landmark_Groundtruth.dat"
    try:
        lm5 = _table(sd_path, 5)
        sds = {int(r[0]): r[3:5].copy() for r in lm5}
    except ValueError:
        sds = {}
    landmarks = {int(r[0]): r[1:3].copy() for r in lm}
    ds = Dataset(path=root, barcodes=barcodes, landmarks=landmarks, landmark_sd=sds)
    numbers = (
        robots
        if robots is not None
        else [n for n in ROBOT_SUBJECTS if (root / f"Robot{n}_Groundtruth.dat").is_file()]
    )
    for n in numbers:
        gt = _sorted(_table(root / f"Robot{n}_Groundtruth.dat", 4))
        odo = _sorted(_table(root / f"Robot{n}_Odometry.dat", 3))
        meas = _sorted(_table(root / f"Robot{n}_Measurement.dat", 4))
        subj = np.array([barcodes.get(int(b), -1) for b in meas[:, 1]], dtype=np.float64)
        known = subj >= 0
        meas = meas[known].copy()
        meas[:, 1] = subj[known]
        if gt.shape[0] < 2:
            raise ValueError(f"Robot{n}_Groundtruth.dat: at least two poses are needed")
        ds.robots[n] = Robot(n, gt, odo, meas, unknown_barcodes=int((~known).sum()))
    return ds


@dataclass
class Inputs:
    """One robot's logs without ground truth: ``odometry`` (n, 3) t, v, omega (commands);
    ``measurements`` (n, 4) t, subject, range, bearing (robot frame) of landmarks only
    (barcodes mapped to subjects; unknown barcodes dropped, counted); ``sightings`` (s, 4) the
    same for the other robots it saw (subjects 1-5; ``robot_sightings`` rows)."""

    robot: int
    odometry: np.ndarray
    measurements: np.ndarray
    unknown_barcodes: int
    robot_sightings: int
    sightings: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))


def read_inputs(path: str | Path, robot: int) -> Inputs:
    """Read robot ``robot``'s odometry and landmark measurements from an MRCLAM folder. Opens
    ``Barcodes.dat``, ``Robot{robot}_Odometry.dat`` and ``Robot{robot}_Measurement.dat`` only."""
    root = Path(path)
    if not root.is_dir():
        raise FileNotFoundError(f"MRCLAM folder not found: {root}")
    bc = _table(root / "Barcodes.dat", 2).astype(int)
    barcodes = {int(b): int(s) for s, b in bc}
    odo = _sorted(_table(root / f"Robot{robot}_Odometry.dat", 3))
    meas = _sorted(_table(root / f"Robot{robot}_Measurement.dat", 4))
    if odo.shape[0] < 1:
        raise ValueError(f"Robot{robot}_Odometry.dat: no command")
    subj = np.array([barcodes.get(int(b), -1) for b in meas[:, 1]], dtype=np.int64)
    known = subj >= 0
    is_robot = np.isin(subj, list(ROBOT_SUBJECTS))
    keep = known & ~is_robot
    out = meas[keep].copy()
    out[:, 1] = subj[keep]
    sight = meas[known & is_robot].copy()
    sight[:, 1] = subj[known & is_robot]
    return Inputs(robot, odo, out, int((~known).sum()), int(sight.shape[0]), sight)
