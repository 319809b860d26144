"""E10: tightness and cost of every filter shape against the exact hull.

Random stable (eigenvalues of modulus 0.72-0.9) and marginally stable (rotations of modulus 1)
systems x(k+1) = A x + B u + w, y = C x + v with n = 2, 4, 6, 12 and several output counts m
(random dense C), |w_i| <= eps_w_i in [0.02, 0.1], |v_i| <= eps_v_i in [0.05, 0.3], noise at
its bounds or inside, 30 steps from a box containing the truth. For every shape (box,
parallelotope, zonotope of order 3 and 5, constrained zonotope (Scott et al. 2016) at order 16
with 8 n constraints and at order 32 with 12 n constraints, its hull the certified LP hull)
the filter's final interval hull is compared with
the exact interval hull of the feasible set given all the data (``batch_hull``, LP over the
whole history; the solver's primal optimum, so the ratios are not understated): the width
ratio per coordinate, its mean and its worst, and the time per step (one Python call per
step, and per step inside one ``run_arrays`` call, which is the Rust core's time plus
copying). ``runs`` systems per (n, m, stability) configuration.

JSON: ``E10.json["configs"]`` rows (n, m, stability, shape, ratio_mean, ratio_worst,
call_us, batch_us) averaged over the systems (ratio_worst: the largest over them), and
``E10.json["shapes"][shape]`` the same over all configurations with n <= 6. Table
``E10_tightness.csv``; figure ``E10_ratio_vs_cost.png`` (mean ratio against time per step).
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np

from smest import Box, LinearSetFilter, batch_hull

from ._runner import Context, Result, experiment

STEPS = 30
_Shape = Literal["box", "parallelotope", "zonotope", "constrained_zonotope"]
# (label, shape, order, constraints per state dimension; 0: not a constrained zonotope)
SHAPES: tuple[tuple[str, _Shape, int, int], ...] = (
    ("box", "box", 1, 0),
    ("parallelotope", "parallelotope", 1, 0),
    ("zonotope-3", "zonotope", 3, 0),
    ("zonotope-5", "zonotope", 5, 0),
    ("cz-16/8n", "constrained_zonotope", 16, 8),
    ("cz-32/12n", "constrained_zonotope", 32, 12),
)
CONFIGS: tuple[tuple[int, int], ...] = ((2, 1), (4, 1), (4, 2), (6, 2), (6, 4), (12, 4), (12, 8))


def system(rng: np.random.Generator, n: int, m: int, marginal: bool) -> dict[str, np.ndarray]:
    """A = Q R Q^-1, R block-diagonal rotations (modulus 1 or 0.72-0.9), Q of condition <= 10."""
    r = np.zeros((n, n))
    for i in range(0, n - 1, 2):
        th = rng.uniform(0.05, 0.6)
        rho = 1.0 if marginal else rng.uniform(0.72, 0.9)
        r[i : i + 2, i : i + 2] = rho * np.array(
            [[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]
        )
    if n % 2:
        r[n - 1, n - 1] = 1.0 if marginal else 0.9
    while True:
        q = rng.uniform(-1, 1, (n, n))
        if np.linalg.cond(q) <= 10:
            break
    return dict(
        A=q @ r @ np.linalg.inv(q),
        B=rng.uniform(-1, 1, (n, 1)),
        G=np.eye(n),
        C=rng.uniform(-1, 1, (m, n)),
        eps_w=rng.uniform(0.02, 0.1, n),
        eps_v=rng.uniform(0.05, 0.3, m),
    )


def simulate(rng: np.random.Generator, sys: dict[str, np.ndarray]):
    """Initial box (containing the truth), inputs and measurements of STEPS steps."""
    n, m = sys["A"].shape[0], sys["C"].shape[0]
    h0 = rng.uniform(0.5, 2.0, n)
    x = rng.uniform(-3, 3, n)
    c0 = x + 0.9 * h0 * rng.uniform(-1, 1, n)
    us = rng.uniform(-1, 1, (STEPS, 1))
    ys = np.empty((STEPS, m))
    for k in range(STEPS):
        w = sys["eps_w"] * rng.choice([-1.0, 1.0, 0.0, 0.5], n)
        x = sys["A"] @ x + sys["B"] @ us[k] + w
        ys[k] = sys["C"] @ x + sys["eps_v"] * rng.uniform(-1, 1, m)
    return Box.from_center(c0, h0), us, ys


def run_system(item: tuple[int, int, int, bool]) -> list[dict]:
    """Every shape on one random system: ratios at the last step and times per step."""
    seed, n, m, marginal = item
    rng = np.random.default_rng([seed, 10, n, m, int(marginal)])
    sys = system(rng, n, m, marginal)
    init, us, ys = simulate(rng, sys)
    hull = batch_hull(**sys, initial=init, U=us, Y=ys, steps=[STEPS - 1])
    exact = np.asarray(hull.inner_upper)[0] - np.asarray(hull.inner_lower)[0]
    rows = []
    for label, shape, order, per_dim in SHAPES:

        def make(shape: _Shape = shape, order: int = order, per_dim: int = per_dim):
            a, b, g, c, ew, ev = (sys[k] for k in ("A", "B", "G", "C", "eps_w", "eps_v"))
            limits = dict(constraints=per_dim * n) if per_dim else {}
            return LinearSetFilter(a, b, g, c, ew, ev, init, shape=shape, order=order, **limits)

        f = make()
        t0 = time.perf_counter()
        for k in range(STEPS):
            f.step(us[k], ys[k])
        call_us = (time.perf_counter() - t0) / STEPS * 1e6
        g = make()
        t0 = time.perf_counter()
        g.run_arrays(us, ys)
        batch_us = (time.perf_counter() - t0) / STEPS * 1e6
        half = np.asarray(f.set.bounding_box().half_widths)
        ratio = 2 * half / np.maximum(exact, 1e-300)
        rows.append(
            dict(
                n=n,
                m=m,
                stability="marginal" if marginal else "stable",
                shape=label,
                ratio_mean=float(ratio.mean()),
                ratio_worst=float(ratio.max()),
                call_us=call_us,
                batch_us=batch_us,
            )
        )
    return rows


def aggregate(rows: list[dict], keys: tuple[str, ...]) -> list[dict]:
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    out = []
    for key, rs in groups.items():
        out.append(
            {
                **dict(zip(keys, key, strict=True)),
                "systems": len(rs),
                "ratio_mean": float(np.mean([r["ratio_mean"] for r in rs])),
                "ratio_worst": float(np.max([r["ratio_worst"] for r in rs])),
                "call_us": float(np.median([r["call_us"] for r in rs])),
                "batch_us": float(np.median([r["batch_us"] for r in rs])),
            }
        )
    return out


@experiment("E10", "Tightness and cost of every shape against the exact hull", 10)
def run(ctx: Context) -> Result:
    items = [
        (ctx.seed * 100_003 + s, n, m, marginal)
        for n, m in CONFIGS
        for marginal in (False, True)
        for s in range(ctx.runs)
    ]
    rows = [r for rs in ctx.map(run_system, items) for r in rs]
    configs = aggregate(rows, ("n", "m", "stability", "shape"))
    small = aggregate([r for r in rows if r["n"] <= 6], ("shape",))
    summary = {
        "steps": STEPS,
        "configs": configs,
        "shapes": {r["shape"]: r for r in small},
    }
    lines = [
        f"{'n':>3} {'m':>3} {'system':<9} {'shape':<14} {'mean':>7} {'worst':>7} "
        f"{'call us':>8} {'batch us':>9}"
    ]
    for r in configs:
        lines.append(
            f"{r['n']:>3} {r['m']:>3} {r['stability']:<9} {r['shape']:<14} "
            f"{r['ratio_mean']:>7.3f} {r['ratio_worst']:>7.3f} {r['call_us']:>8.1f} "
            f"{r['batch_us']:>9.1f}"
        )
    figures = []
    if ctx.plot:
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4.5))
        for label, *_ in SHAPES:
            pts = [r for r in configs if r["shape"] == label]
            ax.scatter([r["batch_us"] for r in pts], [r["ratio_mean"] for r in pts], label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time per step in run_arrays (us)")
        ax.set_ylabel("mean width ratio to the exact hull (last step)")
        ax.legend()
        ax.grid(True, which="both", alpha=0.3)
        figures.append(ctx.save_figure(fig, "E10_ratio_vs_cost"))
    return Result(summary, tables={"E10_tightness": configs}, figures=figures, lines=lines)
