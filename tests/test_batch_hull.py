"""``smest.batch_hull``: the certified interval hull of the feasible set by LP over the history.

Soundness (the simulated truth inside at every step), the hull inside every sound filter's set
(``LinearSetFilter`` boxes and parallelotopes), exactness against brute force (n = 1, where the
interval recursion of the box filter is exact; n = 2 with one step against a dense grid of the
feasible initial states and noises), inner values within the solver's tolerance, and hostile
input: one test per bad argument, and inconsistent data as ``EmptySetError``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smest
from conftest import filter_examples
from smest import Box, LinearSetFilter, Parallelotope


def simulate(seed: int, n: int, q: int, m: int, k: int, parallelotope: bool = False):
    """A random system, data of k steps (noise inside its bounds, often at them) and the truth."""
    rng = np.random.default_rng(seed)
    a = np.eye(n) + 0.3 * rng.uniform(-1, 1, (n, n))
    a /= max(1.0, np.linalg.norm(a, 2))
    b = rng.uniform(-1, 1, (n, 1))
    g = rng.uniform(-1, 1, (n, q))
    c = rng.uniform(-1, 1, (m, n))
    eps_w = rng.uniform(0.02, 0.3, q)
    eps_v = rng.uniform(0.05, 0.5, m)
    x = rng.uniform(-1, 1, n)
    half = rng.uniform(0.3, 2.0, n)
    center = x + 0.8 * half * rng.uniform(-1, 1, n)
    if parallelotope:
        t = np.diag(half) + 0.3 * rng.uniform(-1, 1, (n, n)) * (1 - np.eye(n))
        x = center + t @ rng.uniform(-0.8, 0.8, n)
        initial: Box | Parallelotope = Parallelotope(center, t)
    else:
        initial = Box.from_center(center, half)

    def bounded(eps):
        e = rng.uniform(-1, 1, eps.shape) * eps
        at = rng.random(eps.shape) < 0.4
        return np.where(at, np.sign(e) * eps, e)

    u = rng.uniform(-1, 1, (k, 1))
    y = np.zeros((k, m))
    truth = np.zeros((k, n))
    for s in range(k):
        x = a @ x + b @ u[s] + g @ bounded(eps_w)
        y[s] = c @ x + bounded(eps_v)
        truth[s] = x
    model = dict(A=a, B=b, G=g, C=c, eps_w=eps_w, eps_v=eps_v, initial=initial)
    return model, u, y, truth


@settings(max_examples=filter_examples())
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 3),
    k=st.integers(1, 6),
    par=st.booleans(),
)
def test_truth_inside_and_inside_the_filters(seed, n, k, par):
    model, u, y, truth = simulate(seed, n, max(1, n - 1), n, k, par)
    h = smest.batch_hull(**model, U=u, Y=y)
    assert h.lower.shape == h.upper.shape == (k, n)
    assert list(h.steps) == list(range(k))
    assert h.fallbacks == 0
    tol = 1e-12 * (1 + np.abs(truth))
    assert np.all(h.lower - tol <= truth) and np.all(truth <= h.upper + tol)
    assert np.all(h.lower <= h.inner_lower) and np.all(h.inner_upper <= h.upper)
    width = h.upper - h.lower
    gap = (h.inner_lower - h.lower) + (h.upper - h.inner_upper)
    assert np.all(gap <= 1e-6 * (1 + width))
    for shape in ("box", "parallelotope"):
        f = LinearSetFilter(**model, shape=shape)
        for s, st_ in enumerate(f.run(u, y)):
            bb = st_.bounding_box()
            slack = 1e-6 * (1 + width[s])
            assert np.all(h.lower[s] >= bb.lower - slack), (shape, s)
            assert np.all(h.upper[s] <= bb.upper + slack), (shape, s)


def test_one_dimension_equals_the_exact_recursion():
    for seed in range(10):
        model, u, y, _ = simulate(seed, 1, 1, 1, 8)
        h = smest.batch_hull(**model, U=u, Y=y)
        f = LinearSetFilter(**model, shape="box")
        for s, st_ in enumerate(f.run(u, y)):
            bb = st_.bounding_box()
            scale = 1e-6 * (1 + bb.upper[0] - bb.lower[0])
            assert abs(h.lower[s, 0] - bb.lower[0]) <= scale
            assert abs(h.upper[s, 0] - bb.upper[0]) <= scale


def test_two_dimensions_against_a_dense_grid():
    """One step, n = 2, q = 1: x1 = A (c + T a) + B u + G w over a 121 x 121 x 41 grid of
    (a, w); the grid's feasible points lie inside the hull, and its extremes come within the
    grid spacing of the hull's bounds."""
    model, u, y, _ = simulate(3, 2, 1, 1, 1)
    h = smest.batch_hull(**model, U=u, Y=y)
    init = model["initial"]
    t = np.diag(init.half_widths)
    c0 = init.center
    a1, a2, w = np.meshgrid(
        np.linspace(-1, 1, 121), np.linspace(-1, 1, 121), np.linspace(-1, 1, 41)
    )
    pts = np.stack([a1.ravel(), a2.ravel()])
    x0 = c0[:, None] + t @ pts
    x1 = (
        model["A"] @ x0
        + model["B"] @ u[0][:, None]
        + model["G"] @ (model["eps_w"][:, None] * w.ravel()[None, :])
    )
    ok = np.abs(y[0][:, None] - model["C"] @ x1) <= model["eps_v"][:, None]
    ok = ok.all(axis=0)
    assert ok.sum() > 100
    feas = x1[:, ok]
    assert np.all(feas.min(axis=1) >= h.lower[0] - 1e-9)
    assert np.all(feas.max(axis=1) <= h.upper[0] + 1e-9)
    spacing = (
        np.abs(model["A"] @ t).sum(axis=1) / 60
        + np.abs(model["G"]).sum(axis=1) * model["eps_w"] / 20
    )
    spacing += 0.05 * (h.upper[0] - h.lower[0])  # the strip's cut of the grid
    assert np.all(feas.min(axis=1) <= h.lower[0] + spacing)
    assert np.all(feas.max(axis=1) >= h.upper[0] - spacing)


