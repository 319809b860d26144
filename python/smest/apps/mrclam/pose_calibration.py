"""``smest mrclam calibrate``: fit every bound the heading-state SLAM needs on MRCLAM ground truth.

This step READS GROUND TRUTH (``RobotN_Groundtruth.dat`` of the calibration robots and
``Landmark_Groundtruth.dat``); it says so in its output and in the file it writes. It is the
only step besides scoring that does; ``estimate`` uses only the JSON file it writes.

The fit (all against the motion-capture truth, interpolated at the step times):

1. Command delay: the delay d in {0, 0.02, ..., 0.5} s minimising the RMS turn error per step of
   the commands integrated with that delay (the turn is the component the delay affects most).
2. Steps (:mod:`.pose_inputs`): measurement times within ``merge`` s form one step, gaps
   are filled every ``max_step`` s (given, not fitted: 0.05 s and 1 s; the calibration records
   them and ``estimate`` must use the same).
3. Odometry: per step, the commanded body-frame motion (forward f, lateral l, turn w) against
   the true one (the truth's displacement rotated into the truth's heading at the step's start,
   and its heading change). Bounds ``eps_f = a_f + b_f |d|``, ``eps_l = a_l + b_l |d|`` (|d| the
   commanded step length), ``eps_w = a_w + b_w |w|``: for every b on a grid (0 to 1.5 by 0.01)
   the smallest a covering the ``odometry_quantile`` share of the steps, and the (a, b) pair
   with the least mean bound.
4. Range: ``eps_r = r0 + r1 r`` (r the measured range), the same least-mean-bound fit at
   ``range_quantile``; bearing: the ``bearing_quantile`` quantile of the wrapped bearing error.
   The errors are taken against the truth *at the step time* the measurement is assigned to,
   as the filter uses them.

The quantiles are below 1 on purpose: the robust filter (q-relaxed intersection, outlier
rejection, recovery) must absorb the steps and measurements beyond them. The defaults are the
quantiles chosen by leave-one-out measurement (README, MRCLAM table). The bounds hold only as
well as the fit generalises from the calibration robots: a calibration, not a guarantee.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from smest.datasets import mrclam as loader
from smest.datasets.mrclam import Inputs

from .pose_inputs import CommandPath, build_steps

__all__ = [
    "Calibration",
    "calibrate",
    "odometry_bounds",
    "measurement_bounds",
    "GROUND_TRUTH_NOTE",
    "DEFAULT_QUANTILES",
]

GROUND_TRUTH_NOTE = (
    "this calibration READ GROUND TRUTH (RobotN_Groundtruth.dat of the calibration robots and "
    "Landmark_Groundtruth.dat); estimation reads only this file and the robot's odometry and "
    "measurements"
)
#: Leave-one-out choice (README): odometry, range, bearing quantiles.
DEFAULT_QUANTILES = {"odometry": 0.95, "range": 0.95, "bearing": 0.95}
MERGE_S = 0.05
MAX_STEP_S = 1.0
DELAYS = np.round(np.arange(0.0, 0.5001, 0.02), 2)
SLOPES = np.round(np.arange(0.0, 1.5001, 0.01), 2)


@dataclass
class Calibration:
    """The fitted bounds (module documentation). ``odometry`` maps "forward", "lateral",
    "turn" to ``{"a": ..., "b": ...}``; ``range`` is ``{"r0": ..., "r1": ...}``."""

    robots: list[int]
    delay_s: float
    merge_s: float
    max_step_s: float
    odometry: dict[str, dict[str, float]]
    range: dict[str, float]
    bearing_rad: float
    quantiles: dict[str, float]
    steps: int
    measurements: int
    note: str = GROUND_TRUTH_NOTE
    model: dict[str, str] = field(
        default_factory=lambda: {
            "forward": "a + b * |commanded step length| (m)",
            "lateral": "a + b * |commanded step length| (m)",
            "turn": "a + b * |commanded turn| (rad)",
            "range": "r0 + r1 * measured range (m)",
            "bearing": "constant (rad)",
            "delay": "commands act delay_s after their time stamps",
            "steps": "measurement times within merge_s form one step; gaps filled every max_step_s",
        }
    )

    def to_json(self, path: str | Path) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(asdict(self), indent=2) + "\n")

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Calibration:
        try:
            cal = cls(
                robots=[int(r) for r in d["robots"]],
                delay_s=float(d["delay_s"]),
                merge_s=float(d["merge_s"]),
                max_step_s=float(d["max_step_s"]),
                odometry={
                    k: {"a": float(d["odometry"][k]["a"]), "b": float(d["odometry"][k]["b"])}
                    for k in ("forward", "lateral", "turn")
                },
                range={"r0": float(d["range"]["r0"]), "r1": float(d["range"]["r1"])},
                bearing_rad=float(d["bearing_rad"]),
                quantiles={k: float(v) for k, v in d["quantiles"].items()},
                steps=int(d["steps"]),
                measurements=int(d["measurements"]),
            )
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"not a smest MRCLAM calibration: {e!r}") from None
        vals = [cal.delay_s, cal.bearing_rad, cal.range["r0"], cal.range["r1"]]
        vals += [v for o in cal.odometry.values() for v in o.values()]
        if not all(np.isfinite(v) and v >= 0 for v in vals) or cal.max_step_s <= 0:
            raise ValueError("calibration: bounds must be finite and non-negative")
        return cal

    @classmethod
    def from_json(cls, path: str | Path) -> Calibration:
        return cls.from_dict(json.loads(Path(path).read_text()))


def odometry_bounds(cal: Calibration, motion: np.ndarray) -> np.ndarray:
    """Per-step bounds (K, 3) of the commanded (forward, lateral, turn) ``motion`` (row 0, the
    start, gets zero bounds: the start pose is the frame)."""
    d = np.hypot(motion[:, 0], motion[:, 1])
    o = cal.odometry
    out = np.stack(
        [
            o["forward"]["a"] + o["forward"]["b"] * d,
            o["lateral"]["a"] + o["lateral"]["b"] * d,
            o["turn"]["a"] + o["turn"]["b"] * np.abs(motion[:, 2]),
        ],
        axis=1,
    )
    out[0] = 0.0
    return out


def measurement_bounds(cal: Calibration, ranges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Range and bearing bounds (N,), (N,) of measured ``ranges``."""
    eps_r = cal.range["r0"] + cal.range["r1"] * np.asarray(ranges)
    return eps_r, np.full(np.shape(ranges), cal.bearing_rad)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _least_mean_bound(err: np.ndarray, x: np.ndarray, q: float) -> tuple[float, float]:
    """(a, b) with ``a + b x`` covering the ``q`` share of ``err`` and the least mean bound."""
    best = None
    for b in SLOPES:
        a = float(np.quantile(np.maximum(0.0, err - b * x), q))
        mean = float(np.mean(a + b * x))
        if best is None or mean < best[0] - 1e-15:
            best = (mean, a, float(b))
    assert best is not None
    return best[1], best[2]


