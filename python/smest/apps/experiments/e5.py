"""E5: dynamic pose estimation (SPEC 8, Figs 7.10-7.11).

Room 20 x 20 m, 5 landmarks, bearing bound 2 degrees, motion bounds [0.2 m, 0.2 m, 2 deg]
(G = I, world-frame increments), initial position box with half-widths (5, 5) around (5, -5),
heading unknown in [-pi, pi]; the robot drives a rough square counter-clockwise for 30 steps,
facing its direction of motion (the heading crosses ±pi on the west leg). `runs` noise
realizations (100); sequential refinement (at most 10 iterations).

JSON: ``E5.json`` with ``box_area_m2``, ``position_error_m``, ``heading_width_deg``,
``heading_error_deg`` (lists: mean over realizations at steps 0..30), ``truth_inside_share`` and
``time_us`` (mean time of one step: prediction + update).
"""

from __future__ import annotations

import math
import time

import numpy as np

from smest import Box, PoseEstimator

from . import _loc_common as C
from ._runner import Context, Result, experiment

STEPS = 30
EPS = math.radians(2.0)
EPS_U = np.array([0.2, 0.2, math.radians(2.0)])


def square() -> tuple[np.ndarray, float, np.ndarray]:
    """Start (x, y), start heading and the 30 nominal moves [dx, dy, dtheta] (a 6 m square)."""
    legs = [(0.0, 0.8), (math.pi / 2, 0.8), (math.pi, 0.8), (-math.pi / 2, 0.8)]
    moves, prev = [], 0.0
    for k in range(STEPS):
        h, d = legs[min(3, int(k / 7.5))]
        moves.append([d * math.cos(h), d * math.sin(h), float(C.wrap(h - prev))])
        prev = h
    return np.array([2.0, -6.0]), 0.0, np.array(moves)


def landmarks(seed: int) -> np.ndarray:
    return C.landmarks(np.random.default_rng([seed, 5]), 5)


def run_realization(item: tuple[int, int]) -> dict:
    seed, k = item
    lm = landmarks(seed)
    rng = np.random.default_rng([seed, 5, k])
    p, th, moves = square()
    th = float(th)
    est = PoseEstimator(lm, Box.from_center([5.0, -5.0], [5.0, 5.0]), None)
    area, err, hw, he, inside, dt = [], [], [], [], True, 0.0
    for step in range(STEPS + 1):
        t0 = time.perf_counter()
        if step > 0:
            u = moves[step - 1]
            w = rng.uniform(-EPS_U, EPS_U)
            p = p + u[:2] + w[:2]
            th = float(C.wrap(th + u[2] + w[2]))
            est.predict(u, EPS_U)
        b = C.wrap(C.bearings(lm, p, th) + rng.uniform(-EPS, EPS, len(lm)))
        t1 = time.perf_counter()
        est.update(b, EPS, refine="sequential", max_iter=10)
        dt += (time.perf_counter() - t1) + (t1 - t0 if step > 0 else 0.0)
        pos, h = est.position, est.heading
        area.append(pos.volume)
        err.append(float(np.linalg.norm(np.asarray(pos.center) - p)))
        hw.append(math.degrees(h.width))
        he.append(math.degrees(abs(float(C.wrap(h.center - th)))))
        inside = inside and bool(pos.contains(p)) and h.contains(th)
    return {"area": area, "err": err, "hw": hw, "he": he, "inside": inside, "dt": dt / (STEPS + 1)}


@experiment("E5", "Dynamic pose estimation (rough square, 30 steps)", 100)
def run(ctx: Context) -> Result:
    res = ctx.map(run_realization, [(ctx.seed, k) for k in range(ctx.runs)], label="E5")
    summary = {
        "box_area_m2": np.mean([r["area"] for r in res], axis=0).tolist(),
        "position_error_m": np.mean([r["err"] for r in res], axis=0).tolist(),
        "heading_width_deg": np.mean([r["hw"] for r in res], axis=0).tolist(),
        "heading_error_deg": np.mean([r["he"] for r in res], axis=0).tolist(),
        "truth_inside_share": C.mean([float(r["inside"]) for r in res]),
        "time_us": 1e6 * C.mean([r["dt"] for r in res]),
    }
    rows = [
        {
            "step": k,
            **{
                q: summary[q][k]
                for q in (
                    "box_area_m2",
                    "position_error_m",
                    "heading_width_deg",
                    "heading_error_deg",
                )
            },
        }
        for k in range(STEPS + 1)
    ]
    figures = []
    if ctx.plot:
        from smest.plot.localization import localization_figure, series_figure

        steps = list(range(STEPS + 1))
        for name, curves in (
            (
                "position",
                {"box area (m²)": "box_area_m2", "position error (m)": "position_error_m"},
            ),
            (
                "heading",
                {
                    "heading width (deg)": "heading_width_deg",
                    "heading error (deg)": "heading_error_deg",
                },
            ),
        ):
            series = {label: summary[key] for label, key in curves.items()}
            fig = series_figure(
                steps, series, "step", "mean over realizations", f"E5: {name}", logy=True
            )
            figures.append(ctx.save_figure(fig, f"E5_{name}"))
        p0, _, moves = square()
        fig = localization_figure(
            landmarks(ctx.seed),
            {"initial box": Box.from_center([5.0, -5.0], [5.0, 5.0])},
            truth=p0,
            title="E5: landmarks, initial box, nominal square",
        )
        path = np.vstack([p0, p0 + np.cumsum(moves[:, :2], axis=0)])
        fig.axes[0].plot(path[:, 0], path[:, 1], "r--", linewidth=1)
        figures.append(ctx.save_figure(fig, "E5_trajectory"))
    lines = [
        f"E5: final box area {summary['box_area_m2'][-1]:.4f} m2, final heading width "
        f"{summary['heading_width_deg'][-1]:.3f} deg, "
        f"truth inside {summary['truth_inside_share']:.3f}, "
        f"{summary['time_us']:.0f} us/step"
    ]
    return Result(summary=summary, tables={"E5": rows}, figures=figures, lines=lines)
