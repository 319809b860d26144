"""``smest mrclam calibrate | estimate | score``: the calibration file round trip, the
ground-truth-free inputs, the SE(2) EKF baseline, estimation on a folder holding no ground truth,
the score keys and the command-line arguments. Real-data tests use a few hundred steps of the
MRCLAM folder (``shared/data/mrclam6`` beside the repository, or ``$SMEST_MRCLAM``; read in
place, never copied into the repository; ``conftest.mrclam_data``) and skip when it is absent."""

from __future__ import annotations

import json
import math
import pathlib
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import mrclam_data, run_smest
from smest.apps.mrclam.common import integrate_commands
from smest.apps.mrclam.pose_calibration import (
    Calibration,
    calibrate,
    measurement_bounds,
    odometry_bounds,
)
from smest.apps.mrclam.pose_inputs import CommandPath, step_grid
from smest.apps.mrclam.turn_windows import fit_turn_windows
from smest.baselines.ekf_se2 import EkfSe2Slam, normal_quantile
from smest.datasets import mrclam as loader
from smest.datasets.mrclam import read_inputs

REAL = mrclam_data()
real = pytest.mark.skipif(not REAL.is_dir(), reason="the MRCLAM data folder is not present")

try:
    from smest import PoseSlam  # noqa: F401

    HAVE_POSE = True
except ImportError:
    HAVE_POSE = False
pose = pytest.mark.skipif(not HAVE_POSE, reason="smest.PoseSlam is not built")


def test_command_path_is_the_unicycle_arc():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.01, 0.05, 200)) + 100.0
    odo = np.column_stack([t, rng.uniform(-0.1, 0.2, 200), rng.uniform(-0.5, 0.5, 200)])
    times = np.sort(rng.uniform(t[0] - 0.5, t[-1] + 0.5, 40))
    got = CommandPath(odo, 0.25).steps(times)
    assert np.all(got[0] == 0.0)
    for k in range(1, len(times)):
        d, th = integrate_commands(odo, times[k - 1], times[k], 0.25)
        assert np.allclose(got[k, :2], d, atol=1e-12) and math.isclose(got[k, 2], th, abs_tol=1e-12)


def test_step_grid_merges_and_fills():
    meas = np.array([0.0, 0.01, 0.04, 0.3, 0.31, 3.0, 3.0])
    times, step = step_grid(meas, merge=0.05, max_step=1.0)
    assert np.allclose(times, [0.0, 0.3, 1.3, 2.3, 3.0])
    assert step.tolist() == [0, 0, 0, 1, 1, 4, 4]
    assert np.all(np.diff(times) > 0) and np.all(np.diff(times) <= 1.0 + 1e-9)
    with pytest.raises(ValueError):
        step_grid(np.zeros(0), 0.05, 1.0)


def _cal() -> Calibration:
    return Calibration(
        robots=[2],
        delay_s=0.2,
        merge_s=0.05,
        max_step_s=1.0,
        window_steps=16,
        odometry={
            "forward": {"a": 0.01, "b": 0.2},
            "lateral": {"a": 0.002, "b": 0.05},
            "turn": {"a": 0.02, "b": 0.3},
        },
        range={"lower_a": 0.05, "lower_b": 0.1, "upper_a": 0.02, "upper_b": 0.04},
        bearing_rad=0.03,
        quantiles={"odometry": 0.95, "range": 0.95, "bearing": 0.95},
        steps=10,
        measurements=20,
    )


def test_calibration_file_rejects_bad_content(tmp_path):
    p = tmp_path / "c.json"
    _cal().to_json(p)
    d = json.loads(p.read_text())
    assert "GROUND TRUTH" in d["note"]
    d["odometry"]["turn"]["a"] = -1.0
    p.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="non-negative"):
        Calibration.from_json(p)
    p.write_text(json.dumps({"robots": [1]}))
    with pytest.raises(ValueError, match="not a smest MRCLAM calibration"):
        Calibration.from_json(p)


def test_range_interval_is_the_calibrated_one():
    r, e, b = measurement_bounds(_cal(), np.array([0.0, 2.0]))
    # measured - true in [-(0.05 + 0.1 r), 0.02 + 0.04 r]:
    # true in [r - 0.02 - 0.04 r, r + 0.05 + 0.1 r]
    assert np.allclose(r - e, [-0.02, 2.0 - 0.1]) and np.allclose(r + e, [0.05, 2.0 + 0.25])
    assert np.all(b == 0.03)


