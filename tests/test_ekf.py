"""The EKF-SLAM baseline (smest.baselines.EkfSlam) on the inputs of smest.Slam."""

from __future__ import annotations

import math

import numpy as np
import pytest

from smest.baselines import EkfSlam, chi2_2dof
from smest.slam import e6_scenario


def run_e6(seed: int, gate=None):
    sc = e6_scenario(np.random.default_rng(seed))
    ekf = EkfSlam(sc.landmarks.shape[0], gate=gate)
    covs = np.array([np.diag(e**2 / 3) for e in sc.eps_u])
    out = ekf.run(
        sc.u, covs, sc.steps, sc.ids, sc.ranges, sc.bearings, sc.eps_range, sc.eps_bearing
    )
    return sc, ekf, out


def test_chi2_and_ellipse_area():
    assert chi2_2dof(0.99) == pytest.approx(9.21034, rel=1e-5)
    assert EkfSlam.ellipse_area(np.eye(2), 0.99) == pytest.approx(math.pi * 9.21034, rel=1e-5)
    with pytest.raises(ValueError):
        chi2_2dof(1.0)


def test_e6_centre_error_and_consistency():
    sc, ekf, out = run_e6(1)
    err = np.hypot(*(out["center"] - sc.path[1:]).T)
    assert err.mean() < 0.2
    inside = [
        EkfSlam.inside(out["center"][k], out["cov"][k], sc.path[k + 1]) for k in range(sc.n_steps)
    ]
    assert np.mean(inside) > 0.8
    assert ekf.bounded.all()
    assert np.mean([ekf.landmark_inside(i, sc.landmarks[i]) for i in range(10)]) >= 0.8
    assert out["seconds"].shape == (sc.n_steps,) and (out["seconds"] > 0).all()


def test_step_api_matches_run():
    sc, ekf, out = run_e6(2)
    e2 = EkfSlam(sc.landmarks.shape[0])
    for k in range(sc.n_steps):
        e2.predict_box(sc.u[k], sc.eps_u[k])
        e2.update(*sc.scan(k))
    assert np.allclose(e2.robot_mean, out["center"][-1]) and np.allclose(
        e2.robot_cov, out["cov"][-1]
    )


def test_gate_rejects_a_gross_outlier():
    sc = e6_scenario(np.random.default_rng(3))
    j = int(np.flatnonzero(sc.steps == 20)[4])
    sc.ranges[j] += 5.0
    ekf = EkfSlam(10, gate=0.999)
    for k in range(sc.n_steps):
        ekf.predict_box(sc.u[k], sc.eps_u[k])
        ekf.update(*sc.scan(k))
    assert (21, 4, int(sc.ids[j])) in ekf.outliers


def test_first_sighting_initialises_from_the_inverse_measurement():
    e = EkfSlam(1)
    e.predict_set([1.0, 0.0], np.diag([0.1, 0.1]))
    e.update([0], [2.0], [np.pi / 2], 0.01, 0.1)
    assert np.allclose(e.landmark_mean(0), [1.0, 2.0])
    cov = e.landmark_cov(0)
    assert cov[0, 0] > cov[1, 1] > 0  # the bearing error spreads across the line of sight


def test_bad_ids():
    e = EkfSlam(2)
    with pytest.raises(ValueError):
        e.update([2], [1.0], [0.0], 0.1, 0.1)
    with pytest.raises(ValueError):
        EkfSlam(-1)
