"""The MRCLAM loader and ``smest mrclam`` on small files written in the MRCLAM format by the
tests (the real data are never copied), plus a short run on the real data when the folder
``shared/data/mrclam6`` beside the repository (or $SMEST_MRCLAM, see
``conftest.mrclam_data``) exists."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import MRCLAM_HEADER as HEADER
from conftest import mrclam_data, run_smest, write_mrclam_files
from smest.apps.mrclam.single import REPORT_KEYS
from smest.datasets import mrclam

BARCODES = {1: 5, 2: 14, 6: 63, 7: 81, 8: 7, 9: 70}  # subject -> barcode
LANDMARKS = {6: (2.0, 1.0), 7: (-1.5, 2.5), 8: (0.5, -2.0), 9: (3.0, -1.0)}
REAL = mrclam_data()


def write_dataset(root: Path, seed: int = 0, duration: float = 40.0) -> None:
    """Two robots on circles, commands at 50 Hz, ground truth at 60 Hz, measurements every 0.5 s
    of the landmarks within 5 m (robot-frame bearings, small noise), one unknown barcode and
    one sighting of the other robot."""
    rng = np.random.default_rng(seed)
    robots = {}
    t0 = 1248444000.0
    for n, (v, w) in {1: (0.12, 0.1), 2: (0.1, -0.12)}.items():
        tc = t0 + np.arange(0.0, duration, 0.02)
        odo = np.column_stack([tc, np.full(tc.shape, v), np.full(tc.shape, w)])
        tg = t0 + np.arange(0.0, duration, 1 / 60)
        # Commands take effect 0.25 s late: the truth starts moving then.
        s = np.clip(tg - t0 - 0.25, 0.0, None)
        th0 = 0.3 * n
        th = th0 + w * s
        x = 0.5 * n + v / w * (np.sin(th) - np.sin(th0))
        y = -v / w * (np.cos(th) - np.cos(th0))
        gt = np.column_stack([tg, x, y, np.angle(np.exp(1j * th))])
        rows = []
        for tm in t0 + np.arange(1.0, duration - 1.0, 0.5):
            p = np.array([np.interp(tm, tg, x), np.interp(tm, tg, y)])
            h = np.interp(tm, tg, th)
            for subj, lm in LANDMARKS.items():
                q = np.array(lm) - p
                d = np.hypot(*q)
                if d < 5.0:
                    r = d * (1 + rng.uniform(-0.03, 0.03))
                    b = np.angle(
                        np.exp(1j * (np.arctan2(q[1], q[0]) - h + rng.uniform(-0.01, 0.01)))
                    )
                    rows.append(f"{tm:.3f} \t {BARCODES[subj]} \t {r:.3f} \t {b:.3f}\n")
        rows.insert(3, f"{t0 + 1.0:.3f} \t 99 \t 1.000 \t 0.000\n")  # unknown barcode
        rows.insert(5, f"{t0 + 1.5:.3f} \t {BARCODES[3 - n]} \t 2.000 \t 0.100\n")  # a robot
        robots[n] = (odo, gt, rows)
    write_mrclam_files(root, BARCODES, LANDMARKS, robots)


def test_loader_maps_barcodes_and_drops_unknown(tmp_path):
    write_dataset(tmp_path)
    ds = mrclam.load(tmp_path)
    assert ds.barcodes[63] == 6 and set(ds.landmarks) == set(LANDMARKS)
    assert np.allclose(ds.landmarks[7], LANDMARKS[7])
    assert set(ds.robots) == {1, 2}
    r = ds.robots[1]
    assert r.unknown_barcodes == 1
    assert set(np.unique(r.measurements[:, 1]).astype(int)) <= set(BARCODES)
    lm = r.landmark_measurements(ds.landmarks)
    assert set(np.unique(lm[:, 1]).astype(int)) <= set(LANDMARKS)
    assert lm.shape[0] == r.measurements.shape[0] - 1  # the sighting of robot 2 is not a landmark
    assert np.all(np.diff(r.groundtruth[:, 0]) > 0)
    pose = r.pose_at(r.groundtruth[10, 0])
    assert np.allclose(pose, r.groundtruth[10, 1:])


def test_loader_subset_and_errors(tmp_path):
    write_dataset(tmp_path)
    assert set(mrclam.load(tmp_path, robots=[2]).robots) == {2}
    with pytest.raises(FileNotFoundError):
        mrclam.load(tmp_path / "missing")
    with pytest.raises(FileNotFoundError):
        mrclam.load(tmp_path, robots=[4])
    (tmp_path / "Robot1_Odometry.dat").write_text(HEADER + "1.0 \t abc \t 0.1\n")
    with pytest.raises(ValueError, match="not a number"):
        mrclam.load(tmp_path, robots=[1])
    (tmp_path / "Robot1_Odometry.dat").write_text(HEADER + "1.0 \t 0.1\n")
    with pytest.raises(ValueError, match="columns"):
        mrclam.load(tmp_path, robots=[1])


def test_integrate_commands_is_the_unicycle_arc():
    from smest.apps.mrclam.common import integrate_commands

    odo = np.array([[0.0, 0.2, 0.5], [1.0, 0.2, 0.5], [2.0, 0.0, 0.0]])
    d, turn = integrate_commands(odo, 0.0, 2.0, delay=0.0)
    exact = 0.2 / 0.5 * np.array([np.sin(1.0), 1 - np.cos(1.0)])
    assert np.allclose(d, exact) and turn == pytest.approx(1.0)
    d, _ = integrate_commands(odo, 0.0, 2.0, delay=0.5)  # the first 0.5 s: no command yet
    assert np.allclose(d, 0.2 / 0.5 * np.array([np.sin(0.75), 1 - np.cos(0.75)]))


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return run_smest("mrclam", *args)


# The JSON contract, pinned here (not read from single.py, so a rename there fails this test).
_CONTRACT = "robot_inside_share landmarks_inside_share outliers"
KEYS = set(f"{_CONTRACT} mean_robot_area_m2 mean_landmark_area_m2 us_per_step".split())


def test_report_keys_are_the_contract():
    assert set(REPORT_KEYS) == KEYS


def check_report(path: Path) -> dict:
    rep = json.loads(path.read_text())
    assert set(rep) == KEYS | {"ekf"} and set(rep["ekf"]) == KEYS
    for r in (rep, rep["ekf"]):
        assert 0.0 <= r["robot_inside_share"] <= 1.0 and isinstance(r["outliers"], int)
        assert r["us_per_step"] > 0 and r["mean_robot_area_m2"] >= 0
    return rep


def test_cli_on_written_files(tmp_path):
    write_dataset(tmp_path / "data")
    out = tmp_path / "out"
    r = run_cli(
        "--data",
        str(tmp_path / "data"),
        "--robot",
        "1",
        "--json",
        str(tmp_path / "r.json"),
        "--out",
        str(out),
        "--compass-deg",
        "2",
    )
    assert r.returncode == 0, r.stderr
    assert "SIMULATED compass" in r.stdout and "calibrated on the ground truth" in r.stdout
    rep = check_report(tmp_path / "r.json")
    # Clean synthetic data, bounds calibrated on the other robot: the truth stays inside.
    assert rep["robot_inside_share"] == 1.0 and rep["landmarks_inside_share"] == 1.0
    png = out / "mrclam_robot1.png"
    assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG"


def test_cli_rejects_bad_arguments(tmp_path):
    write_dataset(tmp_path)
    r = run_cli("--data", str(tmp_path), "--robot", "7", "--no-plot")
    assert r.returncode != 0 and "no robot 7" in r.stderr
    r = run_cli("--data", str(tmp_path / "nope"), "--robot", "1", "--no-plot")
    assert r.returncode != 0 and "not found" in r.stderr
    r = run_cli("--data", str(tmp_path), "--robot", "1", "--steps", "0", "--compass-deg", "2")
    assert r.returncode != 0 and "--steps" in r.stderr


@pytest.mark.skipif(not REAL.is_dir(), reason="the MRCLAM data folder is not present")
def test_real_data_short_run(tmp_path):
    """A few hundred steps of robot 1 of the real data (read in place, never copied)."""
    r = run_cli(
        "--data",
        str(REAL),
        "--robot",
        "1",
        "--steps",
        "300",
        "--json",
        str(tmp_path / "r.json"),
        "--no-plot",
        "--compass-deg",
        "2",
    )
    assert r.returncode == 0, r.stderr
    rep = check_report(tmp_path / "r.json")
    assert rep["robot_inside_share"] > 0.9