def test_odometry_bounds_follow_the_model():
    cal = _cal()
    motion = np.array([[0.0, 0.0, 0.0], [0.03, 0.04, -0.2], [0.0, 0.0, 0.1]])
    b = odometry_bounds(cal, motion)
    assert np.all(b[0] == 0.0)
    assert np.allclose(b[1], [0.01 + 0.2 * 0.05, 0.002 + 0.05 * 0.05, 0.02 + 0.3 * 0.2])
    assert np.allclose(b[2], [0.01, 0.002, 0.02 + 0.03])


def _simulate_se2(rng, steps=150, m=6, eps=(0.02, 0.01, 0.02), eps_r=0.1, eps_b=0.03):
    """A robot on a circle among m landmarks, uniform bounded noise; (truth, inputs)."""
    lms = rng.uniform(-6, 6, (m, 2))
    pose = np.zeros(3)
    truth, motion, bounds, rows = [pose.copy()], [np.zeros(3)], [np.zeros(3)], []
    for k in range(1, steps):
        u = np.array([0.1, 0.0, 0.05])
        w = rng.uniform(-1, 1, 3) * eps
        f, lat, th = u + w
        c, s = np.cos(pose[2]), np.sin(pose[2])
        pose = pose + [c * f - s * lat, s * f + c * lat, th]
        truth.append(pose.copy())
        motion.append(u)
        bounds.append(np.array(eps))
        for i in range(m):
            q = lms[i] - pose[:2]
            r = np.hypot(*q) + rng.uniform(-eps_r, eps_r)
            b = np.arctan2(q[1], q[0]) - pose[2] + rng.uniform(-eps_b, eps_b)
            rows.append((k, i, r, b))
    r = np.array(rows)
    return np.array(truth), lms, np.array(motion), np.array(bounds), r


def test_ekf_se2_tracks_a_simulated_robot():
    rng = np.random.default_rng(1)
    truth, lms, motion, bounds, r = _simulate_se2(rng)
    ekf = EkfSe2Slam(len(lms), gate=0.999)
    n = r.shape[0]
    out = ekf.run(
        motion,
        bounds,
        r[:, 0].astype(int),
        r[:, 1].astype(int),
        r[:, 2],
        r[:, 3],
        np.full(n, 0.1),
        np.full(n, 0.03),
    )
    err = np.hypot(*(out["mean"][:, :2] - truth[:, :2]).T)
    assert err.max() < 0.5 and np.all(out["heading_var"] >= 0)
    inside = [
        EkfSe2Slam.inside(out["mean"][k, :2], out["cov"][k], truth[k, :2]) for k in range(1, 150)
    ]
    assert np.mean(inside) > 0.8
    assert all(np.hypot(*(ekf.landmark_mean(i) - lms[i])) < 0.5 for i in range(len(lms)))
    # A gross outlier is gated.
    ekf.update(0, 50.0, 0.0, 0.1, 0.03)
    assert ekf.outliers and EkfSe2Slam.ellipse_area(np.eye(2)) > 0
    assert math.isclose(normal_quantile(0.99), 2.5758, abs_tol=1e-4)


def test_turn_windows_cover_the_calibration_runs():
    """The fitted windows (safety included) cover every run of every calibration log, at
    least the held-out worst case; fewer than 3 robots give none."""
    rng = np.random.default_rng(3)
    turns = [rng.uniform(-0.3, 0.3, 3000) for _ in range(4)]
    errs = [0.05 * t + rng.uniform(-0.01, 0.01, 3000) for t in turns]
    rows, safety = fit_turn_windows(errs, turns, 0.99, (16, 64, 256))
    assert [r[0] for r in rows] == [16, 64, 256] and all(f >= 1.0 for f in safety)
    for (w, a, b), f in zip(rows, safety, strict=True):
        assert a >= 0 and b >= 0 and f >= 1
        ones = np.ones(int(w))
        cover = []
        for e, t in zip(errs, turns, strict=True):
            se = np.abs(np.convolve(e, ones, "valid"))
            sx = np.abs(np.convolve(t, ones, "valid"))
            cover.append(np.mean(se <= w * a + b * sx))
        # the fit covers 99% of the pooled runs; the safety factor only widens it
        assert np.mean(cover) >= 0.99 and min(cover) >= 0.97, cover
    assert fit_turn_windows(errs[:2], turns[:2], 0.99) == ([], [])
    with pytest.raises(ValueError):
        fit_turn_windows(errs, turns[:3], 0.99)


