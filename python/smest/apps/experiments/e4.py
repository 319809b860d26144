"""E4: static pose estimation (SPEC 8, Tables 7.1-7.2, Fig. 7.9).

Room of side 20 m, robot at the centre with a uniform random heading, prior
[±10 m, ±10 m] x [-pi, pi]; 5 and 10 landmarks uniform in the room; bearings (relative to the
heading) with bound eps (i.u.d.); `runs` configurations (1000). The tables use the iterative
refinement with the exact LP (3.36)-(3.37), at most 10 iterations, stopping when an iteration
reduces the area by less than 0.1%. Fig. 7.9 compares no refinement, the sequential wedges and
the LP for eps in 0.25 ... 2.5 degrees.

JSON: ``E4.json[m][eps]`` with m in ("5", "10") and eps in ("0.5", "1.0", "1.5", "2.0",
"2.5"): ``position_error_m``, ``box_area_m2``, ``heading_error_deg``, ``heading_width_deg``,
``truth_inside_share`` (LP refinement). ``E4.json["refinement"][m][eps][mode]`` (mode in
"none", "sequential", "lp"; eps in "0.25" ... "2.5") holds the same five quantities and
``iterations``, ``time_us`` (mean time of one update).
"""

from __future__ import annotations

import math
import time
from typing import Literal

import numpy as np

from smest import Box, PoseEstimator

from . import _loc_common as C
from ._runner import Context, Result, experiment

TABLE_EPS = [0.5, 1.0, 1.5, 2.0, 2.5]
FIG_EPS = [0.25 * k for k in range(1, 11)]
SIZES = (5, 10)
MODES: dict[str, Literal["lp", "sequential"] | None] = {
    "none": None,
    "sequential": "sequential",
    "lp": "lp",
}
QUANTITIES = (
    "position_error_m",
    "box_area_m2",
    "heading_error_deg",
    "heading_width_deg",
    "truth_inside_share",
)


def fig_key(e: float) -> str:
    return f"{e:g}"


def run_config(item: tuple[int, int, int]) -> dict:
    seed, k, m = item
    rng = np.random.default_rng([seed, 4, m, k])
    lm = C.landmarks(rng, m)
    truth = np.zeros(2)
    heading = float(rng.uniform(-math.pi, math.pi))
    room = Box([-10.0, -10.0], [10.0, 10.0])
    exact = C.bearings(lm, truth, heading)
    out: dict = {}
    for e in FIG_EPS:
        eps = math.radians(e)
        b = C.wrap(exact + rng.uniform(-eps, eps, m))
        row = {}
        for name, mode in MODES.items():
            est = PoseEstimator(lm, room, None)
            t0 = time.perf_counter()
            est.update(b, eps, refine=mode, max_iter=10, min_gain=1e-3)
            dt = time.perf_counter() - t0
            pos, h = est.position, est.heading
            row[name] = (
                float(np.linalg.norm(np.asarray(pos.center) - truth)),
                pos.volume,
                math.degrees(abs(float(C.wrap(h.center - heading)))),
                math.degrees(h.width),
                float(bool(pos.contains(truth)) and h.contains(heading)),
                est.iterations,
                dt,
            )
        out[fig_key(e)] = row
    return out


def _means(vals: list) -> dict:
    return {
        "position_error_m": C.mean([v[0] for v in vals]),
        "box_area_m2": C.mean([v[1] for v in vals]),
        "heading_error_deg": C.mean([v[2] for v in vals]),
        "heading_width_deg": C.mean([v[3] for v in vals]),
        "truth_inside_share": C.mean([v[4] for v in vals]),
        "iterations": C.mean([v[5] for v in vals]),
        "time_us": 1e6 * C.mean([v[6] for v in vals]),
    }


@experiment("E4", "Static pose estimation from relative bearings (with refinement)", 1000)
def run(ctx: Context) -> Result:
    summary: dict = {}
    refinement: dict = {}
    rows = []
    for m in SIZES:
        res = ctx.map(run_config, [(ctx.seed, k, m) for k in range(ctx.runs)], label=f"E4 m={m}")
        refinement[str(m)] = {
            fig_key(e): {name: _means([r[fig_key(e)][name] for r in res]) for name in MODES}
            for e in FIG_EPS
        }
        summary[str(m)] = {
            C.key(e): {q: refinement[str(m)][fig_key(e)]["lp"][q] for q in QUANTITIES}
            for e in TABLE_EPS
        }
        for e in TABLE_EPS:
            rows.append({"landmarks": m, "eps_deg": e, **summary[str(m)][C.key(e)]})
    summary["refinement"] = refinement
    gain_rows = [
        {"landmarks": m, "eps_deg": e, "mode": name, **refinement[str(m)][fig_key(e)][name]}
        for m in SIZES
        for e in FIG_EPS
        for name in MODES
    ]
    figures = []
    if ctx.plot:
        figures += C.sweep_figures(
            ctx,
            refinement,
            FIG_EPS,
            bound_key=fig_key,
            curves=MODES,
            metrics=[
                ("position_error_m", "mean position error (m)"),
                ("box_area_m2", "mean box area (m²)"),
                ("heading_error_deg", "mean heading error (deg)"),
                ("heading_width_deg", "mean heading width (deg)"),
            ],
            xlabel="bearing bound eps (degrees)",
            title="E4 refinement gain",
            stem="E4_refinement",
            sizes=SIZES,
        )
    lines = [
        f"E4 m={m} eps={C.key(e)}: err {summary[str(m)][C.key(e)]['position_error_m']:.3f} m, "
        f"area {summary[str(m)][C.key(e)]['box_area_m2']:.4f} m2, heading err "
        f"{summary[str(m)][C.key(e)]['heading_error_deg']:.3f} deg, width "
        f"{summary[str(m)][C.key(e)]['heading_width_deg']:.3f} deg, inside "
        f"{summary[str(m)][C.key(e)]['truth_inside_share']:.3f}"
        for m in SIZES
        for e in TABLE_EPS
    ]
    return Result(
        summary=summary,
        tables={"E4": rows, "E4_refinement": gain_rows},
        figures=figures,
        lines=lines,
    )
