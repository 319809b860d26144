"""Experiment E6 at a tiny size through the CLI: the JSON keys, CSVs and PNGs it promises."""

from __future__ import annotations

from conftest import run_reproduce

METRICS = {"final_mean_landmark_area_m2", "mean_robot_area_m2", "mean_robot_error_m"}


def test_e6_tiny_run(tmp_path):
    out = tmp_path / "tmp"
    rep = run_reproduce("E6", out)
    assert set(rep) == {
        "typical",
        "kappa_sweep",
        "rho_sweep",
        "truth_always_inside",
        "configurations",
        "configurations_outside",
        "us_per_step",
        "meta",
    }
    assert rep["truth_always_inside"] is True and rep["configurations_outside"] == 0
    assert rep["configurations"] == 2 * (6 + 2 * 5)
    for shape in (
        "box",
        "parallelotope",
        "parallelotope_table42",
        "box_contract",
        "parallelotope_contract",
    ):
        t = rep["typical"][shape]
        assert METRICS | {"final_mean_landmark_error_m", "truth_inside", "us_per_step"} == set(t)
        assert t["truth_inside"] is True
        assert set(rep["kappa_sweep"][shape]) == METRICS
        assert all(len(v) == 6 for v in rep["kappa_sweep"][shape].values())
        for kd in ("kappa_d=0.0002", "kappa_d=0.002"):
            assert all(len(v) == 5 for v in rep["rho_sweep"][shape][kd].values())
    for name in ("e6_typical", "e6_kappa_sweep", "e6_rho_sweep"):
        assert (out / f"{name}.csv").is_file()
    for name in ("e6_typical", "e6_kappa", "e6_rho"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


def test_e6_range_bounds_come_from_the_measured_range():
    """The filter's range interval is the quadratic-bound interval of the
    measured range (it holds the true distance), not kappa_d d^2 of the true distance."""
    import numpy as np

    from smest.fusion import quadratic_range_interval
    from smest.slam import e6_scenario

    kappa = 0.005
    sc = e6_scenario(np.random.default_rng(4), kappa_d=kappa)
    q = sc.landmarks[sc.ids] - sc.path[sc.steps + 1]
    d = np.hypot(q[:, 0], q[:, 1])
    assert np.all(np.abs(sc.ranges - d) <= sc.eps_range)
    assert not np.allclose(sc.eps_range, kappa * d**2)
    # Centre and half-width are the interval of one measured value D: d_min = c - e solves
    # d_min + kappa d_min^2 = D and d_max = c + e solves d_max - kappa d_max^2 = D.
    lo, hi = sc.ranges - sc.eps_range, sc.ranges + sc.eps_range
    measured = lo + kappa * lo**2
    assert np.allclose(hi - kappa * hi**2, measured, rtol=1e-9, atol=1e-9)
    c, e = quadratic_range_interval(measured, kappa)
    assert np.allclose(c, sc.ranges) and np.allclose(e, sc.eps_range)
