"""``smest reproduce E<k>``: run an experiment of SPEC 8 and write JSON, CSV and PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._runner import load_experiments, run_experiment


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``smest reproduce`` (the help lists the experiments)."""
    names = ", ".join(f"{k} ({s.title})" for k, s in load_experiments().items())
    names = names.replace("%", "%%")  # argparse formats help strings with %
    p.add_argument("experiment", help=f"which experiment: {names or 'none registered'}")
    p.add_argument("--runs", type=int, default=None, help="configurations (default: the SPEC's)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--no-plot", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """``smest reproduce E<k>``: run it, print its lines and the files written."""
    try:
        # The options passed on under their own names (and --no-plot as plot).
        passed = {k: getattr(args, k) for k in ("runs", "seed", "out", "quiet", "jobs")}
        result, path = run_experiment(args.experiment, plot=not args.no_plot, **passed)
    except (KeyError, ValueError) as e:
        raise SystemExit(f"smest reproduce: {e.args[0]}") from None
    for line in result.lines:
        print(line)
    print(f"results: {path}")
    for fig in result.figures:
        print(f"figure: {fig}")
    return 0
