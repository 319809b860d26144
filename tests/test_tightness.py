"""Tightness against brute force (SPEC section 9): the kernels that promise an exact or optimal
result are compared with vertex enumeration, LPs (scipy.optimize.linprog) or the volume of every
candidate. Tolerances are relative and stated at each use; the library rounds outward on purpose
(a few ulps), so "equal" means equal up to that rounding (or the LP solver's accuracy).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

import smest
from conftest import (
    box_strip_vertices,
    boxes,
    coords,
    coords_box_strip_vertices,
    entries,
    generator_matrix,
    matrices,
    meeting_box,
    parallelotopes,
    point_in,
    pos_widths,
    time_update_case,
    unit_box_point,
    vectors,
    well_conditioned,
    widths,
    zonotope_points,
)
from smest import Box, Parallelotope, Strip, Zonotope

REL = 1e-12  # exact kernels: a few ulps of outward rounding, far below this
OPT = 1e-9  # optimality among candidates (volumes computed from float64 vertices)


U = np.finfo(float).eps / 2  # unit roundoff


def close(x, ref, scale, rel=REL):
    x, ref, scale = np.asarray(x), np.asarray(ref), np.asarray(scale)
    return bool(np.all(np.abs(x - ref) <= rel * (1.0 + np.abs(scale))))


def volume_rtol(result, *magnitudes: float) -> float:
    """Relative tolerance on the volume of ``result``: OPT, plus the library's outward rounding,
    which is a few dozen ulps of the data magnitudes (centre, strip value...) measured in the
    result's own generator coordinates (large when a small set sits far from the origin)."""
    n = result.dim
    inv = np.abs(np.linalg.inv(result.generators)).sum(axis=1).max()
    mag = 1.0 + np.abs(result.center).max() + sum(magnitudes)
    return OPT + 256 * n * U * mag * inv


# --------------------------------------------------------------------------------------------
# Proposition 2.1 (box time update), box ∩ box, box + box
# --------------------------------------------------------------------------------------------


@given(st.data())
def test_box_time_update_is_bounding_box_of_vertices(data):
    b = data.draw(boxes(max_dim=4))
    a, drift, w, pts = time_update_case(data.draw, b)
    r = b.time_update(a, drift, w)
    mag = np.abs(a) @ (np.abs(b.center) + b.half_widths) + np.abs(drift) + np.abs(w).sum(axis=1)
    assert close(r.lower, pts.min(axis=0), mag), (r.lower, pts.min(axis=0))
    assert close(r.upper, pts.max(axis=0), mag), (r.upper, pts.max(axis=0))
    # The closed form of Proposition 2.1.
    hw = np.abs(a) @ b.half_widths + np.abs(w).sum(axis=1)
    assert close(r.half_widths, hw, mag)
    assert close(r.center, a @ b.center + drift, mag)


@given(st.data())
def test_box_intersect_and_sum_exact(data):
    b = data.draw(boxes())
    o = meeting_box(data.draw, b)
    lo = np.maximum(b.lower, o.lower)
    hi = np.minimum(b.upper, o.upper)
    assume(np.all(lo <= hi))
    r = b.intersect(o)
    scale = np.abs(b.center) + b.half_widths + np.abs(o.center) + o.half_widths
    assert close(r.lower, lo, scale) and close(r.upper, hi, scale)
    s = b.minkowski_sum(o)
    assert close(s.lower, b.lower + o.lower, scale) and close(s.upper, b.upper + o.upper, scale)


# --------------------------------------------------------------------------------------------
# Theorem 2.6, box variant: exact projections of B ∩ S
# --------------------------------------------------------------------------------------------

lp_normals = st.one_of(st.just(0.0), st.floats(0.1, 10.0), st.floats(-10.0, -0.1))


