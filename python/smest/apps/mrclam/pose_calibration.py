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
3. Command scale: the true motion is a fixed fraction of the commanded one (measured on MRCLAM-6:
   the robots turn about 8% less than commanded, true / commanded turn 0.92 by least squares).
   ``scale["forward"]`` and ``scale["turn"]`` are the least-squares factors (true ~ scale x
   commanded, over the steps that move or turn); the commands (v, omega) are multiplied by them
   before integration, here and in ``estimate`` (:func:`scaled_commands`).
   Odometry: per step, the scaled commanded body-frame motion (forward f, lateral l, turn w)
   against the true one (the truth's displacement rotated into the truth's heading at the step's
   start, and its heading change). Bounds ``eps_f = a_f + b_f |d|``, ``eps_l = a_l + b_l |d|``
   (|d| the commanded step length), ``eps_w = a_w + b_w |w|``, fitted on runs of ``window``
   consecutive steps (default 16, about 8 s): for every b on a grid (0 to 1.5 by 0.01) the
   smallest a such that the summed bound of a run covers the absolute summed error of the run
   for the ``odometry_quantile`` share of the runs, and the (a, b) pair with the least mean
   bound. The filter adds the bounds step after step, so what must hold is the summed bound over
   the steps between corrections; per step (``window = 1``) the fit would also cover the
   step-to-step jitter of the timing and of the motion capture, which cancels over a run
   (measured: the turn bound per step at the 95% quantile is 0.016 rad fitted per step, 0.005
   rad fitted on runs of 16 steps). A rate model ``a dt + b |w|`` was measured and not kept:
   its bound on the short steps (0.2 s) is too small for the timing jitter, and the truth
   left the heading interval at the first step of robots 3 and 5.
4. Range, two-sided because the errors are skewed (measured ranges are more often too short):
   the error ``e = r - d`` (r measured, d true) lies in ``[-(a_lo + b_lo r), a_hi + b_hi r]``,
   each side fitted as in 3 at the ``(1 + range_quantile) / 2`` quantile of its side (so that
   the interval covers the ``range_quantile`` share); the filter gets the interval's centre
   ``r - (a_hi + b_hi r - a_lo - b_lo r) / 2`` and half-width as range and bound.
5. Bearing: the ``bearing_quantile`` quantile of the wrapped bearing error.
6. Turn windows (:mod:`.turn_windows`): bounds on the turn error summed over runs of 32 to
   1024 steps, at the odometry quantile, each times a leave-one-out safety factor (needs 3
   calibration robots or more); ``estimate`` gives them to :class:`smest.PoseSlam`
   (``turn_windows``).

Measurement errors are taken against the truth *at the step time* the measurement is assigned
to, as the filter uses them.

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

from .bound_fit import least_mean_cover, least_mean_side_bound
from .pose_inputs import CommandPath, build_steps
from .turn_windows import fit_turn_windows

