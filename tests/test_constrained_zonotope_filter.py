"""The constrained-zonotope shape of LinearSetFilter (Scott et al. 2016): soundness on random
runs, the complexity bounds, run_arrays, pickling (of the set and of the filter), tightness
against batch_hull, and one test per hostile input (the empty-set transaction and exact data
are tested with the zonotope shape's, in test_zonotope_filter.py)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import smest
from conftest import examples
from smest import Box, ConstrainedZonotope, LinearSetFilter
from test_zonotope_filter import simulate, system

CASES = examples(40)


@pytest.mark.parametrize("seed", range(max(1, CASES // 8)))
def test_truth_inside_every_step(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    m = int(rng.integers(1, n + 1))
    sys = system(rng, n, m, radius=1.0 if seed % 2 else 0.9)
    init, us, ys, xs = simulate(rng, sys, 12)
    constraints = int(rng.integers(1, 2 * n + 1))
    order = (n + constraints) // n + 1 + int(rng.integers(0, 3))
    f = LinearSetFilter(
        **sys, initial=init, shape="constrained_zonotope", order=order, constraints=constraints
    )
    assert (f.order, f.constraints) == (order, constraints)
    for u, y, x in zip(us, ys, xs, strict=True):
        f.predict(u)
        assert f.set.contains(x)
        assert f.update(y)
        z = f.set
        assert isinstance(z, ConstrainedZonotope)
        assert z.generators.shape[1] <= order * n
        assert z.A.shape[0] <= constraints
        assert z.contains(x)
        assert z.propagated_hull().contains(x)
    assert f.set.bounding_box().contains(xs[-1])


def test_run_arrays_hold_the_propagated_hull():
    rng = np.random.default_rng(3)
    sys = system(rng, 4, 2)
    init, us, ys, xs = simulate(rng, sys, 10)
    f1 = LinearSetFilter(**sys, initial=init, shape="constrained_zonotope")
    f2 = LinearSetFilter(**sys, initial=init, shape="constrained_zonotope")
    centers, gens = f1.run_arrays(us, ys)
    assert centers.shape == (10, 4) and gens.shape == (10, 4, 4)
    for k, z in enumerate(f2.run(us, ys)):
        hull = z.propagated_hull()
        np.testing.assert_array_equal(centers[k], hull.center)
        np.testing.assert_array_equal(np.diag(gens[k]), hull.half_widths)
        assert np.all(np.abs(xs[k] - centers[k]) <= np.diag(gens[k]))


def test_set_pickle_round_trip_and_fields():
    z = ConstrainedZonotope([0.0, 1.0], np.eye(2), [[1.0, 1.0]], [0.5])
    assert pickle.loads(pickle.dumps(z)) == z
    assert z.dim == 2 and z.A.shape == (1, 2) and z.b.shape == (1,)
    assert z.contains([0.25 + 0.0, 1.25])
    assert not z.contains([1.0, 2.0])
    np.testing.assert_array_equal(z.contains(np.array([[0.25, 1.25], [1.0, 2.0]])), [True, False])
    bb = z.bounding_box()
    # The exact hull is [-0.5, 1] x [0.5, 2]: certified bounds contain it, within 1e-9.
    np.testing.assert_allclose(bb.lower, [-0.5, 0.5], atol=1e-9)
    np.testing.assert_allclose(bb.upper, [1.0, 2.0], atol=1e-9)
    assert np.all(np.asarray(bb.lower) <= [-0.5, 0.5])
    assert np.all(np.asarray(bb.upper) >= [1.0, 2.0])
    assert "constraints=1" in repr(z)


def test_filter_pickle_round_trip_resumes_identically():
    rng = np.random.default_rng(5)
    sys = system(rng, 3, 2)
    init, us, ys, _ = simulate(rng, sys, 8)
    f = LinearSetFilter(**sys, initial=init, shape="constrained_zonotope", order=6, constraints=3)
    f.run(us[:4], ys[:4])
    g = pickle.loads(pickle.dumps(f))
    assert (g.shape, g.order, g.constraints, g.steps) == ("constrained_zonotope", 6, 3, 4)
    assert g.set == f.set
    a, b = f.run(us[4:], ys[4:]), g.run(us[4:], ys[4:])
    assert a == b


def test_tightness_against_batch_hull():
    """Near the exact hull at the default limits (measured ratios, see benches/README.md)."""
    rng = np.random.default_rng(11)
    sys = system(rng, 4, 2, radius=0.9)
    init, us, ys, _ = simulate(rng, sys, 20)
    hull = smest.batch_hull(**sys, initial=init, U=us, Y=ys, steps=[19])
    lo, hi = np.asarray(hull.inner_lower)[0], np.asarray(hull.inner_upper)[0]
    f = LinearSetFilter(**sys, initial=init, shape="constrained_zonotope")
    f.run(us, ys)
    ratio = 2 * np.asarray(f.set.bounding_box().half_widths) / (hi - lo)
    assert np.all(ratio >= 1 - 1e-6)
    assert ratio.mean() <= 1.15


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
        shape="constrained_zonotope",
    )


def test_limits_without_room_are_rejected():
    with pytest.raises(smest.InvalidInputError, match="constraints"):
        LinearSetFilter(**_args(), order=2, constraints=4)


def test_constraints_zero_is_rejected():
    with pytest.raises(smest.InvalidInputError, match="constraints"):
        LinearSetFilter(**_args(), constraints=0)


def test_constraints_float_is_rejected():
    with pytest.raises(smest.InvalidInputError, match="constraints"):
        LinearSetFilter(**_args(), constraints=2.5)


def test_set_with_mismatched_constraints_is_rejected():
    with pytest.raises(smest.ShapeError):
        ConstrainedZonotope([0.0, 0.0], np.eye(2), np.ones((1, 3)), [0.0])
    with pytest.raises(smest.ShapeError):
        ConstrainedZonotope([0.0, 0.0], np.eye(2), np.ones((1, 2)), [0.0, 1.0])


def test_set_with_nan_is_rejected():
    with pytest.raises(smest.NonFiniteError):
        ConstrainedZonotope([0.0, 0.0], np.eye(2), [[np.nan, 1.0]], [0.0])


def test_empty_set_hull_raises():
    z = ConstrainedZonotope([0.0, 0.0], np.eye(2), [[1.0, 0.0]], [2.0])
    with pytest.raises(smest.EmptySetError):
        z.bounding_box()
    with pytest.raises(smest.EmptySetError):
        z.propagated_hull()


def test_constrained_zonotope_initial_set_is_accepted():
    z = ConstrainedZonotope([0.0, 0.0], np.eye(2), [[1.0, 1.0]], [0.0])
    f = LinearSetFilter(**{**_args(), "initial": z})
    assert f.set == z
    f.step(None, [0.0])
    assert f.set.contains([0.0, 0.0])


def test_nan_measurement_is_rejected():
    f = LinearSetFilter(**_args())
    with pytest.raises(smest.NonFiniteError, match="y"):
        f.update([np.nan])


def test_extreme_magnitudes_overflow_cleanly():
    args = _args()
    args["A"] = np.eye(2) * 1e300
    f = LinearSetFilter(**args)
    f.predict()
    with pytest.raises(smest.NumericalOverflowError):
        f.predict()