@st.composite
def box_and_meeting_strip(draw, normals=entries):
    b = draw(boxes(max_dim=4))
    normal = draw(vectors(b.dim, normals))
    assume(np.any(normal != 0))
    x = point_in(draw, b)
    hw = draw(st.one_of(st.just(0.0), pos_widths))
    value = float(normal @ x) + draw(st.floats(-1.0, 1.0)) * hw
    return b, Strip(normal, value, hw)


def strip_scale(b: Box, s: Strip) -> np.ndarray:
    """Per-coordinate magnitude of the data behind each tightened interval of B ∩ S: the
    library's error bound lives in the strip's units (|value| + |normal| . (|c| + b)) and maps
    to coordinate i through 1/|normal_i|."""
    mag = abs(s.value) + s.half_width + np.abs(s.normal) @ (np.abs(b.center) + b.half_widths)
    with np.errstate(divide="ignore", invalid="ignore"):
        through = np.where(s.normal != 0, mag / np.abs(s.normal), 0.0)
    return np.abs(b.center) + b.half_widths + through


@given(box_and_meeting_strip())
def test_box_intersect_strip_equals_vertex_enumeration(bs):
    b, s = bs
    r = b.intersect_strip(s)
    v = box_strip_vertices(b, s)
    assume(len(v) > 0)
    scale = strip_scale(b, s)
    assert close(r.lower, v.min(axis=0), scale), (r.lower, v.min(axis=0))
    assert close(r.upper, v.max(axis=0), scale), (r.upper, v.max(axis=0))


