"""The sub-commands ``smest mrclam calibrate | estimate | score`` and the blind one-shot form.

- ``calibrate --data DIR [--robots N ...] --out cal.json``: READS GROUND TRUTH
  (:mod:`smest.apps.mrclam.pose_calibration`).
- ``estimate --data DIR --robot N --calibration cal.json --out est.npz [--shape ...]``: never
  opens a ground-truth file (:mod:`smest.apps.mrclam.estimate`).
- ``score --data DIR --estimates est.npz [--json report.json] [--figure F.png]``: READS GROUND
  TRUTH (:mod:`smest.apps.mrclam.score`).
- ``--team`` forms of the three (the whole team, blind): :mod:`.team_command`.
- ``smest mrclam --data DIR --robot N`` (no sub-command, no ``--compass-deg``): the three in a
  row, calibrated on the other robots of the folder (leave-one-out); files in ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

import smest

from . import team_command
from .common import exit_on, load_dataset, print_table, write_report
from .estimate import FilterOptions, estimate, prepare, save
from .pose_calibration import DEFAULT_QUANTILES, Calibration, calibrate, describe
from .score import figure, score_file

__all__ = ["filter_args", "add_subcommands", "run_subcommand", "run_blind"]


#: The columns of the score table (:func:`.common.print_table`).
SCORE_COLUMNS = (
    ("position in", "position_inside", "%"),
    ("heading in", "heading_inside", "%"),
    ("landmarks in", "landmarks_inside", "%"),
    ("robot m2", "mean_robot_area_m2", ".4g"),
    ("landmark m2", "mean_landmark_area_m2", ".4g"),
    ("heading rad", "mean_heading_width_rad", ".4g"),
    ("outliers", "outliers", ""),
)


def filter_args(p: Any, common: bool = True) -> None:
    """Add the PoseSlam options to the parser or group ``p`` (``common``: also ``--shape`` and
    ``--steps``)."""
    d = FilterOptions()
    if common:
        p.add_argument("--shape", choices=["box", "parallelotope"], default=d.shape)
        p.add_argument("--steps", type=int, default=None, help="only the first K steps")
    p.add_argument("--q", type=float, default=d.q, help=f"q-relaxed share (default {d.q:g})")
    p.add_argument("--passes", type=int, default=d.passes, help="contraction passes per step")
    p.add_argument("--outlier-mode", choices=["strict", "reject"], default=d.outliers)
    p.add_argument("--no-recovery", action="store_true", help="fail instead of recovering")
    p.add_argument(
        "--pairs", action="store_true", help="heading from pairs of landmarks seen in a step"
    )
    p.add_argument(
        "--no-turn-windows",
        action="store_true",
        help="ignore the calibration's turn windows (bounds on the turn error over runs)",
    )
    p.add_argument("--recovery-inflation", type=float, default=d.recovery_inflation, help="metres")
    p.add_argument(
        "--recovery-heading-inflation",
        type=float,
        default=d.recovery_heading_inflation,
        help="radians",
    )


def options_of(args: argparse.Namespace) -> FilterOptions:
    if not 0.0 <= args.q < 1.0:
        raise SystemExit("smest mrclam: --q must be in [0, 1)")
    if args.passes < 1:
        raise SystemExit("smest mrclam: --passes must be at least 1")
    if args.steps is not None and args.steps < 1:
        raise SystemExit("smest mrclam: --steps must be at least 1")
    return FilterOptions(
        shape=args.shape,
        outliers=args.outlier_mode,
        q=args.q,
        passes=args.passes,
        recovery=not args.no_recovery,
        recovery_inflation=args.recovery_inflation,
        recovery_heading_inflation=args.recovery_heading_inflation,
        pairs=args.pairs,
        turn_windows=not args.no_turn_windows,
    )


def add_subcommands(p: argparse.ArgumentParser) -> None:
    """Add ``calibrate``, ``estimate`` and ``score`` under ``smest mrclam``."""
    sub = p.add_subparsers(dest="action", metavar="[calibrate|estimate|score]")
    c = sub.add_parser("calibrate", help="fit the bounds on ground truth (READS GROUND TRUTH)")
    c.add_argument("--data", type=Path, required=True)
    c.add_argument("--robots", type=int, nargs="+", default=None, help="default: all")
    c.add_argument("--out", type=Path, required=True, help="calibration JSON to write")
    for k, v in DEFAULT_QUANTILES.items():
        c.add_argument(f"--{k}-quantile", type=float, default=v, help=f"default {v:g}")
    c.add_argument("--team", action="store_true", help="every robot fitted on the others")
    sighting_arg(c)
    e = sub.add_parser("estimate", help="heading-state SM-SLAM on one robot, no ground truth")
    e.add_argument("--data", type=Path, required=True)
    e.add_argument("--robot", type=int, default=None, help="the robot (not with --team)")
    e.add_argument("--team", action="store_true", help="the whole team (TeamPoseSlam)")
    e.add_argument("--robots", type=int, nargs="+", default=None, help="--team: default all")
    e.add_argument("--calibration", type=Path, required=True)
    e.add_argument("--out", type=Path, required=True, help="estimates (.npz) to write")
    filter_args(e)
    s = sub.add_parser("score", help="score estimates, beside SE(2) EKF-SLAM (READS GROUND TRUTH)")
    s.add_argument("--data", type=Path, required=True)
    s.add_argument("--estimates", type=Path, required=True)
    s.add_argument("--json", type=Path, default=None, help="write the report here")
    s.add_argument("--figure", type=Path, default=None, help="figure path (default: beside npz)")
    s.add_argument("--no-plot", action="store_true")
    s.add_argument("--no-alone", action="store_true", help="team: skip each robot alone")


def sighting_arg(p: Any) -> None:
    """``--sighting-quantile`` (team calibration)."""
    p.add_argument(
        "--sighting-quantile",
        type=float,
        default=0.999,
        help="team: quantile of the robot-sighting bounds (default 0.999)",
    )


def quantiles_of(args: argparse.Namespace) -> dict[str, float]:
    """The ``--odometry/range/bearing-quantile`` values."""
    return {k: getattr(args, f"{k}_quantile") for k in DEFAULT_QUANTILES}


def _calibrate(args: argparse.Namespace) -> int:
    from smest.datasets import mrclam as loader

    if args.team:
        return team_command.calibrate_command(args, quantiles_of(args))
    with exit_on("smest mrclam calibrate", FileNotFoundError, ValueError):
        ds = loader.load(args.data, robots=args.robots)
        q = quantiles_of(args)
        cal = calibrate(ds, args.robots or sorted(ds.robots), q)
    cal.to_json(args.out)
    print("smest mrclam calibrate: READS GROUND TRUTH")
    print(describe(cal))
    print(f"calibration: {args.out}")
    return 0


def _estimate_into(data: Path, robot: int, cal: Calibration, opts: FilterOptions, out: Path, steps):
    with exit_on("smest mrclam estimate", FileNotFoundError, ValueError):
        x = prepare(data, robot, cal, steps)
    with exit_on("smest mrclam estimate", ValueError, ArithmeticError, smest.SmestError, name=True):
        res = estimate(x, cal, opts)
    save(out, res)
    k = len(res["t"])
    print(
        f"smest mrclam estimate: robot {robot}, {k} steps, {len(x.ids)} landmark measurements, "
        f"{opts.shape} heading-state SM-SLAM; no ground truth read, no compass"
    )
    print(
        f"  {float(res['seconds']):.3f} s ({1e6 * float(res['seconds']) / k:.0f} us/step); "
        f"outliers {int(res['outliers'])}, recoveries {int(res['recoveries'])}"
    )
    print(f"estimates: {out}")
    return res


def _estimate(args: argparse.Namespace) -> int:
    opts = options_of(args)
    if args.team:
        if args.robot is not None:
            raise SystemExit("smest mrclam estimate: --team estimates every robot; drop --robot")
        return team_command.estimate_command(args, opts)
    if args.robot is None:
        raise SystemExit("smest mrclam estimate: give --robot N (or --team)")
    with exit_on("smest mrclam estimate", OSError, ValueError):
        cal = Calibration.from_json(args.calibration)
    _estimate_into(args.data, args.robot, cal, opts, args.out, args.steps)
    return 0


def _print_report(rep: dict[str, Any]) -> None:
    ek = rep["ekf"]
    print(
        f"smest mrclam score: robot {rep['robot']}, {rep['steps']} steps, calibrated on "
        f"{rep['calibrated_on']}; READS GROUND TRUTH (the estimate did not)"
    )
    print_table(SCORE_COLUMNS, [("SM-SLAM", rep), ("EKF (99%)", ek)])
    print(
        f"  area ratio SM / EKF 99%: robot {rep['area_ratio_robot']:.3g}, landmarks "
        f"{rep['area_ratio_landmarks']:.3g}; recoveries {rep['recoveries']}"
    )


def _score(
    data: Path, estimates: Path, json_path: Path | None, fig: Path | None, plot: bool
) -> dict[str, Any]:
    with exit_on("smest mrclam score", FileNotFoundError, ValueError):
        rep, est, arrays = score_file(data, estimates)
    _print_report(rep)
    write_report(json_path, rep, indent=2)
    if plot:
        path = fig if fig is not None else estimates.with_suffix(".png")
        print(f"figure: {figure(est, arrays, rep, path)}")
    return rep


def run_subcommand(args: argparse.Namespace) -> int:
    """Dispatch ``args.action``."""
    if args.action == "calibrate":
        return _calibrate(args)
    if args.action == "estimate":
        return _estimate(args)
    with exit_on("smest mrclam score", OSError, ValueError):
        team = "team" in np.load(args.estimates, allow_pickle=False).files
    if team:
        return team_command.score_command(args)
    _score(args.data, args.estimates, args.json, args.figure, not args.no_plot)
    return 0


def run_blind(args: argparse.Namespace) -> int:
    """The one-shot form: calibrate on the other robots, estimate blind, score."""
    opts = options_of(args)
    ds = load_dataset(args.data)
    if args.robot not in ds.robots:
        raise SystemExit(f"smest mrclam: no robot {args.robot} in {args.data}")
    others = [n for n in ds.robots if n != args.robot]
    if not others:
        raise SystemExit("smest mrclam: calibration needs another robot in the folder")
    with exit_on("smest mrclam", ValueError):
        cal = calibrate(ds, others)
    out: Path = args.out
    cal_path = out / f"mrclam_robot{args.robot}_calibration.json"
    est_path = out / f"mrclam_robot{args.robot}_estimates.npz"
    cal.to_json(cal_path)
    print(f"smest mrclam calibrate (robots {cal.robots}): READS GROUND TRUTH -> {cal_path}")
    print(describe(cal))
    _estimate_into(args.data, args.robot, cal, opts, est_path, args.steps)
    _score(args.data, est_path, args.json, out / f"mrclam_robot{args.robot}.png", not args.no_plot)
    return 0
