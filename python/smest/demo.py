"""``smest demo``: the main job of this stage — a linear system tracked by a box filter and a
parallelotope filter under bounded noise (SPEC 2), with a per-step table and a figure."""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._core import Box, LinearSetFilter
from .cli import command


@dataclass
class DemoSystem:
    """x(k+1) = A x + B u + G w, y = C x + v, |w| <= eps_w, |v| <= eps_v (SPEC 2)."""

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    C: np.ndarray
    eps_w: np.ndarray
    eps_v: np.ndarray
    x0: np.ndarray
    prior: Box


def demo_system() -> DemoSystem:
    """A lightly damped planar oscillator driven by a known input, observed through two
    oblique scalar measurements (rotated axes: the case where parallelotopes beat boxes)."""
    angle = 0.3
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return DemoSystem(
        A=0.99 * rot,
        B=np.array([[0.0], [1.0]]),
        G=np.eye(2),
        C=np.array([[1.0, 0.6], [-0.5, 1.0]]),
        eps_w=np.array([0.05, 0.05]),
        eps_v=np.array([0.2, 0.3]),
        x0=np.array([2.0, -1.0]),
        prior=Box([-6.0, -6.0], [6.0, 6.0]),
    )


def simulate(sys: DemoSystem, steps: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Truth X (steps+1, n), inputs U (steps, p) and measurements Y (steps, m), noise drawn
    uniformly within its bounds."""
    rng = np.random.default_rng(seed)
    n, p, m = sys.A.shape[0], sys.B.shape[1], sys.C.shape[0]
    xs = np.empty((steps + 1, n))
    us = 0.3 * np.sin(0.2 * np.arange(steps))[:, None] * np.ones((1, p))
    ys = np.empty((steps, m))
    xs[0] = sys.x0
    for k in range(steps):
        w = rng.uniform(-sys.eps_w, sys.eps_w)
        xs[k + 1] = sys.A @ xs[k] + sys.B @ us[k] + sys.G @ w
        ys[k] = sys.C @ xs[k + 1] + rng.uniform(-sys.eps_v, sys.eps_v)
    return xs, us, ys


def _register(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=30, help="number of filter steps (default 30)")
    p.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")


@command("demo", "Track a linear system with box and parallelotope set filters.", _register)
def run_demo(args: argparse.Namespace) -> int:
    if args.steps < 1:
        raise SystemExit("smest demo: --steps must be at least 1")
    sys = demo_system()
    xs, us, ys = simulate(sys, args.steps, args.seed)
    filters = {
        shape: LinearSetFilter(
            sys.A, sys.B, sys.G, sys.C, sys.eps_w, sys.eps_v, sys.prior, shape=shape
        )
        for shape in ("box", "parallelotope")
    }
    results, timing = {}, {}
    for shape, f in filters.items():
        t0 = time.perf_counter()
        results[shape] = f.run(us, ys)
        timing[shape] = (time.perf_counter() - t0) / args.steps * 1e6

    header = (
        f"{'step':>4} | {'box volume':>11} {'par volume':>11} | "
        f"{'box err':>8} {'par err':>8} | {'truth in box':>12} {'truth in par':>12}"
    )
    print("smest demo: x(k+1) = A x + B u + G w, y = C x + v with |w| <= eps_w, |v| <= eps_v")
    print(header)
    print("-" * len(header))
    all_inside = True
    for k in range(args.steps):
        truth = xs[k + 1]
        b, p = results["box"][k], results["parallelotope"][k]
        in_b, in_p = bool(b.contains(truth)), bool(p.contains(truth))
        all_inside &= in_b and in_p
        eb = float(np.linalg.norm(b.center - truth))
        ep = float(np.linalg.norm(p.center - truth))
        print(
            f"{k + 1:>4} | {b.volume:>11.4g} {p.volume:>11.4g} | {eb:>8.4f} {ep:>8.4f} | "
            f"{'yes' if in_b else 'NO':>12} {'yes' if in_p else 'NO':>12}"
        )
    mean_b = np.mean([s.volume for s in results["box"]])
    mean_p = np.mean([s.volume for s in results["parallelotope"]])
    print("-" * len(header))
    print(
        f"mean volume: box {mean_b:.4g}, parallelotope {mean_p:.4g}; "
        f"time per step: box {timing['box']:.1f} us, parallelotope {timing['parallelotope']:.1f} us"
    )
    print(f"truth inside every set: {'yes' if all_inside else 'NO'}")
    if not args.no_plot:
        path = plot_demo(args.out, sys, xs, results)
        print(f"figure: {path}")
    return 0 if all_inside else 1


def plot_demo(out: Path, sys: DemoSystem, xs: np.ndarray, results: dict) -> Path:
    """Sets over time in the plane (every few steps) and set volumes versus time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import draw_set

    out.mkdir(parents=True, exist_ok=True)
    steps = len(results["box"])
    fig, (ax, axv) = plt.subplots(1, 2, figsize=(12, 5.5))
    cmap = plt.get_cmap("viridis")
    every = max(1, steps // 8)
    for k in range(0, steps, every):
        color = cmap(k / max(1, steps - 1))
        draw_set(ax, results["box"][k], edgecolor=color, linestyle="--", linewidth=1)
        draw_set(ax, results["parallelotope"][k], edgecolor=color, linewidth=1.5)
        ax.plot(*xs[k + 1], "o", color=color, markersize=4)
    ax.plot(xs[1:, 0], xs[1:, 1], "-", color="0.6", linewidth=0.8, label="true state")
    ax.plot([], [], "--", color="k", label="box R(k|k)")
    ax.plot([], [], "-", color="k", label="parallelotope R(k|k)")
    ax.set_title(f"Guaranteed sets every {every} steps (colour = time)")
    ax.set_xlabel("x1")
    ax.set_ylabel("x2")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.legend(loc="best")
    ks = np.arange(1, steps + 1)
    axv.semilogy(ks, [s.volume for s in results["box"]], "--", label="box")
    axv.semilogy(ks, [s.volume for s in results["parallelotope"]], "-", label="parallelotope")
    axv.set_xlabel("step k")
    axv.set_ylabel("area of R(k|k)")
    axv.set_title("Set size versus time")
    axv.legend()
    fig.tight_layout()
    path = out / "demo.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
