"""Degenerate sets and models (SPEC 0: "degenerate sets ... are legal and must flow through every
operation without NaN or panic"): a filter started from a point, singular A, zero noise bounds,
and the set operations on zero-width boxes and singular parallelotopes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smest
from conftest import (
    assert_contains,
    assert_no_nan,
    filter_examples,
    simulate,
    stable_matrix,
    zonotope_points,
)
from smest import Box, LinearSetFilter, Parallelotope, Strip


def point_start(kind: str, x0: np.ndarray):
    n = x0.shape[0]
    if kind == "box":
        return Box.from_center(x0, np.zeros(n))
    return Parallelotope(x0, np.zeros((n, n)))


def run_and_check(a, b, g, c, eps_w, eps_v, initial, shape, xs, us, ys):
    f = LinearSetFilter(a, b, g, c, eps_w, eps_v, initial, shape=shape)
    sets = f.run(us if b is not None and b.shape[1] else None, ys)
    outside = [k for k, s in enumerate(sets) if not s.contains(xs[k + 1])]
    for s in sets:
        assert_no_nan(s)
    assert not outside, f"truth outside at steps {outside[:10]}; first set {sets[outside[0]]!r}"
    return sets


@pytest.mark.parametrize("start", ["box", "parallelotope"])
@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("n", [2, 4, 12])
@settings(max_examples=filter_examples())
@given(seed=st.integers(0, 2**32 - 1), q_full=st.booleans(), steps=st.integers(200, 500))
def test_filter_from_a_point(n, shape, start, seed, q_full, steps):
    """The initial state is known exactly; the noise may span fewer than n directions, so the
    parallelotopes stay degenerate for a while (or for ever)."""
    rng = np.random.default_rng(seed)
    a = stable_matrix(rng, n, 0.9)
    q = n if q_full else max(1, n // 2)
    g = rng.normal(size=(n, q))
    c = rng.normal(size=(max(1, n // 2), n))
    eps_w = rng.uniform(0.01, 0.1, size=q)
    eps_v = rng.uniform(0.05, 0.5, size=c.shape[0])
    x0 = rng.normal(size=n)
    xs, us, ys = simulate(rng, a, np.zeros((n, 0)), g, c, eps_w, eps_v, x0, steps)
    initial = point_start(start, x0)
    assert initial.contains(x0)
    run_and_check(a, None, g, c, eps_w, eps_v, initial, shape, xs, us, ys)


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("kind", ["zero", "rank1", "nilpotent"])
@settings(max_examples=max(5, filter_examples() // 2))
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([2, 4]))
def test_singular_a_is_legal(shape, kind, seed, n):
    rng = np.random.default_rng(seed)
    if kind == "zero":
        a = np.zeros((n, n))
    elif kind == "rank1":
        a = 0.5 * np.outer(rng.normal(size=n), rng.normal(size=n)) / n
    else:
        a = np.diag(np.ones(n - 1), 1)  # shift matrix: A^n = 0
    b = rng.normal(size=(n, 1))
    g = rng.normal(size=(n, n))
    c = rng.normal(size=(1, n))
    eps_w, eps_v = np.full(n, 0.1), np.array([0.2])
    x0 = rng.normal(size=n)
    xs, us, ys = simulate(rng, a, b, g, c, eps_w, eps_v, x0, 100)
    initial = Box.from_center(x0, np.ones(n))
    run_and_check(a, b, g, c, eps_w, eps_v, initial, shape, xs, us, ys)


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@settings(max_examples=max(5, filter_examples() // 2))
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([2, 3, 4]))
def test_zero_process_noise(shape, seed, n):
    rng = np.random.default_rng(seed)
    a = stable_matrix(rng, n, 0.95)
    g = rng.normal(size=(n, n))
    c = rng.normal(size=(n, n))
    eps_w, eps_v = np.zeros(n), rng.uniform(0.05, 0.5, size=n)
    x0 = rng.normal(size=n)
    xs, us, ys = simulate(rng, a, np.zeros((n, 0)), g, c, eps_w, eps_v, x0, 300)
    run_and_check(a, None, g, c, eps_w, eps_v, Box.from_center(x0, np.ones(n)), shape, xs, us, ys)


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
def test_exact_measurements(shape, rng):
    """eps_v = 0: every measurement is a hyperplane (a zero-width strip)."""
    n = 3
    a = stable_matrix(rng, n, 0.9)
    g = np.eye(n)
    c = np.array([[1.0, 0.0, 0.0]])
    eps_w, eps_v = np.full(n, 0.1), np.zeros(1)
    x0 = rng.normal(size=n)
    xs, us, ys = simulate(rng, a, np.zeros((n, 0)), g, c, eps_w, eps_v, x0, 200)
    run_and_check(a, None, g, c, eps_w, eps_v, Box.from_center(x0, np.ones(n)), shape, xs, us, ys)


# --------------------------------------------------------------------------------------------
# set operations on degenerate sets
# --------------------------------------------------------------------------------------------


def test_point_box_operations():
    x = np.array([1.5, -2.0, 0.25])
    b = Box.from_center(x, np.zeros(3))
    assert b.volume == 0.0 and b.contains(x)
    assert b.vertices().shape == (8, 3)
    p = b.to_parallelotope()
    assert p.is_degenerate and p.strip_form() is None and p.volume == 0.0
    assert p.contains(x)
    s = Strip([1.0, 1.0, 1.0], float(x.sum()), 0.0)  # a hyperplane through the point
    r = b.intersect_strip(s)
    assert r.contains(x)
    assert_no_nan(r)
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    assert b.time_update(a).contains(a @ x)
    m = b.linear_map(a, np.ones(3))
    assert m.contains(a @ x + 1.0)
    assert b.intersect(b).contains(x)


def test_point_parallelotope_operations():
    x = np.array([0.5, -1.0])
    p = Parallelotope(x, np.zeros((2, 2)))
    assert p.is_degenerate and p.volume == 0.0 and p.strip_form() is None
    assert p.contains(x)
    assert p.bounding_box() == Box.from_center(x, np.zeros(2))
    assert np.array_equal(p.vertices(), np.tile(x, (4, 1)))
    strips = p.strips()
    assert len(strips) == 2 and all(s.contains(x) for s in strips)
    t = np.array([1.0, 2.0])
    r = p.absorb(t)  # fills an empty slot: exactly the segment
    assert_contains(r, zonotope_points([x], [t]))
    r2 = r.absorb(np.array([1.0, -1.0]))
    assert not r2.is_degenerate
    assert_contains(r2, zonotope_points([x], [t, np.array([1.0, -1.0])]))
    s = Strip([1.0, 0.0], 0.5, 0.0)
    assert p.intersect_strip(s).contains(x)
    assert p.time_update(np.eye(2), noise=np.zeros((2, 2))).contains(x)
    assert p.minkowski_sum(p).contains(2 * x)
    assert smest.sum_parallelograms(p, p).contains(2 * x)


def test_segment_parallelotope_operations():
    c = np.array([1.0, 2.0])
    t = np.array([[1.0, 0.0], [1.0, 0.0]])  # both generators along (1, 1)
    p = Parallelotope(c, t)
    assert p.is_degenerate
    pts = zonotope_points([c], [t])
    assert_contains(p, pts)
    assert_contains(p.bounding_box(), pts)
    assert not p.contains(c + np.array([0.1, -0.1]))
    # a strip across the segment
    s = Strip([1.0, 0.0], 1.5, 0.25)
    r = p.intersect_strip(s)
    assert_no_nan(r)
    assert r.contains(c + np.array([0.5, 0.5]))
    assert r.contains(c + np.array([0.25, 0.25]))
    r = p.absorb(np.array([0.0, 1.0]))
    assert_contains(r, zonotope_points([c], [t, np.array([0.0, 1.0])]))


def test_tighten_on_degenerate_raises_singular():
    p = Parallelotope([0.0, 0.0], [[1.0, 2.0], [1.0, 2.0]])
    with pytest.raises(smest.SingularMatrixError) as e:
        p.tighten([[0.0, 0.0], [1.0, 1.0]])
    assert isinstance(e.value, ValueError) and isinstance(e.value, smest.SmestError)
    with pytest.raises(smest.SingularMatrixError):
        Parallelotope([0.0, 0.0], np.zeros((2, 2))).tighten([[0.0, 0.0]])


def test_near_singular_parallelotope_contains_its_vertices():
    t = np.array([[1.0, 1.0], [0.0, 1e-9]])
    p = Parallelotope([0.0, 0.0], t)
    assert_contains(p, p.vertices())
    r = p.time_update(np.array([[0.9, 0.1], [-0.1, 0.9]]), noise=0.01 * np.eye(2))
    assert_no_nan(r)
