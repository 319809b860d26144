"""The blind team (``smest mrclam --team``, ``calibrate/estimate/score --team``,
``smest.TeamPoseSlam``): the class, the one-shot command on small files written in the MRCLAM
format (three robots, the truth inside everywhere on clean data), and on the real data (skipped
when ``shared/data/mrclam6`` is absent) an estimate on a folder holding no ground truth file."""

from __future__ import annotations

import json
import pathlib
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import smest
from conftest import mrclam_data, run_smest
from smest.apps.mrclam.estimate import FilterOptions
from smest.apps.mrclam.team_blind import estimate_team, prepare_team
from smest.apps.mrclam.team_calibration import TeamCalibration, calibrate_team
from smest.datasets import mrclam as loader
from test_mrclam_blind import _cal
from test_mrclam_team import write_team_dataset

REAL = mrclam_data()
real = pytest.mark.skipif(not REAL.is_dir(), reason="the MRCLAM data folder is not present")


def test_team_pose_slam_links_and_refuses_bad_input():
    t = smest.TeamPoseSlam(3)
    assert t.is_known(0) and not t.is_known(1) and t.position(1) is None and t.heading(1) is None
    # Robot 0 sees robot 1 at 3 m ahead and landmark 0 (target 3) at 5 m.
    assert t.update([0, 0], [1, 3], [3.0, 5.0], [0.0, 0.9], 0.01, 0.01) == 0
    assert t.is_known(1) and t.links[0]["kind"] == "sighted"
    assert t.position(1).contains([3.0, 0.0]) and t.heading(1).width >= 2 * np.pi
    for obs, tgt in [(1, 1), (3, 0)]:
        with pytest.raises(smest.InvalidInputError):
            t.update([obs], [tgt], [1.0], [0.0], 0.1, 0.1)
    with pytest.raises(smest.InvalidInputError):
        t.predict(5, 0.1, 0.0, 0.0, 0.01, 0.01, 0.01)
    assert t.updates == 1


def test_team_pose_slam_run_matches_steps():
    rng = np.random.default_rng(4)
    lms = rng.uniform(-5, 5, (4, 2))
    a, b = smest.TeamPoseSlam(2), smest.TeamPoseSlam(2)
    rows, meas = [], []
    pose = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.5]])
    for k in range(30):
        for i in range(2):
            f, w = 0.1, 0.05 * (i + 1)
            c, s = np.cos(pose[i, 2]), np.sin(pose[i, 2])
            pose[i] += [c * f, s * f, w]
            rows.append((k, i, f, w))
            a.predict(i, f, 0.0, w, 0.02, 0.01, 0.02)
        z = []
        for i in range(2):
            for h, lm in enumerate(lms):
                q = lm - pose[i, :2]
                z.append((k, i, 2 + h, np.hypot(*q), np.arctan2(q[1], q[0]) - pose[i, 2]))
            q = pose[1 - i, :2] - pose[i, :2]
            z.append((k, i, 1 - i, np.hypot(*q), np.arctan2(q[1], q[0]) - pose[i, 2]))
        zz = np.array(z)
        a.update(zz[:, 1], zz[:, 2], zz[:, 3], zz[:, 4], 0.05, 0.02)
        meas.extend(z)
    r, m = np.array(rows), np.array(meas)
    odo = np.column_stack([r[:, 2], np.zeros(len(r)), r[:, 3]])
    out = b.run(
        r[:, 0], r[:, 1], odo, np.tile([0.02, 0.01, 0.02], (len(r), 1)), m[:, 0], m[:, 1],
        m[:, 2], m[:, 3], m[:, 4], 0.05, 0.02, 30,
    )  # fmt: skip
    assert out["known"].all() and out["robot_lower"].shape == (60, 2)
    for i in range(2):
        assert a.position(i) == b.position(i)
        assert a.position(i).contains(pose[i, :2])
    assert a.landmarks == b.landmarks


