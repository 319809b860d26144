"""E9 — guaranteed time to contact from a tracked contour (SPEC 8, Figs 7.19-7.25).

A planar textured object (a smooth 8-control-point cubic B-spline outline, 1.2 m x 0.84 m) at
d0 = 10 m is approached at constant speed by a pinhole camera (f = 500 px, 640 x 480): along the
optical axis towards the outline's centre ("centred") or towards a point of the outline
("off_centre"). True tau(0) = 12.5 s, so tau(t) = 12.5 - t; frames every delta = 0.5 s for
t = 0 .. 10 s (21 frames). The 12-state parallelotope tracker with the uniform-approach model runs
with the guesses tau_hat0 in {12.5, 9.5, 15.5}, on contour points with i.u.d. errors
(|e| <= eps_v = 0.5 px, 16 points per frame: input "points") and end to end on rendered frames
(pixel noise +-0.02, edge search along the normals, 32 normals per frame: input "frames"; the
guaranteed tracker certifies every edge under the renderer's stated scene bounds
``ApproachScene.scene_bounds`` — an interval containing the true crossing plus the tangential
slip, no stated pixel bound; the plain model and the Kalman baseline use the former stated
1 px bound). The Kalman baseline runs on the same data with both covariance matchings (inner and
equal-volume ellipsoids) and its bounds at 99% and 99.9%. ``--runs N``: N noise realizations per
configuration (run 0 is the one plotted).

The set-membership tracker runs in its guaranteed mode (``model_error="bounded"``): the
remainder of the linearized model is bounded over the set at every step, under the stated
physical bounds (a uniform approach, eps_w = 0; tau >= 2 delta at every frame; tau(0) anything
positive) — no hand-picked eps_w. The plain model (``model_error="none"``, eps_w = 1e-3, the
former E9 setting) runs on the same data for comparison: with wrong guesses it returns confident
intervals that miss the true tau a frame or two before its set empties. The key that must be 0:
``summary_totals.wrong_frames`` (frames whose true tau is outside a non-empty guaranteed bound).

JSON (``E9.json``):
- ``config``: the parameters above;
- ``runs``: one entry per (approach, input, tau_guess, realization) with ``approach``, ``input``,
  ``tau_guess``, ``realization``, ``t``, ``tau_true``, ``tau_min``, ``tau_nominal``, ``tau_max``
  (arrays over the frames; null after invalidation, "inf" where unbounded), ``volumes``
  (parallelotope volume per frame, 0 after invalidation), ``consistent`` (per frame),
  ``invalidated_at_step`` (frame index at which the feasible set became empty, or null),
  ``invalidated_at_time`` (s, or null), ``truth_inside`` (fraction of consistent frames whose
  true tau is within the bounds), ``time_per_frame_us`` (mean wall time of a tracker step),
  ``wrong_frames`` (frames whose true tau is outside a non-empty bound: must be 0),
  ``plain``: the plain model's ``tau_min``, ``tau_max``, ``consistent``, ``invalidated_at_step``
  and ``wrong_frames`` on the same data, and ``kalman``: a dict keyed ``inner_99``,
  ``inner_999``, ``equal_volume_99``, ``equal_volume_999``, each with ``tau_min``,
  ``tau_nominal``, ``tau_max``, ``consistent`` (innovation gate) and ``truth_inside``;
- ``summary``: one row per (approach, input, tau_guess): mean invalidation step over the
  realizations (null if never), how many realizations were invalidated, mean truth_inside of the
  set-membership and of each Kalman variant, ``sm_wrong_frames`` and ``plain_wrong_frames``
  (sums over the realizations), the mean width of the guaranteed bound over the frames where it
  is finite (``sm_mean_width``) and the last frame's bound of realization 0;
- ``summary_totals``: ``wrong_frames`` (guaranteed mode, all runs: must be 0),
  ``plain_wrong_frames`` (the plain model on the same data) and ``frames`` (consistent frames).
CSV: ``E9_series.csv`` (one row per run and frame) and ``E9_summary.csv``. PNG: bounds vs time per
(approach, input), volumes, Kalman comparison.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ._runner import Context, Result, experiment

TAU0 = 12.5
DELTA = 0.5
FRAMES = 21
GUESSES = (12.5, 9.5, 15.5)
APPROACHES = ("centred", "off_centre")
INPUTS = ("points", "frames")
EPS_W = 1e-3  # the plain model's (and the Kalman baseline's) hand-picked acceleration bound
EPS_W_BOUNDED = 0.0  # guaranteed mode: no deviation from a uniform approach (the scene's class)
EPS_V = 0.5
POINTS = 16
NORMALS = 32
PIXEL_NOISE = 0.02
EDGE_BOUND = 1.0
KALMAN = (("inner", 0.99), ("inner", 0.999), ("equal_volume", 0.99), ("equal_volume", 0.999))

CONFIG: dict[str, Any] = {
    "tau0": TAU0,
    "delta": DELTA,
    "frames": FRAMES,
    "tau_guesses": list(GUESSES),
    "approaches": list(APPROACHES),
    "inputs": list(INPUTS),
    "state": "12",
    "set": "parallelotope",
    "model": "uniform",
    "model_error": "bounded",
    "eps_w_bounded": EPS_W_BOUNDED,
    "min_tau": 2 * DELTA,
    "eps_w": EPS_W,
    "eps_v_px": EPS_V,
    "points_per_frame": POINTS,
    "normals_per_frame": NORMALS,
    "pixel_noise": PIXEL_NOISE,
    "edge_bound_px": EDGE_BOUND,
    "edge_bound_guaranteed": "certified (ApproachScene.scene_bounds)",
    "camera": {"width": 640, "height": 480, "focal_px": 500.0, "distance_m": 10.0},
    "outline": "smest.ttc.ellipse_outline(8, 0.6, 0.42)",
}


def _scene(approach: str, noise: float) -> Any:
    from smest import ttc

    outline = ttc.ellipse_outline(8, 0.6, 0.42)
    target = (0.0, 0.0)
    if approach == "off_centre":
        # A point of the outline: the curve at u = 0 (rightmost part), in the object plane.
        space = ttc.ShapeSpace(outline, 3)
        p = space.evaluate([0.0, 0.0, 1.0, 1.0, 0.0, 0.0], [0.0])[0]
        target = (float(p[0]), float(p[1]))
    return ttc.ApproachScene(outline, tau0=TAU0, target=target, noise=noise)


def _tracker(kind: str, template: np.ndarray, guess: float, **kw: Any) -> Any:
    from smest import ttc

    common: dict[str, Any] = dict(delta=DELTA, eps_w=EPS_W, eps_v=EPS_V, state="12")
    if kind == "sm":
        common["eps_w"] = EPS_W_BOUNDED
        return ttc.ContourTracker(template, 3, "uniform", guess, model_error="bounded", **common)
    if kind == "plain":
        return ttc.ContourTracker(template, 3, "uniform", guess, model_error="none", **common)
    return ttc.KalmanTracker(template, 3, "uniform", guess, **common, **kw)


def _inside(lo: float, hi: float, truth: float) -> bool:
    return bool(lo <= truth <= hi)


def _wrong(lo: list[float], hi: list[float], truth: list[float], ok: list[bool]) -> int:
    """Frames whose true tau is outside a non-empty (consistent) bound."""
    return sum(
        1 for a, b, t, c in zip(lo, hi, truth, ok, strict=True) if c and not _inside(a, b, t)
    )


def run_one(item: dict[str, Any]) -> dict[str, Any]:
    """One (approach, input, guess, realization): the set-membership run and the four Kalman
    variants on the same data. Module-level (runs in a worker process)."""
    approach, source, guess = item["approach"], item["input"], item["tau_guess"]
    rng = np.random.default_rng(item["seed"])
    scene = _scene(approach, PIXEL_NOISE if source == "frames" else 0.0)
    template = scene.contour_control_points(0.0)
    from smest import ttc

    space = ttc.ShapeSpace(template, 3)
    params = np.arange(POINTS) * space.count / POINTS
    ts = DELTA * np.arange(FRAMES)
    data: list[Any] = []
    for k, t in enumerate(ts):
        if source == "points":
            q = space.shape_of(scene.contour_control_points(float(t)))
            pts = space.evaluate(q, params)
            data.append(pts + rng.uniform(-EPS_V, EPS_V, size=pts.shape))
        else:
            data.append(scene.render(float(t), int(item["seed"]) * 1000 + k))

    bounds = scene.scene_bounds

    def feed(tr: Any, frame: Any, certified: bool = False) -> Any:
        if source == "points":
            return tr.step(frame, params)
        if certified:
            return tr.step_frame(frame, scene=bounds)
        return tr.step_frame(frame, edge_bound=EDGE_BOUND)

    tau_true = [TAU0 - float(t) for t in ts]

    def track(
        tr: Any, fields: dict[str, str], certified: bool = False
    ) -> tuple[dict[str, Any], float]:
        """Feed every frame to ``tr`` (frames: certified edges or the stated bound): the series
        ``key: [estimate.attribute per frame]`` of ``fields`` (key -> attribute) and the seconds
        spent in the tracker's steps."""
        out: dict[str, Any] = {k: [] for k in fields}
        spent = 0.0
        for frame in data:
            t0 = time.perf_counter()
            e = feed(tr, frame, certified)
            spent += time.perf_counter() - t0
            for k, attr in fields.items():
                v = getattr(e, attr)
                out[k].append(bool(v) if attr == "consistent" else v)
        return out, spent

    tau = {"tau_min": "tau_min", "tau_nominal": "tau_nominal", "tau_max": "tau_max"}
    sm = _tracker("sm", template, guess)
    series, elapsed = track(
        sm, {**tau, "volumes": "volume", "consistent": "consistent"}, certified=True
    )
    ok = [
        _inside(lo, hi, tt)
        for lo, hi, tt, c in zip(
            series["tau_min"], series["tau_max"], tau_true, series["consistent"], strict=True
        )
        if c
    ]
    inv = sm.invalidated_at
    plain_tr = _tracker("plain", template, guess)
    plain, _ = track(
        plain_tr, {"tau_min": "tau_min", "tau_max": "tau_max", "consistent": "consistent"}
    )
    plain["invalidated_at_step"] = plain_tr.invalidated_at
    plain["wrong_frames"] = _wrong(
        plain["tau_min"], plain["tau_max"], tau_true, plain["consistent"]
    )
    kalman: dict[str, Any] = {}
    for matching, level in KALMAN:
        kf = _tracker("kf", template, guess, matching=matching, confidence=level)
        ks, _ = track(kf, {**tau, "consistent": "consistent"})
        inside = [
            _inside(lo, hi, tt)
            for lo, hi, tt in zip(ks["tau_min"], ks["tau_max"], tau_true, strict=True)
        ]
        ks["truth_inside"] = float(np.mean(inside))
        kalman[f"{matching}_{'99' if level == 0.99 else '999'}"] = ks
    return {
        "approach": approach,
        "input": source,
        "tau_guess": guess,
        "realization": item["realization"],
        "t": ts.tolist(),
        "tau_true": tau_true,
        **series,
        "invalidated_at_step": inv,
        "invalidated_at_time": None if inv is None else float(ts[inv]),
        "truth_inside": float(np.mean(ok)) if ok else None,
        "wrong_frames": _wrong(
            series["tau_min"], series["tau_max"], tau_true, series["consistent"]
        ),
        "time_per_frame_us": 1e6 * elapsed / FRAMES,
        "plain": plain,
        "kalman": kalman,
    }


