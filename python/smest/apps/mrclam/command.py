"""``smest mrclam``: the command (arguments, checks, printed table, JSON report, figure).

- ``smest mrclam calibrate | estimate | score``: the blind heading-state SLAM pipeline
  (:mod:`.subcommands`).
- ``smest mrclam --robot N``: blind one-shot form (calibrate on the other robots, estimate,
  score; :func:`.subcommands.run_blind`); with ``--compass-deg X`` the compass mode of
  :mod:`.single` instead.
- ``smest mrclam --team``: the blind team (calibrate leave-one-out, estimate with
  ``TeamPoseSlam``, score; :func:`.team_command.run_team`); with ``--compass-deg X`` the
  former compass mode of :mod:`.team` instead (SIMULATED compass, known starts)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from smest import EmptySetError, NumericalOverflowError

from . import subcommands, team_command
from .calibration import calibrate
from .common import check_arguments, load_dataset, print_table, save_figure, write_report
from .pose_calibration import DEFAULT_QUANTILES
from .single import build_log, run_ekf, run_slam
from .subcommands import add_subcommands, filter_args, run_blind, run_subcommand, sighting_arg
from .team import compare, run_alone, run_team
from .team_log import build_team_log

#: The columns of the compass-mode table (:func:`.common.print_table`).
SINGLE_COLUMNS = (
    ("robot inside", "robot_inside_share", "%"),
    ("landmarks inside", "landmarks_inside_share", "%"),
    ("outliers", "outliers", ""),
    ("robot area m2", "mean_robot_area_m2", ".4g"),
    ("lm area m2", "mean_landmark_area_m2", ".4g"),
    ("us/step", "us_per_step", ".1f"),
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``smest mrclam`` (the one-shot forms, the ``--team`` group, the blind
    filter options) and its sub-commands."""
    p.add_argument("--data", type=Path, default=None, help="the MRCLAM folder (never copied)")
    p.add_argument("--robot", type=int, default=None, help="robot number (1-5); not with --team")
    p.add_argument(
        "--team",
        action="store_true",
        help="all robots, blind: TeamPoseSlam (robot sightings too) vs each robot alone "
        "(python/smest/apps/mrclam/team_blind.py documents the design); with --compass-deg the "
        "compass team mode (team.py)",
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
        help="compass mode: simulated compass of this bound in deg; without it --robot N and "
        "--team are blind (calibrate on the other robots, estimate, score)",
    )
    p.add_argument("--quantile", type=float, default=0.99, help="measurement-bound quantile")
    p.add_argument("--odo-quantile", type=float, default=1.0, help="odometry-bound quantile")
    p.add_argument("--calibrate-on", choices=["others", "self"], default="others")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")
    g = p.add_argument_group("team mode (--team)")
    g.add_argument(
        "--period", type=float, default=0.25, help="common step grid period in s (default 0.25)"
    )
    g.add_argument(
        "--init",
        choices=["starts", "links"],
        default="starts",
        help="starts: every robot starts at its known start (robot 1's start is the origin); "
        "links: only robot 1 known, the others once a measurement links them",
    )
    g.add_argument(
        "--series-every", type=int, default=1, help="write every K-th step to the JSON series"
    )
    blind = p.add_argument_group("blind forms (--robot N or --team without --compass-deg)")
    filter_args(blind, common=False)
    sighting_arg(blind)
    add_subcommands(p)


def run(args: argparse.Namespace) -> int:
    """``smest mrclam``: a sub-command, one robot (``--robot N``) or the whole team
    (``--team``)."""
    if args.action is not None:
        return run_subcommand(args)
    if args.data is None:
        raise SystemExit("smest mrclam: --data DIR is required")
    if args.team:
        if args.robot is not None:
            raise SystemExit("smest mrclam: --team runs every robot; drop --robot")
        if args.compass_deg is None:
            check_arguments(args)
            return team_command.run_team(args, subcommands.options_of(args), DEFAULT_QUANTILES)
        return run_team_command(args)
    if args.robot is None:
        raise SystemExit("smest mrclam: give --robot N (or --team)")
    if args.compass_deg is None:
        check_arguments(args)
        return run_blind(args)
    return run_single_command(args)


