"""Time to contact (SPEC 7) through the Python API: the shape space against brute force,
Theorem 6.1 against vertex enumeration and sampling, the trackers (soundness on an exact model,
model invalidation, the Kalman baseline, end to end from rendered frames), hostile inputs, and a
tiny E9 run through the CLI."""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smest
from conftest import filter_examples
from smest import ttc

TAU0, DELTA = 12.5, 0.5


def random_template(seed: int, m: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    th = 2 * np.pi * np.arange(m) / m
    r = rng.uniform(20.0, 40.0, size=m)
    c = rng.uniform(-50, 50, size=2)
    return np.column_stack([c[0] + r * np.cos(th), c[1] + r * np.sin(th)])


def shoelace(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@given(st.integers(0, 2**32 - 1), st.integers(1, 5), st.integers(0, 6))
def test_area_matches_polygon_and_round_trip(seed, degree, extra):
    m = max(degree + 1, 3) + extra  # 2 points are collinear (W' H W singular)
    tmpl = random_template(seed, m)
    sp = ttc.ShapeSpace(tmpl, degree)
    s = sp.area_matrix
    assert np.array_equal(s, -s.T)
    u = np.linspace(0, m, 1000 * m, endpoint=False)
    q0 = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0])
    dense = sp.evaluate(q0, u)
    assert sp.area(q0) == pytest.approx(shoelace(dense), rel=1e-5)
    assert sp.template_area == pytest.approx(tmpl[:, 0] @ s @ tmpl[:, 1], rel=1e-9, abs=1e-9)
    rng = np.random.default_rng(seed)
    q = np.concatenate([rng.uniform(-5, 5, 2), rng.uniform(0.5, 2, 2), rng.uniform(-0.3, 0.3, 2)])
    back = sp.shape_of(sp.control_points(q))
    np.testing.assert_allclose(back, q, rtol=1e-9, atol=1e-9)
    assert sp.area(q) == pytest.approx(shoelace(sp.evaluate(q, u)), rel=1e-5)
    # M is a left inverse of W; K reproduces X' S Y.
    np.testing.assert_allclose(sp.M @ sp.W, np.eye(6), atol=1e-9)
    cp = sp.control_points(q)
    assert cp[:, 0] @ s @ cp[:, 1] == pytest.approx(sp.area(q), rel=1e-9)


def test_area_matrix_against_numerical_integration():
    for degree, m in [(1, 3), (2, 4), (3, 4), (3, 8), (4, 11)]:
        sp = ttc.ShapeSpace(random_template(degree, m), degree)
        # S_ij = int B_i B_j' du: B_i(u) is the curve of the unit control vector e_i.
        k = 20000
        u = (np.arange(m * k) + 0.5) / k
        basis = np.array([_cardinal(degree, (u - i) % m) for i in range(m)])
        deriv = np.gradient(basis, 1.0 / k, axis=1)
        num = basis @ deriv.T / k
        np.testing.assert_allclose(sp.area_matrix, num, atol=1e-4)


def _cardinal(p: int, x: np.ndarray) -> np.ndarray:
    """Cardinal B-spline N_p on the knots 0..p+1 (Cox-de Boor), vectorized reference."""
    vals = [((x - r >= 0) & (x - r < 1)).astype(float) for r in range(p + 1)]
    for q in range(1, p + 1):
        vals = [((x - r) * vals[r] + (q + 1 - (x - r)) * vals[r + 1]) / q for r in range(p + 1 - q)]
    return vals[0]


