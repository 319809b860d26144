"""E6 — set-membership SLAM (SPEC 8, Figs 7.12-7.15).

A robot drives three rough circles (about 100 m) in a 20 m square with 10 random landmarks, a
SLAM step every metre, every landmark seen at every step; compass and odometry; bearing bound
``eps_theta``, range bound ``eps_d = kappa_d d^2``; the odometry over-reads (per axis an error in
``[0, rho |u|]`` along the motion). Landmarks start unbounded. Boxes (Table 4.1) against
parallelograms in two methods: ``parallelotope`` is the default, tighter method (each
intersection with ``P_l + M`` by strips containing the exact sum, in six directions, the smaller
of that and the box step kept); ``parallelotope_table42`` is the source's Table 4.2 taken
literally (Proposition 4.3 rectangles, Theorem 3.1 sums, two-strip Theorem 2.6 intersections,
``Slam(method="table-4.2")``), the comparison the source's figures make; ``box_contract`` and
``parallelotope_contract`` add the exact contraction after each intersection
(``Slam(contract=True)``: robot and landmark cut to the bounding boxes of their feasible parts
given the annular sector).

- Typical run: rho = 5 %, eps_theta = 3 deg, kappa_d = 0.002: mean landmark area, robot area
  and robot error versus time (``e6_typical.csv``, ``e6_typical.png``).
- Sweep over kappa_d in [0.0002, 0.01] (eps_theta = 4 deg, rho = 10 %), ``runs`` worlds per
  value (``e6_kappa_sweep.csv``, ``e6_kappa.png``).
- Sweep over rho in [0.02, 0.1] for kappa_d in {0.0002, 0.002} (eps_theta = 4 deg, as in the
  kappa sweep: the SPEC leaves it open), ``runs`` worlds per point (``e6_rho_sweep.csv``,
  ``e6_rho.png``).

Per configuration: the final mean landmark area, the mean robot area over the run and the mean
robot error, and whether the truth stayed inside every set (it must).

JSON keys (``E6.json``):

- ``typical``: ``params`` and, per method (``box``, ``parallelotope``,
  ``parallelotope_table42``, ``box_contract``, ``parallelotope_contract``; "per shape" below
  means per one of these five):
  ``final_mean_landmark_area_m2``, ``mean_robot_area_m2``, ``mean_robot_error_m``,
  ``final_mean_landmark_error_m``, ``truth_inside`` (bool), ``us_per_step``.
- ``kappa_sweep``: ``eps_theta_deg``, ``rho``, ``kappa_d`` (list) and per shape the lists
  ``final_mean_landmark_area_m2``, ``mean_robot_area_m2``, ``mean_robot_error_m`` (means over
  the runs, one entry per kappa_d).
- ``rho_sweep``: ``eps_theta_deg``, ``rho`` (list), ``kappa_d`` (the two values) and per shape
  and per ``kappa_d=<value>`` the same three lists (one entry per rho).
- ``truth_always_inside`` (bool), ``configurations`` (count), ``configurations_outside``
  (count of configurations where a truth left a set), ``us_per_step`` per shape (mean over all
  configurations, one batched ``Slam.run`` per configuration).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from smest.slam import e6_scenario, run_scenario

from ._runner import Context, Result, experiment

#: Result key -> (Slam shape, Slam method, exact contraction).
METHODS = {
    "box": ("box", "tight", False),
    "parallelotope": ("parallelotope", "tight", False),
    "parallelotope_table42": ("parallelotope", "table-4.2", False),
    "box_contract": ("box", "tight", True),
    "parallelotope_contract": ("parallelotope", "tight", True),
}
SHAPES = tuple(METHODS)
KAPPAS = [0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01]
RHOS = [0.02, 0.04, 0.06, 0.08, 0.1]
RHO_KAPPAS = [0.0002, 0.002]
SWEEP_EPS_THETA_DEG = 4.0
METRICS = ("final_mean_landmark_area_m2", "mean_robot_area_m2", "mean_robot_error_m")


def _one(item: tuple[str, float, float, float, int]) -> dict[str, Any]:
    """One configuration of a sweep (module-level for the process pool)."""
    sweep, kappa, rho, eps_deg, seed = item
    sc = e6_scenario(
        np.random.default_rng(seed), rho=rho, kappa_d=kappa, eps_theta=np.deg2rad(eps_deg)
    )
    out: dict[str, Any] = {"sweep": sweep, "kappa_d": kappa, "rho": rho}
    for key, (shape, method, contract) in METHODS.items():
        r = run_scenario(sc, shape, per_step=False, method=method, contract=contract)
        out[key] = {
            "final_mean_landmark_area_m2": float(r.landmark_area[-1]),
            "mean_robot_area_m2": float(np.mean(r.robot_area)),
            "mean_robot_error_m": float(np.mean(r.robot_error)),
            "inside": r.all_inside,
            "us_per_step": r.us_per_step,
        }
    return out


def _means(rows: list[dict[str, Any]], shape: str) -> dict[str, float]:
    return {k: float(np.mean([r[shape][k] for r in rows])) for k in METRICS}


@experiment("E6", "Set-membership SLAM: typical run, sweeps over kappa_d and rho", full_runs=100)
def run(ctx: Context) -> Result:
    # Typical run (step by step, to score the landmark sets after every step).
    sc = e6_scenario(ctx.rng(6, 0))
    typ = {
        key: run_scenario(sc, shape, per_step=True, method=method, contract=contract)
        for key, (shape, method, contract) in METHODS.items()
    }
    typical_rows = [
        {
            "step": k + 1,
            **{
                f"{name}_{shape}": float(getattr(typ[shape], attr)[k])
                for shape in SHAPES
                for name, attr in (
                    ("landmark_area_m2", "landmark_area"),
                    ("robot_area_m2", "robot_area"),
                    ("robot_error_m", "robot_error"),
                )
            },
        }
        for k in range(sc.n_steps)
    ]
    # Sweeps.
    items: list[tuple[str, float, float, float, int]] = []
    for i, kappa in enumerate(KAPPAS):
        for j in range(ctx.runs):
            seed = int(ctx.rng(6, 1, i, j).integers(2**63))
            items.append(("kappa", kappa, 0.10, SWEEP_EPS_THETA_DEG, seed))
    for a, kappa in enumerate(RHO_KAPPAS):
        for i, rho in enumerate(RHOS):
            for j in range(ctx.runs):
                seed = int(ctx.rng(6, 2, a, i, j).integers(2**63))
                items.append(("rho", kappa, rho, SWEEP_EPS_THETA_DEG, seed))
    rows = ctx.map(_one, items, label="E6 sweeps")
    kappa_rows, rho_rows = [], []
    kappa_summary: dict[str, Any] = {
        "eps_theta_deg": SWEEP_EPS_THETA_DEG,
        "rho": 0.10,
        "kappa_d": KAPPAS,
        **{s: {k: [] for k in METRICS} for s in SHAPES},
    }
    for kappa in KAPPAS:
        sel = [r for r in rows if r["sweep"] == "kappa" and r["kappa_d"] == kappa]
        row: dict[str, Any] = {"kappa_d": kappa, "runs": len(sel)}
        for s in SHAPES:
            m = _means(sel, s)
            for k in METRICS:
                kappa_summary[s][k].append(m[k])
                row[f"{k}_{s}"] = m[k]
        kappa_rows.append(row)
    rho_summary: dict[str, Any] = {
        "eps_theta_deg": SWEEP_EPS_THETA_DEG,
        "rho": RHOS,
        "kappa_d": RHO_KAPPAS,
        **{s: {f"kappa_d={kd}": {k: [] for k in METRICS} for kd in RHO_KAPPAS} for s in SHAPES},
    }
    for kd in RHO_KAPPAS:
        for rho in RHOS:
            sel = [
                r for r in rows if r["sweep"] == "rho" and r["kappa_d"] == kd and r["rho"] == rho
            ]
            row = {"kappa_d": kd, "rho": rho, "runs": len(sel)}
            for s in SHAPES:
                m = _means(sel, s)
                for k in METRICS:
                    rho_summary[s][f"kappa_d={kd}"][k].append(m[k])
                    row[f"{k}_{s}"] = m[k]
            rho_rows.append(row)
    outside = sum(1 for r in rows if not all(r[s]["inside"] for s in SHAPES))
    typical_inside = all(t.all_inside for t in typ.values())
    summary: dict[str, Any] = {
        "typical": {
            "params": sc.params,
            **{
                s: {
                    "final_mean_landmark_area_m2": float(typ[s].landmark_area[-1]),
                    "mean_robot_area_m2": float(np.mean(typ[s].robot_area)),
                    "mean_robot_error_m": float(np.mean(typ[s].robot_error)),
                    "final_mean_landmark_error_m": float(typ[s].landmark_error[-1]),
                    "truth_inside": typ[s].all_inside,
                    "us_per_step": typ[s].us_per_step,
                }
                for s in SHAPES
            },
        },
        "kappa_sweep": kappa_summary,
        "rho_sweep": rho_summary,
        "truth_always_inside": bool(outside == 0 and typical_inside),
        "configurations": len(rows),
        "configurations_outside": outside,
        "us_per_step": {s: float(np.mean([r[s]["us_per_step"] for r in rows])) for s in SHAPES},
    }
    figures = _figures(ctx, typ, kappa_summary, rho_summary) if ctx.plot else []
    lines = [
        "E6 typical run (rho 5%, eps_theta 3 deg, kappa_d 0.002): "
        + "; ".join(
            f"{s}: final landmark area {summary['typical'][s]['final_mean_landmark_area_m2']:.4g}"
            f" m^2, mean robot area {summary['typical'][s]['mean_robot_area_m2']:.4g} m^2,"
            f" mean robot error {summary['typical'][s]['mean_robot_error_m']:.3f} m"
            for s in SHAPES
        ),
        f"E6 sweeps: {len(rows)} configurations x {len(SHAPES)} methods, truth always inside: "
        f"{'yes' if summary['truth_always_inside'] else 'NO'}",
    ]
    return Result(
        summary=summary,
        tables={
            "e6_typical": typical_rows,
            "e6_kappa_sweep": kappa_rows,
            "e6_rho_sweep": rho_rows,
        },
        figures=figures,
        lines=lines,
    )


def _figures(ctx: Context, typ: dict, kappa: dict, rho: dict) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = {
        "box": ("C1", "--"),
        "parallelotope": ("C0", "-"),
        "parallelotope_table42": ("C2", ":"),
        "box_contract": ("C3", "-."),
        "parallelotope_contract": ("C4", "-"),
    }
    figs = []

    def finish(
        fig: Any, axes: Any, xlabel: str, titles: Any, suptitle: str, name: str, **leg: Any
    ) -> None:
        """Label the three panels, title the figure and save it as ``name``."""
        for ax, t in zip(axes, titles, strict=True):
            ax.set_xlabel(xlabel)
            ax.set_title(t)
            ax.legend(**leg)
        fig.suptitle(suptitle)
        fig.tight_layout()
        figs.append(ctx.save_figure(fig, name))

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for s, r in typ.items():
        col, ls = styles[s]
        ks = np.arange(1, len(r.robot_area) + 1)
        axes[0].semilogy(ks, r.landmark_area, ls, color=col, label=s)
        axes[1].semilogy(ks, r.robot_area, ls, color=col, label=s)
        axes[2].plot(ks, r.robot_error, ls, color=col, label=s)
    titles = ["mean landmark area (m$^2$)", "robot area (m$^2$)", "robot centre error (m)"]
    suptitle = "E6 typical run: rho 5%, eps_theta 3 deg, kappa_d 0.002"
    finish(fig, axes, "step k", titles, suptitle, "e6_typical")

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for s in SHAPES:
        col, ls = styles[s]
        for ax, k in zip(axes, METRICS, strict=True):
            ax.loglog(kappa["kappa_d"], kappa[s][k], ls + "o", color=col, label=s)
    suptitle = "E6 sweep over kappa_d (eps_theta 4 deg, rho 10%)"
    finish(fig, axes, "kappa_d", METRICS, suptitle, "e6_kappa")

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for s in SHAPES:
        col, ls = styles[s]
        for kd, mk in zip(rho["kappa_d"], ("o", "s"), strict=True):
            for ax, k in zip(axes, METRICS, strict=True):
                ax.semilogy(
                    rho["rho"], rho[s][f"kappa_d={kd}"][k], ls + mk, color=col, label=f"{s}, {kd}"
                )
    suptitle = "E6 sweep over the odometry bound rho (eps_theta 4 deg)"
    finish(fig, axes, "rho", METRICS, suptitle, "e6_rho", fontsize=8)
    return figs