__all__ = [
    "Calibration",
    "calibrate",
    "odometry_bounds",
    "scaled_commands",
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
DEFAULT_QUANTILES = {"odometry": 0.99, "range": 0.99, "bearing": 0.99}
MERGE_S = 0.05
MAX_STEP_S = 1.0
#: Odometry bounds are fitted on runs of this many steps (see the module documentation).
WINDOW = 16
DELAYS = np.round(np.arange(0.0, 0.5001, 0.02), 2)
RANGE_KEYS = ("lower_a", "lower_b", "upper_a", "upper_b")


@dataclass
class Calibration:
    """The fitted bounds (module documentation). ``odometry`` maps "forward", "lateral",
    "turn" to ``{"a": ..., "b": ...}``; ``range`` has ``lower_a, lower_b, upper_a, upper_b``
    (measured minus true range in ``[-(lower_a + lower_b r), upper_a + upper_b r]``)."""

    robots: list[int]
    delay_s: float
    merge_s: float
    max_step_s: float
    window_steps: int
    odometry: dict[str, dict[str, float]]
    range: dict[str, float]
    bearing_rad: float
    quantiles: dict[str, float]
    steps: int
    measurements: int
    scale: dict[str, float] = field(default_factory=lambda: {"forward": 1.0, "turn": 1.0})
    turn_windows: list[list[float]] = field(default_factory=list)
    turn_window_safety: list[float] = field(default_factory=list)
    note: str = GROUND_TRUTH_NOTE
    model: dict[str, str] = field(
        default_factory=lambda: {
            "forward": "a + b * |commanded step length| (m)",
            "lateral": "a + b * |commanded step length| (m)",
            "turn": "a + b * |commanded turn| (rad)",
            "scale": "commands (v, omega) multiplied by scale forward / turn before integration",
            "odometry_fit": "summed over window_steps consecutive steps, the bounds cover the "
            "summed error at the odometry quantile",
            "range": "measured - true in [-(lower_a + lower_b r), upper_a + upper_b r] (m)",
            "bearing": "constant (rad)",
            "turn_windows": "rows [W, a, b]: over any W consecutive steps |summed turn error| "
            "<= W a + b |summed commanded turn| (rad), safety factor included",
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
                window_steps=int(d["window_steps"]),
                odometry={
                    k: {"a": float(d["odometry"][k]["a"]), "b": float(d["odometry"][k]["b"])}
                    for k in ("forward", "lateral", "turn")
                },
                range={k: float(d["range"][k]) for k in RANGE_KEYS},
                bearing_rad=float(d["bearing_rad"]),
                quantiles={k: float(v) for k, v in d["quantiles"].items()},
                steps=int(d["steps"]),
                measurements=int(d["measurements"]),
                scale={k: float(d["scale"][k]) for k in ("forward", "turn")},
                turn_windows=[[float(v) for v in r] for r in d.get("turn_windows", [])],
                turn_window_safety=[float(v) for v in d.get("turn_window_safety", [])],
            )
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"not a smest MRCLAM calibration: {e!r}") from None
        vals = [cal.delay_s, cal.bearing_rad, cal.range["lower_b"], cal.range["upper_b"]]
        vals += [v for o in cal.odometry.values() for v in o.values()]
        vals += list(cal.scale.values())
        vals += [v for r in cal.turn_windows for v in r] + cal.turn_window_safety
        if any(len(r) != 3 or r[0] < 1 or r[0] != int(r[0]) for r in cal.turn_windows):
            raise ValueError("calibration: turn_windows rows must be [steps >= 1, a, b]")
        if not all(np.isfinite(v) and v >= 0 for v in vals) or cal.max_step_s <= 0:
            raise ValueError("calibration: bounds must be finite and non-negative")
        if not all(np.isfinite(v) for v in cal.range.values()) or cal.window_steps < 1:
            raise ValueError("calibration: range bounds must be finite, window_steps >= 1")
        return cal

    @classmethod
    def from_json(cls, path: str | Path) -> Calibration:
        return cls.from_dict(json.loads(Path(path).read_text()))


def scaled_commands(cal: Calibration, odometry: np.ndarray) -> np.ndarray:
    """The odometry log ``(t, v, omega)`` with v and omega multiplied by the calibrated scales."""
    out = np.array(odometry, dtype=np.float64, copy=True)
    out[:, 1] *= cal.scale["forward"]
    out[:, 2] *= cal.scale["turn"]
    return out


def odometry_bounds(cal: Calibration, motion: np.ndarray) -> np.ndarray:
    """Per-step bounds (K, 3) of the commanded (forward, lateral, turn) ``motion`` (scaled
    commands; row 0, the start, gets zero bounds: the start pose is the frame)."""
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


def measurement_bounds(
    cal: Calibration, ranges: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The filter's range (the centre of the calibrated interval of the true range), its bound
    and the bearing bound, (N,) each, of measured ``ranges``."""
    r = np.asarray(ranges, dtype=np.float64)
    g = cal.range
    lo = r - (g["upper_a"] + g["upper_b"] * r)  # smallest true range
    hi = r + (g["lower_a"] + g["lower_b"] * r)  # largest true range
    hi = np.maximum(hi, lo)
    return 0.5 * (lo + hi), 0.5 * (hi - lo), np.full(r.shape, cal.bearing_rad)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _least_mean_window_bound(
    err: list[np.ndarray], x: list[np.ndarray], q: float, window: int
) -> tuple[float, float]:
    """(a, b) such that over every run of ``window`` consecutive steps of one log, the summed
    bound ``sum(a + b x)`` covers ``|sum(err)|`` for the ``q`` share of the runs, with the least
    mean bound (``err`` signed per step; for ``window = 1`` the plain per-step fit)."""
    ones = np.ones(window)
    runs = [
        (np.abs(np.convolve(e, ones, "valid")), np.convolve(v, ones, "valid"))
        for e, v in zip(err, x, strict=True)
        if len(e) >= window
    ]
    if not runs:
        raise ValueError(f"calibration: no log has {window} steps")
    se = np.concatenate([r[0] for r in runs])
    sx = np.concatenate([r[1] for r in runs])
    return least_mean_cover(se, sx, q, float(np.mean(np.concatenate(x))), window)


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
    window: int = WINDOW,
) -> Calibration:
    """Fit the bounds on the ground truth of ``robots`` (module documentation). READS GROUND
    TRUTH."""
    q = {**DEFAULT_QUANTILES, **(quantiles or {})}
    if not all(0.5 <= v <= 1.0 for v in q.values()):
        raise ValueError("quantiles must be in [0.5, 1]")
    if window < 1:
        raise ValueError("window must be at least 1")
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
    # 3. command scale, then odometry
    c_all = np.concatenate(
        [
            CommandPath(ds.robots[n].odometry, delay).steps(st.times)[1:]
            for n, (st, _) in grids.items()
        ]
    )
    t_all = np.concatenate([tr[1:] for _, tr in grids.values()])
    sc: dict[str, float] = {}
    for name, col, floor in (("forward", 0, 1e-3), ("turn", 2, 0.02)):
        m = np.abs(c_all[:, col]) > floor
        den = float(np.sum(c_all[m, col] ** 2))
        k = float(np.sum(t_all[m, col] * c_all[m, col]) / den) if den > 0 else 1.0
        sc[name] = k if np.isfinite(k) and k > 0 else 1.0
    cmd: list[np.ndarray] = []
    err: list[np.ndarray] = []
    r_all: list[np.ndarray] = []
    er_all: list[np.ndarray] = []
    eb_all: list[np.ndarray] = []
    for n, (st, tr) in grids.items():
        scaled = ds.robots[n].odometry.copy()
        scaled[:, 1] *= sc["forward"]
        scaled[:, 2] *= sc["turn"]
        c = CommandPath(scaled, delay).steps(st.times)[1:]
        t = tr[1:]
        cmd.append(c)
        err.append(np.column_stack([t[:, :2] - c[:, :2], _wrap(t[:, 2] - c[:, 2])]))
        # 4. measurements against the truth at their step times
        pose = ds.robots[n].pose_at(st.times[st.step])
        lm = np.array([ds.landmarks[int(s)] for s in st.subject]).reshape(-1, 2)
        v = lm - pose[:, :2]
        dist = np.hypot(v[:, 0], v[:, 1])
        r_all.append(st.range)
        er_all.append(st.range - dist)
        eb_all.append(np.abs(_wrap(st.bearing - (np.arctan2(v[:, 1], v[:, 0]) - pose[:, 2]))))
    odo = {}
    for i, name in enumerate(("forward", "lateral", "turn")):
        xs = [np.hypot(c[:, 0], c[:, 1]) if i < 2 else np.abs(c[:, 2]) for c in cmd]
        a, b = _least_mean_window_bound([e[:, i] for e in err], xs, q["odometry"], window)
        odo[name] = {"a": a, "b": b}
    windows, safety = fit_turn_windows(
        [e[:, 2] for e in err], [c[:, 2] for c in cmd], q["odometry"]
    )
    rr, er, eb = np.concatenate(r_all), np.concatenate(er_all), np.concatenate(eb_all)
    side = (1.0 + q["range"]) / 2.0
    upper_a, upper_b = least_mean_side_bound(er, rr, side)
    lower_a, lower_b = least_mean_side_bound(-er, rr, side)
    return Calibration(
        robots=sorted(grids),
        delay_s=delay,
        merge_s=float(merge),
        max_step_s=float(max_step),
        window_steps=int(window),
        odometry=odo,
        range={"lower_a": lower_a, "lower_b": lower_b, "upper_a": upper_a, "upper_b": upper_b},
        bearing_rad=float(np.quantile(eb, q["bearing"])),
        quantiles=q,
        steps=int(sum(len(c) for c in cmd)),
        measurements=int(rr.shape[0]),
        scale=sc,
        turn_windows=windows,
        turn_window_safety=safety,
    )


def describe(cal: Calibration) -> str:
    """A few lines for the command's output."""
    o, g = cal.odometry, cal.range
    return (
        f"  {cal.note}\n"
        f"  robots {cal.robots}: {cal.steps} steps, {cal.measurements} measurements; "
        f"quantiles {cal.quantiles}\n"
        f"  delay {cal.delay_s:g} s; steps: merge {cal.merge_s:g} s, max {cal.max_step_s:g} s; "
        f"odometry fitted on runs of {cal.window_steps} steps\n"
        f"  commands scaled by {cal.scale['forward']:.4g} (forward), {cal.scale['turn']:.4g} "
        f"(turn)\n"
        f"  forward {o['forward']['a']:.4g} + {o['forward']['b']:g}|d| m, lateral "
        f"{o['lateral']['a']:.4g} + {o['lateral']['b']:g}|d| m, turn {o['turn']['a']:.4g} + "
        f"{o['turn']['b']:g}|w| rad\n"
        f"  range: measured - true in [-({g['lower_a']:.4g} + {g['lower_b']:g} r), "
        f"{g['upper_a']:.4g} + {g['upper_b']:g} r] m, bearing "
        f"{cal.bearing_rad:.4g} rad\n"
        f"  turn windows: "
        + (
            ", ".join(
                f"{int(r[0])} steps {r[0] * r[1]:.3g} + {r[2]:.3g}|S| rad (safety {f:.2f})"
                for r, f in zip(cal.turn_windows, cal.turn_window_safety, strict=True)
            )
            or "none"
        )
    )