def test_team_pose_slam_pickle_continues_identically():
    """A pickled / copied TeamPoseSlam (links, a landmark prior, outliers) continues bit for bit
    like the original; a corrupted pickle is refused."""
    import copy
    import pickle

    t = smest.TeamPoseSlam(3, shape="parallelotope", landmark_prior=smest.Box([-20, -20], [20, 20]))
    t.predict(0, 0.5, 0.0, 0.1, 0.05, 0.02, 0.02)
    t.update([0, 0, 0], [1, 3, 4], [3.0, 5.0, 4.0], [0.0, 0.9, -0.5], 0.05, 0.02)
    t.update([0, 0], [3, 3], [5.0, 40.0], [0.9, 0.9], 0.05, 0.02)  # a gross range: flagged
    assert t.outliers and t.links
    u, c = pickle.loads(pickle.dumps(t)), copy.deepcopy(t)
    for x in (t, u, c):
        x.predict(0, 0.4, 0.0, 0.05, 0.05, 0.02, 0.02)
        x.predict(1, 0.2, 0.0, 0.0, 0.05, 0.02, 0.02)
        x.update([0, 1], [3, 4], [4.8, 3.0], [0.85, 0.2], 0.05, 0.02)
    for i in range(3):
        assert u.is_known(i) == t.is_known(i) and u.position(i) == t.position(i)
        assert (u.heading(i) is None) == (t.heading(i) is None)
        if t.heading(i) is not None:
            assert u.heading(i) == t.heading(i)
    assert u.landmarks == t.landmarks == c.landmarks
    assert (u.links, u.outliers, u.recoveries) == (t.links, t.outliers, t.recoveries)
    assert (u.updates, u.unlinked, u.shape) == (t.updates, t.unlinked, t.shape)
    fn, args = t.__reduce__()
    with pytest.raises(smest.InvalidInputError):
        fn(args[0], args[1], args[2], [False] + list(args[3][1:]), *args[4:])
    with pytest.raises(smest.InvalidInputError):
        fn("cone", *args[1:])


def _covering_calibration(robots: list[int]) -> TeamCalibration:
    """Bounds that hold on :func:`write_team_dataset` by construction: exact commands with the
    written 0.25 s delay, ranges within 3% (written to 1 mm), bearings within 0.01 rad (written to
    1 mrad), time stamps to 1 ms."""
    c = replace(
        _cal(),
        robots=robots,
        delay_s=0.25,
        odometry={k: {"a": 0.002, "b": 0.02} for k in ("forward", "lateral", "turn")},
        range={"lower_a": 0.005, "lower_b": 0.035, "upper_a": 0.005, "upper_b": 0.035},
        bearing_rad=0.012,
        quantiles={"odometry": 1.0, "range": 1.0, "bearing": 1.0},
    )
    return TeamCalibration({n: c for n in robots})


