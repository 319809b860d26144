"""E8 — dynamic cooperative localization and mapping (SPEC 8, Figs 7.17-7.18).

4 robots and 10 landmarks over about 8000 m^2: a square of side sqrt(8000) = 89.4 m centred at
the origin, features restricted to the disc of radius 50 m (the square's corners cut off) so that
every feature stays within the 100 m sensor reach and all features are seen at every step.
Robots follow rough circles of different radii (12, 18, 24, 30 m; random centres, start angles
and +-10% radial jitter of the waypoints), one lap in ``STEPS`` = 35 steps. Odometry: the reading
u is the planned displacement; the true one is u - w with w uniform in |w_a| <= 10% |u| per axis
(the bound the filters use). Sensor as in E7: eps_theta = 3 degrees, eps_d = kappa_d d^2,
kappa_d = 0.002 (guaranteed range interval of the measured range). Every robot measures every
other feature at every step.

Team (CLAM): one map fusion (SPEC 6.2) of the self-centred maps of the first measurements
initializes the team filter (SPEC 6.1), then 35 team steps with all measurements. Alone: each
robot runs the same filter with one robot (= box SM-SLAM, Table 4.1) on its own landmark
measurements, in its own start frame.

JSON: ``steps``; ``team_robot_uncertainty_m2`` / ``team_landmark_uncertainty_m2`` (mean over the
runs of the total box area, per step); ``alone_robot_uncertainty_m2`` (sum over the 4 robots of
their own-filter robot areas); ``alone_robot_uncertainty_per_robot_m2`` and
``alone_landmark_uncertainty_m2`` (one curve per robot); ``final_robot_reduction_pct`` (team vs
the alone sum, last step), ``final_landmark_reduction_vs_best_alone_pct``;
``truth_inside_share`` ({"team", "alone"}: share of runs whose sets contained the truth at every
step — the team up to one translation, fixed by the fusion); ``outliers`` (must be 0);
``us_per_team_step``; errors of the center estimate (scoring against ground truth, distances of
the box centers to the true positions, mean over the runs): ``team_robot_center_error_m``,
``team_landmark_center_error_m``, ``alone_robot_center_error_m``,
``alone_landmark_center_error_m`` (per step, mean over the features) and ``center_error``
({"team_robot", "team_landmark", "alone_robot", "alone_landmark"} -> {"mean", "max"} over every
step, feature and run). The team map is compared after the one translation of its containment
check (the midpoint of the translations feasible at every step); each robot alone in its own
start frame (its start is its origin, as in its containment check). CSV ``E8_uncertainty.csv``
(also the per-step center errors); figures ``E8_uncertainty.png``, ``E8_map.png``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from smest.fusion import TeamSlam, quadratic_range_interval

from ._runner import Context, Result, experiment

N_ROBOTS = 4
N_LANDMARKS = 10
STEPS = 35
SIDE = float(np.sqrt(8000.0))
DISC = 50.0
RADII = (12.0, 18.0, 24.0, 30.0)
RHO = 0.10
KAPPA_D = 0.002
EPS_THETA = np.radians(3.0)
CENTER_ERRORS = ("team_robot", "team_landmark", "alone_robot", "alone_landmark")


def world(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Landmarks (m, 2) and planned waypoints (STEPS + 1, n, 2)."""
    half = SIDE / 2
    lm: list[np.ndarray] = []
    while len(lm) < N_LANDMARKS:
        p = rng.uniform(-half, half, 2)
        if np.hypot(*p) <= DISC:
            lm.append(p)
    way = np.empty((STEPS + 1, N_ROBOTS, 2))
    for i, r in enumerate(RADII):
        reach = DISC - 2.0 - 1.1 * r
        while True:
            c = rng.uniform(-reach, reach, 2)
            if np.hypot(*c) <= reach:
                break
        a0 = rng.uniform(0, 2 * np.pi)
        a = a0 + 2 * np.pi * np.arange(STEPS + 1) / STEPS
        rr = r * (1 + rng.uniform(-0.1, 0.1, STEPS + 1))
        way[:, i, 0] = c[0] + rr * np.cos(a)
        way[:, i, 1] = c[1] + rr * np.sin(a)
    return np.array(lm), way


def measure(
    rng: np.random.Generator, robots: np.ndarray, landmarks: np.ndarray
) -> dict[str, np.ndarray]:
    """Every robot measures every other feature (batch arrays, features robots first)."""
    feats = np.vstack([robots, landmarks])
    obs, tgt = [], []
    for j in range(len(robots)):
        for f in range(len(feats)):
            if f != j:
                obs.append(j)
                tgt.append(f)
    o, t = np.array(obs), np.array(tgt)
    d = feats[t] - robots[o]
    dist = np.hypot(d[:, 0], d[:, 1])
    meas = dist + rng.uniform(-1, 1, len(dist)) * KAPPA_D * dist**2
    centre, eps = quadratic_range_interval(meas, KAPPA_D)
    bearing = np.arctan2(d[:, 1], d[:, 0]) + rng.uniform(-EPS_THETA, EPS_THETA, len(dist))
    return {"observers": o, "targets": t, "ranges": centre, "bearings": bearing, "eps_range": eps}


