"""The zonotope shape of LinearSetFilter: soundness on random runs, the generator
bound order * n, run_arrays, pickling, the empty-set transaction, tightness against
batch_hull, and one test per hostile input."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import smest
from conftest import examples
from smest import Box, LinearSetFilter, Zonotope

CASES = examples(40)


def system(rng: np.random.Generator, n: int, m: int, radius: float = 1.0):
    """A = Q R Q^-1 with rotations of radius `radius`, random C, G = I."""
    r = np.zeros((n, n))
    for i in range(0, n - 1, 2):
        th = rng.uniform(0.05, 0.6)
        r[i : i + 2, i : i + 2] = radius * np.array(
            [[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]
        )
    if n % 2:
        r[n - 1, n - 1] = radius
    q = rng.normal(size=(n, n)) + 3 * np.eye(n)
    a = q @ r @ np.linalg.inv(q)
    return dict(
        A=a,
        B=rng.normal(size=(n, 1)),
        G=np.eye(n),
        C=rng.normal(size=(m, n)),
        eps_w=rng.uniform(0.02, 0.1, n),
        eps_v=rng.uniform(0.05, 0.3, m),
    )


def simulate(rng, sys, steps: int):
    n = sys["A"].shape[0]
    h0 = rng.uniform(0.5, 2.0, n)
    x = rng.normal(size=n)
    c0 = x + 0.9 * h0 * rng.uniform(-1, 1, n)
    us, ys, xs = [], [], []
    for _ in range(steps):
        u = rng.uniform(-1, 1, 1)
        w = sys["eps_w"] * rng.choice([-1.0, 1.0, 0.3], n)
        x = sys["A"] @ x + sys["B"] @ u + sys["G"] @ w
        v = sys["eps_v"] * rng.choice([-1.0, 1.0, 0.5], len(sys["eps_v"]))
        us.append(u)
        ys.append(sys["C"] @ x + v)
        xs.append(x.copy())
    return Box.from_center(c0, h0), np.array(us), np.array(ys), xs


@pytest.mark.parametrize("seed", range(max(1, CASES // 4)))
def test_truth_inside_every_step(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    m = int(rng.integers(1, n + 1))
    sys = system(rng, n, m, radius=1.0 if seed % 2 else 0.9)
    init, us, ys, xs = simulate(rng, sys, 15)
    order = int(rng.integers(1, 5))
    f = LinearSetFilter(**sys, initial=init, shape="zonotope", order=order)
    for u, y, x in zip(us, ys, xs, strict=True):
        f.predict(u)
        assert f.set.contains(x)
        assert f.update(y)
        z = f.set
        assert isinstance(z, Zonotope)
        assert z.generators.shape[1] <= order * n
        assert z.contains(x)


def test_run_arrays_shape_and_values():
    rng = np.random.default_rng(3)
    sys = system(rng, 4, 2)
    init, us, ys, _ = simulate(rng, sys, 10)
    f1 = LinearSetFilter(**sys, initial=init, shape="zonotope", order=2)
    f2 = LinearSetFilter(**sys, initial=init, shape="zonotope", order=2)
    centers, gens = f1.run_arrays(us, ys)
    assert centers.shape == (10, 4) and gens.shape == (10, 4, 8)
    sets = f2.run(us, ys)
    for k, z in enumerate(sets):
        m = z.generators.shape[1]
        np.testing.assert_array_equal(centers[k], z.center)
        np.testing.assert_array_equal(gens[k][:, :m], z.generators)
        assert not gens[k][:, m:].any()


def test_pickle_round_trip_resumes_identically():
    rng = np.random.default_rng(5)
    sys = system(rng, 3, 2)
    init, us, ys, _ = simulate(rng, sys, 8)
    f = LinearSetFilter(**sys, initial=init, shape="zonotope", order=4, passes=2)
    f.run(us[:4], ys[:4])
    g = pickle.loads(pickle.dumps(f))
    assert (g.shape, g.order, g.passes, g.steps) == ("zonotope", 4, 2, 4)
    assert g.set == f.set
    a, b = f.run(us[4:], ys[4:]), g.run(us[4:], ys[4:])
    assert a == b


@pytest.mark.parametrize("shape", ["zonotope", "constrained_zonotope"])
def test_empty_update_leaves_filter_unchanged(shape):
    rng = np.random.default_rng(7)
    sys = system(rng, 3, 2)
    init, us, ys, _ = simulate(rng, sys, 3)
    f = LinearSetFilter(**sys, initial=init, shape=shape)
    f.predict(us[0])
    before = f.set
    with pytest.raises(smest.EmptySetError) as e:
        f.update(ys[0] + 1e6)
    assert e.value.measurement == 0 and e.value.step == 1
    assert f.set == before
    assert f.update(ys[0] + 1e6, raise_on_empty=False) is False
    assert f.set == before


@pytest.mark.parametrize("shape", ["zonotope", "constrained_zonotope"])
def test_zero_noise_and_exact_measurements(shape):
    rng = np.random.default_rng(9)
    sys = system(rng, 3, 3)
    sys["eps_w"] = np.zeros(3)
    sys["eps_v"] = np.zeros(3)
    init, us, ys, xs = simulate(rng, sys, 6)
    f = LinearSetFilter(**sys, initial=init, shape=shape)
    for u, y, x in zip(us, ys, xs, strict=True):
        f.step(u, y)
        assert np.all(np.isfinite(f.set.generators))
        assert f.set.bounding_box().contains(x)


def test_tightness_against_batch_hull():
    """The zonotope's hull against the exact hull (measured ratios, see benches/README.md)."""
    rng = np.random.default_rng(11)
    sys = system(rng, 4, 2, radius=0.9)
    init, us, ys, _ = simulate(rng, sys, 20)
    hull = smest.batch_hull(**sys, initial=init, U=us, Y=ys, steps=[19])
    lo, hi = np.asarray(hull.lower)[0], np.asarray(hull.upper)[0]
    f = LinearSetFilter(**sys, initial=init, shape="zonotope")
    f.run(us, ys)
    bb = f.set.bounding_box()
    ratio = 2 * np.asarray(bb.half_widths) / (hi - lo)
    assert np.all(ratio >= 1 - 1e-6)
    assert ratio.mean() <= 4.0


