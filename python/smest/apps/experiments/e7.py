"""E7 — map fusion (SPEC 8, Tables 7.3-7.4, Fig. 7.16).

n robots (2..6) and m non-sensing landmarks (0..5) uniformly at random in a square of side
``SIDE`` m. Each robot measures range and absolute bearing to every other feature once (noise
uniform within the bounds) and builds its self-centred box map: itself the point 0, every
other feature ``B{M_L}`` (Prop. 4.2). The n maps are fused by the LP of SPEC 6.2. Per
experiment: the percentage reduction of the total uncertainty (sum of feature-box areas) of the
fused map against the average input map and against the best one. ``runs`` experiments per
(n, m) cell (SPEC: 100).

Sensor model (SPEC 8, E6/E8): bearing bound eps_theta = 3 degrees, range bound
eps_d = kappa_d d^2 with kappa_d = 0.002 (d the true distance); the filter receives the
guaranteed range interval of the measured range (:func:`smest.fusion.quadratic_range_interval`),
so no true distance leaks into the bounds.

JSON keys (stable): ``reduction_vs_average_pct`` and ``reduction_vs_best_pct`` (mapping "n" ->
"m" -> mean percentage), ``truth_inside_share`` (share of experiments whose fused map contains
the truth up to a translation; must be 1.0), ``center_error_mean_m`` and ``center_error_max_m``
("n" -> "m" -> the mean over the experiments of the mean distance, and the largest distance, of
a feature's fused-box center to its true position; scoring against ground truth, after the
translation the containment check uses — ``FusionResult.translation_to``, the midpoint of the
feasible translations — so it is the error of the map's shape, which is all the fusion
estimates). CSV: ``E7_reduction.csv`` (one row per cell, with
standard deviations, mean uncertainties and the fusion time), ``E7_config.csv``. Figures:
``E7_tables.png`` (both tables), ``E7_example.png`` (one fusion, Fig. 7.16).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from smest.fusion import fuse_maps, quadratic_range_interval, self_centred_map

from ._runner import Context, Result, experiment

SIDE = 20.0
KAPPA_D = 0.002
EPS_THETA = np.radians(3.0)
ROBOTS = range(2, 7)
LANDMARKS = range(0, 6)


def measurements(rng: np.random.Generator, truth: np.ndarray, observer: int) -> tuple:
    """Robot ``observer``'s range-bearing measurements of every other feature."""
    targets = np.array([f for f in range(len(truth)) if f != observer], dtype=np.int64)
    d = truth[targets] - truth[observer]
    dist = np.hypot(d[:, 0], d[:, 1])
    ranges = dist + rng.uniform(-1.0, 1.0, len(dist)) * KAPPA_D * dist**2
    bearings = np.arctan2(d[:, 1], d[:, 0]) + rng.uniform(-EPS_THETA, EPS_THETA, len(dist))
    centre, eps = quadratic_range_interval(ranges, KAPPA_D)
    return targets, centre, bearings, eps, np.full(len(dist), EPS_THETA)


def one_experiment(
    rng: np.random.Generator, n: int, m: int
) -> tuple[list[np.ndarray], Any, np.ndarray]:
    truth = rng.uniform(0.0, SIDE, size=(n + m, 2))
    maps = [self_centred_map(n, m, i, *measurements(rng, truth, i)) for i in range(n)]
    return maps, fuse_maps(maps), truth


def center_errors(r: Any, truth: np.ndarray) -> np.ndarray:
    """Distances of the fused boxes' centers to the truth (scoring: reads the ground truth).

    The translation is the containment check's (``translation_to``); if the truth is not inside
    (then ``truth_inside_share`` < 1 reports it) the mean offset of the centers is used instead.
    Features the fusion cannot place are skipped.
    """
    center = 0.5 * (r.lower + r.upper)
    known = np.asarray(r.known) & np.all(np.isfinite(center), axis=1)
    t = r.translation_to(truth)
    if t is None:
        t = np.mean(center[known] - truth[known], axis=0)
    return np.hypot(*(center[known] - truth[known] - t).T)


