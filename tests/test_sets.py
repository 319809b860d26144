"""Soundness of the set kernels through the Python API (property-based).

Each property builds random sets and checks that the exact result of the operation (vertices of
Minkowski sums, vertices of intersections, points sampled inside them) is inside the returned set,
using the set's own few-ulp ``contains``. Also: ``contains`` itself (inside and outside points).
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

import smest
from conftest import (
    LD,
    assert_contains,
    assert_no_nan,
    box_strip_vertices,
    boxes,
    coords,
    entries,
    exact_intersection_vertices,
    generator_matrix,
    matrices,
    meeting_box,
    parallelotope_strip_vertices,
    parallelotopes,
    point_in,
    pos_widths,
    sign_matrix,
    time_update_case,
    unit_box_point,
    vectors,
    widths,
    zonotope_points,
)
from smest import Box, Parallelotope, Strip, Zonotope

# --------------------------------------------------------------------------------------------
# strategies local to this module
# --------------------------------------------------------------------------------------------


@st.composite
def strip_through(draw, s, inside: bool = True):
    """A strip meeting the set ``s`` (its centre line passes through a point of ``s`` when
    ``inside``), with random normal and half-width (zero allowed)."""
    n = s.dim
    normal = draw(vectors(n, entries))
    assume(np.any(normal != 0.0))
    x = point_in(draw, s)
    hw = draw(st.one_of(st.just(0.0), pos_widths))
    offset = draw(st.floats(-1.0, 1.0)) * hw if inside else 0.0
    return Strip(normal, float(normal @ x) + offset, hw)


def assert_time_update_sound(data, s, what: str) -> None:
    """``s.time_update(A, d, W)`` (drawn) has no NaN and holds every exact point of
    A s + d + W B_inf."""
    a, d, w, pts = time_update_case(data.draw, s)
    r = s.time_update(a, d, w)
    assert_no_nan(r)
    assert_contains(r, pts, what)


# --------------------------------------------------------------------------------------------
# Box
# --------------------------------------------------------------------------------------------


@given(boxes())
def test_box_constructors_agree_and_contain_corners(b):
    again = Box(b.lower, b.upper)
    assert_contains(again, zonotope_points([b.center], [np.diag(b.half_widths)]), "corner")
    assert_contains(b, b.vertices(), "vertex")
    assert b.bounding_box() == b


@given(st.data())
def test_box_time_update_sound(data):
    assert_time_update_sound(data, data.draw(boxes(max_dim=4)), "vertex of A B + drift + W B_inf")


@given(st.data())
def test_box_intersect_strip_sound(data):
    b = data.draw(boxes())
    s = data.draw(strip_through(b))
    r = b.intersect_strip(s)
    assert r is not None
    assert_no_nan(r)
    verts = box_strip_vertices(b, s)
    assert_contains(r, verts, "vertex of B ∩ S")
    # Points sampled inside B ∩ S by rejection.
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    pts = b.center + (rng.uniform(-1, 1, size=(200, b.dim)) * b.half_widths)
    keep = np.abs(pts @ s.normal - s.value) <= s.half_width
    assert_contains(r, pts[keep], "sampled point of B ∩ S")


@given(st.data())
def test_box_intersect_box_sound(data):
    b = data.draw(boxes())
    n = b.dim
    other = meeting_box(data.draw, b)
    r = b.intersect(other)
    assert r is not None
    ilo = np.maximum(b.lower, other.lower)
    ihi = np.minimum(b.upper, other.upper)
    assume(np.all(ilo <= ihi))
    corners = np.where(sign_matrix(n) < 0, ilo, ihi)
    assert_contains(r, corners, "corner of B1 ∩ B2")
    assert_contains(b, corners, "corner of B1 ∩ B2")


@given(st.data())
def test_box_minkowski_sum_and_linear_map_sound(data):
    b = data.draw(boxes(max_dim=4))
    n = b.dim
    o = data.draw(boxes(n))
    s = b.minkowski_sum(o)
    pts = zonotope_points([b.center, o.center], [np.diag(b.half_widths), np.diag(o.half_widths)])
    assert_contains(s, pts, "vertex of B1 + B2")
    a = data.draw(matrices(n, n))
    d = data.draw(vectors(n))
    p = b.linear_map(a, d)
    assert isinstance(p, Parallelotope)
    v = (np.asarray(b.vertices(), LD) @ np.asarray(a, LD).T + np.asarray(d, LD)).astype(float)
    assert_contains(p, v, "vertex of A B + d")


@given(boxes())
def test_box_to_parallelotope_exact(b):
    p = b.to_parallelotope()
    assert np.array_equal(p.center, b.center)
    assert np.array_equal(p.generators, np.diag(b.half_widths))
    assert Parallelotope.from_box(b) == p
    assert_contains(p, b.vertices(), "box vertex")


# --------------------------------------------------------------------------------------------
# contains: inside and outside
# --------------------------------------------------------------------------------------------


@given(st.data())
def test_box_contains_inside_and_outside(data):
    b = data.draw(boxes())
    n = b.dim
    a = data.draw(unit_box_point(n))
    assert b.contains(b.center + a * b.half_widths)
    i = data.draw(st.integers(0, n - 1))
    far = b.center.copy()
    far[i] = b.upper[i] + 1e-6 * (1.0 + abs(b.upper[i]))
    assert not b.contains(far)
    res = b.contains(np.vstack([b.center, far]))
    assert res.dtype == bool and res.tolist() == [True, False]


@given(parallelotopes(), st.data())
def test_parallelotope_contains_inside_and_outside(p, data):
    n = p.dim
    # Inside: the vertices and a random point, each correctly rounded from the exact value.
    a = data.draw(unit_box_point(n))
    exact = np.asarray(p.center, LD) + np.asarray(p.generators, LD) @ np.asarray(a, LD)
    assert_contains(p, np.vstack([zonotope_points([p.center], [p.generators]), [exact]]))
    # Outside: just beyond a face.
    i = data.draw(st.integers(0, n - 1))
    a_out = a.copy()
    a_out[i] = 1.0 + 1e-6
    assert not p.contains(p.center + p.generators @ a_out)
    assert not p.is_degenerate
    pm, sv = p.strip_form()
    np.testing.assert_allclose(pm @ p.generators, np.eye(n), atol=1e-6)


@given(st.data())
def test_strip_contains(data):
    n = data.draw(st.integers(1, 5))
    normal = data.draw(vectors(n, entries))
    assume(np.any(normal != 0))
    value = data.draw(coords)
    hw = data.draw(widths)
    s = Strip(normal, value, hw)
    k = int(np.argmax(np.abs(normal)))
    x = np.zeros(n)
    for target in (value - hw, value, value + hw):
        x[k] = target / normal[k]
        assert s.contains(x)
    x[k] = (value + hw + 1e-6 * (1 + abs(value) + hw)) / normal[k]
    assert not s.contains(x)
    m = Strip.from_measurement(normal, value, hw)
    assert m == s


# --------------------------------------------------------------------------------------------
# Parallelotope
# --------------------------------------------------------------------------------------------


@given(st.data())
def test_parallelotope_time_update_sound(data):
    p = data.draw(parallelotopes(degenerate=data.draw(st.booleans())))
    assert_time_update_sound(data, p, "vertex of A P + d + W B_inf")


@given(st.data())
def test_parallelotope_absorb_sound(data):
    p = data.draw(parallelotopes(degenerate=data.draw(st.booleans())))
    t = data.draw(vectors(p.dim, entries))
    r = p.absorb(t)
    assert_no_nan(r)
    assert_contains(r, zonotope_points([p.center], [p.generators, t]), "vertex of P + seg(t)")


@given(st.data())
def test_parallelotope_minkowski_sum_sound(data):
    n = data.draw(st.integers(1, 4))
    p = data.draw(parallelotopes(n, degenerate=data.draw(st.booleans())))
    q = data.draw(st.one_of(parallelotopes(n, degenerate=True), boxes(n)))
    r = p.minkowski_sum(q)
    qg = generator_matrix(q)
    assert_contains(r, zonotope_points([p.center, q.center], [p.generators, qg]), "vertex of P+Q")


@given(st.data())
def test_sum_parallelograms_sound(data):
    p = data.draw(st.one_of(parallelotopes(2, degenerate=True), boxes(2)))
    q = data.draw(st.one_of(parallelotopes(2, degenerate=True), boxes(2)))
    r = smest.sum_parallelograms(p, q)
    assert_no_nan(r)
    pg = generator_matrix(p)
    qg = generator_matrix(q)
    assert_contains(r, zonotope_points([p.center, q.center], [pg, qg]), "vertex of P+Q")


@given(st.data())
def test_parallelotope_intersect_strip_sound(data):
    p = data.draw(parallelotopes(degenerate=data.draw(st.booleans())))
    s = data.draw(strip_through(p))
    r = p.intersect_strip(s)
    assert r is not None
    assert_no_nan(r)
    verts, _ = parallelotope_strip_vertices(p, s)
    assert_contains(r, verts, "vertex of P ∩ S")
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    pts = p.center + rng.uniform(-1, 1, size=(200, p.dim)) @ p.generators.T
    keep = np.abs(pts @ s.normal - s.value) <= s.half_width
    assert_contains(r, pts[keep], "sampled point of P ∩ S")


@given(st.data())
def test_parallelotope_intersect_sound(data):
    n = data.draw(st.integers(1, 3))
    p = data.draw(parallelotopes(n))
    q = data.draw(st.one_of(parallelotopes(n), boxes(n).filter(lambda b: b.volume > 0)))
    # Make Q meet P: move its centre to a point of P.
    a = data.draw(unit_box_point(n))
    x = p.center + p.generators @ a
    if isinstance(q, Box):
        q = Box.from_center(x, q.half_widths)
        qt = np.diag(q.half_widths)
    else:
        q = Parallelotope(x, q.generators)
        qt = q.generators
    r = p.intersect(q)
    assert r is not None
    assert_no_nan(r)
    # Vertices of P ∩ Q: brute force over active constraints, in exact arithmetic.
    verts = exact_intersection_vertices(p, q.center, qt)
    assert len(verts) > 0
    assert_contains(r, verts, "vertex of P ∩ Q")
    qinv = np.linalg.inv(qt)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    pts = p.center + rng.uniform(-1, 1, size=(300, n)) @ p.generators.T
    keep = np.all(np.abs((pts - q.center) @ qinv.T) <= 1.0 - 1e-9, axis=1)
    assert_contains(r, pts[keep], "sampled point of P ∩ Q")


@given(st.data())
def test_parallelotope_tighten_sound(data):
    p = data.draw(parallelotopes())
    k = data.draw(st.integers(1, 12))
    pts = np.array([p.center + p.generators @ data.draw(unit_box_point(p.dim)) for _ in range(k)])
    pts = pts + np.asarray(data.draw(vectors(p.dim, entries))) * data.draw(
        st.sampled_from([0.0, 1e-3, 1.0])
    )
    r = p.tighten(pts)
    assert_no_nan(r)
    assert_contains(r, pts, "tightened point")


@given(st.data())
def test_parallelotope_linear_map_sound(data):
    p = data.draw(parallelotopes(degenerate=data.draw(st.booleans())))
    n = p.dim
    a = data.draw(matrices(n, n))
    d = data.draw(vectors(n))
    r = p.linear_map(a, d)
    v = (np.asarray(p.vertices(), LD) @ np.asarray(a, LD).T + np.asarray(d, LD)).astype(float)
    assert_contains(r, v, "vertex of A P + d")


@given(st.data())
def test_parallelotope_bounding_box_sound(data):
    p = data.draw(parallelotopes(degenerate=data.draw(st.booleans())))
    bb = p.bounding_box()
    assert_contains(bb, p.vertices(), "vertex")
    assert np.array_equal(bb.lower, p.lower) and np.array_equal(bb.upper, p.upper)


# --------------------------------------------------------------------------------------------
# Zonotope
# --------------------------------------------------------------------------------------------


@st.composite
def zonotopes(draw, n: int | None = None):
    if n is None:
        n = draw(st.integers(1, 3))
    m = draw(st.integers(0, 5))
    return Zonotope(draw(vectors(n)), draw(matrices(n, m)))


@given(zonotopes())
def test_zonotope_to_parallelotope_and_bounding_box_sound(z):
    pts = zonotope_points([z.center], [z.generators])
    p = z.to_parallelotope()
    assert_no_nan(p)
    assert_contains(p, pts, "point of Z")
    assert_contains(z.bounding_box(), pts, "point of Z")
    assert_contains(z, z.center, "centre")


@given(zonotopes(2))
def test_zonotope_vertices_in_plane(z):
    v = z.vertices()
    assert v.ndim == 2 and v.shape[1] == 2
    assert_contains(z.bounding_box(), v, "vertex")


@given(zonotopes())
def test_zonotope_contains_its_points(z):
    assert_contains(z, zonotope_points([z.center], [z.generators]), "point of Z")
