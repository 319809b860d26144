"""Visual-angle localization and pose estimation (SPEC 3-4) through the Python API."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import smest

ROOM = smest.Box([-10.0, -10.0], [10.0, 10.0])


def wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def bearings(lm: np.ndarray, p: np.ndarray, heading: float = 0.0) -> np.ndarray:
    return wrap(np.arctan2(lm[:, 1] - p[1], lm[:, 0] - p[0]) - heading)


def config(seed: int, m: int):
    rng = np.random.default_rng(seed)
    lm = rng.uniform(-10, 10, (m, 2))
    p = rng.uniform(-9, 9, 2)
    return rng, lm, p


@given(
    seed=st.integers(0, 2**31),
    m=st.integers(2, 8),
    shape=st.sampled_from(["box", "parallelotope"]),
    eps=st.sampled_from([0.0, 1e-4, 0.01, 0.05]),
)
def test_localizer_is_sound(seed, m, shape, eps):
    rng, lm, p = config(seed, m)
    b = bearings(lm, p, 0.3) + rng.uniform(-eps, eps, m) / 2
    loc = smest.VisualAngleLocalizer(lm, ROOM, shape=shape)
    loc.update_bearings(b, eps / 2)
    assert loc.set.contains(p)
    assert loc.area <= ROOM.volume
    assert loc.center.shape == (2,)


@given(seed=st.integers(0, 2**31), m=st.integers(2, 6), rho=st.sampled_from([0.0, 0.05, 0.2]))
def test_relative_bound_is_sound(seed, m, rho):
    rng, lm, p = config(seed, m)
    i, j = np.triu_indices(m, 1)
    theta = wrap(
        np.arctan2(lm[j, 1] - p[1], lm[j, 0] - p[0]) - np.arctan2(lm[i, 1] - p[1], lm[i, 0] - p[0])
    )
    meas = theta * (1 + rng.uniform(-rho, rho, len(i)))
    for shape in ("box", "parallelotope"):
        loc = smest.VisualAngleLocalizer(lm, ROOM, shape=shape)
        loc.update(i, j, meas, rho, relative=True)
        assert loc.set.contains(p)


@given(
    seed=st.integers(0, 2**31),
    m=st.integers(2, 10),
    refine=st.sampled_from([None, "sequential", "lp"]),
    eps=st.sampled_from([0.0, 0.005, 0.02]),
)
def test_pose_is_sound(seed, m, refine, eps):
    rng, lm, p = config(seed, m)
    heading = rng.uniform(-math.pi, math.pi)
    b = bearings(lm, p, heading) + rng.uniform(-eps, eps, m)
    est = smest.PoseEstimator(lm, ROOM, None)
    est.update(b, eps, refine=refine, max_iter=10)
    assert est.position.contains(p)
    assert est.heading.contains(heading)
    h = est.heading
    assert 0.0 <= h.width <= 2 * math.pi
    if h.is_full:
        assert (h.lower, h.upper) == (-math.pi, math.pi)
    else:
        assert -math.pi < h.lower <= math.pi and -math.pi < h.upper <= math.pi


def test_refinement_never_enlarges_and_lp_is_tighter():
    for seed in range(30):
        rng, lm, p = config(seed, 6)
        heading = rng.uniform(-math.pi, math.pi)
        b = bearings(lm, p, heading) + rng.uniform(-0.01, 0.01, 6)
        out = {}
        for refine in (None, "sequential", "lp"):
            est = smest.PoseEstimator(lm, ROOM, None)
            est.update(b, 0.01, refine=refine)
            out[refine] = est.position
        assert out["sequential"].volume <= out[None].volume * (1 + 1e-12)
        assert out["lp"].volume <= out["sequential"].volume * (1 + 1e-5) + 1e-9


def test_dynamic_pose_and_heading_across_pi():
    rng = np.random.default_rng(3)
    lm = rng.uniform(-10, 10, (5, 2))
    p, th = np.array([5.0, -5.0]), math.pi - 0.01
    est = smest.PoseEstimator(lm, smest.Box.from_center([5, -5], [5, 5]), (-math.pi, math.pi))
    eps_u = np.array([0.2, 0.2, math.radians(2)])
    for _ in range(20):
        u = np.array([0.3, 0.2, 0.02])
        p = p + u[:2] + rng.uniform(-0.2, 0.2, 2)
        th = float(wrap(th + u[2] + rng.uniform(-eps_u[2], eps_u[2])))
        est.predict(u, eps_u)
        est.update(bearings(lm, p, th) + rng.uniform(-0.03, 0.03, 5), 0.03)
        assert est.position.contains(p)
        assert est.heading.contains(th)
    assert est.steps == 20


def test_heading_interval_is_wrap_aware():
    h = smest.HeadingInterval(3.0, -3.0)  # crosses pi
    assert h.contains(math.pi) and h.contains(-3.1) and not h.contains(0.0)
    assert h.width == pytest.approx(2 * math.pi - 6.0)
    assert abs(wrap(h.center - math.pi)) < 1e-12
    with pytest.warns(DeprecationWarning, match="center"):
        assert h.centre == h.center
    assert smest.HeadingInterval.full().is_full
    assert smest.HeadingInterval(-math.pi, math.pi).is_full


def test_strict_mode_names_the_measurement_and_keeps_the_set():
    lm = np.array([[-5.0, 5.0], [5.0, 5.0], [0.0, -6.0]])
    p = np.array([0.5, 0.5])
    b = bearings(lm, p)
    loc = smest.VisualAngleLocalizer(lm, ROOM)
    loc.update_bearings(b, 0.005)
    before = loc.set
    with pytest.raises(smest.EmptySetError) as info:
        loc.update([0], [1], [b[1] - b[0] + 1.0], [0.01])
    assert info.value.measurement == 0 and info.value.step == 0
    assert "(0, 1)" in str(info.value)
    assert loc.set == before


def test_robust_mode_records_outliers():
    lm = np.array([[-5.0, 5.0], [5.0, 5.0], [0.0, -6.0], [8.0, -2.0]])
    p = np.array([0.5, 0.5])
    b = bearings(lm, p, 0.2)
    b_bad = b.copy()
    b_bad[2] += 1.0
    loc = smest.VisualAngleLocalizer(lm, ROOM, robust=True)
    loc.update_bearings(b, 0.005)
    loc.update([0, 1], [1, 3], [wrap(b[1] - b[0]) + 1.0, wrap(b[3] - b[1])], 0.01)
    assert loc.outliers == [(0, 0, 1)]
    assert loc.set.contains(p)
    est = smest.PoseEstimator(lm, ROOM, None, robust=True)
    est.update(b_bad, 0.01)
    assert est.outliers
    with pytest.raises(smest.EmptySetError):
        smest.PoseEstimator(lm, ROOM, None).update(b_bad, 0.01)


def test_bad_input():
    lm = np.array([[-5.0, 5.0], [5.0, 5.0], [0.0, -6.0]])
    with pytest.raises(smest.ShapeError):
        smest.VisualAngleLocalizer(lm[:, :1], ROOM)
    with pytest.raises(smest.InvalidInputError):
        smest.VisualAngleLocalizer(lm[:1], ROOM)
    with pytest.raises(smest.ShapeError):
        smest.VisualAngleLocalizer(lm, ROOM, shape="circle")
    with pytest.raises(smest.ShapeError):
        smest.VisualAngleLocalizer(lm, smest.Box([0, 0, 0], [1, 1, 1]))
    loc = smest.VisualAngleLocalizer(lm, ROOM)
    with pytest.raises(smest.NonFiniteError):
        loc.update_bearings([0.0, np.nan, 1.0], 0.01)
    with pytest.raises(smest.NegativeBoundError):
        loc.update_bearings([0.0, 0.5, 1.0], -0.01)
    with pytest.raises(smest.ShapeError):
        loc.update_bearings([0.0, 0.5], 0.01)
    with pytest.raises(smest.InvalidInputError):
        loc.update([0], [7], [0.1], [0.01])
    with pytest.raises(smest.InvalidInputError):
        loc.update([0], [0], [0.1], [0.01])
    with pytest.raises(smest.ShapeError):
        loc.update([0, 1], [1], [0.1, 0.2], [0.01])
    with pytest.raises(smest.InvalidInputError):
        loc.update([0], [1], [0.1], [1.5], relative=True)
    with pytest.raises(smest.NegativeBoundError):
        loc.predict([0.0, 0.0], [-0.1, 0.1])
    est = smest.PoseEstimator(lm, ROOM)
    with pytest.raises(smest.ShapeError):
        est.update([0.0, 0.1, 0.2], 0.01, refine="magic")
    with pytest.raises(smest.InvalidInputError):
        est.update([0.0, 0.1, 0.2], 0.01, max_iter=0)
    with pytest.raises(smest.ShapeError):
        est.predict([0.0, 0.0], 0.1)
    with pytest.raises(smest.ShapeError):
        smest.PoseEstimator(lm, ROOM, (0.0, 1.0, 2.0))


@given(seed=st.integers(0, 2**31), shape=st.sampled_from(["box", "parallelotope"]))
def test_dynamic_localizer_is_sound(seed, shape):
    rng, lm, p = config(seed, 5)
    p = rng.uniform(-4, 4, 2)
    loc = smest.VisualAngleLocalizer(lm, ROOM, shape=shape, passes=2)
    for _ in range(8):
        u = rng.uniform(-0.8, 0.8, 2)
        p = p + u + rng.uniform(-0.2, 0.2, 2)
        loc.predict(u, 0.2)
        assert loc.set.contains(p)
        loc.update_bearings(bearings(lm, p, 1.0) + rng.uniform(-0.02, 0.02, 5), 0.02)
        assert loc.set.contains(p)
    assert loc.steps == 8


def test_plot_helpers(tmp_path):
    pytest.importorskip("matplotlib")
    from smest.plot.localization import localization_figure, series_figure

    lm = np.array([[-5.0, 5.0], [5.0, 5.0], [0.0, -6.0]])
    p = np.array([0.5, 0.5])
    b = bearings(lm, p)
    loc = smest.VisualAngleLocalizer(lm, ROOM, shape="parallelotope")
    loc.update_bearings(b, 0.02)
    rings = [(0, 1, float(wrap(b[1] - b[0])), 0.04)]
    fig = localization_figure(lm, {"parallelogram": loc.set}, truth=p, rings=rings, title="t")
    fig.savefig(tmp_path / "loc.png")
    fig2 = series_figure([1, 2], {"a": [1.0, 2.0]}, "x", "y", logy=True)
    fig2.savefig(tmp_path / "s.png")
    assert (tmp_path / "loc.png").stat().st_size > 0


@given(
    seed=st.integers(0, 2**31),
    m=st.integers(3, 7),
    relative=st.booleans(),
    eps_deg=st.sampled_from([0.5, 2.0, 5.0]),
)
def test_exact_region_holds_the_truth(seed, m, relative, eps_deg):
    rng, lm, p = config(seed, m)
    i, j = np.triu_indices(m, 1)
    b = np.arctan2(lm[:, 1] - p[1], lm[:, 0] - p[0])
    theta = wrap(b[j] - b[i])
    if relative:
        bound = 0.2
        angles = theta * (1 + rng.uniform(-bound, bound, len(i)))
    else:
        bound = math.radians(eps_deg)
        angles = wrap(theta + rng.uniform(-bound, bound, len(i)))
    r = smest.localization.exact_region(lm, i, j, angles, bound, ROOM, relative=relative, depth=8)
    assert r.outer is not None and r.outer.contains(p)
    if r.inner is not None:
        assert np.all(np.asarray(r.outer.lower) <= np.asarray(r.inner.lower))
        assert np.all(np.asarray(r.inner.upper) <= np.asarray(r.outer.upper))
    assert r.depth_reached <= 8 and r.cells_examined >= 1


def test_exact_region_bad_input():
    lm = np.array([[-8.0, 5.0], [7.0, 6.0], [2.0, -9.0]])
    with pytest.raises(smest.InvalidInputError):
        smest.localization.exact_region(lm, [0], [3], [0.5], 0.01, ROOM)
    with pytest.raises(smest.NonFiniteError):
        smest.localization.exact_region(lm, [0], [1], [math.nan], 0.01, ROOM)
    with pytest.raises(smest.InvalidInputError):
        smest.localization.exact_region(lm, [0], [1], [0.5], 0.01, ROOM, depth=61)
