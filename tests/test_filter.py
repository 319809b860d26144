"""LinearSetFilter (SPEC 2): soundness over random stable systems, run == repeated step,
time-varying models, and the filter's bookkeeping."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import (
    assert_no_nan,
    assert_same_set,
    filter_examples,
    simulate,
    stable_matrix,
)
from smest import Box, LinearSetFilter, NumericalOverflowError, Parallelotope


@dataclass
class System:
    A: np.ndarray
    B: np.ndarray | None
    G: np.ndarray
    C: np.ndarray
    eps_w: np.ndarray
    eps_v: np.ndarray
    initial: Box | Parallelotope
    x0: np.ndarray

    @property
    def b_matrix(self) -> np.ndarray:
        n = self.A.shape[0]
        return np.zeros((n, 0)) if self.B is None else self.B

    def filter(self, shape: str, passes: int = 1) -> LinearSetFilter:
        return LinearSetFilter(
            self.A,
            self.B,
            self.G,
            self.C,
            self.eps_w,
            self.eps_v,
            self.initial,
            shape=shape,
            passes=passes,
        )


@st.composite
def systems(draw, n: int) -> System:
    """A random stable system x+ = A x + B u + G w, y = C x + v with bounded noise, and an
    initial set (a Box or a Parallelotope) containing the true initial state. Singular A and
    zero bounds are covered by test_degenerate.py."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    a = stable_matrix(rng, n, draw(st.sampled_from([0.3, 0.8, 0.95, 0.99])))
    p = draw(st.integers(0, 2))
    b = None if p == 0 and draw(st.booleans()) else rng.normal(size=(n, p))
    q = draw(st.integers(1, n))
    g = rng.normal(size=(n, q))
    m = draw(st.integers(1, n))
    c = rng.normal(size=(m, n))
    eps_w = rng.uniform(0.01, 0.2, size=q) * draw(st.sampled_from([1e-3, 1.0]))
    eps_v = rng.uniform(0.01, 0.5, size=m) * draw(st.sampled_from([1e-3, 1.0, 10.0]))
    x0 = rng.normal(size=n) * 3.0
    kind = draw(st.sampled_from(["box", "parallelotope"]))
    if kind == "box":
        half = rng.uniform(0.1, 5.0, size=n)
        a0 = rng.choice([-1.0, 1.0, 0.3], size=n)
        initial = Box.from_center(x0 - a0 * half, half)
    else:
        # Strictly inside: x0 - t @ a0 is rounded, and a user-built parallelotope has no
        # outward margin, so a vertex start would test the rounding of this line.
        t = rng.normal(size=(n, n))
        a0 = rng.choice([-0.99, 0.99, 0.3], size=n)
        initial = Parallelotope(x0 - t @ a0, t)
    return System(a, b, g, c, eps_w, eps_v, initial, x0)


def check_sound(sets, xs) -> None:
    """No set has a NaN, and the truth xs[k + 1] is in sets[k] for every step."""
    for s in sets:
        assert_no_nan(s)
    outside = [k for k, s in enumerate(sets) if not s.contains(xs[k + 1])]
    assert not outside, (
        f"truth outside the set at {len(outside)} steps, first at step {outside[0]}: "
        f"{sets[outside[0]]!r}, truth {xs[outside[0] + 1].tolist()}"
    )