@settings(max_examples=max(10, filter_examples() // 2))
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_tau_bounds_vertices_and_samples(seed, wide):
    rng = np.random.default_rng(seed)
    sp = ttc.ShapeSpace(random_template(seed, 8), 3)
    s = rng.uniform(0.8, 3.0)
    rate = rng.uniform(0.02, 0.3)
    c = np.array([0, 0, s, s, 0, 0, 0, 0, rate, rate, 0, 0], dtype=float)
    c[:2] = rng.uniform(-5, 5, 2)
    hw = rng.uniform(0, 1, 12) * (0.1 if wide else 0.01)
    hw[6:] *= 3 * rate
    box = smest.Box.from_center(c, hw)
    tb = ttc.tau_bounds(box, sp.area_form)
    lo, nominal, hi, vanish = tb
    assert isinstance(tb, ttc.TauBounds)
    corners = c + np.array(list(itertools.product((-1.0, 1.0), repeat=12))) * hw
    a = np.array([sp.area(v[:6]) for v in corners])
    d = np.array([sp.area_rate(v[:6], v[6:]) for v in corners])
    assert vanish == bool((d <= 0).any())
    if not vanish:
        taus = 2 * a / d
        assert lo <= taus.min() and hi >= taus.max()
        assert lo == pytest.approx(taus.min(), rel=1e-9) and hi == pytest.approx(
            taus.max(), rel=1e-9
        )
    else:
        assert hi == math.inf
    pts = c + rng.uniform(-1, 1, size=(500, 12)) * hw
    for v in pts:
        rate_v = sp.area_rate(v[:6], v[6:])
        if rate_v > 0:
            assert lo <= 2 * sp.area(v[:6]) / rate_v <= hi
    assert nominal == pytest.approx(2 * sp.area(c[:6]) / sp.area_rate(c[:6], c[6:]), rel=1e-12)


@given(
    st.integers(1, 120),
    st.floats(0.5, 0.9999),
)
def test_chi2_quantile_matches_scipy(dof, prob):
    scipy_stats = pytest.importorskip("scipy.stats")
    assert ttc.chi2_quantile(dof, prob) == pytest.approx(scipy_stats.chi2.ppf(prob, dof), rel=1e-9)


def approach(
    guess, state="12", steps=21, seed=0, eps_v=0.5, kind="sm", target=(0.0, 0.0), eps_w=1e-3, **kw
):
    """E9-like run from points: returns (tracker, estimates)."""
    sc = ttc.ApproachScene(ttc.ellipse_outline(8, 0.6, 0.42), tau0=TAU0, target=target)
    tmpl = sc.contour_control_points(0.0)
    sp = ttc.ShapeSpace(tmpl)
    cls = ttc.ContourTracker if kind == "sm" else ttc.KalmanTracker
    tr = cls(tmpl, 3, "uniform", guess, delta=DELTA, eps_w=eps_w, eps_v=eps_v, state=state, **kw)
    rng = np.random.default_rng(seed)
    u = np.arange(16) / 2.0
    out = []
    for k in range(steps):
        q = sp.shape_of(sc.contour_control_points(DELTA * k))
        pts = sp.evaluate(q, u) + rng.uniform(-eps_v, eps_v, size=(16, 2)) * (1 - 1e-9)
        out.append(tr.step(pts, u))
    return tr, out


@pytest.mark.parametrize("state", ["12", "8"])
def test_right_guess_contains_true_tau(state):
    """The plain model (6.13) with the right guess (its eps_w covers the linearization here)."""
    tr, est = approach(12.5, state, model_error="none")
    assert tr.invalidated_at is None
    for k, e in enumerate(est):
        assert isinstance(e, ttc.TtcEstimate)
        lo, nom, hi, vol, ok = e  # unpacks as the 5-tuple
        assert ok and vol > 0
        assert lo <= TAU0 - DELTA * k <= hi
    assert est[-1].tau_nominal == pytest.approx(TAU0 - DELTA * 20, abs=0.1)


@pytest.mark.parametrize("guess", [9.5, 15.5])
def test_wrong_guess_invalidates(guess):
    """The plain model's invalidation on a wrong guess (it may give wrong intervals before)."""
    tr, est = approach(guess, model_error="none")
    k = tr.invalidated_at
    assert k is not None
    assert all(e.consistent for e in est[:k])
    for e in est[k:]:
        assert not e.consistent and e.volume == 0.0 and math.isnan(e.tau_min)


@settings(max_examples=max(10, filter_examples() // 4), deadline=None)
@given(
    st.integers(0, 2**31 - 1),
    st.sampled_from([12.5, 9.5, 15.5]),
    st.sampled_from([(0.0, 0.0), (0.63, 0.05)]),
    st.sampled_from(["box", "parallelotope"]),
)
def test_guaranteed_mode_never_a_wrong_interval(seed, guess, target, shape):
    """The default guaranteed mode on the E9 approach with right and wrong guesses:
    at every frame the true tau is inside the bounds or the set is empty (reported)."""
    tr, est = approach(guess, seed=seed, target=target, eps_w=0.0, shape=shape)
    for k, e in enumerate(est):
        if e.consistent:
            assert e.tau_min <= TAU0 - DELTA * k <= e.tau_max, (k, e)
            assert math.isfinite(e.tau_max) and e.tau_min >= 2 * DELTA
        else:
            assert tr.invalidated_at is not None and k >= tr.invalidated_at


def test_model_error_option():
    tmpl = ttc.ellipse_outline(8, 30, 21)
    common = dict(delta=DELTA, eps_w=0.0, eps_v=0.5)
    for bad in (
        dict(model_error="exact"),
        dict(min_tau=DELTA),
        dict(min_tau=float("nan")),
        dict(tau0_range=(5.0, 4.0)),
        dict(tau0_range=(-1.0, 4.0)),
    ):
        with pytest.raises(smest.InvalidInputError):
            ttc.ContourTracker(tmpl, 3, "uniform", 12.5, **common, **bad)
    ttc.ContourTracker(tmpl, 3, "uniform", 12.5, **common, model_error="none")
    ttc.ContourTracker(tmpl, 3, "uniform", 12.5, **common, tau0_range=(5.0, 20.0), min_tau=1.0)


def test_exact_model_soundness_random_walk():
    """The truth follows the tracker's own model (transition()) with bounded noise."""
    sc_t = ttc.ellipse_outline(8, 30, 21) + [320, 240]
    sp = ttc.ShapeSpace(sc_t)
    for seed, shape in itertools.product(range(3), ["box", "parallelotope"]):
        rng = np.random.default_rng(seed)
        tr = ttc.ContourTracker(
            sc_t, 3, "random_walk", delta=DELTA, eps_w=2e-3, eps_v=0.3, shape=shape
        )
        hw = np.array([2, 2, 0.05, 0.05, 0.05, 0.05, 15, 15, 0.05, 0.05, 0.05, 0.05])
        xi = np.array([0, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0.0]) + hw * rng.uniform(-1, 1, 12)
        u = np.arange(12) * 8 / 12
        for k in range(15):
            if k:
                a, g = tr.transition()
                xi = a @ xi + g @ rng.uniform(-2e-3, 2e-3, 6)
            pts = sp.evaluate(xi[:6], u) + rng.uniform(-0.3, 0.3, (12, 2)) * (1 - 1e-9)
            e = tr.step(pts, u)
            assert e.consistent
            assert tr.set.contains(xi)
            rate = sp.area_rate(xi[:6], xi[6:])
            if rate > 0:
                assert e.tau_min <= 2 * sp.area(xi[:6]) / rate <= e.tau_max


@pytest.mark.parametrize("matching", ["inner", "equal_volume"])
@pytest.mark.parametrize("confidence", [0.99, 0.999])
def test_kalman_interface(matching, confidence):
    kf, est = approach(12.5, kind="kf", matching=matching, confidence=confidence)
    assert all(isinstance(e, ttc.TtcEstimate) for e in est)
    assert est[-1].tau_nominal == pytest.approx(2.5, abs=0.2)
    assert kf.mean.shape == (12,) and kf.covariance.shape == (12, 12)
    assert isinstance(kf.confidence_box(), smest.Box)


@pytest.mark.parametrize("target", [(0.0, 0.0), (0.63, 0.05)])
def test_end_to_end_from_frames(target):
    sc = ttc.ApproachScene(ttc.ellipse_outline(8, 0.6, 0.42), target=target, noise=0.02)
    assert sc.shape == (480, 640)
    tr = ttc.ContourTracker(
        sc.contour_control_points(0.0), 3, "uniform", 12.5, delta=DELTA, eps_w=1e-3, eps_v=0.5
    )
    kf = ttc.KalmanTracker(
        sc.contour_control_points(0.0), 3, "uniform", 12.5, delta=DELTA, eps_w=1e-3, eps_v=0.5
    )
    for k in range(0, 12):
        img = sc.render(DELTA * k, seed=k)
        assert img.shape == (480, 640) and np.isfinite(img).all()
        e = tr.step_frame(img, scene=sc.scene_bounds)
        kf.step_frame(img)
        assert e.consistent
        assert e.tau_min <= sc.true_tau(DELTA * k) <= e.tau_max
        edges = tr.last_edges
        # Certified intervals [lo, hi] and non-negative slip bounds; at frame 0 (the prior's
        # small set) most edges certify, later the predicted set's tangential range (several px
        # on a 60 x 42 px object) can defeat the certificate: those edges are dropped.
        assert edges.shape[1] == 10 and (len(edges) >= 16 or k > 0)
        assert (edges[:, 7] <= edges[:, 8]).all() and (edges[:, 9] >= 0).all()
        assert kf.last_edges.shape[1] == 10 and len(kf.last_edges) >= 28


def test_edge_bound_arguments():
    sc = ttc.ApproachScene(ttc.ellipse_outline(8, 0.6, 0.42), noise=0.02)
    b = sc.scene_bounds
    assert isinstance(b, ttc.SceneBounds)
    assert b.background[0] < b.background[1] < b.object[0] < b.object[1]
    assert b.noise >= 0.02 and b.contour_tolerance > 0
    tmpl = sc.contour_control_points(0.0)
    img = sc.render(0.0)
    tr = ttc.ContourTracker(tmpl, 3, "uniform", 12.5, delta=DELTA, eps_w=0.0, eps_v=0.5)
    with pytest.raises(smest.InvalidInputError):
        tr.step_frame(img)  # the guaranteed mode states its scene (or an explicit bound)
    with pytest.raises(smest.InvalidInputError):
        tr.step_frame(img, edge_bound=1.0, scene=b)
    assert tr.step_frame(img, edge_bound=1.0).consistent  # the stated bound, explicitly
    plain = ttc.ContourTracker(
        tmpl, 3, "uniform", 12.5, delta=DELTA, eps_w=1e-3, eps_v=0.5, model_error="none"
    )
    assert plain.step_frame(img).consistent  # stated 1 px by default outside the guaranteed mode
    with pytest.raises(smest.InvalidInputError):
        ttc.SceneBounds((0.3, 0.2), (0.7, 0.8))
    with pytest.raises(smest.NegativeBoundError):
        ttc.SceneBounds((0.2, 0.3), (0.7, 0.8), noise=-1.0)


def test_hostile_inputs():
    tmpl = ttc.ellipse_outline(8, 30, 21)
    kw = dict(delta=0.5, eps_w=1e-3, eps_v=0.5)
    with pytest.raises(smest.ShapeError):
        ttc.ContourTracker(tmpl[:, :1], 3, "uniform", 12.5, **kw)
    with pytest.raises(smest.NonFiniteError):
        ttc.ContourTracker(np.where(tmpl == tmpl[0, 0], np.nan, tmpl), 3, "uniform", 12.5, **kw)
    with pytest.raises(smest.InvalidInputError):
        ttc.ContourTracker(tmpl, 3, "uniform", None, **kw)
    with pytest.raises(smest.InvalidInputError):
        ttc.ContourTracker(tmpl, 3, "ballistic", 12.5, **kw)
    with pytest.raises(smest.InvalidInputError):
        ttc.ContourTracker(tmpl, 3, "uniform", 12.5, state="10", **kw)
    with pytest.raises(smest.InvalidInputError):
        ttc.ContourTracker(tmpl, 3, "uniform", -1.0, **kw)
    with pytest.raises(smest.InvalidInputError):
        ttc.ContourTracker(tmpl, 9, "uniform", 12.5, **kw)
    with pytest.raises(smest.SingularMatrixError):
        ttc.ContourTracker(
            np.column_stack([np.arange(8.0), np.arange(8.0)]), 3, "uniform", 12.5, **kw
        )
    with pytest.raises(smest.NegativeBoundError):
        ttc.ContourTracker(tmpl, 3, "uniform", 12.5, delta=0.5, eps_w=1e-3, eps_v=-1.0)
    with pytest.raises(smest.ShapeError):
        ttc.ContourTracker(tmpl, 3, "uniform", 12.5, delta=0.5, eps_w=[1e-3] * 5, eps_v=0.5)
    with pytest.raises(TypeError):
        ttc.ContourTracker(tmpl, 3, "uniform", 12.5)  # type: ignore[call-arg]
    tr = ttc.ContourTracker(tmpl, 3, "uniform", 12.5, **kw)
    with pytest.raises(smest.NonFiniteError):
        tr.step(np.full((4, 2), np.nan))
    with pytest.raises(smest.ShapeError):
        tr.step(np.zeros((4, 3)))
    with pytest.raises(smest.ShapeError):
        tr.step(np.zeros((4, 2)), params=[0.0, 1.0])
    with pytest.raises(smest.ShapeError):
        tr.step_frame(np.zeros((1, 5)), edge_bound=1.0)
    with pytest.raises(smest.NonFiniteError):
        tr.step_frame(np.full((10, 10), np.inf), edge_bound=1.0)
    with pytest.raises(smest.InvalidInputError):
        ttc.KalmanTracker(tmpl, 3, "uniform", 12.5, matching="outer", **kw)
    with pytest.raises(smest.InvalidInputError):
        ttc.KalmanTracker(tmpl, 3, "uniform", 12.5, confidence=1.5, **kw)
    with pytest.raises(smest.InvalidInputError):
        ttc.chi2_quantile(0, 0.5)
    with pytest.raises(smest.ShapeError):
        ttc.tau_bounds(smest.Box.from_center(np.zeros(3), np.zeros(3)), np.zeros((2, 2)))
    with pytest.raises(smest.InvalidInputError):
        ttc.tau_bounds(smest.Box.from_center(np.zeros(4), np.zeros(4)), np.eye(2))
    with pytest.raises(smest.InvalidInputError):
        ttc.ApproachScene(tmpl, tau0=-1.0)
    sc = ttc.ApproachScene(ttc.ellipse_outline())
    with pytest.raises(smest.InvalidInputError):
        sc.render(12.5)
    # Data contradicting the model: reported, never raised.
    pts = ttc.ShapeSpace(tmpl).evaluate([0, 0, 1, 1, 0, 0], np.arange(8.0))
    assert tr.step(pts).consistent
    e = tr.step(pts + 200.0)
    assert not e.consistent and tr.invalidated_at == 1


def test_e9_cli_tiny(tmp_path):
    out = tmp_path / "e9"
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "smest",
            "reproduce",
            "E9",
            "--runs",
            "1",
            "--out",
            str(out),
            "--quiet",
            "--jobs",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    data = json.loads((out / "E9.json").read_text())
    assert set(data) >= {"config", "runs", "summary", "meta"}
    assert len(data["runs"]) == 2 * 2 * 3
    keys = {
        "approach",
        "input",
        "tau_guess",
        "realization",
        "t",
        "tau_true",
        "tau_min",
        "tau_nominal",
        "tau_max",
        "volumes",
        "consistent",
        "invalidated_at_step",
        "invalidated_at_time",
        "truth_inside",
        "wrong_frames",
        "time_per_frame_us",
        "plain",
        "kalman",
    }
    for run in data["runs"]:
        assert set(run) == keys
        assert set(run["kalman"]) == {
            "inner_99",
            "inner_999",
            "equal_volume_99",
            "equal_volume_999",
        }
        assert len(run["tau_min"]) == 21
        assert run["wrong_frames"] == 0
        if run["tau_guess"] == 12.5:
            assert run["invalidated_at_step"] is None and run["truth_inside"] == 1.0
        else:
            assert run["plain"]["invalidated_at_step"] is not None
    assert data["summary_totals"]["wrong_frames"] == 0
    for name in ("E9_series.csv", "E9_summary.csv", "E9_volume.png"):
        assert (out / name).is_file()