def test_requested_steps_and_no_input():
    model, u, y, truth = simulate(5, 2, 2, 2, 6)
    full = smest.batch_hull(**model, U=u, Y=y)
    some = smest.batch_hull(**model, U=u, Y=y, steps=[5, 0, 5])
    assert list(some.steps) == [5, 0, 5]
    np.testing.assert_allclose(some.lower[1], full.lower[0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(some.upper[0], full.upper[5], rtol=0, atol=1e-7)
    none = smest.batch_hull(**model, U=u, Y=y, steps=np.array([], dtype=np.int64))
    assert none.lower.shape == (0, 2)
    free = dict(model, B=None)
    h = smest.batch_hull(**free, U=None, Y=y, steps=[0])
    assert h.lower.shape == (1, 2)
    assert "BatchHull" in repr(h)


def test_inconsistent_data_raise_empty_set_error():
    # No process noise, strips in three directions at two steps: both filters stay non-empty
    # (they over-approximate the hexagon of step 0), the six strips together miss by 0.02; the
    # LP proves it (a Farkas certificate).
    args = dict(
        A=np.eye(2),
        B=None,
        G=np.eye(2),
        C=np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]),
        eps_w=np.zeros(2),
        eps_v=np.array([0.3, 0.3, 0.05]),
        initial=Box([-1.0, -1.0], [1.0, 1.0]),
        U=None,
    )
    y = np.array([[0.16, 0.83, 0.40], [-0.07, 0.52, 0.54]])
    model = {k: v for k, v in args.items() if k != "U"}
    for shape in ("box", "parallelotope"):
        LinearSetFilter(**model, shape=shape).run(np.zeros((2, 0)), y)
    with pytest.raises(smest.EmptySetError):
        smest.batch_hull(**args, Y=y)
    with pytest.raises(smest.EmptySetError):
        smest.batch_hull(**args, Y=np.full((2, 3), 5.0))
    smest.batch_hull(**args, Y=y, steps=[0])


# ---- hostile input, one per bad argument ------------------------------------------------------

GOOD = dict(
    A=np.array([[0.9, 0.2], [-0.1, 0.8]]),
    B=np.array([[0.0], [1.0]]),
    G=np.eye(2),
    C=np.array([[1.0, 0.0]]),
    eps_w=np.array([0.1, 0.1]),
    eps_v=np.array([0.2]),
    initial=Box([-1.0, -1.0], [1.0, 1.0]),
    U=np.zeros((3, 1)),
    Y=np.zeros((3, 1)),
)

BAD = [
    ("A", np.ones((2, 3)), smest.ShapeError),
    ("A", np.array([[np.nan, 0.0], [0.0, 1.0]]), smest.NonFiniteError),
    ("B", np.ones((3, 1)), smest.ShapeError),
    ("G", np.ones((3, 2)), smest.ShapeError),
    ("G", np.array([[np.inf, 0.0], [0.0, 1.0]]), smest.NonFiniteError),
    ("C", np.ones((1, 3)), smest.ShapeError),
    ("eps_w", np.array([0.1]), smest.ShapeError),
    ("eps_w", np.array([-0.1, 0.1]), smest.NegativeBoundError),
    ("eps_v", np.array([np.nan]), smest.NonFiniteError),
    ("eps_v", np.array([-1.0]), smest.NegativeBoundError),
    ("initial", Box([0.0], [1.0]), smest.ShapeError),
    ("initial", "box", smest.ShapeError),
    ("U", np.zeros((2, 1)), smest.ShapeError),
    ("U", None, smest.ShapeError),
    ("U", np.full((3, 1), np.inf), smest.NonFiniteError),
    ("Y", np.zeros((3, 2)), smest.ShapeError),
    ("Y", np.full((3, 1), np.nan), smest.NonFiniteError),
    ("Y", "data", smest.ShapeError),
    ("steps", [3], smest.InvalidInputError),
    ("steps", [-1], smest.InvalidInputError),
    ("steps", 2, smest.ShapeError),
    ("steps", ["a"], smest.ShapeError),
]


@pytest.mark.parametrize(
    ("name", "value", "error"), BAD, ids=[f"{b[0]}-{i}" for i, b in enumerate(BAD)]
)
def test_hostile_input(name, value, error):
    with pytest.raises(error, match=name):
        smest.batch_hull(**dict(GOOD, **{name: value}))


def test_good_arguments_are_accepted():
    h = smest.batch_hull(**GOOD)
    assert np.all(np.isfinite(h.lower)) and np.all(np.isfinite(h.upper))
    assert list(itertools.chain(h.steps)) == [0, 1, 2]
