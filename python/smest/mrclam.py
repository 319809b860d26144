"""``smest mrclam``: set-membership SLAM on a real robot of the UTIAS MRCLAM data.

Without ``--compass-deg``, and through the sub-commands ``calibrate | estimate | score``
(:mod:`smest.mrclam_cli`), the run is blind: heading-state SLAM with no compass and no ground
truth at run time (:mod:`smest.mrclam_estimate`). This module is the older compass mode
(``--compass-deg X``), kept as a comparison, and the ``--team`` entry point:
compass-mode set-membership SLAM beside EKF-SLAM on the same inputs.

What is real and what is not (stated in the output too):

- Real: the odometry commands, the range-and-bearing measurements, the ground truth (motion
  capture) used to score the estimates.
- Simulated: the compass. MRCLAM robots have none, so the heading is the ground-truth heading
  plus uniform noise within ``±--compass-deg`` (and the filters are told that bound).

Calibration (``calibrate``), documented because the bounds are not given by the data set:

1. Odometry: commands are integrated as piecewise-constant unicycle motions (exact arcs),
   delayed by 0.25 s (the commands take effect 0.2-0.3 s after their time stamps), over each
   SLAM step, in the body frame at the step's start. Against the ground-truth body-frame
   displacement, each axis i gets the bound ``eps_i = c + a_i dt + b_i |d|`` (c = 5 mm;
   ``dt`` the step's duration, ``d`` the odometry displacement): for every ``b_i`` on a grid
   (0 to 1 by 0.01) the smallest ``a_i`` that covers the ``--odo-quantile`` share of the
   steps (default 1.0, every step), and the pair with the least mean bound.
2. Range: ``eps_r = r0 + r1 * range`` with r0 = 5 cm and r1 the ``--quantile`` (default 0.99)
   quantile of ``(|error| - r0) / range``. Bearing: ``eps_b`` the same quantile of the bearing
   error, plus the compass bound (bearings are made absolute with the compass reading).
   Measurements beyond these bounds (by construction about 1 - quantile of them, and the
   gross outliers of the data) are what robust mode must catch.
3. The calibration uses the ground truth of the *other* robots of the data set by default
   (``--calibrate-on others``), so the scored robot's own ground truth only scores it;
   ``--calibrate-on self`` calibrates on the scored robot itself. Either way the bounds are
   fitted to ground truth of this data set and hold only as well as that fit generalises: it
   is a calibration, not a guarantee.

Frame: the SLAM frame is the robot's start (SPEC 5.3) with the compass's (world) axes; the
ground truth is compared through the known start pose (truth - start position).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._core import Parallelotope, Slam, world_displacements
from .baselines.ekf_slam import EkfSlam
from .cli import command
from .datasets import mrclam as loader

DELAY = 0.25
ODO_C = 0.005
RANGE_R0 = 0.05
REPORT_KEYS = (
    "robot_inside_share",
    "landmarks_inside_share",
    "outliers",
    "mean_robot_area_m2",
    "mean_landmark_area_m2",
    "us_per_step",
)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def integrate_commands(odo: np.ndarray, t0: float, t1: float, delay: float = DELAY):
    """Body-frame displacement (forward, left) and turn from ``t0`` to ``t1`` of the
    piecewise-constant commands ``odo`` (t, v, omega) taking effect ``delay`` s late."""
    t = odo[:, 0] + delay
    inner = t[(t > t0) & (t < t1)]
    edges = np.concatenate([[t0], inner, [t1]])
    idx = np.searchsorted(t, edges[:-1], side="right") - 1
    ok = idx >= 0
    j = np.clip(idx, 0, None)
    v = np.where(ok, odo[j, 1], 0.0)
    w = np.where(ok, odo[j, 2], 0.0)
    dt = np.diff(edges)
    th = np.concatenate([[0.0], np.cumsum(w * dt)])[:-1]
    half = w * dt / 2
    chord = v * dt * np.sinc(half / np.pi)
    d = np.array([np.sum(chord * np.cos(th + half)), np.sum(chord * np.sin(th + half))])
    return d, float(np.sum(w * dt))


def step_times(meas_t: np.ndarray, max_gap: float = 1.0) -> np.ndarray:
    """SLAM step times: every distinct measurement time, plus steps every ``max_gap`` s in
    longer gaps (so that the path is tracked between sightings)."""
    ts = np.unique(meas_t)
    out = [ts[:1]]
    for a, b in zip(ts[:-1], ts[1:], strict=True):
        if b - a > max_gap:
            out.append(np.arange(a + max_gap, b - 1e-9, max_gap))
        out.append(np.array([b]))
    return np.concatenate(out)


@dataclass
class Calibration:
    """Bounds fitted against ground truth (see the module documentation)."""

    delay_s: float
    odo_c_m: float
    odo_a_m_per_s: list[float]
    odo_b: list[float]
    range_r0_m: float
    range_r1: float
    bearing_rad: float
    quantile: float
    odo_quantile: float
    robots: list[int]
    steps: int
    measurements: int


def _odometry_errors(robot: loader.Robot, times: np.ndarray):
    d, err, dts = [], [], []
    poses = robot.pose_at(times)
    for k in range(len(times) - 1):
        dk, _ = integrate_commands(robot.odometry, times[k], times[k + 1])
        pa, pb = poses[k], poses[k + 1]
        c, s = np.cos(pa[2]), np.sin(pa[2])
        g = np.array([[c, s], [-s, c]]) @ (pb[:2] - pa[:2])
        d.append(np.hypot(*dk))
        err.append(np.abs(g - dk))
        dts.append(times[k + 1] - times[k])
    return np.array(d), np.array(err).reshape(-1, 2), np.array(dts)


def _measurement_errors(ds: loader.Dataset, robot: loader.Robot):
    lm = robot.landmark_measurements(ds.landmarks)
    p = robot.pose_at(lm[:, 0])
    pos = np.array([ds.landmarks[int(s)] for s in lm[:, 1]]).reshape(-1, 2)
    q = pos - p[:, :2]
    d = np.hypot(q[:, 0], q[:, 1])
    er = np.abs(lm[:, 2] - d)
    eb = np.abs(_wrap(lm[:, 3] - (np.arctan2(q[:, 1], q[:, 0]) - p[:, 2])))
    return lm[:, 2], er, eb


def calibrate(
    ds: loader.Dataset, robots: list[int], quantile: float = 0.99, odo_quantile: float = 1.0
) -> Calibration:
    """Fit the bounds on the ground truth of ``robots`` (module documentation, steps 1-2)."""
    d_all, e_all, dt_all, r_all, er_all, eb_all = [], [], [], [], [], []
    for n in robots:
        r = ds.robots[n]
        lm = r.landmark_measurements(ds.landmarks)
        if lm.shape[0] < 2:
            continue
        d, e, dt = _odometry_errors(r, step_times(lm[:, 0]))
        d_all.append(d)
        e_all.append(e)
        dt_all.append(dt)
        rr, er, eb = _measurement_errors(ds, r)
        r_all.append(rr)
        er_all.append(er)
        eb_all.append(eb)
    if not d_all:
        raise ValueError("calibration: no robot with measurements")
    d, e, dt = np.concatenate(d_all), np.concatenate(e_all), np.concatenate(dt_all)
    dt = np.maximum(dt, 1e-3)
    a_fit, b_fit = [], []
    for i in range(2):
        best = None
        for b in np.linspace(0.0, 1.0, 101):
            need = np.maximum(0.0, e[:, i] - ODO_C - b * d) / dt
            a = float(np.quantile(need, odo_quantile))
            mean = float(np.mean(ODO_C + a * dt + b * d))
            if best is None or mean < best[0]:
                best = (mean, a, float(b))
        assert best is not None
        a_fit.append(best[1])
        b_fit.append(best[2])
    rr, er, eb = np.concatenate(r_all), np.concatenate(er_all), np.concatenate(eb_all)
    r1 = float(np.quantile(np.maximum(0.0, er - RANGE_R0) / np.maximum(rr, 1e-3), quantile))
    return Calibration(
        delay_s=DELAY,
        odo_c_m=ODO_C,
        odo_a_m_per_s=a_fit,
        odo_b=b_fit,
        range_r0_m=RANGE_R0,
        range_r1=r1,
        bearing_rad=float(np.quantile(eb, quantile)),
        quantile=quantile,
        odo_quantile=odo_quantile,
        robots=list(robots),
        steps=int(d.shape[0]),
        measurements=int(rr.shape[0]),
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
    heading = poses[:, 2] + rng.uniform(-1.0, 1.0, size=len(times)) * compass * (1 - 1e-9)
    body = np.zeros((len(times), 2))
    dts = np.zeros(len(times))
    for k in range(1, len(times)):
        body[k], _ = integrate_commands(r.odometry, times[k - 1], times[k])
        dts[k] = times[k] - times[k - 1]
    dist = np.hypot(body[:, 0], body[:, 1])
    eps_body = np.stack(
        [cal.odo_c_m + np.array(cal.odo_a_m_per_s)[i] * dts + cal.odo_b[i] * dist for i in (0, 1)],
        axis=1,
    )
    eps_body[0] = 0.0  # step 0: no motion (the start)
    start_heading = np.concatenate([heading[:1], heading[:-1]])
    u, gens = world_displacements(body, eps_body, start_heading, compass)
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
    trace = slam.run(
        log.u,
        None,
        log.steps,
        log.ids,
        log.ranges,
        log.bearings,
        log.eps_range,
        log.eps_bearing,
        generators=log.generators,
    )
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
    out = ekf.run(
        log.u,
        covs,
        log.steps,
        log.ids,
        log.ranges,
        log.bearings,
        log.eps_range,
        log.eps_bearing,
    )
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


def _register(p: argparse.ArgumentParser) -> None:
    from .mrclam_cli import add_subcommands, filter_args

    p.add_argument("--data", type=Path, default=None, help="the MRCLAM folder (never copied)")
    p.add_argument("--robot", type=int, default=None, help="robot number (1-5); not with --team")
    p.add_argument(
        "--team",
        action="store_true",
        help="all robots: the team filter (robot sightings too) vs each robot alone "
        "(python/smest/mrclam_team.py documents the design and the report keys)",
    )
    p.add_argument("--json", type=Path, default=None, help="write the report here (JSON)")
    p.add_argument("--steps", type=int, default=None, help="only the first K steps")
    p.add_argument("--out", type=Path, default=Path("out"), help="figure folder (default out/)")
    p.add_argument("--shape", choices=["box", "parallelotope"], default="box")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated compass noise")
    p.add_argument(
        "--compass-deg",
        type=float,
        default=None,
        help="compass mode: simulated compass of this bound (deg; --team: default 2); without "
        "it the one-shot form is blind (calibrate on the other robots, estimate, score)",
    )
    p.add_argument("--quantile", type=float, default=0.99, help="measurement-bound quantile")
    p.add_argument("--odo-quantile", type=float, default=1.0, help="odometry-bound quantile")
    p.add_argument("--calibrate-on", choices=["others", "self"], default="others")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")
    from .mrclam_team import add_arguments

    add_arguments(p)
    g = p.add_argument_group("blind one-shot form (no --compass-deg)")
    filter_args(g, common=False)  # type: ignore[arg-type]
    add_subcommands(p)


def _fmt(r: dict[str, Any]) -> list[str]:
    return [
        f"{100 * r['robot_inside_share']:.1f} %",
        f"{100 * r['landmarks_inside_share']:.1f} %",
        f"{r['outliers']}",
        f"{r['mean_robot_area_m2']:.4g}",
        f"{r['mean_landmark_area_m2']:.4g}",
        f"{r['us_per_step']:.1f}",
    ]


@command(
    "mrclam",
    "SM-SLAM on a real MRCLAM robot: calibrate | estimate (blind, no compass) | score "
    "sub-commands, the blind one-shot form --robot N, compass mode --compass-deg, "
    "--team: all robots in the team filter vs each alone (compass mode).",
    _register,
)
def run_mrclam(args: argparse.Namespace) -> int:
    from .mrclam_cli import run_blind, run_subcommand

    if args.action is not None:
        return run_subcommand(args)
    if args.data is None:
        raise SystemExit("smest mrclam: --data DIR is required")
    if args.team:
        if args.compass_deg is None:
            args.compass_deg = 2.0
        if args.robot is not None:
            raise SystemExit("smest mrclam: --team runs every robot; drop --robot")
        from .mrclam_team import run_team_command

        return run_team_command(args)
    if args.robot is None:
        raise SystemExit("smest mrclam: give --robot N (or --team)")
    if args.steps is not None and args.steps < 1:
        raise SystemExit("smest mrclam: --steps must be at least 1")
    if args.compass_deg is None:
        return run_blind(args)
    if not 0.5 <= args.quantile <= 1.0 or not 0.5 <= args.odo_quantile <= 1.0:
        raise SystemExit("smest mrclam: quantiles must be in [0.5, 1]")
    try:
        ds = loader.load(args.data)
    except (FileNotFoundError, ValueError) as e:
        raise SystemExit(f"smest mrclam: {e}") from None
    if args.robot not in ds.robots:
        raise SystemExit(f"smest mrclam: no robot {args.robot} in {args.data}")
    others = [n for n in ds.robots if n != args.robot]
    cal_robots = others if args.calibrate_on == "others" and others else [args.robot]
    cal = calibrate(ds, cal_robots, args.quantile, args.odo_quantile)
    compass = float(np.deg2rad(args.compass_deg))
    rng = np.random.default_rng(args.seed)
    log = build_log(ds, args.robot, cal, steps=args.steps, compass=compass, rng=rng)
    sm, slam, trace = run_slam(log, args.shape)
    ek, _, ekf_out = run_ekf(log)
    print(
        f"smest mrclam: robot {args.robot}, {len(log.times)} steps, "
        f"{len(log.ids)} landmark measurements, {args.shape} SM-SLAM (robust) vs EKF-SLAM"
    )
    print(
        f"  heading: SIMULATED compass = ground-truth heading + uniform noise within "
        f"±{args.compass_deg:g} deg (MRCLAM robots have no compass)"
    )
    print(
        f"  bounds calibrated on the ground truth of robot(s) {cal.robots}: odometry "
        f"eps_i = {cal.odo_c_m:g} + a_i dt + b_i |d| with a = "
        f"{np.round(cal.odo_a_m_per_s, 4).tolist()} m/s, b = {cal.odo_b}; range "
        f"{cal.range_r0_m:g} + {cal.range_r1:.3f} r; bearing {cal.bearing_rad:.4f} rad "
        f"(+ compass); quantile {cal.quantile:g}, odometry quantile {cal.odo_quantile:g}"
    )
    names = ["robot inside", "landmarks inside", "outliers", "robot area m2", "lm area m2"]
    names.append("us/step")
    rows = [("SM-SLAM", _fmt(sm)), ("EKF (99%)", _fmt(ek))]
    widths = [max(len(n), *(len(r[1][i]) for r in rows)) for i, n in enumerate(names)]

    def line(label: str, cells: list[str]) -> str:
        padded = (c.rjust(w) for c, w in zip(cells, widths, strict=True))
        return f"  {label:>10} | " + " | ".join(padded)

    print(line("", names))
    for label, vals in rows:
        print(line(label, vals))
    print("  (EKF: truth inside the 99% ellipse; areas of 99% ellipses; outliers = gated at 99.9%)")
    report = {**sm, "ekf": ek}
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2) + "\n")
        print(f"report: {args.json}")
    if not args.no_plot:
        import matplotlib.pyplot as plt

        from .plot.slam import map_figure

        args.out.mkdir(parents=True, exist_ok=True)
        fig = map_figure(
            slam.landmarks,
            log.landmarks,
            log.path,
            trace,
            title=f"MRCLAM robot {args.robot}: {args.shape} SM-SLAM (simulated compass)",
            ekf_path=ekf_out["center"],
        )
        path = args.out / f"mrclam_robot{args.robot}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        print(f"figure: {path}")
    _ = asdict(cal)
    return 0