def diverging_run(f, sys, us, ys) -> list:
    """Step until the NumericalOverflowError; the sets before it must have really blown up."""
    sets = []
    for k in range(len(ys)):
        try:
            f.step(None if sys.B is None else us[k], ys[k])
        except NumericalOverflowError:
            break
        sets.append(f.set)
    else:
        raise AssertionError("run() overflowed but step() did not")
    assert sets, "overflow at the first step"
    size = np.abs(sets[-1].bounding_box().half_widths).max()
    assert size > 1e100, f"NumericalOverflowError although the set is only of size {size:g}"
    return sets


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("n", [2, 4, 12])
@settings(max_examples=filter_examples())
@given(data=st.data())
def test_filter_run_is_sound(n, shape, data):
    sys = data.draw(systems(n))
    steps = data.draw(st.integers(200, 1000))
    passes = data.draw(st.sampled_from([1, 1, 2]))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    xs, us, ys = simulate(
        rng, sys.A, sys.b_matrix, sys.G, sys.C, sys.eps_w, sys.eps_v, sys.x0, steps
    )
    assert sys.initial.contains(sys.x0)
    f = sys.filter(shape, passes)
    try:
        sets = f.run(None if sys.B is None else us, ys)
    except NumericalOverflowError:
        # The wrapping effect can make a (sound) set filter diverge on a non-normal system; that
        # must be a genuine blow-up reported explicitly. Check every set up to it.
        sets = diverging_run(sys.filter(shape, passes), sys, us, ys)
        check_sound(sets, xs)
        return
    assert len(sets) == steps
    assert f.steps == steps
    expected = Box if shape == "box" else Parallelotope
    assert all(type(s) is expected for s in sets)
    check_sound(sets, xs)


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("n", [2, 4, 12])
@settings(max_examples=max(3, filter_examples() // 3))
@given(data=st.data())
def test_run_equals_repeated_step(n, shape, data):
    sys = data.draw(systems(n))
    steps = data.draw(st.integers(200, 400))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    xs, us, ys = simulate(
        rng, sys.A, sys.b_matrix, sys.G, sys.C, sys.eps_w, sys.eps_v, sys.x0, steps
    )
    u_arg = None if sys.B is None else us
    f_run, f_step, f_pu = sys.filter(shape), sys.filter(shape), sys.filter(shape)
    sets = f_run.run(u_arg, ys)
    for k in range(steps):
        uk = None if sys.B is None else us[k]
        assert f_step.step(uk, ys[k]) is True
        f_pu.predict(uk)
        assert f_pu.update(ys[k]) is True
        assert_same_set(sets[k], f_step.set)
        assert_same_set(sets[k], f_pu.set)
    assert f_run.steps == f_step.steps == f_pu.steps == steps
    assert_same_set(f_run.set, sets[-1])
    assert np.array_equal(f_run.center, sets[-1].center)


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@settings(max_examples=filter_examples())
@given(n=st.sampled_from([2, 3, 4]), seed=st.integers(0, 2**32 - 1))
def test_time_varying_model_is_sound(shape, n, seed):
    """Matrices and bounds replaced at every step through predict(A=, B=, G=, eps_w=) and
    update(C=, eps_v=)."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n)
    f = LinearSetFilter(
        np.eye(n),
        None,
        np.eye(n),
        np.eye(n),
        np.full(n, 0.1),
        np.full(n, 0.1),
        Box.from_center(x, np.full(n, 2.0)),
        shape=shape,
    )
    for k in range(200):
        a = stable_matrix(rng, n, 0.9)
        p, q, m = rng.integers(0, 3), rng.integers(1, n + 1), rng.integers(1, n + 1)
        b = rng.normal(size=(n, p))
        g = rng.normal(size=(n, q))
        eps_w = rng.uniform(0, 0.1, size=q)
        c = rng.normal(size=(m, n))
        eps_v = rng.uniform(0.01, 0.3, size=m)
        u = rng.normal(size=p)
        x = a @ x + b @ u + g @ rng.uniform(-eps_w, eps_w)
        y = c @ x + rng.uniform(-eps_v, eps_v)
        f.predict(u, A=a, B=b, G=g, eps_w=eps_w)
        assert f.set.contains(x), f"prediction lost the truth at step {k}"
        assert f.update(y, C=c, eps_v=eps_v) is True
        assert f.set.contains(x), f"correction lost the truth at step {k}"
        assert np.array_equal(f.A, a) and np.array_equal(f.C, c)
        assert np.array_equal(f.eps_w, eps_w) and np.array_equal(f.eps_v, eps_v)
        assert f.B.shape == (n, p) and f.G.shape == (n, q)
    assert f.steps == 200


def test_filter_properties_and_initial_conversion():
    a = np.array([[0.9, 0.1], [0.0, 0.8]])
    b = np.array([[0.0], [1.0]])
    g = np.eye(2)
    c = np.array([[1.0, 0.5]])
    initial = Parallelotope([1.0, 2.0], [[1.0, 0.5], [0.0, 2.0]])
    fb = LinearSetFilter(a, b, g, c, [0.1, 0.2], [0.3], initial, shape="box")
    assert fb.shape == "box" and isinstance(fb.set, Box)
    # A parallelotope start becomes its bounding box (Lemma 6.1).
    assert fb.set == initial.bounding_box()
    fp = LinearSetFilter(a, b, g, c, [0.1, 0.2], [0.3], Box([0, 0], [1, 1]), passes=3)
    assert fp.shape == "parallelotope" and fp.passes == 3 and fp.dim == 2 and fp.steps == 0
    assert fp.set == Box([0, 0], [1, 1]).to_parallelotope()
    for name, value in dict(A=a, B=b, G=g, C=c, eps_w=[0.1, 0.2], eps_v=[0.3]).items():
        assert np.array_equal(getattr(fp, name), value), name
    assert np.array_equal(fp.center, fp.set.center)
    # No input: B=None means p = 0, u may be omitted.
    f0 = LinearSetFilter(a, None, g, c, [0.1, 0.2], [0.3], initial)
    assert f0.B.shape == (2, 0)
    f0.predict()
    f0.predict(None)
    assert f0.step(None, [1.0]) is True
    assert f0.steps == 3
    assert len(f0.run(None, np.ones((4, 1)))) == 4
    assert "LinearSetFilter" in repr(f0)


def test_passes_never_lose_the_truth(rng):
    n = 3
    a = stable_matrix(rng, n, 0.9)
    g = np.eye(n)
    c = rng.normal(size=(5, n))
    eps_w, eps_v = np.full(n, 0.05), np.full(5, 0.1)
    x0 = rng.normal(size=n)
    xs, _, ys = simulate(rng, a, np.zeros((n, 0)), g, c, eps_w, eps_v, x0, 300)
    for passes in (1, 2, 5):
        f = LinearSetFilter(
            a, None, g, c, eps_w, eps_v, Box.from_center(x0, np.ones(n)), passes=passes
        )
        check_sound(f.run(None, ys), xs)