def _boxes_contain(bounds: np.ndarray, x: np.ndarray) -> bool:
    tol = 1e-9 * (1 + np.abs(x))
    return bool(np.all(bounds[:, :, 0] - tol <= x) and np.all(x <= bounds[:, :, 1] + tol))


def _areas(bounds: np.ndarray) -> np.ndarray:
    w = bounds[:, :, 1] - bounds[:, :, 0]
    return np.where(np.isnan(w).any(axis=1), np.inf, w[:, 0] * w[:, 1])


def _center_distances(bounds: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Distances of the box centers to the points ``x`` (NaN for an unbounded box)."""
    c = 0.5 * (bounds[:, :, 0] + bounds[:, :, 1])
    d = np.hypot(*(c - x).T)
    return np.where(np.isfinite(d), d, np.nan)


def run_one(item: tuple[int, int]) -> dict[str, Any]:
    """One configuration (module-level: runs in a worker process)."""
    seed, run = item
    rng = np.random.default_rng([seed, 8, run])
    landmarks, way = world(rng)
    truth = way[0].copy()
    n, m = N_ROBOTS, N_LANDMARKS
    team = TeamSlam(n, m)
    z = measure(rng, truth, landmarks)
    eb = np.full(len(z["targets"]), EPS_THETA)
    team.initialize(z["observers"], z["targets"], z["ranges"], z["bearings"], z["eps_range"], eb)
    alone = [TeamSlam(1, m) for _ in range(n)]
    start = truth.copy()

    def alone_update(z: dict[str, np.ndarray], u: np.ndarray | None, e: np.ndarray | None) -> None:
        for i in range(n):
            sel = (z["observers"] == i) & (z["targets"] >= n)
            args = (
                np.zeros(sel.sum(), dtype=np.int64),
                z["targets"][sel] - n + 1,
                z["ranges"][sel],
                z["bearings"][sel],
                z["eps_range"][sel],
                EPS_THETA,
            )
            if u is None or e is None:
                alone[i].update(0, *args[1:])
            else:
                alone[i].step(u[i : i + 1], e[i : i + 1], *args)

    alone_update(z, None, None)
    rows = np.empty((STEPS + 1, 2 + 2 * n))
    # Team centers and truths per step (the errors need the final translation); the alone
    # errors per step: (robots, landmarks) distances of every robot's own filter.
    team_centers, team_truths = [], []
    alone_err = np.full((STEPS + 1, 2, n, max(1, m)), np.nan)
    lo_t, hi_t = np.full(2, -np.inf), np.full(2, np.inf)
    team_ok, alone_ok = True, True
    us = 0.0
    for k in range(STEPS + 1):
        if k > 0:
            u = way[k] - way[k - 1]
            e = RHO * np.linalg.norm(u, axis=1)
            truth = truth + u - rng.uniform(-1, 1, (n, 2)) * e[:, None]
            z = measure(rng, truth, landmarks)
            eb = np.full(len(z["targets"]), EPS_THETA)
            eps2 = np.repeat(e[:, None], 2, axis=1)
            t0 = time.perf_counter()
            team.step(
                u,
                eps2,
                z["observers"],
                z["targets"],
                z["ranges"],
                z["bearings"],
                z["eps_range"],
                eb,
            )
            us += 1e6 * (time.perf_counter() - t0)
            alone_update(z, u, eps2)
        both = np.vstack([team.robots, team.landmarks])
        x = np.vstack([truth, landmarks])
        lo_t = np.maximum(lo_t, np.max(both[:, :, 0] - x, axis=0))
        hi_t = np.minimum(hi_t, np.min(both[:, :, 1] - x, axis=0))
        team_ok &= bool(np.all(lo_t <= hi_t + 1e-9 * (1 + np.abs(lo_t))))
        team_centers.append(0.5 * (both[:, :, 0] + both[:, :, 1]))
        team_truths.append(x)
        rows[k, 0] = _areas(team.robots).sum()
        rows[k, 1] = _areas(team.landmarks).sum()
        for i in range(n):
            a = alone[i]
            alone_ok &= _boxes_contain(a.robots, (truth[i] - start[i])[None, :])
            alone_ok &= _boxes_contain(a.landmarks, landmarks - start[i])
            rows[k, 2 + i] = _areas(a.robots).sum()
            rows[k, 2 + n + i] = _areas(a.landmarks).sum()
            alone_err[k, 0, i, 0] = _center_distances(a.robots, (truth[i] - start[i])[None, :])[0]
            alone_err[k, 1, i, :m] = _center_distances(a.landmarks, landmarks - start[i])
    # The team's translation: the containment check's (midpoint of the feasible ones), or the
    # mean offset when the truth was not inside (team_ok then reports it).
    tc, tx = np.array(team_centers), np.array(team_truths)
    finite = np.isfinite(tc).all(axis=2)
    t = 0.5 * (lo_t + hi_t) if team_ok else np.mean((tc - tx)[finite], axis=0)
    d = np.hypot(*np.moveaxis(tc - tx - t, 2, 0))
    team_err = np.where(finite, d, np.nan)
    outliers = len(team.outliers) + sum(len(a.outliers) for a in alone)
    return {
        "rows": rows,
        "team_ok": team_ok,
        "alone_ok": alone_ok,
        "outliers": outliers,
        "us_per_step": us / STEPS,
        "landmarks": landmarks,
        "way": way,
        "team_map": np.vstack([team.robots, team.landmarks]),
        "truth": truth,
        "team_robot_err": team_err[:, :n],
        "team_landmark_err": team_err[:, n:],
        "alone_robot_err": alone_err[:, 0, :, 0],
        "alone_landmark_err": alone_err[:, 1, :, :m],
    }


@experiment("E8", "Dynamic CLAM: team filter vs each robot alone (Figs 7.17-7.18)", full_runs=100)
def run(ctx: Context) -> Result:
    res = ctx.map(run_one, [(ctx.seed, r) for r in range(ctx.runs)], label="E8 runs")
    rows = np.mean([r["rows"] for r in res], axis=0)
    n = N_ROBOTS
    steps = list(range(STEPS + 1))
    team_r, team_l = rows[:, 0], rows[:, 1]
    alone_r = rows[:, 2 : 2 + n]
    alone_l = rows[:, 2 + n :]
    alone_sum = alone_r.sum(axis=1)
    share_team = float(np.mean([r["team_ok"] for r in res]))
    share_alone = float(np.mean([r["alone_ok"] for r in res]))
    fin_r = 100 * (1 - team_r[-1] / alone_sum[-1])
    fin_l = 100 * (1 - team_l[-1] / alone_l[-1].min())
    err: dict[str, np.ndarray] = {
        key: np.array([r[f"{key}_err"] for r in res]) for key in CENTER_ERRORS
    }
    # Per step: mean over runs and features (the last axes); overall mean and max.
    err_curve = {
        key: np.nanmean(v.reshape(v.shape[0], v.shape[1], -1), axis=(0, 2))
        for key, v in err.items()
    }
    err_stats = {
        key: {"mean": float(np.nanmean(v)), "max": float(np.nanmax(v))} for key, v in err.items()
    }
    summary = {
        "steps": steps,
        "team_robot_uncertainty_m2": team_r,
        "team_landmark_uncertainty_m2": team_l,
        "alone_robot_uncertainty_m2": alone_sum,
        "alone_robot_uncertainty_per_robot_m2": alone_r.T,
        "alone_landmark_uncertainty_m2": alone_l.T,
        "final_robot_reduction_pct": fin_r,
        "final_landmark_reduction_vs_best_alone_pct": fin_l,
        "truth_inside_share": {"team": share_team, "alone": share_alone},
        "outliers": int(sum(r["outliers"] for r in res)),
        "us_per_team_step": float(np.mean([r["us_per_step"] for r in res])),
        **{f"{key}_center_error_m": err_curve[key] for key in CENTER_ERRORS},
        "center_error": err_stats,
    }
    table = []
    for k in steps:
        row: dict[str, Any] = {
            "step": k,
            "team_robot_m2": team_r[k],
            "team_landmark_m2": team_l[k],
            "alone_robot_sum_m2": alone_sum[k],
        }
        for key in CENTER_ERRORS:
            row[f"{key}_center_error_m"] = err_curve[key][k]
        for i in range(n):
            row[f"alone_robot{i}_robot_m2"] = alone_r[k, i]
            row[f"alone_robot{i}_landmark_m2"] = alone_l[k, i]
        table.append(row)
    figures = []
    if ctx.plot:
        from smest.plot.fusion import team_map, team_uncertainty

        figures.append(
            ctx.save_figure(
                team_uncertainty(
                    steps,
                    {"robot": team_r, "landmark": team_l},
                    {"robot": alone_r.T, "landmark": alone_l.T},
                ),
                "E8_uncertainty",
            )
        )
        r0 = res[0]
        figures.append(
            ctx.save_figure(
                team_map(r0["team_map"], r0["way"], r0["landmarks"], r0["truth"], N_ROBOTS),
                "E8_map",
            )
        )
    lines = [
        f"E8 final total robot uncertainty: team {team_r[-1]:.3g} m^2, robots alone "
        f"{alone_sum[-1]:.3g} m^2 ({fin_r:.1f}% less)",
        f"E8 final total landmark uncertainty: team {team_l[-1]:.3g} m^2, best robot alone "
        f"{alone_l[-1].min():.3g} m^2 ({fin_l:.1f}% less)",
        f"E8 truth inside at every step: team {share_team:.3f}, alone {share_alone:.3f}; "
        f"outliers {summary['outliers']}; {summary['us_per_team_step']:.1f} us per team step",
        "E8 center error (m), mean / max over steps, features and runs: "
        + ", ".join(
            f"{key.replace('_', ' ')} {err_stats[key]['mean']:.3f} / {err_stats[key]['max']:.3f}"
            for key in CENTER_ERRORS
        ),
    ]
    return Result(summary=summary, tables={"E8_uncertainty": table}, figures=figures, lines=lines)