def _clean(x: float) -> float | None:
    return None if math.isnan(x) else x


def _mean_width(runs: list[dict[str, Any]]) -> float | None:
    """Mean width of the guaranteed bound over the frames where it is finite and consistent."""
    w = [
        hi - lo
        for r in runs
        for lo, hi, c in zip(r["tau_min"], r["tau_max"], r["consistent"], strict=True)
        if c and lo is not None and hi is not None and math.isfinite(hi) and math.isfinite(lo)
    ]
    return float(np.mean(w)) if w else None


def _last_bound(r: dict[str, Any]) -> list[float | None]:
    """[tau_min, tau_true, tau_max] at the last frame (None after invalidation)."""
    return [r["tau_min"][-1], r["tau_true"][-1], r["tau_max"][-1]]


@experiment("E9", "Guaranteed time to contact from a tracked contour", full_runs=5)
def run(ctx: Context) -> Result:
    items = []
    for a_i, approach in enumerate(APPROACHES):
        for s_i, source in enumerate(INPUTS):
            for g_i, guess in enumerate(GUESSES):
                for rep in range(ctx.runs):
                    seed = int(ctx.rng(9, a_i, s_i, g_i, rep).integers(0, 2**31 - 1))
                    items.append(
                        {
                            "approach": approach,
                            "input": source,
                            "tau_guess": guess,
                            "realization": rep,
                            "seed": seed,
                        }
                    )
    runs = ctx.map(run_one, items, label="E9")
    for r in runs:
        for key in ("tau_min", "tau_nominal", "tau_max"):
            r[key] = [_clean(v) for v in r[key]]
            for kv in r["kalman"].values():
                kv[key] = [_clean(v) for v in kv[key]]
            if key in r["plain"]:
                r["plain"][key] = [_clean(v) for v in r["plain"][key]]

    series_rows = []
    for r in runs:
        for k, t in enumerate(r["t"]):
            row: dict[str, Any] = {
                "approach": r["approach"],
                "input": r["input"],
                "tau_guess": r["tau_guess"],
                "realization": r["realization"],
                "frame": k,
                "t": t,
                "tau_true": r["tau_true"][k],
                "tau_min": r["tau_min"][k],
                "tau_nominal": r["tau_nominal"][k],
                "tau_max": r["tau_max"][k],
                "volume": r["volumes"][k],
                "consistent": r["consistent"][k],
            }
            for name, kv in r["kalman"].items():
                row[f"kf_{name}_min"] = kv["tau_min"][k]
                row[f"kf_{name}_max"] = kv["tau_max"][k]
            series_rows.append(row)

    summary_rows = []
    lines = []
    for approach in APPROACHES:
        for source in INPUTS:
            for guess in GUESSES:
                sel = [
                    r
                    for r in runs
                    if r["approach"] == approach
                    and r["input"] == source
                    and r["tau_guess"] == guess
                ]
                inv = [
                    r["invalidated_at_step"] for r in sel if r["invalidated_at_step"] is not None
                ]
                inside = [r["truth_inside"] for r in sel if r["truth_inside"] is not None]
                srow: dict[str, Any] = {
                    "approach": approach,
                    "input": source,
                    "tau_guess": guess,
                    "realizations": len(sel),
                    "invalidated": len(inv),
                    "mean_invalidated_at_step": float(np.mean(inv)) if inv else None,
                    "sm_truth_inside": float(np.mean(inside)) if inside else None,
                    "sm_wrong_frames": int(sum(r["wrong_frames"] for r in sel)),
                    "plain_wrong_frames": int(sum(r["plain"]["wrong_frames"] for r in sel)),
                    "plain_invalidated": sum(
                        1 for r in sel if r["plain"]["invalidated_at_step"] is not None
                    ),
                    "sm_mean_width": _mean_width(sel),
                    "sm_last_bound": _last_bound(sel[0]),
                    "time_per_frame_us": float(np.mean([r["time_per_frame_us"] for r in sel])),
                }
                for name in sel[0]["kalman"]:
                    srow[f"kf_{name}_truth_inside"] = float(
                        np.mean([r["kalman"][name]["truth_inside"] for r in sel])
                    )
                summary_rows.append(srow)
                lines.append(
                    f"{approach:10s} {source:6s} tau_hat0={guess:4.1f}: invalidated "
                    f"{len(inv)}/{len(sel)} (mean frame {srow['mean_invalidated_at_step']}), "
                    f"truth inside {srow['sm_truth_inside']}, wrong frames "
                    f"{srow['sm_wrong_frames']} (plain model: {srow['plain_wrong_frames']}), "
                    f"{srow['time_per_frame_us']:.0f} us/frame"
                )

    figures = []
    if ctx.plot:
        from smest.plot import ttc as plot_ttc

        first = [r for r in runs if r["realization"] == 0]
        for approach in APPROACHES:
            for source in INPUTS:
                sel = [r for r in first if r["approach"] == approach and r["input"] == source]
                fig = plot_ttc.bounds_figure(sel, f"E9 {approach}, from {source}")
                figures.append(ctx.save_figure(fig, f"E9_bounds_{approach}_{source}"))
                fig = plot_ttc.kalman_figure(
                    [r for r in sel if r["tau_guess"] == TAU0][0],
                    f"E9 Kalman vs set-membership, {approach}, from {source}",
                )
                figures.append(ctx.save_figure(fig, f"E9_kalman_{approach}_{source}"))
        figures.append(ctx.save_figure(plot_ttc.volume_figure(first), "E9_volume"))

    return Result(
        summary={
            "config": CONFIG,
            "runs": runs,
            "summary": summary_rows,
            "summary_totals": {
                "wrong_frames": int(sum(r["wrong_frames"] for r in runs)),
                "plain_wrong_frames": int(sum(r["plain"]["wrong_frames"] for r in runs)),
                "frames": int(sum(sum(r["consistent"]) for r in runs)),
            },
        },
        tables={"E9_series": series_rows, "E9_summary": summary_rows},
        figures=figures,
        lines=lines,
    )
