"""E1: static localization from visual angles (SPEC 8, Figs 7.1-7.2).

Square room of side 20 m, robot at the centre, prior = the room; 5 and 10 landmarks uniform in
the room; every pair measured with absolute bound eps in {0.5, 1, ..., 5} degrees (noise i.u.d.);
`runs` landmark configurations (1000). Boxes, parallelograms and the minimum box of the exact
feasible set (gridding 80 x 80 inside the box estimate, which contains it): mean position error
of the centre and mean area versus eps.

JSON: ``E1.json[m][eps][method]`` with m in ("5", "10"), eps as "0.5" ... "5.0" and method in
("box", "parallelotope", "exact_box"), each holding ``position_error_m``, ``area_m2`` (means)
and ``truth_inside_share``; plus ``time_us`` per localization step.
"""

from __future__ import annotations

import math
import time

import numpy as np

from smest import Box, VisualAngleLocalizer

from . import _loc_common as C
from ._runner import Context, Result, experiment

EPS_DEG = [0.5 * k for k in range(1, 11)]
SIZES = (5, 10)
METHODS = ("box", "parallelotope", "exact_box")


def run_config(item: tuple[int, int, int]) -> dict:
    seed, k, m = item
    rng = np.random.default_rng([seed, 1, m, k])
    lm = C.landmarks(rng, m)
    truth = np.zeros(2)
    room = Box([-10.0, -10.0], [10.0, 10.0])
    i, j = C.pairs(m)
    theta = C.visual_angles(lm, truth)
    out: dict = {}
    for eps_deg in EPS_DEG:
        eps = math.radians(eps_deg)
        meas = C.wrap(theta + rng.uniform(-eps, eps, len(i)))
        row: dict = {}
        for shape in ("box", "parallelotope"):
            loc = VisualAngleLocalizer(lm, room, shape=shape)
            t0 = time.perf_counter()
            loc.update(i, j, meas, eps)
            dt = time.perf_counter() - t0
            row[shape] = (
                float(np.linalg.norm(loc.center - truth)),
                loc.area,
                bool(loc.set.contains(truth)),
                dt,
            )
            if shape == "box":
                box = loc.set
        g = C.grid_exact_box(
            lm,
            meas,
            np.asarray(box.lower),
            np.asarray(box.upper),
            eps,
        )
        if g is None:  # thinner than the grid: the box estimate is the best bound known
            lo, hi = np.asarray(box.lower), np.asarray(box.upper)
        else:
            lo, hi = g
        c = 0.5 * (lo + hi)
        inside = bool(np.all(lo - 1e-9 <= truth) and np.all(truth <= hi + 1e-9))
        row["exact_box"] = (float(np.linalg.norm(c - truth)), float(np.prod(hi - lo)), inside, 0.0)
        out[C.key(eps_deg)] = row
    return out


def example_figure(seed: int, m: int = 5, eps_deg: float = 2.0, zoom: bool = False):
    """One configuration like Fig. 7.1: landmarks, rings, box and parallelogram, truth."""
    from smest.plot.localization import localization_figure

    rng = np.random.default_rng([seed, 1, m, 0])
    lm = C.landmarks(rng, m)
    eps = math.radians(eps_deg)
    i, j = C.pairs(m)
    meas = C.wrap(C.visual_angles(lm, np.zeros(2)) + rng.uniform(-eps, eps, len(i)))
    room = Box([-10.0, -10.0], [10.0, 10.0])
    sets = {}
    for shape in ("box", "parallelotope"):
        loc = VisualAngleLocalizer(lm, room, shape=shape)
        loc.update(i, j, meas, eps)
        sets[shape] = loc.set
    n = len(i) if zoom else 3
    rings = [
        (int(a), int(b), float(t), eps) for a, b, t in zip(i[:n], j[:n], meas[:n], strict=True)
    ]
    extent = (-10.0, 10.0, -10.0, 10.0)
    if zoom:
        lo, hi = np.asarray(sets["box"].lower), np.asarray(sets["box"].upper)
        c, r = 0.5 * (lo + hi), 0.6 * float(max(hi - lo)) + 1e-3
        extent = (c[0] - r, c[0] + r, c[1] - r, c[1] + r)
    title = f"E1: {m} landmarks, eps = {eps_deg} deg" + (" (zoom, all rings)" if zoom else "")
    return localization_figure(lm, sets, truth=np.zeros(2), rings=rings, extent=extent, title=title)


@experiment("E1", "Static localization from visual angles (boxes, parallelograms, exact)", 1000)
def run(ctx: Context) -> Result:
    summary: dict = {}
    rows = []
    for m in SIZES:
        items = [(ctx.seed, k, m) for k in range(ctx.runs)]
        res = ctx.map(run_config, items, label=f"E1 m={m}")
        sm: dict = {}
        for eps_deg in EPS_DEG:
            ek = C.key(eps_deg)
            se: dict = {}
            for meth in METHODS:
                vals = [r[ek][meth] for r in res]
                se[meth] = {
                    "position_error_m": C.mean([v[0] for v in vals]),
                    "area_m2": C.mean([v[1] for v in vals]),
                    "truth_inside_share": C.mean([float(v[2]) for v in vals]),
                }
                if meth != "exact_box":
                    se[meth]["time_us"] = 1e6 * C.mean([v[3] for v in vals])
                rows.append({"landmarks": m, "eps_deg": eps_deg, "method": meth, **se[meth]})
            sm[ek] = se
        summary[str(m)] = sm
    figures = []
    if ctx.plot:
        from smest.plot.localization import series_figure

        for m in SIZES:
            for metric, label in (
                ("position_error_m", "mean position error (m)"),
                ("area_m2", "mean area (m²)"),
            ):
                series = {
                    meth: [summary[str(m)][C.key(e)][meth][metric] for e in EPS_DEG]
                    for meth in METHODS
                }
                fig = series_figure(
                    EPS_DEG,
                    series,
                    "bound eps (degrees)",
                    label,
                    f"E1: {m} landmarks",
                    logy=metric == "area_m2",
                )
                figures.append(ctx.save_figure(fig, f"E1_{metric}_{m}"))
    if ctx.plot:
        figures.append(ctx.save_figure(example_figure(ctx.seed), "E1_example"))
        figures.append(ctx.save_figure(example_figure(ctx.seed, zoom=True), "E1_example_zoom"))
    lines = [
        f"E1 m={m} eps={C.key(e)}: "
        + ", ".join(
            f"{meth} err {summary[str(m)][C.key(e)][meth]['position_error_m']:.3f} m "
            f"area {summary[str(m)][C.key(e)][meth]['area_m2']:.4f} m2"
            for meth in METHODS
        )
        for m in SIZES
        for e in (EPS_DEG[0], EPS_DEG[-1])
    ]
    return Result(summary=summary, tables={"E1": rows}, figures=figures, lines=lines)