@real
def test_calibration_round_trip_on_real_data(tmp_path):
    ds = loader.load(REAL, robots=[2, 4])
    cal = calibrate(ds, [2, 4])
    p = tmp_path / "cal.json"
    cal.to_json(p)
    back = Calibration.from_json(p)
    assert back == cal
    assert 0.0 <= cal.delay_s <= 0.5 and cal.robots == [2, 4]
    assert cal.bearing_rad > 0 and cal.window_steps == 16
    assert cal.turn_windows == []  # two robots: no leave-one-out, no windows
    three = calibrate(loader.load(REAL, robots=[2, 3, 4]), [2, 3, 4])
    assert [int(r[0]) for r in three.turn_windows] == [32, 64, 128, 256, 512, 1024]
    assert all(f >= 1.0 for f in three.turn_window_safety)
    three.to_json(tmp_path / "cal3.json")
    assert Calibration.from_json(tmp_path / "cal3.json") == three
    # The commands are scaled to the true motion (the robots turn less than commanded).
    assert 0.5 < cal.scale["forward"] < 1.5 and 0.5 < cal.scale["turn"] < 1.5
    # The range interval [lo, hi] holds most true ranges (skewed: measured often too short).
    r, e, _ = measurement_bounds(cal, np.array([1.0, 3.0, 6.0]))
    assert np.all(e > 0) and np.all(r > np.array([1.0, 3.0, 6.0]))
    assert all(v["a"] >= 0 and v["b"] >= 0 for v in cal.odometry.values())
    # A higher quantile never gives a smaller bound at the data's median motion.
    hi = calibrate(ds, [2, 4], {"odometry": 0.99, "range": 0.99, "bearing": 0.99})
    assert hi.bearing_rad >= cal.bearing_rad
    med = np.array([[0, 0, 0], [0.02, 0.0, 0.01]])
    assert np.all(odometry_bounds(hi, med)[1] >= odometry_bounds(cal, med)[1] - 1e-12)


def _blind_copy(dst: Path, robot: int) -> Path:
    """The robot's odometry, measurements and the barcodes, and nothing else (test-only
    temporary copy, deleted with tmp_path)."""
    dst.mkdir()
    for name in ("Barcodes.dat", f"Robot{robot}_Odometry.dat", f"Robot{robot}_Measurement.dat"):
        shutil.copy(REAL / name, dst / name)
    assert not list(dst.glob("*Groundtruth*"))
    return dst


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return run_smest("mrclam", *args)


@real
def test_read_inputs_opens_no_ground_truth(tmp_path, monkeypatch):
    blind = _blind_copy(tmp_path / "blind", 1)
    opened: list[str] = []
    real_open = pathlib.Path.open

    def spy(self, *a, **k):
        opened.append(self.name)
        assert "Groundtruth" not in self.name
        return real_open(self, *a, **k)

    monkeypatch.setattr(pathlib.Path, "open", spy)
    inp = read_inputs(blind, 1)
    assert set(opened) == {"Barcodes.dat", "Robot1_Odometry.dat", "Robot1_Measurement.dat"}
    assert inp.measurements.shape[0] > 1000 and inp.robot_sightings > 0
    assert np.all(inp.measurements[:, 1] >= 6)