# -- hostile inputs, one test each --------------------------------------------------------


def _args():
    return dict(
        A=np.eye(2) * 0.9,
        B=None,
        G=np.eye(2),
        C=np.array([[1.0, 0.5]]),
        eps_w=[0.1, 0.1],
        eps_v=[0.2],
        initial=Box([0.0, 0.0], [1.0, 1.0]),
        shape="zonotope",
    )


def test_order_zero_is_rejected():
    with pytest.raises(smest.InvalidInputError, match="order"):
        LinearSetFilter(**_args(), order=0)


def test_order_negative_is_rejected():
    with pytest.raises(smest.InvalidInputError, match="order"):
        LinearSetFilter(**_args(), order=-2)


def test_order_bool_is_rejected():
    with pytest.raises(smest.InvalidInputError, match="order"):
        LinearSetFilter(**_args(), order=True)


def test_order_float_is_rejected():
    with pytest.raises(smest.InvalidInputError, match="order"):
        LinearSetFilter(**_args(), order=2.5)


def test_unknown_shape_is_rejected():
    args = _args()
    args["shape"] = "zonotop"
    with pytest.raises(smest.InvalidInputError, match="shape"):
        LinearSetFilter(**args)


def test_nan_measurement_is_rejected():
    f = LinearSetFilter(**_args())
    with pytest.raises(smest.NonFiniteError, match="y"):
        f.update([np.nan])


def test_infinite_input_is_rejected():
    args = _args()
    args["B"] = np.ones((2, 1))
    f = LinearSetFilter(**args)
    with pytest.raises(smest.NonFiniteError, match="u"):
        f.predict([np.inf])


def test_wrong_zonotope_dimension_is_rejected():
    args = _args()
    args["initial"] = Zonotope([0.0, 0.0, 0.0], np.eye(3))
    with pytest.raises(smest.ShapeError, match="initial"):
        LinearSetFilter(**args)


def test_extreme_magnitudes_overflow_cleanly():
    args = _args()
    args["A"] = np.eye(2) * 1e300
    f = LinearSetFilter(**args)
    f.predict()
    with pytest.raises(smest.NumericalOverflowError):
        f.predict()


def test_zonotope_initial_is_reduced_to_the_order():
    args = _args()
    args["initial"] = Zonotope([0.0, 0.0], np.random.default_rng(1).normal(size=(2, 9)))
    f = LinearSetFilter(**args, order=2)
    assert f.set.generators.shape[1] <= 4
    for v in np.asarray(args["initial"].vertices()):
        assert f.set.contains(v)
