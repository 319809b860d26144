"""DIAGNOSTIC: what limits the blind MRCLAM set areas (README "MRCLAM without a compass").

Every robot with bounds calibrated on the other four (as ``benches/mrclam_table.py``), run under
each ablation of :data:`smest.apps.mrclam.limits.ABLATIONS`. The ``true_heading`` and
``exact_landmarks`` ablations READ GROUND TRUTH inside the filter loop (they are diagnostics,
not estimates); the ``half_*`` ones use bounds below the calibration (not guaranteed).

Usage: python benches/mrclam_limits.py [--data DIR] [--robots 1 2 3 4 5] [--ablations ...]
       [--shape box] [--pairs] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mrclam_table import DEFAULT  # the same data folder (SMEST_MRCLAM)
from smest.apps.mrclam.estimate import FilterOptions
from smest.apps.mrclam.limits import ABLATIONS, ablate
from smest.apps.mrclam.pose_calibration import calibrate
from smest.datasets import mrclam as loader


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT)
    ap.add_argument("--robots", type=int, nargs="+", default=None)
    ap.add_argument("--ablations", nargs="+", default=list(ABLATIONS))
    ap.add_argument("--shape", default="box")
    ap.add_argument("--pairs", action="store_true", help="PoseSlam(pairs=True)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    ds = loader.load(args.data)
    robots = args.robots or sorted(ds.robots)
    opts = FilterOptions(shape=args.shape, pairs=args.pairs)
    rows = []
    print(
        "| ablation | robot | position in | heading in | landmarks in | robot m² | landmark m² "
        "| heading width rad | outliers | recoveries |"
    )
    print("|" + " --- |" * 10)
    for n in robots:
        cal = calibrate(ds, [r for r in ds.robots if r != n])
        for name in args.ablations:
            r = ablate(ds, args.data, n, cal, name, opts)
            rows.append(r)
            print(
                f"| {name} | {n} | {100 * r['position_inside']:.1f}% | "
                f"{100 * r['heading_inside']:.1f}% | {100 * r['landmarks_inside']:.0f}% | "
                f"{r['mean_robot_area_m2']:.3g} | {r['mean_landmark_area_m2']:.3g} | "
                f"{r['mean_heading_width_rad']:.3g} | {r['outliers']} | {r['recoveries']} |",
                flush=True,
            )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print("done", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