def run_cell(item: tuple[int, int, int, int]) -> dict[str, Any]:
    """All experiments of one (n, m) cell (module-level: runs in a worker process)."""
    seed, n, m, runs = item
    avg, best, inside, fused, mean_in, best_in, ms = [], [], [], [], [], [], []
    err_mean, err_max = [], []
    for e in range(runs):
        rng = np.random.default_rng([seed, 7, n, m, e])
        t0 = time.perf_counter()
        maps, r, truth = one_experiment(rng, n, m)
        ms.append(1e3 * (time.perf_counter() - t0))
        avg.append(r.reduction_vs_average_pct)
        best.append(r.reduction_vs_best_pct)
        inside.append(r.contains(truth))
        fused.append(r.fused_uncertainty)
        mean_in.append(r.average_input_uncertainty)
        best_in.append(r.best_input_uncertainty)
        err = center_errors(r, truth)
        err_mean.append(float(np.mean(err)))
        err_max.append(float(np.max(err)))
    return {
        "n_robots": n,
        "n_landmarks": m,
        "experiments": runs,
        "reduction_vs_average_pct": float(np.mean(avg)),
        "reduction_vs_average_std": float(np.std(avg)),
        "reduction_vs_best_pct": float(np.mean(best)),
        "reduction_vs_best_std": float(np.std(best)),
        "truth_inside": int(np.sum(inside)),
        "mean_input_uncertainty_m2": float(np.mean(mean_in)),
        "mean_best_input_uncertainty_m2": float(np.mean(best_in)),
        "mean_fused_uncertainty_m2": float(np.mean(fused)),
        "center_error_mean_m": float(np.mean(err_mean)),
        "center_error_max_m": float(np.max(err_max)),
        "ms_per_experiment": float(np.mean(ms)),
    }


@experiment("E7", "Map fusion by LP: uncertainty reduction (Tables 7.3-7.4)", full_runs=100)
def run(ctx: Context) -> Result:
    items = [(ctx.seed, n, m, ctx.runs) for n in ROBOTS for m in LANDMARKS]
    rows = ctx.map(run_cell, items, label="E7 cells")
    vs_avg: dict[str, dict[str, float]] = {str(n): {} for n in ROBOTS}
    vs_best: dict[str, dict[str, float]] = {str(n): {} for n in ROBOTS}
    err_mean: dict[str, dict[str, float]] = {str(n): {} for n in ROBOTS}
    err_max: dict[str, dict[str, float]] = {str(n): {} for n in ROBOTS}
    for r in rows:
        n_key, m_key = str(r["n_robots"]), str(r["n_landmarks"])
        vs_avg[n_key][m_key] = r["reduction_vs_average_pct"]
        vs_best[n_key][m_key] = r["reduction_vs_best_pct"]
        err_mean[n_key][m_key] = r["center_error_mean_m"]
        err_max[n_key][m_key] = r["center_error_max_m"]
    total = sum(r["experiments"] for r in rows)
    share = sum(r["truth_inside"] for r in rows) / total
    summary = {
        "reduction_vs_average_pct": vs_avg,
        "reduction_vs_best_pct": vs_best,
        "truth_inside_share": share,
        "center_error_mean_m": err_mean,
        "center_error_max_m": err_max,
    }
    config: list[dict[str, Any]] = [
        {"parameter": "side_m", "value": SIDE},
        {"parameter": "kappa_d", "value": KAPPA_D},
        {"parameter": "eps_theta_deg", "value": float(np.degrees(EPS_THETA))},
        {"parameter": "experiments_per_cell", "value": ctx.runs},
        {"parameter": "noise", "value": "uniform within the bounds"},
    ]
    figures = []
    if ctx.plot:
        from smest.plot.fusion import fusion_example, reduction_tables

        figures.append(
            ctx.save_figure(
                reduction_tables(
                    {
                        "reduction vs average input (%)": vs_avg,
                        "reduction vs best input (%)": vs_best,
                    }
                ),
                "E7_tables",
            )
        )
        maps, r, truth = one_experiment(ctx.rng(99), 4, 3)
        title = (
            f"4 robots, 3 landmarks: -{r.reduction_vs_average_pct:.0f}% vs average, "
            f"-{r.reduction_vs_best_pct:.0f}% vs best"
        )
        figures.append(ctx.save_figure(fusion_example(maps, r, truth, 4, title), "E7_example"))
    lines = ["E7 reduction of the total uncertainty vs the average input map (%), rows n, cols m:"]
    titles = {
        "best": "E7 reduction vs the best input map (%):",
        "mean": "E7 mean distance of the fused centers to the truth (m, up to the translation):",
        "max": "E7 largest distance of a fused center to the truth (m):",
    }
    for table, name, fmt in (
        (vs_avg, "average", "6.1f"),
        (vs_best, "best", "6.1f"),
        (err_mean, "mean", "6.3f"),
        (err_max, "max", "6.3f"),
    ):
        if name in titles:
            lines.append(titles[name])
        lines.append("  n\\m " + " ".join(f"{m:>6d}" for m in LANDMARKS))
        for n in ROBOTS:
            lines.append(
                f"  {n:>3d} " + " ".join(f"{table[str(n)][str(m)]:{fmt}}" for m in LANDMARKS)
            )
    lines.append(f"E7 truth inside the fused map (up to a translation): {share:.3f} of {total}")
    return Result(
        summary=summary,
        tables={"E7_reduction": rows, "E7_config": config},
        figures=figures,
        lines=lines,
    )
