"""Pickling: every set class and LinearSetFilter round-trips exactly (bit for bit, including the
strip form a parallelotope carries), and a filter restored mid-run continues bit-identically."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import smest
from conftest import (
    assert_same_set,
    boxes,
    entries,
    parallelotopes,
    same_bits,
    simulate,
    stable_matrix,
)
from smest import Box, LinearSetFilter, Parallelotope, Strip, Zonotope

PROTOCOLS = list(range(pickle.HIGHEST_PROTOCOL + 1))


def roundtrip(obj, protocol=pickle.HIGHEST_PROTOCOL):
    return pickle.loads(pickle.dumps(obj, protocol=protocol))


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_every_class_roundtrips(protocol):
    objs = [
        Box([0.1, -0.2], [0.3, 0.7]),
        Box.from_center([1.0 / 3.0], [0.0]),
        Parallelotope([0.1, 0.2], [[1.0 / 3.0, 0.5], [0.0, 2.0 / 7.0]]),
        Parallelotope([0.0, 0.0], np.zeros((2, 2))),
        Zonotope([0.1, 0.2], [[1.0, 0.0, 1.0 / 3.0], [0.0, 1.0, 0.1]]),
        Zonotope([0.5], np.zeros((1, 0))),
        Strip([1.0 / 3.0, 2.0], 0.1, 0.7),
    ]
    for o in objs:
        r = roundtrip(o, protocol)
        assert type(r) is type(o)
        assert r == o
        assert same_bits(
            r.center if not isinstance(o, Strip) else r.normal,
            o.center if not isinstance(o, Strip) else o.normal,
        )
        if isinstance(o, Box):
            assert same_bits(r.half_widths, o.half_widths)
        elif isinstance(o, Parallelotope):
            assert_same_set(r, o)
        elif isinstance(o, Zonotope):
            assert same_bits(r.generators, o.generators)
        else:
            assert (r.value, r.half_width) == (o.value, o.half_width)
    for o in objs:
        assert copy.deepcopy(o) == o
        assert copy.copy(o) == o


@given(st.one_of(boxes(), parallelotopes(degenerate=True)))
def test_sets_roundtrip_bit_for_bit(s):
    assert_same_set(roundtrip(s), s)


@given(parallelotopes(), st.data())
def test_carried_strip_form_survives_pickling(p, data):
    """After kernels the carried strip form differs from a fresh inverse in the last bits; the
    pickle must keep the carried one so later kernels give identical results."""
    n = p.dim
    t = data.draw(st.lists(entries, min_size=n, max_size=n))
    q = p.absorb(np.array(t)).absorb(np.ones(n))
    r = roundtrip(q)
    assert_same_set(r, q)
    s = Strip(np.ones(n), float(np.sum(q.center)), 0.5)
    assert_same_set(r.intersect_strip(s), q.intersect_strip(s))
    assert_same_set(
        r.time_update(np.eye(n) * 0.9, noise=np.eye(n)),
        q.time_update(np.eye(n) * 0.9, noise=np.eye(n)),
    )


def make_filter(rng, n, shape, passes=1):
    a = stable_matrix(rng, n, 0.9)
    b = rng.normal(size=(n, 1))
    g = rng.normal(size=(n, n))
    c = rng.normal(size=(max(1, n // 2), n))
    eps_w = rng.uniform(0.01, 0.1, size=n)
    eps_v = rng.uniform(0.05, 0.3, size=c.shape[0])
    x0 = rng.normal(size=n)
    f = LinearSetFilter(
        a, b, g, c, eps_w, eps_v, Box.from_center(x0, np.ones(n)), shape=shape, passes=passes
    )
    return f, (a, b, g, c, eps_w, eps_v, x0)


def assert_same_filter(f, g):
    assert (f.shape, f.passes, f.steps, f.dim) == (g.shape, g.passes, g.steps, g.dim)
    for name in ("A", "B", "G", "C", "eps_w", "eps_v", "center"):
        assert same_bits(getattr(f, name), getattr(g, name)), name
    assert_same_set(f.set, g.set)


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("n", [2, 4, 12])
@pytest.mark.parametrize("protocol", [0, 2, pickle.HIGHEST_PROTOCOL])
def test_filter_roundtrip_and_resume(shape, n, protocol, rng):
    f, (a, b, g, c, eps_w, eps_v, x0) = make_filter(rng, n, shape, passes=2)
    xs, us, ys = simulate(rng, a, b, g, c, eps_w, eps_v, x0, 200)
    fresh = roundtrip(f, protocol)
    assert_same_filter(fresh, f)
    f.run(us[:120], ys[:120])
    restored = roundtrip(f, protocol)
    assert isinstance(restored, LinearSetFilter)
    assert_same_filter(restored, f)
    # Continue both: the restored filter gives bit-identical sets.
    tail_f = f.run(us[120:], ys[120:])
    tail_r = restored.run(us[120:], ys[120:])
    for x, y in zip(tail_f, tail_r, strict=True):
        assert_same_set(x, y)
    assert_same_filter(restored, f)
    # ... and with step-by-step calls after another restore.
    again = roundtrip(restored, protocol)
    for k in range(10):
        again.step(us[k], ys[k], raise_on_empty=False)
        f.step(us[k], ys[k], raise_on_empty=False)
        assert_same_set(again.set, f.set)


def test_filter_roundtrip_keeps_replaced_model(rng):
    f, _ = make_filter(rng, 3, "parallelotope")
    f.predict([0.0], A=np.eye(3) * 0.5, eps_w=np.zeros(3))
    f.update(f.C @ f.center, eps_v=np.full(f.C.shape[0], 10.0))
    r = roundtrip(f)
    assert_same_filter(r, f)
    assert np.array_equal(r.A, np.eye(3) * 0.5)


def test_filter_deepcopy_is_independent(rng):
    f, _ = make_filter(rng, 2, "parallelotope")
    g = copy.deepcopy(f)
    assert_same_filter(g, f)
    g.predict([1.0])
    assert g.steps == f.steps + 1


def test_pickled_errors_keep_attributes():
    f, _ = make_filter(np.random.default_rng(0), 2, "box")
    with pytest.raises(smest.EmptySetError) as e:
        f.update(np.full(f.C.shape[0], 1e6))
    r = roundtrip(e.value)
    assert (r.measurement, r.step) == (e.value.measurement, e.value.step) == (0, 0)
