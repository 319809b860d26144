"""``smest demo``: the main job — set-membership SLAM (SPEC 5) on the simulated scenario of
experiment E6 (SPEC 8), with boxes (Table 4.1) and parallelograms (Table 4.2): a per-step
table, a summary (areas, errors, truth always inside, time per step) and a figure of the
landmark sets and the robot path."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from smest.slam import ScenarioRun, SlamScenario, e6_scenario, run_scenario

SHAPES = ("box", "parallelotope")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``smest demo``."""
    p.add_argument(
        "--steps", type=int, default=100, help="SLAM steps, one per metre (default 100: E6)"
    )
    p.add_argument("--seed", type=int, default=1, help="world and noise seed (default 1)")
    p.add_argument("--landmarks", type=int, default=10, help="number of landmarks (default 10)")
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")


def demo_scenario(steps: int, seed: int, landmarks: int = 10) -> SlamScenario:
    """E6's typical run (rho = 5%, eps_theta = 3 deg, kappa_d = 0.002, landmarks unbounded at
    the start), ``steps`` metres long (three laps whatever the length)."""
    rng = np.random.default_rng(seed)
    return e6_scenario(rng, m=landmarks, length=float(steps), step=1.0)


def run(args: argparse.Namespace) -> int:
    """``smest demo``: both shapes on one scenario; exit status 1 if a set lost the truth."""
    if args.steps < 1:
        raise SystemExit("smest demo: --steps must be at least 1")
    if args.landmarks < 1:
        raise SystemExit("smest demo: --landmarks must be at least 1")
    sc = demo_scenario(args.steps, args.seed, args.landmarks)
    runs = {shape: run_scenario(sc, shape) for shape in SHAPES}
    b, p = runs["box"], runs["parallelotope"]
    print(
        "smest demo: set-membership SLAM (SPEC 5) on the E6 scenario: "
        f"{sc.landmarks.shape[0]} landmarks in a {sc.params['side_m']:.0f} m square, "
        f"{sc.n_steps} steps of about 1 m, compass, rho = {sc.params['rho']:.0%}, "
        f"eps_theta = {sc.params['eps_theta_deg']:.0f} deg, kappa_d = {sc.params['kappa_d']}"
    )
    header = (
        f"{'step':>4} | {'robot area box':>14} {'par':>8} | {'robot err box':>13} {'par':>7} | "
        f"{'lm area box':>11} {'par':>8} | {'truth inside':>12}"
    )
    print(header)
    print("-" * len(header))
    every = max(1, sc.n_steps // 20)
    rows = sorted(set(range(0, sc.n_steps, every)) | {sc.n_steps - 1})
    for k in rows:
        inside = bool(b.robot_inside[k] and p.robot_inside[k])
        print(
            f"{k + 1:>4} | {b.robot_area[k]:>14.4g} {p.robot_area[k]:>8.4g} | "
            f"{b.robot_error[k]:>13.3f} {p.robot_error[k]:>7.3f} | "
            f"{b.landmark_area[k]:>11.4g} {p.landmark_area[k]:>8.4g} | "
            f"{'yes' if inside else 'NO':>12}"
        )
    print("-" * len(header))
    for r in (b, p):
        print(_summary(r))
    all_inside = all(r.all_inside for r in runs.values())
    print(f"truth inside every set: {'yes' if all_inside else 'NO'}")
    if not args.no_plot:
        path = plot_demo(args.out, sc, [b, p])
        print(f"figure: {path}")
    return 0 if all_inside else 1


def _summary(r: ScenarioRun) -> str:
    return (
        f"{r.shape:>13}: mean robot area {np.mean(r.robot_area):.4g} m^2, "
        f"mean robot error {np.mean(r.robot_error):.3f} m, final mean landmark area "
        f"{r.landmark_area[-1]:.4g} m^2, final mean landmark error {r.landmark_error[-1]:.3f} m, "
        f"{r.us_per_step:.1f} us per step"
    )


def plot_demo(out: Path, sc: SlamScenario, runs: list[ScenarioRun]) -> Path:
    """The landmark sets, the robot path and sets, and the set sizes versus time."""
    import matplotlib.pyplot as plt

    from smest.plot.slam import slam_figure

    out.mkdir(parents=True, exist_ok=True)
    fig = slam_figure(runs, sc.landmarks, sc.path, title="SM-SLAM (E6 scenario)")
    path = out / "demo.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