def test_blind_team_commands_on_written_files(tmp_path):
    data = tmp_path / "data"
    write_team_dataset(data)
    cal = tmp_path / "cal.json"
    r = run_smest("mrclam", "calibrate", "--team", "--data", str(data), "--out", str(cal))
    assert r.returncode == 0, r.stderr
    assert "READS GROUND TRUTH" in r.stdout
    assert set(json.loads(cal.read_text())["calibrations"]) == {"1", "2", "3"}
    # Estimate with bounds that hold: the truth must stay inside everywhere.
    held = tmp_path / "held.json"
    _covering_calibration([1, 2, 3]).to_json(held)
    est = tmp_path / "est.npz"
    r = run_smest(
        "mrclam", "estimate", "--team", "--data", str(data), "--calibration", str(held),
        "--out", str(est),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "no ground truth read" in r.stdout
    rep_path = tmp_path / "r.json"
    r = run_smest(
        "mrclam", "score", "--data", str(data), "--estimates", str(est), "--json", str(rep_path)
    )
    assert r.returncode == 0, r.stderr
    rep = json.loads(rep_path.read_text())
    assert rep["robots"] == [1, 2, 3] and rep["sightings"] > 0
    assert rep["sightings_within_bounds"] == 1.0 and rep["outliers"] == 0
    for n, p in rep["per_robot"].items():
        assert p["known_share"] > 0.99, n
        assert p["position_inside"] == 1.0 and p["heading_inside"] == 1.0, (n, p)
    assert rep["landmarks_inside"] == 1.0 and rep["landmarks_bounded"] == 5
    assert set(rep["alone"]) == {"1", "2", "3"}
    with np.load(est) as z:
        assert z["r1_robot_area"][0] == 0.0 and abs(z["r1_heading_lower"][0]) < 1e-300
        assert z["r2_robot_lower"].shape == (len(z["r2_t"]), 2)
    # The one-shot form runs the three in a row.
    r = run_smest("mrclam", "--team", "--data", str(data), "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / "mrclam_team_estimates.npz").is_file()


def test_team_calibration_file(tmp_path):
    write_team_dataset(tmp_path)
    ds = loader.load(tmp_path)
    cal = calibrate_team(ds, [1, 2, 3])
    assert set(cal.calibrations) == {1, 2, 3} and cal.calibrations[1].robots == [2, 3]
    assert set(cal.sightings) <= {1, 2, 3}
    p = tmp_path / "cal.json"
    cal.to_json(p)
    back = TeamCalibration.from_json(p, [1, 2, 3])
    assert back.calibrations == cal.calibrations and back.sightings == cal.sightings
    with pytest.raises(ValueError, match="no entry"):
        TeamCalibration.from_json(p, [1, 2, 4])
    with pytest.raises(ValueError, match="two robots"):
        calibrate_team(ds, [1])


def _blind_team_copy(dst: Path) -> Path:
    """Barcodes and every robot's odometry and measurements, nothing else (test-only temporary
    copy, deleted with tmp_path)."""
    dst.mkdir()
    names = ["Barcodes.dat"] + [
        f"Robot{n}_{kind}.dat" for n in range(1, 6) for kind in ("Odometry", "Measurement")
    ]
    for name in names:
        shutil.copy(REAL / name, dst / name)
    assert not list(dst.glob("*Groundtruth*"))
    return dst


@real
def test_team_estimate_reads_no_ground_truth(tmp_path, monkeypatch):
    robots = [1, 2, 3, 4, 5]
    ds = loader.load(REAL)
    cal = calibrate_team(ds, robots)
    cal_path = tmp_path / "cal.json"
    cal.to_json(cal_path)
    blind = _blind_team_copy(tmp_path / "blind")
    opened: list[str] = []
    real_open = pathlib.Path.open

    def spy(self, *a, **k):
        opened.append(self.name)
        assert "Groundtruth" not in self.name
        return real_open(self, *a, **k)

    monkeypatch.setattr(pathlib.Path, "open", spy)
    x = prepare_team(blind, robots, cal, steps=400)
    monkeypatch.undo()
    assert {n for n in opened} <= {p.name for p in blind.iterdir()}
    res = estimate_team(x, cal, FilterOptions())
    assert res["team_steps"] == 400 and res["r1_known"].all()
    est = tmp_path / "est.npz"
    r = run_smest(
        "mrclam", "estimate", "--team", "--data", str(blind), "--calibration", str(cal_path),
        "--out", str(est), "--steps", "400",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "no ground truth read" in r.stdout
    with np.load(est) as z:
        assert np.array_equal(z["r3_robot_upper"], res["r3_robot_upper"], equal_nan=True)
    rep_path = tmp_path / "rep.json"
    r = run_smest(
        "mrclam", "score", "--data", str(REAL), "--estimates", str(est), "--json", str(rep_path),
        "--no-alone",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rep = json.loads(rep_path.read_text())
    assert set(rep["per_robot"]) == {"1", "2", "3", "4", "5"}
    assert rep["per_robot"]["1"]["position_inside"] > 0.95 and rep["team_steps"] == 400


def test_limit_ablations_on_written_files(tmp_path):
    """The DIAGNOSTIC ablations (smest.apps.mrclam.limits) on clean written data: every one that
    keeps the calibrated bounds holds the truth; the true heading shrinks the heading width to
    its 2 mrad and the robot set below the blind one; exact landmarks give point landmark sets."""
    from smest.apps.mrclam.limits import TRUE_HEADING_HALF_WIDTH, ablate

    write_team_dataset(tmp_path, duration=12.0)
    ds = loader.load(tmp_path)
    cal = _covering_calibration([1, 2, 3]).calibrations[1]
    r = {a: ablate(ds, tmp_path, 1, cal, a) for a in ("blind", "true_heading", "exact_landmarks")}
    for a in r:
        assert r[a]["position_inside"] == 1.0 and r[a]["landmarks_inside"] == 1.0, a
        assert r[a]["reads_ground_truth_in_loop"] == (a != "blind")
    assert r["blind"]["heading_inside"] == 1.0
    assert r["true_heading"]["mean_heading_width_rad"] <= 2 * TRUE_HEADING_HALF_WIDTH + 1e-9
    assert r["true_heading"]["mean_robot_area_m2"] < r["blind"]["mean_robot_area_m2"]
    assert r["exact_landmarks"]["mean_landmark_area_m2"] < 1e-12
    with pytest.raises(KeyError):
        ablate(ds, tmp_path, 1, cal, "no such ablation")