@given(box_and_meeting_strip(lp_normals))
def test_box_intersect_strip_equals_lp_extremes(bs):
    b, s = bs
    n = b.dim
    assume(s.half_width > 0)
    r = b.intersect_strip(s)
    a_ub = np.vstack([s.normal, -s.normal])
    b_ub = np.array([s.value + s.half_width, -(s.value - s.half_width)])
    bounds = list(zip(b.lower, b.upper, strict=True))
    lo, hi = np.empty(n), np.empty(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        mn = linprog(e, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
        mx = linprog(-e, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
        assume(mn.status == 0 and mx.status == 0)
        lo[i], hi[i] = mn.x[i], mx.x[i]
    scale = strip_scale(b, s)
    assert close(r.lower, lo, scale, rel=1e-7), (r.lower, lo)
    assert close(r.upper, hi, scale, rel=1e-7), (r.upper, hi)


# --------------------------------------------------------------------------------------------
# Lemma 6.1 and vertices
# --------------------------------------------------------------------------------------------


@given(parallelotopes(degenerate=True))
def test_parallelotope_bounding_box_is_bounding_box_of_vertices(p):
    v = p.vertices()
    assert v.shape == (2**p.dim, p.dim)
    scale = np.abs(p.center) + np.abs(p.generators).sum(axis=1)
    bb = p.bounding_box()
    assert close(bb.lower, v.min(axis=0), scale) and close(bb.upper, v.max(axis=0), scale)
    exact = zonotope_points([p.center], [p.generators])
    assert close(np.sort(v, axis=0), np.sort(exact, axis=0), scale)


@given(boxes())
def test_box_vertices_are_the_corners(b):
    v = b.vertices()
    assert v.shape == (2**b.dim, b.dim)
    corners = zonotope_points([b.center], [np.diag(b.half_widths)])
    assert {tuple(x) for x in v} == {tuple(x) for x in corners}


# --------------------------------------------------------------------------------------------
# Theorem 3.1: optimal parallelogram containing the sum of two parallelograms
# --------------------------------------------------------------------------------------------


def tight_volume(points: np.ndarray, center: np.ndarray, dirs: np.ndarray) -> float:
    """Volume of the smallest parallelotope with edge directions ``dirs`` (columns)
    containing ``points``."""
    y = np.linalg.solve(dirs, (points - center).T)
    return float(abs(np.linalg.det(dirs)) * np.prod(y.max(axis=1) - y.min(axis=1)))


def best_pair_area(points, center, dirs4) -> float:
    best = np.inf
    for i, j in itertools.combinations(range(4), 2):
        d = dirs4[:, [i, j]]
        if np.linalg.cond(d) > 1e8:
            continue
        best = min(best, tight_volume(points, center, d))
    return best


@st.composite
def parallelograms(draw):
    return draw(
        st.one_of(parallelotopes(2), boxes(2).filter(lambda b: bool(np.all(b.half_widths > 0))))
    )


@given(parallelograms(), parallelograms())
def test_sum_parallelograms_is_best_pair_and_beats_two_absorbs(p, q):
    r = smest.sum_parallelograms(p, q)
    pg, qg = generator_matrix(p), generator_matrix(q)
    pts = zonotope_points([p.center, q.center], [pg, qg])
    c = p.center + q.center
    dirs4 = np.hstack([pg, qg])
    best = best_pair_area(pts, c, dirs4)
    assume(np.isfinite(best))
    rtol = volume_rtol(r)
    assert r.volume == pytest.approx(best, rel=rtol), (r.volume, best)
    pp = p if isinstance(p, Parallelotope) else p.to_parallelotope()
    for order in ([0, 1], [1, 0]):
        two = pp.absorb(qg[:, order[0]]).absorb(qg[:, order[1]])
        assert r.volume <= two.volume * (1 + rtol), (r.volume, two.volume)
    # The same optimum through minkowski_sum and time_update (n = 2, q <= 2).
    assert pp.minkowski_sum(q).volume == pytest.approx(r.volume, rel=rtol)
    tu = pp.time_update(np.eye(2), q.center, qg)
    assert tu.volume == pytest.approx(r.volume, rel=rtol)


# --------------------------------------------------------------------------------------------
# Theorem 2.5: minimum volume among the n + 1 candidate direction sets
# --------------------------------------------------------------------------------------------


def parallelotope_and_direction(data) -> tuple[Parallelotope, np.ndarray]:
    """A parallelotope of dimension 1 to 4 and a nonzero vector of that dimension (a segment
    to absorb, a strip normal)."""
    n = data.draw(st.integers(1, 4))
    p = data.draw(parallelotopes(n))
    v = data.draw(vectors(n, entries))
    assume(np.any(v != 0))
    return p, v


@given(st.data())
def test_absorb_is_best_of_candidates(data):
    p, t = parallelotope_and_direction(data)
    n = p.dim
    r = p.absorb(t)
    pts = zonotope_points([p.center], [p.generators, t])
    cols = np.hstack([p.generators, t[:, None]])
    cands = []
    for k in range(n + 1):
        d = np.delete(cols, k, axis=1)
        if np.linalg.cond(d) < 1e8:
            cands.append(tight_volume(pts, p.center, d))
    assume(cands)
    best = min(cands)
    assert r.volume == pytest.approx(best, rel=volume_rtol(r)), (r.volume, cands)


# --------------------------------------------------------------------------------------------
# Theorem 2.6: minimum volume among the n + 1 candidate strip sets
# --------------------------------------------------------------------------------------------


@given(st.data())
def test_intersect_strip_is_best_of_candidates(data):
    p, normal = parallelotope_and_direction(data)
    n = p.dim
    x = point_in(data.draw, p)
    hw = data.draw(pos_widths)
    s = Strip(normal, float(normal @ x) + data.draw(st.floats(-1.0, 1.0)) * hw, hw)
    r = p.intersect_strip(s)
    g = normal @ p.generators
    delta = float(normal @ p.center) - s.value
    a = np.asarray(coords_box_strip_vertices(g, delta, hw), dtype=np.float64)
    assume(len(a) > 0)
    half = (a.max(axis=0) - a.min(axis=0)) / 2  # tightened coordinate strips
    ga = a @ g
    hnew = (ga.max() - ga.min()) / 2  # tightened new strip
    det_t = abs(np.linalg.det(p.generators))
    cands = [2**n * det_t * np.prod(half)]  # drop the new strip
    for k in range(n):
        if abs(g[k]) > 1e-8 * np.abs(g).max():
            w = np.append(np.delete(half, k), hnew)
            cands.append(2**n * det_t * np.prod(w) / abs(g[k]))
    best = min(cands)
    rtol = volume_rtol(r, abs(s.value) / np.abs(normal).max())
    assert r.volume == pytest.approx(best, rel=rtol, abs=1e-12 * p.volume), (r.volume, cands)


# --------------------------------------------------------------------------------------------
# Proposition 3.1: fixed-shape tightening
# --------------------------------------------------------------------------------------------


@given(st.data())
def test_tighten_touches_every_face(data):
    p = data.draw(parallelotopes())
    n = p.dim
    k = data.draw(st.integers(1, 10))
    pts = np.array([p.center + p.generators @ data.draw(unit_box_point(n)) for _ in range(k)])
    pts = pts + data.draw(vectors(n, entries)) * data.draw(st.sampled_from([0.0, 1.0]))
    r = p.tighten(pts)
    # Same directions: the new generators are the old ones scaled.
    pin = np.linalg.inv(p.generators)
    y = (pts - p.center) @ pin.T  # coordinates in the old shape
    half = (y.max(axis=0) - y.min(axis=0)) / 2
    assume(np.all(half > 1e-6 * (1 + np.abs(y).max())))
    # Points far outside P in its own coordinates carry an outward-rounding margin that grows
    # with that distance (|T| |a| enters the error bound): compare near P only.
    assume(np.abs(y).max() <= 100.0)
    rtol = volume_rtol(r, np.abs(pts).max())
    rc = np.linalg.solve(r.generators, (pts - r.center).T)
    assert np.allclose(rc.max(axis=1), 1.0, atol=rtol), rc.max(axis=1)
    assert np.allclose(rc.min(axis=1), -1.0, atol=rtol), rc.min(axis=1)
    assert r.volume == pytest.approx(p.volume * np.prod(half), rel=n * rtol)


# --------------------------------------------------------------------------------------------
# Zonotope: bounding box, vertices and volume
# --------------------------------------------------------------------------------------------


@given(st.data())
def test_zonotope_bounding_box_vertices_volume(data):
    n = data.draw(st.integers(2, 3))
    m = data.draw(st.integers(n, 5))
    c = data.draw(vectors(n, coords))
    g = data.draw(well_conditioned(n)) if m == n else data.draw(matrices(n, m))
    z = Zonotope(c, g)
    pts = zonotope_points([c], [g])
    scale = np.abs(c) + np.abs(g).sum(axis=1)
    bb = z.bounding_box()
    assert close(bb.lower, pts.min(axis=0), scale) and close(bb.upper, pts.max(axis=0), scale)
    assume(np.linalg.matrix_rank(g) == n)
    hull = ConvexHull(pts)
    assert z.volume == pytest.approx(hull.volume, rel=1e-8)
    if n == 2:
        v = z.vertices()
        hv = pts[hull.vertices]
        # Every hull vertex is a returned vertex, and every returned vertex is on the hull.
        for x in hv:
            assert np.min(np.abs(v - x).max(axis=1)) <= 1e-9 * (1 + scale.max())
        assert len(v) >= len(hv)


@given(vectors(3), widths)
def test_zonotope_volume_of_a_cube(c, h):
    z = Zonotope(c, np.eye(3) * h)
    assert z.volume == pytest.approx((2 * h) ** 3, rel=1e-12)


@given(boxes(), st.data())
def test_box_volume_formula(b, data):
    assert b.volume == pytest.approx(np.prod(2 * b.half_widths), rel=1e-12)
    p = data.draw(parallelotopes(degenerate=True))
    scale = 2**p.dim * np.prod(np.linalg.norm(p.generators, axis=0))
    assert p.volume == pytest.approx(
        2**p.dim * abs(np.linalg.det(p.generators)), rel=1e-9, abs=1e-12 * scale
    )