@real
@pose
def test_estimate_blind_then_score(tmp_path):
    cal = tmp_path / "cal.json"
    r = run_cli("calibrate", "--data", str(REAL), "--robots", "2", "3", "--out", str(cal))
    assert r.returncode == 0, r.stderr
    assert "READS GROUND TRUTH" in r.stdout and cal.is_file()
    blind = _blind_copy(tmp_path / "blind", 1)
    est = tmp_path / "est.npz"
    r = run_cli(
        "estimate", "--data", str(blind), "--robot", "1", "--calibration", str(cal),
        "--out", str(est), "--steps", "300",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "no ground truth read" in r.stdout
    with np.load(est) as z:
        k = z["t"].shape[0]
        assert k == 300
        for key, shape in {
            "robot_lower": (k, 2), "robot_upper": (k, 2), "robot_area": (k,),
            "heading_lower": (k,), "heading_upper": (k,),
        }.items():  # fmt: skip
            assert z[key].shape == shape, key
        m = z["landmark_subjects"].shape[0]
        assert m > 0 and z["landmark_lower"].shape == (m, 2) and z["landmark_area"].shape == (m,)
        assert np.all(z["heading_lower"] <= z["heading_upper"])
        assert np.all(z["robot_lower"] <= z["robot_upper"])
        assert z["robot_area"][0] == 0.0 and abs(z["heading_lower"][0]) < 1e-300
        assert int(z["outliers"]) >= 0 and np.all(z["landmark_subjects"] >= 6)
    rep_path = tmp_path / "rep.json"
    fig = tmp_path / "fig.png"
    r = run_cli(
        "score", "--data", str(REAL), "--estimates", str(est), "--json", str(rep_path),
        "--figure", str(fig),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rep = json.loads(rep_path.read_text())
    from smest.apps.mrclam.score import SCORE_KEYS

    for d in (rep, rep["ekf"]):
        assert set(SCORE_KEYS) <= set(d)
        for key in ("position_inside", "heading_inside", "landmarks_inside"):
            assert 0.0 <= d[key] <= 1.0
    assert rep["calibrated_on"] == [2, 3] and rep["steps"] == 300
    assert rep["position_inside"] > 0.9 and rep["heading_inside"] > 0.9
    assert fig.read_bytes()[:4] == b"\x89PNG"
    # Scoring on the blind folder cannot work: it has no ground truth.
    r = run_cli("score", "--data", str(blind), "--estimates", str(est), "--no-plot")
    assert r.returncode != 0 and "Groundtruth" in r.stderr


@real
def test_cli_rejects_bad_arguments(tmp_path):
    cal = tmp_path / "cal.json"
    _cal().to_json(cal)
    est = str(tmp_path / "e.npz")
    base = ["estimate", "--data", str(REAL), "--robot", "1", "--out", est]
    r = run_cli(*base, "--calibration", str(tmp_path / "nope.json"))
    assert r.returncode != 0 and "nope.json" in r.stderr
    r = run_cli(*base, "--calibration", str(cal), "--q", "1.5")
    assert r.returncode != 0 and "--q" in r.stderr
    r = run_cli(*base, "--calibration", str(cal), "--steps", "0")
    assert r.returncode != 0 and "--steps" in r.stderr
    r = run_cli("estimate", "--data", str(REAL), "--robot", "9", "--calibration", str(cal),
                "--out", est)  # fmt: skip
    assert r.returncode != 0 and "Robot9" in r.stderr
    r = run_cli("calibrate", "--data", str(REAL), "--robots", "2", "--out", str(cal),
                "--odometry-quantile", "0.2")  # fmt: skip
    assert r.returncode != 0 and "quantiles" in r.stderr
    r = run_cli("score", "--data", str(REAL), "--estimates", str(cal))
    assert r.returncode != 0
    r = run_cli("estimate", "--data", str(REAL))
    assert r.returncode != 0 and "required" in r.stderr
    r = run_cli("--robot", "1")
    assert r.returncode != 0 and "--data" in r.stderr


@real
@pose
def test_one_shot_blind_form(tmp_path):
    """``smest mrclam --data DIR --robot N``: calibrate on the other robots, estimate, score."""
    rep_path = tmp_path / "r.json"
    r = run_cli(
        "--data", str(REAL), "--robot", "2", "--steps", "200", "--json", str(rep_path),
        "--out", str(tmp_path), "--no-plot",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "READS GROUND TRUTH" in r.stdout and "no ground truth read, no compass" in r.stdout
    rep = json.loads(rep_path.read_text())
    assert rep["calibrated_on"] == [1, 3, 4, 5] and rep["steps"] == 200
    cal = Calibration.from_json(tmp_path / "mrclam_robot2_calibration.json")
    assert cal.robots == [1, 3, 4, 5]
    assert (tmp_path / "mrclam_robot2_estimates.npz").is_file()
