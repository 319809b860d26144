"""LinearSetFilter.run_arrays: the batched run returning arrays (centres, generators) instead
of one Python object per step; bit-identical to run() and to repeated step()."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import filter_examples, simulate, stable_matrix
from smest import Box, EmptySetError, LinearSetFilter, ShapeError


def make(n: int, shape: str, rng: np.random.Generator):
    a = stable_matrix(rng, n, 0.95)
    b = rng.normal(size=(n, 2))
    g = np.eye(n)
    c = rng.normal(size=(n, n))
    eps_w = np.full(n, 0.02)
    eps_v = np.full(n, 0.1)
    prior = Box(-np.ones(n), np.ones(n))
    f = LinearSetFilter(a, b, g, c, eps_w, eps_v, prior, shape=shape)
    return f, (a, b, g, c, eps_w, eps_v)


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@settings(max_examples=max(3, filter_examples() // 3))
@given(n=st.sampled_from([2, 3, 12]), seed=st.integers(0, 2**32 - 1))
def test_run_arrays_equals_run(shape, n, seed):
    rng = np.random.default_rng(seed)
    f_arr, (a, b, g, c, eps_w, eps_v) = make(n, shape, rng)
    f_run, _ = make(n, shape, np.random.default_rng(seed))
    x0 = rng.uniform(-1, 1, size=n)
    xs, us, ys = simulate(rng, a, b, g, c, eps_w, eps_v, x0, 60)
    centers, gens = f_arr.run_arrays(us, ys)
    sets = f_run.run(us, ys)
    assert centers.shape == (60, n) and gens.shape == (60, n, n)
    for k, s in enumerate(sets):
        assert np.array_equal(centers[k], s.center)
        if shape == "box":
            assert np.array_equal(gens[k], np.diag(s.half_widths))
        else:
            assert np.array_equal(gens[k], s.generators)
        # Soundness: the true state is inside P(generators[k], centers[k]).
        coords = np.linalg.solve(gens[k], xs[k + 1] - centers[k])
        assert np.abs(coords).max() <= 1 + 1e-9
    assert f_arr.steps == f_run.steps == 60
    assert np.array_equal(f_arr.center, f_run.center)


def test_run_arrays_bad_shapes():
    f, _ = make(3, "parallelotope", np.random.default_rng(0))
    with pytest.raises(ShapeError):
        f.run_arrays(np.zeros((5, 2)), np.zeros((5, 4)))
    with pytest.raises(ShapeError):
        f.run_arrays(np.zeros((4, 2)), np.zeros((5, 3)))
    with pytest.raises(ShapeError):
        f.run_arrays(None, np.zeros((5, 3)))


def test_run_arrays_non_finite():
    f, _ = make(3, "box", np.random.default_rng(0))
    y = np.zeros((2, 3))
    y[1, 2] = np.nan
    with pytest.raises(ValueError):
        f.run_arrays(np.zeros((2, 2)), y)


def test_run_arrays_empty_raises():
    f, _ = make(3, "parallelotope", np.random.default_rng(1))
    with pytest.raises(EmptySetError):
        f.run_arrays(np.zeros((3, 2)), np.full((3, 3), 1e6))


def test_run_arrays_zero_steps():
    f, _ = make(2, "box", np.random.default_rng(2))
    centers, gens = f.run_arrays(np.zeros((0, 2)), np.zeros((0, 2)))
    assert centers.shape == (0, 2) and gens.shape == (0, 2, 2)
