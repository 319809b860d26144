"""``smest mrclam --team --compass-deg 2`` (the compass team mode) on small files written in the
MRCLAM format by the tests (three robots, landmark and robot sightings; the real data are never
copied), plus a short run on the
real data when ``shared/data/mrclam6`` beside the repository (or $SMEST_MRCLAM, see
``conftest.mrclam_data``) exists."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import mrclam_data, run_smest, write_mrclam_files
from smest.apps.mrclam.team import run_alone, run_team
from smest.apps.mrclam.team_log import build_team_log, widen_for_lag
from smest.datasets import mrclam

BARCODES = {1: 5, 2: 14, 3: 41, 6: 63, 7: 81, 8: 7, 9: 70, 10: 45}  # subject -> barcode
LANDMARKS = {6: (2.0, 1.0), 7: (-1.5, 2.5), 8: (0.5, -2.0), 9: (3.0, -1.0), 10: (-2.0, -1.0)}
ROBOTS = {1: (0.12, 0.1), 2: (0.1, -0.12), 3: (0.08, 0.15)}  # v, omega
REAL = mrclam_data()
T0 = 1248444000.0


def _truth(n: int, v: float, w: float, t: np.ndarray) -> tuple[np.ndarray, ...]:
    s = np.clip(t - T0 - 0.25, 0.0, None)  # commands take effect 0.25 s late
    th0 = 0.7 * n
    th = th0 + w * s
    x = 0.6 * n - 1.0 + v / w * (np.sin(th) - np.sin(th0))
    y = 0.3 * n - v / w * (np.cos(th) - np.cos(th0))
    return x, y, th


def write_team_dataset(root: Path, seed: int = 0, duration: float = 30.0, outlier: bool = False):
    """Three robots on circles, commands at 50 Hz, ground truth at 60 Hz, each robot measuring
    every landmark and robot within 5 m every 0.3 s (robots out of phase), small noise; with
    ``outlier``, one landmark range off by 3 m."""
    rng = np.random.default_rng(seed)
    robots = {}
    tg = T0 + np.arange(0.0, duration, 1 / 60)
    truth = {n: _truth(n, v, w, tg) for n, (v, w) in ROBOTS.items()}
    for n, (v, w) in ROBOTS.items():
        tc = T0 + np.arange(0.0, duration, 0.02)
        odo = np.column_stack([tc, np.full(tc.shape, v), np.full(tc.shape, w)])
        x, y, th = truth[n]
        gt = np.column_stack([tg, x, y, np.angle(np.exp(1j * th))])
        rows = []
        for tm in T0 + 1.0 + 0.1 * n + np.arange(0.0, duration - 2.0, 0.3):
            p = np.array([np.interp(tm, tg, x), np.interp(tm, tg, y)])
            h = np.interp(tm, tg, th)
            targets = dict(LANDMARKS)
            for o in ROBOTS:
                if o != n:
                    targets[o] = (np.interp(tm, tg, truth[o][0]), np.interp(tm, tg, truth[o][1]))
            for subj, pos in targets.items():
                q = np.asarray(pos) - p
                d = np.hypot(*q)
                if d < 5.0:
                    r = d * (1 + rng.uniform(-0.03, 0.03))
                    b = np.arctan2(q[1], q[0]) - h + rng.uniform(-0.01, 0.01)
                    b = np.angle(np.exp(1j * b))
                    rows.append(f"{tm:.3f} \t {BARCODES[subj]} \t {r:.3f} \t {b:.3f}\n")
        if outlier and n == 2:
            parts = rows[40].split()
            rows[40] = f"{parts[0]} \t {BARCODES[6]} \t {float(parts[2]) + 3.0:.3f} \t {parts[3]}\n"
        rows.insert(3, f"{T0 + 1.0:.3f} \t 99 \t 1.000 \t 0.000\n")  # unknown barcode
        robots[n] = (odo, gt, rows)
    write_mrclam_files(root, BARCODES, LANDMARKS, robots)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return run_smest("mrclam", "--team", "--compass-deg", "2", *args)


TOP_KEYS = {
    "robots",
    "steps",
    "period_s",
    "init",
    "compass_deg",
    "team",
    "alone",
    "robot_uncertainty_reduction_pct",
    "landmark_uncertainty_reduction_pct",
    "landmark_uncertainty_reduction_vs_best_pct",
    "landmarks_compared",
    "robot_sightings",
    "landmark_measurements",
    "robot_sighting_within_bounds_share",
    "calibration",
    "series",
}
COMMON = {
    "robot_inside_share",
    "landmarks_inside_share",
    "landmarks_bounded",
    "outliers",
    "us_per_step",
    "mean_robot_uncertainty_m2",
    "final_robot_uncertainty_m2",
    "final_landmark_uncertainty_m2",
}


def check_report(path: Path, robots: list[int]) -> dict:
    rep = json.loads(path.read_text())
    assert set(rep) == TOP_KEYS
    assert rep["robots"] == robots
    extra = {"outliers_by_stage", "outlier_list", "robot_mean_area_m2", "robot_known_steps"}
    assert set(rep["team"]) == COMMON | extra
    assert len(rep["team"]["outlier_list"]) == rep["team"]["outliers"]
    assert set(rep["alone"]) == {str(n) for n in robots}
    for a in rep["alone"].values():
        assert set(a) == COMMON and 0.0 <= a["robot_inside_share"] <= 1.0
    assert set(rep["team"]["robot_inside_share"]) == {str(n) for n in robots}
    assert rep["team"]["us_per_step"] > 0 and isinstance(rep["team"]["outliers"], int)
    s = rep["series"]
    assert len(s["t"]) == len(s["team_robot_m2"]) == len(s["alone_robot_m2"])
    assert set(s["alone_landmark_m2"]) == {str(n) for n in robots}
    return rep


def team_report(data: Path, report: Path, *extra: str, robots=(1, 2, 3)) -> dict:
    """``smest mrclam --team --data DATA --json REPORT --no-plot EXTRA``: it succeeds, and
    its report (checked by :func:`check_report` for ``robots``)."""
    r = run_cli("--data", str(data), "--json", str(report), "--no-plot", *extra)
    assert r.returncode == 0, r.stderr
    return check_report(report, list(robots))


def test_team_cli_on_written_files(tmp_path):
    write_team_dataset(tmp_path / "data")
    out = tmp_path / "out"
    r = run_cli(
        "--data", str(tmp_path / "data"), "--json", str(tmp_path / "r.json"), "--out", str(out)
    )
    assert r.returncode == 0, r.stderr
    assert "SIMULATED compass" in r.stdout and "KNOWN start" in r.stdout
    rep = check_report(tmp_path / "r.json", [1, 2, 3])
    assert rep["robot_sightings"] > 0 and rep["robot_sighting_within_bounds_share"] > 0.95
    # Clean data, bounds calibrated on the other robots: the truth stays inside everywhere.
    assert all(v == 1.0 for v in rep["team"]["robot_inside_share"].values())
    assert rep["team"]["landmarks_inside_share"] == 1.0 and rep["team"]["landmarks_bounded"] == 5
    assert all(a["robot_inside_share"] == 1.0 for a in rep["alone"].values())
    # Sharing the map and the sightings shrinks the robots' sets.
    assert rep["robot_uncertainty_reduction_pct"] > 0
    png = out / "mrclam_team.png"
    assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG"


def test_team_links_init_and_outlier(tmp_path):
    write_team_dataset(tmp_path / "data", outlier=True)
    rep = team_report(tmp_path / "data", tmp_path / "r.json", "--init", "links")
    assert rep["init"] == "links"
    known = rep["team"]["robot_known_steps"]
    assert known["1"] == rep["steps"] and 0 < known["2"] and 0 < known["3"]
    assert all(v == 1.0 for v in rep["team"]["robot_inside_share"].values())
    assert rep["team"]["outliers"] >= 1 and rep["alone"]["2"]["outliers"] >= 1
    flagged = rep["team"]["outlier_list"]
    assert any(o["observer"] == 2 and o["target"] == "landmark 6" for o in flagged), flagged


def test_team_single_step(tmp_path):
    """One grid step: no motion, every set from the first scans; no division by zero."""
    write_team_dataset(tmp_path / "data", duration=8.0)
    rep = team_report(tmp_path / "data", tmp_path / "r.json", "--steps", "1")
    assert rep["steps"] == 1 and rep["period_s"] is None
    assert rep["robot_uncertainty_reduction_pct"] is None  # both totals are 0 (points)
    assert all(v == 1.0 for v in rep["team"]["robot_inside_share"].values())


def test_snapping_widens_bounds(tmp_path):
    write_team_dataset(tmp_path)
    ds = mrclam.load(tmp_path)
    log = build_team_log(
        ds,
        period=0.5,
        steps=None,
        compass=0.02,
        quantile=0.99,
        odo_quantile=1.0,
        rng=np.random.default_rng(0),
    )
    n, k = 3, len(log.times)
    assert np.all(np.diff(log.step) >= 0) and log.step.max() < k
    assert np.all(log.observer != log.target) and log.target.max() < n + len(LANDMARKS)
    assert np.any(log.target < n)  # robot sightings kept
    cal = log.calibration
    base = np.array(
        [
            cal[str(o + 1)]["range_r0_m"] + cal[str(o + 1)]["range_r1"] * r
            for o, r in zip(log.observer, log.ranges, strict=True)
        ]
    )
    assert np.all(log.eps_range >= base) and np.any(log.eps_range > base)
    assert np.all(log.eps_bearing <= np.pi) and np.allclose(log.eps[:, 0], 0.0, atol=1e-12)
    team = run_team(log, "starts")
    alone = run_alone(log, 1)
    assert team["history"].shape == (k, n, 2, 2) and alone["history"].shape == (k, 2, 2)
    with pytest.raises(ValueError, match="init"):
        run_team(log, "fusion")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--team", "--robot", "1"], "drop --robot"),
        (["--team", "--compass-deg", "2", "--period", "0"], "--period"),
        (["--team", "--compass-deg", "2", "--shape", "parallelotope"], "boxes"),
        (["--team", "--compass-deg", "2", "--series-every", "0"], "--series-every"),
        (["--team", "--steps", "0"], "--steps"),
        ([], "--robot"),
    ],
)
def test_team_cli_rejects_bad_arguments(tmp_path, extra, message):
    from smest.apps.cli import main

    write_team_dataset(tmp_path, duration=5.0)
    with pytest.raises(SystemExit, match=message):
        main(["mrclam", "--data", str(tmp_path), "--no-plot", *extra])
    with pytest.raises(SystemExit, match="not found"):
        main(["mrclam", "--team", "--data", str(tmp_path / "nope"), "--no-plot"])


@pytest.mark.skipif(not REAL.is_dir(), reason="the MRCLAM data folder is not present")
def test_team_real_data_short_run(tmp_path):
    """The first 150 grid steps (about 37 s) of the five real robots (read in place)."""
    rep = team_report(REAL, tmp_path / "r.json", "--steps", "150", robots=[1, 2, 3, 4, 5])
    assert rep["steps"] == 150
    assert min(rep["team"]["robot_inside_share"].values()) > 0.9


@settings(deadline=None)
@given(
    r_true=st.floats(0.05, 8.0),
    ang=st.floats(-np.pi, np.pi),
    u_r=st.floats(-1.0, 1.0),
    u_b=st.floats(-1.0, 1.0),
    rel=st.floats(0.0, 0.2),
    eps_b=st.floats(0.0, 0.2),
    delta=st.floats(0.0, 0.5),
    turn=st.floats(-np.pi, np.pi),
    frac=st.floats(0.0, 1.0),
)
def test_widen_for_lag_is_sound(r_true, ang, u_r, u_b, rel, eps_b, delta, turn, frac):
    """A measurement of q within its bounds; the offset then moves by at most delta: the
    moved offset satisfies the widened bounds."""
    eps_r = 0.05 + rel * r_true
    rng_meas = r_true + u_r * eps_r
    bearing = ang + u_b * eps_b
    q = r_true * np.array([np.cos(ang), np.sin(ang)])
    moved = q + frac * delta * np.array([np.cos(turn), np.sin(turn)])
    er, eb = widen_for_lag(
        np.array([rng_meas]), np.array([eps_r]), np.array([eps_b]), np.array([delta])
    )
    d = np.hypot(*moved)
    assert abs(rng_meas - d) <= er[0] + 1e-12
    if eb[0] < np.pi and d > 0:
        err = abs(np.angle(np.exp(1j * (bearing - np.arctan2(moved[1], moved[0])))))
        assert err <= eb[0] + 1e-12
