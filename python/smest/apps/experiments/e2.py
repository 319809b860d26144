"""E2: relative bound 20% (SPEC 8, Figs 7.3-7.4).

`runs` groups (100) of 5 landmarks uniform in the 20 m room; the robot at the centre (0, 0) and
near a corner (-9.5, -9.5); every pair measured as theta (1 + nu), |nu| <= 0.2 (i.u.d.); prior
the room. Boxes versus parallelograms, and the certified bounds of the exact feasible set's
minimum box (`smest.localization.exact_region`, depth `DEPTH`, as in E1).

Corner versus centre (measured on the default 100 groups, seed 0). The source reports smaller
sets near a corner: there every visual angle is between 0 and 90 degrees, so a relative bound
means smaller absolute errors. That half holds here (mean |theta| 29 deg against 89 deg at the
centre, mean angle bound 5.8 deg against 17.8 deg), but the landmarks are twice as far (mean
15.3 m against 7.8 m) and all in one quadrant, which widens the rings in position by as much.
The exact sets themselves are not smaller at the corner: their minimum box (outer bound,
within 0.3% of the inner one) has mean area 1.77 m² at the corner against 1.35 m² at the centre
(medians 0.87 and 0.93 m²; smaller at the corner in 52 of 100 groups), and only because the room
clips them: with a prior four times the room the corner's exact boxes have mean area 5.6 m²
(median 1.5 m²). So the SPEC's setup itself yields corner sets of about the centre's size
(median) with a heavier tail (mean), not the source's smaller ones; the implementation follows
the SPEC's relative-bound model (theta in [theta~/(1+rho), theta~/(1-rho)]), which the exact
reference shares. The box and parallelogram means at the corner (16.9 and 11.0 m² against 4.8
and 2.7 m²) are dominated by that tail and by the methods' over-approximation of thin, curved
corner sets; their medians are 5.3 and 1.4 m² against 3.6 and 1.8 m² (the parallelogram's median
is smaller at the corner). ``area_median_m2`` reports the medians.

JSON: ``E2.json[placement][method]`` with placement in ("center", "corner") and method in
("box", "parallelotope", "exact_outer", "exact_inner"): ``position_error_m`` (mean over the
groups where the set exists), ``area_m2`` (mean; an empty inner box counts 0),
``area_median_m2`` and ``truth_inside_share`` (1 for every method but "exact_inner", which
need not hold the truth).
"""

from __future__ import annotations

import math

import numpy as np

from smest import Box, VisualAngleLocalizer
from smest.localization import exact_region

from . import _loc_common as C
from ._runner import Context, Result, experiment

RHO = 0.2
PLACEMENTS = {"center": (0.0, 0.0), "corner": (-9.5, -9.5)}
SHAPES = ("box", "parallelotope")
METHODS = (*SHAPES, "exact_outer", "exact_inner")
# Quadtree depth of the exact-set reference (cells of 20 m / 2^DEPTH).
DEPTH = 18


def _scored(b, truth: np.ndarray) -> tuple:
    """(error of the centre, area, truth inside) of a Box, or of no box (None)."""
    if b is None:
        return (float("nan"), 0.0, False)
    lo, hi = np.asarray(b.lower), np.asarray(b.upper)
    return (float(np.linalg.norm(0.5 * (lo + hi) - truth)), b.volume, bool(b.contains(truth)))


def run_group(item: tuple[int, int]) -> dict:
    seed, k = item
    rng = np.random.default_rng([seed, 2, k])
    lm = C.landmarks(rng, 5)
    room = Box([-10.0, -10.0], [10.0, 10.0])
    i, j = C.pairs(5)
    out: dict = {}
    for name, p in PLACEMENTS.items():
        truth = np.asarray(p)
        theta = C.visual_angles(lm, truth)
        meas = theta * (1.0 + rng.uniform(-RHO, RHO, len(i)))
        out[name] = {}
        for shape in SHAPES:
            loc = VisualAngleLocalizer(lm, room, shape=shape)
            loc.update(i, j, meas, RHO, relative=True)
            out[name][shape] = (
                float(np.linalg.norm(loc.center - truth)),
                loc.area,
                bool(loc.set.contains(truth)),
            )
        reg = exact_region(lm, i, j, meas, RHO, room, relative=True, depth=DEPTH)
        out[name]["exact_outer"] = _scored(reg.outer, truth)
        out[name]["exact_inner"] = _scored(reg.inner, truth)
    return out


@experiment("E2", "Localization with a 20% relative bound (centre and corner)", 100)
def run(ctx: Context) -> Result:
    res = ctx.map(run_group, [(ctx.seed, k) for k in range(ctx.runs)], label="E2")
    summary: dict = {}
    rows = []
    for name in PLACEMENTS:
        summary[name] = {}
        for shape in METHODS:
            vals = [r[name][shape] for r in res]
            summary[name][shape] = {
                "position_error_m": C.mean([v[0] for v in vals if not math.isnan(v[0])]),
                "area_m2": C.mean([v[1] for v in vals]),
                "area_median_m2": float(np.median([v[1] for v in vals])),
                "truth_inside_share": C.mean([float(v[2]) for v in vals]),
            }
            for k, v in enumerate(vals):
                rows.append(
                    {
                        "group": k,
                        "placement": name,
                        "shape": shape,
                        "position_error_m": v[0],
                        "area_m2": v[1],
                    }
                )
    figures = []
    if ctx.plot:
        from smest.plot.localization import series_figure

        groups = list(range(ctx.runs))
        for name in PLACEMENTS:
            for metric, label in (
                ("position_error_m", "position error (m)"),
                ("area_m2", "area (m²)"),
            ):
                series = {
                    s: [r[name][s][0 if metric == "position_error_m" else 1] for r in res]
                    for s in SHAPES
                }
                fig = series_figure(
                    groups, series, "landmark group", label, f"E2: robot at the {name}", logy=True
                )
                figures.append(ctx.save_figure(fig, f"E2_{metric}_{name}"))
    lines = [
        f"E2 {name} {shape}: error {summary[name][shape]['position_error_m']:.3f} m, "
        f"area {summary[name][shape]['area_m2']:.3f} m2"
        for name in PLACEMENTS
        for shape in METHODS
    ]
    return Result(summary=summary, tables={"E2": rows}, figures=figures, lines=lines)
