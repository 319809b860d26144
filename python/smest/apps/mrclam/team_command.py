"""The blind team forms of ``smest mrclam``:

- ``calibrate --team --data DIR [--robots ...] --out cal.json [--sighting-quantile Q]``: READS
  GROUND TRUTH (:mod:`.team_calibration`, every robot's bounds fitted on the others).
- ``estimate --team --data DIR --calibration cal.json --out est.npz [--robots ...]``: never opens
  a ground-truth file (:mod:`.team_blind`).
- ``score --data DIR --estimates est.npz``: a team npz is scored by :mod:`.team_score` (READS
  GROUND TRUTH), beside each robot alone unless ``--no-alone``.
- ``smest mrclam --data DIR --team`` (no ``--compass-deg``): the three in a row (files in
  ``--out``). ``--team --compass-deg X`` is the former compass mode (:mod:`.team`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import smest

from .common import exit_on, print_table, write_report
from .estimate import FilterOptions, save
from .team_blind import estimate_team, prepare_team
from .team_calibration import TeamCalibration, calibrate_team
from .team_score import load_team_estimates, score_alone, score_team

__all__ = ["folder_robots", "calibrate_command", "estimate_command", "score_command", "run_team"]

#: Team table columns (:func:`.common.print_table`).
TEAM_COLUMNS = (
    ("known", "known_share", "%"),
    ("position in", "position_inside", "%"),
    ("heading in", "heading_inside", "%"),
    ("robot m2", "mean_robot_area_m2", ".4g"),
    ("heading rad", "mean_heading_width_rad", ".4g"),
    ("outliers", "outliers", ""),
)
ALONE_COLUMNS = (
    ("position in", "position_inside", "%"),
    ("heading in", "heading_inside", "%"),
    ("landmarks in", "landmarks_inside", "%"),
    ("robot m2", "mean_robot_area_m2", ".4g"),
    ("landmark m2", "mean_landmark_area_m2", ".4g"),
    ("outliers", "outliers", ""),
)


def folder_robots(data: Path) -> list[int]:
    """The robots of a folder, from its ``RobotN_Odometry.dat`` files (no ground truth read)."""
    out = sorted(
        int(p.name[5 : -len("_Odometry.dat")])
        for p in Path(data).glob("Robot*_Odometry.dat")
        if p.name[5 : -len("_Odometry.dat")].isdigit()
    )
    if not out:
        raise SystemExit(f"smest mrclam: no RobotN_Odometry.dat in {data}")
    return out


def calibrate_command(args: argparse.Namespace, quantiles: dict[str, float]) -> int:
    """``calibrate --team``."""
    from smest.datasets import mrclam as loader

    with exit_on("smest mrclam calibrate", FileNotFoundError, ValueError):
        ds = loader.load(args.data, robots=args.robots)
        robots = args.robots or sorted(ds.robots)
        cal = calibrate_team(ds, robots, quantiles, args.sighting_quantile)
    cal.to_json(args.out)
    print("smest mrclam calibrate --team: READS GROUND TRUTH")
    print(f"  {cal.note}; robots {robots}, sighting quantile {args.sighting_quantile:g}")
    print(f"calibration: {args.out}")
    return 0


def _estimate(
    data: Path, robots: list[int], cal: TeamCalibration, opts: FilterOptions, out: Path, steps
) -> dict[str, Any]:
    with exit_on("smest mrclam estimate", FileNotFoundError, ValueError):
        x = prepare_team(data, robots, cal, steps)
    with exit_on("smest mrclam estimate", ValueError, ArithmeticError, smest.SmestError, name=True):
        res = estimate_team(x, cal, opts)
    save(out, res)
    print(
        f"smest mrclam estimate --team: robots {robots} (frame: robot {robots[0]}'s start pose), "
        f"{x.steps} team steps, {len(x.targets)} measurements ({int(res['sightings'])} robot "
        f"sightings); no ground truth read, no compass, no known start"
    )
    print(
        f"  {float(res['seconds']):.3f} s; outliers {int(res['outliers'])}, recoveries "
        f"{int(res['recoveries'])}, unlinked {int(res['unlinked'])}"
    )
    print(f"estimates: {out}")
    return res


def estimate_command(args: argparse.Namespace, opts: FilterOptions) -> int:
    """``estimate --team``."""
    robots = args.robots or folder_robots(args.data)
    with exit_on("smest mrclam estimate", OSError, ValueError):
        cal = TeamCalibration.from_json(args.calibration, robots)
    _estimate(args.data, robots, cal, opts, args.out, args.steps)
    return 0


def _print(rep: dict[str, Any]) -> None:
    print(
        f"smest mrclam score --team: robots {rep['robots']}, frame robot {rep['frame_robot']}; "
        "READS GROUND TRUTH (the estimate did not)"
    )
    nan = float("nan")
    rows = [
        (f"robot {n}", {k: nan if v is None else v for k, v in r.items()})
        for n, r in rep["per_robot"].items()
    ]
    print_table(TEAM_COLUMNS, rows)
    print(
        f"  landmarks: {rep['landmarks_bounded']} bounded, inside "
        f"{100 * rep['landmarks_inside']:.1f} %, mean area {rep['mean_landmark_area_m2']:.4g} m2; "
        f"sightings {rep['sightings']} "
        f"({100 * rep['sightings_within_bounds']:.1f} % within their bounds); links "
        f"{len(rep['links'])}, recoveries {rep['recoveries']}"
    )
    if "alone" in rep:
        print("  each robot alone (blind PoseSlam, its own start frame, same calibration):")
        print_table(ALONE_COLUMNS, [(f"robot {n}", a) for n, a in rep["alone"].items()])


def score_team_file(
    data: Path, estimates: Path, json_path: Path | None, alone: bool
) -> dict[str, Any]:
    """Score a team npz (and each robot alone with the estimate's options), print and write
    the report."""
    from smest.datasets import mrclam as loader

    with exit_on("smest mrclam score", FileNotFoundError, ValueError):
        est = load_team_estimates(estimates)
        robots = [int(n) for n in est["robots"]]
        ds = loader.load(data, robots=robots)
        rep = score_team(ds, est, data)
        if alone:
            cal = TeamCalibration.from_dict(json.loads(str(est["calibration"])), robots)
            used = FilterOptions(**json.loads(str(est["options"])))
            rep["alone"] = score_alone(ds, data, cal, robots, used)
    _print(rep)
    write_report(json_path, rep, indent=2)
    return rep


def score_command(args: argparse.Namespace) -> int:
    """``score`` of a team npz."""
    score_team_file(args.data, args.estimates, args.json, not args.no_alone)
    return 0


def run_team(args: argparse.Namespace, opts: FilterOptions, quantiles: dict[str, float]) -> int:
    """``smest mrclam --data DIR --team``: calibrate (leave-one-out), estimate, score."""
    from smest.datasets import mrclam as loader

    with exit_on("smest mrclam", FileNotFoundError, ValueError):
        ds = loader.load(args.data)
        robots = sorted(ds.robots)
        cal = calibrate_team(ds, robots, quantiles, args.sighting_quantile)
    out: Path = args.out
    cal_path, est_path = out / "mrclam_team_calibration.json", out / "mrclam_team_estimates.npz"
    cal.to_json(cal_path)
    print(f"smest mrclam calibrate --team (leave-one-out): READS GROUND TRUTH -> {cal_path}")
    _estimate(args.data, robots, cal, opts, est_path, args.steps)
    score_team_file(args.data, est_path, args.json, True)
    return 0
