"""E1: static localization from visual angles (SPEC 8, Figs 7.1-7.2).

Square room of side 20 m, robot at the centre, prior = the room; 5 and 10 landmarks uniform in
the room; every pair measured with absolute bound eps in {0.5, 1, ..., 5} degrees (noise i.u.d.);
`runs` landmark configurations (1000). Boxes, parallelograms and the minimum box of the exact
feasible set: mean position error of the centre and mean area versus eps.

The exact set's minimum box is bracketed, not sampled: `smest.localization.exact_region` (a
quadtree over the room, `DEPTH` levels, cells decided by a sound enclosure of the visual angles)
gives an outer box that provably contains the exact feasible set (``exact_outer``: the truth is
always inside) and an inner box spanned by proven members (``exact_inner``: inside the exact
set's minimum box; empty when no member was proven at this depth, e.g. a set thinner than the
cells). The true ratio of the mean areas (method / exact minimum box) therefore lies in
[``exact_area_ratio_lower``, ``exact_area_ratio_upper``] = [mean area / mean outer area,
mean area / mean inner area] (the upper one None when no inner box was found).

JSON: ``E1.json[m][eps][method]`` with m in ("5", "10"), eps as "0.5" ... "5.0" and method in
("box", "parallelotope", "exact_outer", "exact_inner"), each holding ``position_error_m``
(mean over the configurations where the set exists), ``area_m2`` (means; an empty inner box
counts 0) and ``truth_inside_share``; "box" and "parallelotope" also ``time_us`` per
localization step and ``exact_area_ratio_lower`` / ``exact_area_ratio_upper``;
"exact_outer" its ``time_us`` and ``cells_examined`` (means); "exact_inner"
``found_share`` (share of configurations with a proven member).
"""

from __future__ import annotations

import math
import time

import numpy as np

from smest import Box, VisualAngleLocalizer
from smest.localization import exact_region

from . import _loc_common as C
from ._runner import Context, Result, experiment

EPS_DEG = [0.5 * k for k in range(1, 11)]
SIZES = (5, 10)
METHODS = ("box", "parallelotope", "exact_outer", "exact_inner")
# Quadtree depth of the exact-set reference: cells of 20 m / 2^DEPTH.
DEPTH = 20


def _scored(b, truth: np.ndarray, dt: float) -> tuple:
    """(error of the centre, area, truth inside, time) of a Box, or of no box (None)."""
    if b is None:
        return (float("nan"), 0.0, False, dt)
    lo, hi = np.asarray(b.lower), np.asarray(b.upper)
    return (float(np.linalg.norm(0.5 * (lo + hi) - truth)), b.volume, bool(b.contains(truth)), dt)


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
        t0 = time.perf_counter()
        reg = exact_region(lm, i, j, meas, eps, room, depth=DEPTH)
        dt = time.perf_counter() - t0
        row["exact_outer"] = (*_scored(reg.outer, truth, dt), reg.cells_examined)
        row["exact_inner"] = _scored(reg.inner, truth, 0.0)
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
                    "position_error_m": C.mean([v[0] for v in vals if not math.isnan(v[0])]),
                    "area_m2": C.mean([v[1] for v in vals]),
                    "truth_inside_share": C.mean([float(v[2]) for v in vals]),
                }
                if meth != "exact_inner":
                    se[meth]["time_us"] = 1e6 * C.mean([v[3] for v in vals])
            se["exact_outer"]["cells_examined"] = C.mean([r[ek]["exact_outer"][4] for r in res])
            se["exact_inner"]["found_share"] = C.mean(
                [float(not math.isnan(r[ek]["exact_inner"][0])) for r in res]
            )
            for meth in ("box", "parallelotope"):
                a = se[meth]["area_m2"]
                inner = se["exact_inner"]["area_m2"]
                se[meth]["exact_area_ratio_lower"] = a / se["exact_outer"]["area_m2"]
                se[meth]["exact_area_ratio_upper"] = a / inner if inner > 0 else None
            for meth in METHODS:
                rows.append({"landmarks": m, "eps_deg": eps_deg, "method": meth, **se[meth]})
            sm[ek] = se
        summary[str(m)] = sm
    figures = []
    if ctx.plot:
        figures += C.sweep_figures(
            ctx,
            summary,
            EPS_DEG,
            bound_key=C.key,
            curves=METHODS,
            metrics=[
                ("position_error_m", "mean position error (m)"),
                ("area_m2", "mean area (m²)"),
            ],
            xlabel="bound eps (degrees)",
            title="E1",
            stem="E1",
            log_metrics={"area_m2"},
            sizes=SIZES,
        )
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
