"""The MRCLAM leave-one-out table: every robot estimated blind (no compass, no ground
truth) with bounds calibrated on the ground truth of the OTHER robots, then scored beside the
SE(2) EKF-SLAM on the same inputs. Also the time of a whole robot log (median over repeats).

Usage: python benches/mrclam_table.py [--data DIR] [--robots 1 2 3 4 5] [--shape box]
       [--odometry-quantile Q] [--range-quantile Q] [--bearing-quantile Q] [--q Q]
       [--repeats R] [--pairs] [--json FILE]
Prints a Markdown table (the README's) and, with --json, every report. Same steps as
``smest mrclam calibrate --robots <others>``, ``estimate``, ``score`` (in process).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

from smest.apps.mrclam.estimate import FilterOptions, estimate, prepare
from smest.apps.mrclam.pose_calibration import DEFAULT_QUANTILES, calibrate
from smest.apps.mrclam.score import score
from smest.datasets import mrclam as loader

REPO = Path(__file__).resolve().parents[1]
DEFAULT = Path(os.environ.get("SMEST_MRCLAM", REPO.parent / "shared" / "data" / "mrclam6"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT)
    ap.add_argument("--robots", type=int, nargs="+", default=None)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    for k, v in DEFAULT_QUANTILES.items():
        ap.add_argument(f"--{k}-quantile", type=float, default=v)
    d = FilterOptions()
    ap.add_argument("--shape", default=d.shape)
    ap.add_argument("--q", type=float, default=d.q)
    ap.add_argument("--passes", type=int, default=d.passes)
    ap.add_argument("--pairs", action="store_true", help="PoseSlam(pairs=True)")
    ap.add_argument("--recovery-inflation", type=float, default=d.recovery_inflation)
    ap.add_argument("--no-turn-windows", action="store_true", help="ignore the turn windows")
    args = ap.parse_args()
    ds = loader.load(args.data)
    robots = args.robots or sorted(ds.robots)
    quantiles = {k: getattr(args, f"{k}_quantile") for k in DEFAULT_QUANTILES}
    opts = FilterOptions(
        shape=args.shape,
        q=args.q,
        passes=args.passes,
        recovery_inflation=args.recovery_inflation,
        pairs=args.pairs,
        turn_windows=not args.no_turn_windows,
    )
    reports = []
    for n in robots:
        cal = calibrate(ds, [r for r in ds.robots if r != n], quantiles)
        x = prepare(args.data, n, cal)
        times, est = [], None
        for _ in range(max(1, args.repeats)):
            t0 = time.perf_counter()
            est = estimate(prepare(args.data, n, cal), cal, opts)
            times.append(time.perf_counter() - t0)
        assert est is not None
        rep, _ = score(ds, est, args.data)
        rep["log_seconds_median"] = statistics.median(times)
        rep["measurements"] = len(x.ids)
        reports.append(rep)
        print(f"robot {n} done", file=sys.stderr)
    cols = (
        "| robot | steps | position in | heading in | landmarks in | robot m² | landmark m² | "
        "heading width rad | outliers | recoveries | log s | EKF position in | EKF heading in | "
        "EKF landmarks in | EKF robot m² | EKF landmark m² | ratio robot | ratio landmarks |"
    )
    print(f"quantiles {quantiles}, {opts}")
    print(cols)
    print("|" + " --- |" * (cols.count("|") - 1))
    for r in reports:
        e = r["ekf"]
        print(
            f"| {r['robot']} | {r['steps']} | {100 * r['position_inside']:.1f}% | "
            f"{100 * r['heading_inside']:.1f}% | {100 * r['landmarks_inside']:.0f}% | "
            f"{r['mean_robot_area_m2']:.3g} | {r['mean_landmark_area_m2']:.3g} | "
            f"{r['mean_heading_width_rad']:.3g} | {r['outliers']} | {r['recoveries']} | "
            f"{r['log_seconds_median']:.3f} | {100 * e['position_inside']:.1f}% | "
            f"{100 * e['heading_inside']:.1f}% | {100 * e['landmarks_inside']:.0f}% | "
            f"{e['mean_robot_area_m2']:.3g} | {e['mean_landmark_area_m2']:.3g} | "
            f"{r['area_ratio_robot']:.3g} | {r['area_ratio_landmarks']:.3g} |"
        )
    if args.json is not None:
        args.json.write_text(json.dumps(reports, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
