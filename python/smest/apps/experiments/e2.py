"""E2: relative bound 20% (SPEC 8, Figs 7.3-7.4).

`runs` groups (100) of 5 landmarks uniform in the 20 m room; the robot at the centre (0, 0) and
near a corner (-9.5, -9.5); every pair measured as theta (1 + nu), |nu| <= 0.2 (i.u.d.); prior
the room. Boxes versus parallelograms.

JSON: ``E2.json[placement][shape]`` with placement in ("center", "corner") and shape in
("box", "parallelotope"): ``position_error_m`` and ``area_m2`` (means), plus
``truth_inside_share``.
"""

from __future__ import annotations

import numpy as np

from smest import Box, VisualAngleLocalizer

from . import _loc_common as C
from ._runner import Context, Result, experiment

RHO = 0.2
PLACEMENTS = {"center": (0.0, 0.0), "corner": (-9.5, -9.5)}
SHAPES = ("box", "parallelotope")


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
    return out


@experiment("E2", "Localization with a 20% relative bound (centre and corner)", 100)
def run(ctx: Context) -> Result:
    res = ctx.map(run_group, [(ctx.seed, k) for k in range(ctx.runs)], label="E2")
    summary: dict = {}
    rows = []
    for name in PLACEMENTS:
        summary[name] = {}
        for shape in SHAPES:
            vals = [r[name][shape] for r in res]
            summary[name][shape] = {
                "position_error_m": C.mean([v[0] for v in vals]),
                "area_m2": C.mean([v[1] for v in vals]),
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
        for shape in SHAPES
    ]
    return Result(summary=summary, tables={"E2": rows}, figures=figures, lines=lines)
