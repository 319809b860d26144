"""E3: dynamic localization (SPEC 8, Figs 7.5-7.8).

One trajectory of 16 steps in the 20 m room, p(k+1) = p(k) + u(k) + w(k), |w_i| <= 0.2 m
(i.u.d.); two scenarios: 5 landmarks with a 5 degree absolute bound ("abs5") and 8 landmarks
with a 20% relative bound ("rel8"); `runs` noise realizations (100); prior the room; every pair
measured at every step (after the prediction).

JSON: ``E3.json[scenario][shape]`` with ``area_m2`` and ``position_error_m`` (lists: the mean
over realizations at each step 0..16), ``truth_inside_share`` and ``time_us`` (mean time of one
step: prediction + all pairs).
"""

from __future__ import annotations

import math
import time

import numpy as np

from smest import Box, VisualAngleLocalizer

from . import _loc_common as C
from ._runner import Context, Result, experiment

STEPS = 16
EPS_W = 0.2
SCENARIOS = {"abs5": (5, math.radians(5.0), False), "rel8": (8, 0.2, True)}
SHAPES = ("box", "parallelotope")


def trajectory() -> tuple[np.ndarray, np.ndarray]:
    """Start point and the 16 nominal moves (a smooth arc across the room)."""
    k = np.arange(STEPS)
    u = np.stack([0.8 * np.ones(STEPS), 0.6 * np.cos(k / 3.0)], axis=1)
    return np.array([-6.0, -3.0]), u


def scenario_landmarks(seed: int, m: int) -> np.ndarray:
    return C.landmarks(np.random.default_rng([seed, 3, m]), m)


def run_realization(item: tuple[int, int, str]) -> dict:
    seed, k, scen = item
    m, bound, relative = SCENARIOS[scen]
    lm = scenario_landmarks(seed, m)
    rng = np.random.default_rng([seed, 3, k, m])
    p0, us = trajectory()
    room = Box([-10.0, -10.0], [10.0, 10.0])
    i, j = C.pairs(m)
    truths = [p0]
    for u in us:
        truths.append(truths[-1] + u + rng.uniform(-EPS_W, EPS_W, 2))
    meas = []
    for p in truths:
        theta = C.visual_angles(lm, p)
        if relative:
            meas.append(theta * (1.0 + rng.uniform(-bound, bound, len(i))))
        else:
            meas.append(C.wrap(theta + rng.uniform(-bound, bound, len(i))))
    out: dict = {}
    for shape in SHAPES:
        loc = VisualAngleLocalizer(lm, room, shape=shape)
        area, err, inside, dt = [], [], True, 0.0
        for step, p in enumerate(truths):
            t0 = time.perf_counter()
            if step > 0:
                loc.predict(us[step - 1], EPS_W)
            loc.update(i, j, meas[step], bound, relative=relative)
            dt += time.perf_counter() - t0
            area.append(loc.area)
            err.append(float(np.linalg.norm(loc.center - p)))
            inside = inside and bool(loc.set.contains(p))
        out[shape] = (area, err, inside, dt / len(truths))
    return out


@experiment("E3", "Dynamic localization from visual angles (16 steps)", 100)
def run(ctx: Context) -> Result:
    summary: dict = {}
    rows = []
    for scen in SCENARIOS:
        res = ctx.map(
            run_realization, [(ctx.seed, k, scen) for k in range(ctx.runs)], label=f"E3 {scen}"
        )
        summary[scen] = {}
        for shape in SHAPES:
            area = np.mean([r[shape][0] for r in res], axis=0)
            err = np.mean([r[shape][1] for r in res], axis=0)
            summary[scen][shape] = {
                "area_m2": area.tolist(),
                "position_error_m": err.tolist(),
                "truth_inside_share": C.mean([float(r[shape][2]) for r in res]),
                "time_us": 1e6 * C.mean([r[shape][3] for r in res]),
            }
            for step in range(STEPS + 1):
                rows.append(
                    {
                        "scenario": scen,
                        "shape": shape,
                        "step": step,
                        "area_m2": area[step],
                        "position_error_m": err[step],
                    }
                )
    figures = []
    if ctx.plot:
        from smest.plot.localization import localization_figure, series_figure

        steps = list(range(STEPS + 1))
        for scen in SCENARIOS:
            for metric, label in (
                ("area_m2", "mean area (m²)"),
                ("position_error_m", "mean position error (m)"),
            ):
                series = {s: summary[scen][s][metric] for s in SHAPES}
                fig = series_figure(
                    steps, series, "step", label, f"E3 {scen}", logy=metric == "area_m2"
                )
                figures.append(ctx.save_figure(fig, f"E3_{metric}_{scen}"))
        m = SCENARIOS["abs5"][0]
        lm = scenario_landmarks(ctx.seed, m)
        p0, us = trajectory()
        fig = localization_figure(lm, {}, truth=p0, title="E3: landmarks (abs5) and start")
        ax = fig.axes[0]
        path = np.vstack([p0, p0 + np.cumsum(us, axis=0)])
        ax.plot(path[:, 0], path[:, 1], "r--", linewidth=1)
        figures.append(ctx.save_figure(fig, "E3_trajectory"))
    lines = [
        f"E3 {scen} {s}: final area {summary[scen][s]['area_m2'][-1]:.4f} m2, final error "
        f"{summary[scen][s]['position_error_m'][-1]:.3f} m, "
        f"{summary[scen][s]['time_us']:.0f} us/step"
        for scen in SCENARIOS
        for s in SHAPES
    ]
    return Result(summary=summary, tables={"E3": rows}, figures=figures, lines=lines)