def run_single_command(args: argparse.Namespace) -> int:
    """``smest mrclam --robot N``: SM-SLAM and EKF-SLAM on robot N, bounds calibrated on the
    other robots (``--calibrate-on others``) or on robot N itself."""
    check_arguments(args)
    ds = load_dataset(args.data)
    if args.robot not in ds.robots:
        raise SystemExit(f"smest mrclam: no robot {args.robot} in {args.data}")
    others = [n for n in ds.robots if n != args.robot]
    cal_robots = others if args.calibrate_on == "others" and others else [args.robot]
    cal = calibrate(ds, cal_robots, args.quantile, args.odo_quantile)
    compass = float(np.deg2rad(args.compass_deg))
    rng = np.random.default_rng(args.seed)
    log = build_log(ds, args.robot, cal, steps=args.steps, compass=compass, rng=rng)
    try:
        sm, slam, trace = run_slam(log, args.shape)
    except (EmptySetError, NumericalOverflowError) as e:
        raise SystemExit(
            f"smest mrclam: robot {args.robot}, {args.shape} SM-SLAM stopped: {e} "
            "(the data contradict the calibrated bounds; try a higher --quantile)"
        ) from None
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
    print_table(SINGLE_COLUMNS, [("SM-SLAM", sm), ("EKF (99%)", ek)])
    print("  (EKF: truth inside the 99% ellipse; areas of 99% ellipses; outliers = gated at 99.9%)")
    write_report(args.json, {**sm, "ekf": ek}, indent=2)
    if not args.no_plot:
        from smest.plot.slam import map_figure

        fig = map_figure(
            slam.landmarks,
            log.landmarks,
            log.path,
            trace,
            title=f"MRCLAM robot {args.robot}: {args.shape} SM-SLAM (simulated compass)",
            ekf_path=ekf_out["center"],
        )
        save_figure(fig, args.out, f"mrclam_robot{args.robot}.png")
    return 0


def run_team_command(args: argparse.Namespace) -> int:
    """``smest mrclam --team``: the team filter vs each robot alone (:mod:`.team`)."""
    check_arguments(args)
    if not (np.isfinite(args.period) and args.period > 0):
        raise SystemExit("smest mrclam: --period must be positive")
    if args.series_every < 1:
        raise SystemExit("smest mrclam: --series-every must be at least 1")
    if args.shape != "box":
        raise SystemExit("smest mrclam: --team uses boxes (the team filter has no parallelotopes)")
    ds = load_dataset(args.data)
    if len(ds.robots) < 2:
        raise SystemExit("smest mrclam: --team needs at least two robots in the data")
    compass = float(np.deg2rad(args.compass_deg))
    rng = np.random.default_rng(args.seed)
    try:
        log = build_team_log(
            ds,
            period=args.period,
            steps=args.steps,
            compass=compass,
            quantile=args.quantile,
            odo_quantile=args.odo_quantile,
            rng=rng,
        )
    except ValueError as e:
        raise SystemExit(f"smest mrclam --team: {e}") from None
    team = run_team(log, args.init)
    alone = [run_alone(log, i) for i in range(len(log.numbers))]
    rep = compare(log, team, alone, args.series_every)
    rep["init"] = args.init
    rep["compass_deg"] = float(args.compass_deg)
    print(
        f"smest mrclam --team: robots {log.numbers}, {rep['steps']} steps of {args.period:g} s, "
        f"{rep['landmark_measurements']} landmark measurements, {rep['robot_sightings']} robot "
        "sightings; team filter (boxes, robust) vs each robot alone (box SM-SLAM, robust)"
    )
    print(
        f"  heading: SIMULATED compass = ground-truth heading + uniform noise within "
        f"±{args.compass_deg:g} deg (MRCLAM robots have no compass)"
    )
    print(
        "  bounds: each robot's calibrated on the ground truth of the other robots; "
        f"measurements snapped to the grid with widened bounds; frame: robot {log.numbers[0]}'s "
        + (
            "start, every robot starting at its KNOWN start position (ground truth)"
            if args.init == "starts"
            else "start, the other robots unknown until linked by measurements"
        )
    )
    print("  robot | inside: team | alone | mean robot m2: team | alone | lm inside alone | outl.")
    for num in log.numbers:
        t, a = rep["team"], rep["alone"][str(num)]
        print(
            f"  {num:>5} | {_share(t['robot_inside_share'][str(num)]):>12} | "
            f"{_share(a['robot_inside_share']):>5} | "
            f"{_num(t['robot_mean_area_m2'][str(num)]):>19} | "
            f"{_num(a['mean_robot_uncertainty_m2']):>5} | "
            f"{_share(a['landmarks_inside_share']):>15} | "
            f"{a['outliers']:>5}"
        )
    t = rep["team"]
    print(
        f"  team: landmarks inside {_share(t['landmarks_inside_share'])} of "
        f"{t['landmarks_bounded']} bounded, {t['outliers']} outliers {t['outliers_by_stage']}, "
        f"{t['us_per_step']:.1f} us/step (alone: "
        + ", ".join(f"{rep['alone'][str(x)]['us_per_step']:.1f}" for x in log.numbers)
        + " us/step)"
    )
    print(
        f"  team vs alone: robot uncertainty {_pct(rep['robot_uncertainty_reduction_pct'])} "
        f"lower (mean over steps); final landmark uncertainty "
        f"{_pct(rep['landmark_uncertainty_reduction_pct'])} lower than the average robot alone, "
        f"{_pct(rep['landmark_uncertainty_reduction_vs_best_pct'])} than the best "
        f"({rep['landmarks_compared']} landmarks); robot sightings within the bounds: "
        f"{_share(rep['robot_sighting_within_bounds_share'])}"
    )
    write_report(args.json, rep, indent=1)
    if not args.no_plot:
        from .plot import team_figure

        save_figure(team_figure(log, team, alone, rep), args.out, "mrclam_team.png")
    return 0


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{x:.1f} %"


def _share(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.4g}"