def _true_steps(robot: loader.Robot, times: np.ndarray) -> np.ndarray:
    """True body-frame motion per step (row 0 zero), as CommandPath.steps."""
    gt = robot.groundtruth
    th = np.interp(times, gt[:, 0], np.unwrap(gt[:, 3]))
    x = np.interp(times, gt[:, 0], gt[:, 1])
    y = np.interp(times, gt[:, 0], gt[:, 2])
    out = np.zeros((len(times), 3))
    dx, dy = np.diff(x), np.diff(y)
    c, s = np.cos(th[:-1]), np.sin(th[:-1])
    out[1:, 0] = c * dx + s * dy
    out[1:, 1] = -s * dx + c * dy
    out[1:, 2] = np.diff(th)
    return out


def _inputs(r: loader.Robot, landmarks: dict[int, np.ndarray]) -> Inputs:
    return Inputs(r.number, r.odometry, r.landmark_measurements(landmarks), 0, 0)


def calibrate(
    ds: loader.Dataset,
    robots: list[int],
    quantiles: dict[str, float] | None = None,
    merge: float = MERGE_S,
    max_step: float = MAX_STEP_S,
) -> Calibration:
    """Fit the bounds on the ground truth of ``robots`` (module documentation). READS GROUND
    TRUTH."""
    q = {**DEFAULT_QUANTILES, **(quantiles or {})}
    if not all(0.5 <= v <= 1.0 for v in q.values()):
        raise ValueError("quantiles must be in [0.5, 1]")
    use = [n for n in robots if n in ds.robots]
    if not use:
        raise ValueError(f"calibration: none of robots {robots} in the data")
    grids = {}
    for n in use:
        inp = _inputs(ds.robots[n], ds.landmarks)
        if inp.measurements.shape[0] < 2:
            continue
        st = build_steps(inp, 0.0, merge, max_step)
        grids[n] = (st, _true_steps(ds.robots[n], st.times))
    if not grids:
        raise ValueError("calibration: no robot with landmark measurements")
    # 1. delay
    rms = []
    for d in DELAYS:
        turn_err = [
            _wrap(CommandPath(ds.robots[n].odometry, d).steps(st.times)[1:, 2] - tr[1:, 2])
            for n, (st, tr) in grids.items()
        ]
        rms.append(float(np.sqrt(np.mean(np.concatenate(turn_err) ** 2))))
    delay = float(DELAYS[int(np.argmin(rms))])
    # 3. odometry
    cmd: list[np.ndarray] = []
    err: list[np.ndarray] = []
    r_all: list[np.ndarray] = []
    er_all: list[np.ndarray] = []
    eb_all: list[np.ndarray] = []
    for n, (st, tr) in grids.items():
        c = CommandPath(ds.robots[n].odometry, delay).steps(st.times)[1:]
        t = tr[1:]
        cmd.append(c)
        err.append(np.abs(np.column_stack([t[:, :2] - c[:, :2], _wrap(t[:, 2] - c[:, 2])])))
        # 4. measurements against the truth at their step times
        pose = ds.robots[n].pose_at(st.times[st.step])
        lm = np.array([ds.landmarks[int(s)] for s in st.subject]).reshape(-1, 2)
        v = lm - pose[:, :2]
        dist = np.hypot(v[:, 0], v[:, 1])
        r_all.append(st.range)
        er_all.append(np.abs(st.range - dist))
        eb_all.append(np.abs(_wrap(st.bearing - (np.arctan2(v[:, 1], v[:, 0]) - pose[:, 2]))))
    cm, e = np.concatenate(cmd), np.concatenate(err)
    length = np.hypot(cm[:, 0], cm[:, 1])
    odo = {}
    for i, (name, x) in enumerate(
        (("forward", length), ("lateral", length), ("turn", np.abs(cm[:, 2])))
    ):
        a, b = _least_mean_bound(e[:, i], x, q["odometry"])
        odo[name] = {"a": a, "b": b}
    rr, er, eb = np.concatenate(r_all), np.concatenate(er_all), np.concatenate(eb_all)
    r0, r1 = _least_mean_bound(er, rr, q["range"])
    return Calibration(
        robots=sorted(grids),
        delay_s=delay,
        merge_s=float(merge),
        max_step_s=float(max_step),
        odometry=odo,
        range={"r0": r0, "r1": r1},
        bearing_rad=float(np.quantile(eb, q["bearing"])),
        quantiles=q,
        steps=int(cm.shape[0]),
        measurements=int(rr.shape[0]),
    )


def describe(cal: Calibration) -> str:
    """A few lines for the command's output."""
    o = cal.odometry
    return (
        f"  {cal.note}\n"
        f"  robots {cal.robots}: {cal.steps} steps, {cal.measurements} measurements; "
        f"quantiles {cal.quantiles}\n"
        f"  delay {cal.delay_s:g} s; steps: merge {cal.merge_s:g} s, max {cal.max_step_s:g} s\n"
        f"  forward {o['forward']['a']:.4g} + {o['forward']['b']:g}|d| m, lateral "
        f"{o['lateral']['a']:.4g} + {o['lateral']['b']:g}|d| m, turn {o['turn']['a']:.4g} + "
        f"{o['turn']['b']:g}|w| rad\n"
        f"  range {cal.range['r0']:.4g} + {cal.range['r1']:.4g} r m, bearing "
        f"{cal.bearing_rad:.4g} rad"
    )
