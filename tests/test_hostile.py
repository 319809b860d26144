"""Hostile input, one test per case: NaN / inf in every array argument, wrong shapes, non-numeric
input, negative bounds, singular matrices, empty intersections and extreme magnitudes.

Every error must be the exact smest exception class (input errors are also ValueError) and its
message must name the offending argument; a result is either valid (no NaN) or an explicit error.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Container
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

import smest
from conftest import assert_contains, assert_finite, zonotope_points
from smest import Box, LinearSetFilter, Parallelotope, Strip, Zonotope

# --------------------------------------------------------------------------------------------
# fixtures of valid objects
# --------------------------------------------------------------------------------------------

A2 = np.array([[0.9, 0.2], [-0.1, 0.8]])
B2 = np.array([[0.0], [1.0]])
G2 = np.eye(2)
C2 = np.array([[1.0, 0.0], [0.5, 1.0]])
EW = np.array([0.1, 0.1])
EV = np.array([0.2, 0.2])


def box() -> Box:
    return Box([-1.0, -1.0], [1.0, 1.0])


def par() -> Parallelotope:
    return Parallelotope([0.0, 0.0], [[1.0, 0.5], [0.0, 1.0]])


def zon() -> Zonotope:
    return Zonotope([0.0, 0.0], [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])


def strip() -> Strip:
    return Strip([1.0, 0.0], 0.5, 1.0)


def filter_args(**over):
    args: dict[str, Any] = dict(A=A2, B=B2, G=G2, C=C2, eps_w=EW, eps_v=EV, initial=box())
    args.update(over)
    return args


def filt(shape: str = "parallelotope", **kw) -> LinearSetFilter:
    return LinearSetFilter(**filter_args(**kw), shape=shape)


def names_argument(message: str, name: str) -> bool:
    """Whether ``message`` names ``name`` as a word (``A`` must not match the 'a' of 'array')."""
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", message) is not None


def check_error(excinfo, cls: type, name: str | None) -> None:
    e = excinfo.value
    assert type(e) is cls, f"expected {cls.__name__}, got {type(e).__name__}: {e}"
    assert isinstance(e, smest.SmestError)
    if issubclass(cls, smest.InvalidInputError):
        assert isinstance(e, ValueError)
    if name is not None:
        assert names_argument(str(e), name), f"message does not name {name!r}: {e}"


# --------------------------------------------------------------------------------------------
# the table of array arguments
# --------------------------------------------------------------------------------------------


@dataclass
class Arg:
    """One array (or scalar) argument of one call: ``call(value)`` makes the call with
    ``value`` in that argument's place and valid values elsewhere."""

    id: str
    name: str
    good: Any
    call: Callable[[Any], Any]
    wrong: list[Any] = field(default_factory=list)  # wrong shapes / lengths
    none_ok: bool = False
    scalar: bool = False


def _f(method: str, *args, shape="parallelotope", **kw):
    return getattr(filt(shape), method)(*args, **kw)


def _filter_arg(name: str, good: Any, wrong: list[Any], none_ok: bool = False) -> Arg:
    """The constructor argument ``name`` of LinearSetFilter (valid values elsewhere)."""

    def call(v: Any) -> LinearSetFilter:
        return LinearSetFilter(**filter_args(**{name: v}))

    return Arg(f"LinearSetFilter.{name}", name, good, call, wrong, none_ok=none_ok)


def _method_arg(method: str, first: Any, name: str, good: Any, wrong: list[Any]) -> Arg:
    """The optional keyword argument ``name`` of ``LinearSetFilter.method(first, ...)``."""

    def call(v: Any) -> Any:
        return _f(method, first, **{name: v})

    return Arg(f"LinearSetFilter.{method}.{name}", name, good, call, wrong, none_ok=True)


def _each(
    where: str,
    f: Callable[..., Any],
    valid: dict[str, Any],
    none_ok: Container[str] = (),
    **wrong: list[Any],
) -> list[Arg]:
    """One entry per argument named in ``wrong`` (its wrong shapes): that positional argument
    of ``f(*valid.values())`` (``valid``: every argument, in order), the others valid."""
    names = list(valid)

    def with_value(name: str) -> Callable[[Any], Any]:
        def call(v: Any) -> Any:
            return f(*(v if n == name else valid[n] for n in names))

        return call

    return [
        Arg(
            f"{where}.{name}",
            name,
            valid[name],
            with_value(name),
            shapes,
            none_ok=name in none_ok,
            scalar=np.ndim(valid[name]) == 0,
        )
        for name, shapes in wrong.items()
    ]


def _last(make: Callable[[], Any], method: str, *before: Any) -> Callable[[Any], Any]:
    """``value -> make().method(*before, value)``."""
    return lambda v: getattr(make(), method)(*before, v)


def _contains(owner: str, make: Callable[[], Any], wrong: list[Any]) -> Arg:
    """The points of ``make().contains(points)``."""
    return Arg(f"{owner}.contains.points", "points", [0.0, 0.0], _last(make, "contains"), wrong)


def _time_update_args(owner: str, make: Callable[[], Any], **wrong: list[Any]) -> list[Arg]:
    """The arguments A, drift and noise of ``make().time_update(A, drift, noise)``, with the
    wrong shapes ``wrong[name]``."""
    o, tu = f"{owner}.time_update", "time_update"
    return [
        Arg(f"{o}.A", "A", A2, _last(make, tu), wrong["A"]),
        Arg(f"{o}.drift", "drift", [0.0, 0.0], _last(make, tu, A2), wrong["drift"], none_ok=True),
        Arg(f"{o}.noise", "noise", G2, _last(make, tu, A2, None), wrong["noise"], none_ok=True),
    ]


def _linear_map_args(owner: str, make: Callable[[], Any], **wrong: list[Any]) -> list[Arg]:
    """The arguments A and drift of ``make().linear_map(A, drift)``."""
    o, lm = f"{owner}.linear_map", "linear_map"
    return [
        Arg(f"{o}.A", "A", A2, _last(make, lm), wrong["A"]),
        Arg(f"{o}.drift", "drift", [0.0, 0.0], _last(make, lm, A2), wrong["drift"], none_ok=True),
    ]


ARGS: list[Arg] = [
    # Box
    *_each(
        "Box",
        Box,
        {"lower": [0.0, 0.0], "upper": [1.0, 1.0]},
        lower=[[[0.0, 0.0]]],
        upper=[[1.0, 1.0, 1.0], [[1.0]]],
    ),
    *_each(
        "Box.from_center",
        Box.from_center,
        {"center": [0.0, 0.0], "half_widths": [1.0, 1.0]},
        center=[np.zeros((2, 2))],
        half_widths=[[1.0], [1.0, 1.0, 1.0], [[1.0, 1.0]]],
    ),
    _contains("Box", box, [[0.0], [0.0, 0.0, 0.0], np.zeros((3, 3)), np.zeros((2, 2, 2))]),
    *_time_update_args(
        "Box",
        box,
        A=[np.eye(3), np.ones(2), np.ones((2, 3))],
        drift=[[0.0], [0.0, 0.0, 0.0], np.zeros((2, 2))],
        noise=[np.ones((3, 2)), np.ones(2)],
    ),
    *_linear_map_args("Box", box, A=[np.eye(3), np.ones((2, 1))], drift=[[0.0], [0.0, 0.0, 0.0]]),
    # Parallelotope
    *_each(
        "Parallelotope",
        Parallelotope,
        {"center": [0.0, 0.0], "generators": np.eye(2)},
        center=[np.zeros((2, 2))],
        generators=[np.eye(3), np.ones((2, 3)), np.ones(2), np.ones((2, 2, 2))],
    ),
    _contains("Parallelotope", par, [[0.0], np.zeros((3, 3))]),
    *_time_update_args(
        "Parallelotope",
        par,
        A=[np.eye(3), np.ones(2)],
        drift=[[0.0], [0.0, 0.0, 0.0]],
        noise=[np.ones((3, 2)), np.ones(2)],
    ),
    Arg(
        "Parallelotope.absorb.segment",
        "segment",
        [1.0, 1.0],
        _last(par, "absorb"),
        [[1.0], [1.0, 1.0, 1.0], np.ones((2, 2))],
    ),
    Arg(
        "Parallelotope.tighten.points",
        "points",
        [[0.0, 0.0], [1.0, 1.0]],
        _last(par, "tighten"),
        [np.zeros((2, 3)), [0.0], np.zeros((2, 2, 2))],
    ),
    *_linear_map_args("Parallelotope", par, A=[np.eye(3)], drift=[[0.0]]),
    # Zonotope
    *_each(
        "Zonotope",
        Zonotope,
        {"center": [0.0, 0.0], "generators": np.ones((2, 3))},
        center=[np.zeros((2, 2))],
        generators=[np.ones((3, 3)), np.ones(2)],
    ),
    _contains("Zonotope", zon, [[0.0], np.zeros((3, 3))]),
    # Strip (an optional half_width: None means its default, 1.0)
    *_each(
        "Strip",
        Strip,
        {"normal": [1.0, 0.0], "value": 0.0, "half_width": 1.0},
        none_ok={"half_width"},
        normal=[np.eye(2)],
        value=[[0.0, 1.0]],
        half_width=[[1.0, 1.0]],
    ),
    *_each(
        "Strip.from_measurement",
        Strip.from_measurement,
        {"c": [1.0, 0.0], "y": 0.0, "eps": 1.0},
        c=[np.eye(2)],
        y=[[0.0, 1.0]],
        eps=[[1.0, 1.0]],
    ),
    _contains("Strip", strip, [[0.0], np.zeros((3, 3))]),
    # LinearSetFilter constructor
    _filter_arg("A", A2, [np.ones((2, 3)), np.ones(2)]),
    _filter_arg("B", B2, [np.ones((3, 1)), np.ones(2)], none_ok=True),
    _filter_arg("G", G2, [np.ones((3, 2)), np.ones(2)]),
    _filter_arg("C", C2, [np.ones((2, 3)), np.ones(2)]),
    _filter_arg("eps_w", EW, [[0.1], [0.1, 0.1, 0.1], np.ones((2, 2))]),
    _filter_arg("eps_v", EV, [[0.1], [0.1, 0.1, 0.1], np.ones((2, 2))]),
    # LinearSetFilter methods
    Arg(
        "LinearSetFilter.predict.u",
        "u",
        [0.5],
        lambda v: _f("predict", v),
        [[0.5, 0.5], np.ones((1, 1))],
    ),
    _method_arg("predict", [0.5], "A", A2, [np.eye(3), np.ones(2)]),
    _method_arg("predict", [0.5], "B", B2, [np.ones((3, 1))]),
    _method_arg("predict", [0.5], "G", G2, [np.ones((3, 2)), np.ones(2)]),
    _method_arg("predict", [0.5], "eps_w", EW, [[0.1], [0.1, 0.1, 0.1]]),
    Arg(
        "LinearSetFilter.update.y",
        "y",
        [0.0, 0.0],
        lambda v: _f("update", v),
        [[0.0], [0.0, 0.0, 0.0], np.zeros((2, 2))],
    ),
    _method_arg("update", [0.0, 0.0], "C", C2, [np.ones((2, 3)), np.ones(2)]),
    _method_arg("update", [0.0, 0.0], "eps_v", EV, [[0.1], [0.1, 0.1, 0.1]]),
    Arg("LinearSetFilter.step.u", "u", [0.5], lambda v: _f("step", v, [0.0, 0.0]), [[0.5, 0.5]]),
    Arg(
        "LinearSetFilter.step.y",
        "y",
        [0.0, 0.0],
        lambda v: _f("step", [0.5], v),
        [[0.0], [0.0, 0.0, 0.0]],
    ),
    Arg(
        "LinearSetFilter.run.U",
        "U",
        np.zeros((3, 1)),
        lambda v: _f("run", v, np.zeros((3, 2))),
        [np.ones((2, 1)), np.ones((3, 2)), np.ones(3)],
    ),
    Arg(
        "LinearSetFilter.run.Y",
        "Y",
        np.zeros((3, 2)),
        lambda v: _f("run", np.zeros((3, 1)), v),
        [np.zeros((3, 3)), np.zeros(3)],
    ),
    Arg(
        "LinearSetFilter(box).run.Y",
        "Y",
        np.zeros((3, 2)),
        lambda v: _f("run", np.zeros((3, 1)), v, shape="box"),
        [np.zeros((3, 1))],
    ),
]


def test_the_valid_calls_work():
    """Every table entry succeeds with its good value (so the failures below are the value's)."""
    for a in ARGS:
        a.call(a.good)


def with_bad_element(good, bad: float):
    if np.ndim(good) == 0:
        return bad
    v = np.array(good, dtype=np.float64)
    v.flat[-1] = bad
    return v


NONFINITE = [
    pytest.param(a, bad, id=f"{a.id}={label}")
    for a in ARGS
    for bad, label in ((np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf"))
]


@pytest.mark.parametrize(("arg", "bad"), NONFINITE)
def test_nonfinite_argument(arg: Arg, bad: float):
    with pytest.raises(smest.SmestError) as e:
        arg.call(with_bad_element(arg.good, bad))
    check_error(e, smest.NonFiniteError, arg.name)


def test_nonfinite_in_a_list_and_int_arrays():
    with pytest.raises(smest.NonFiniteError, match="lower"):
        Box([float("nan"), 0.0], [1, 1])
    assert Box(np.array([0, 0]), np.array([1, 1])) == Box([0.0, 0.0], [1.0, 1.0])
    assert Box(np.array([0, 0], dtype=np.float32), [1, 1]) == Box([0.0, 0.0], [1.0, 1.0])


SHAPES = [pytest.param(a, w, id=f"{a.id}=shape{np.shape(w)}") for a in ARGS for w in a.wrong]


@pytest.mark.parametrize(("arg", "wrong"), SHAPES)
def test_wrong_shape(arg: Arg, wrong):
    with pytest.raises(smest.SmestError) as e:
        arg.call(wrong)
    check_error(e, smest.ShapeError, arg.name)


NON_NUMERIC = [
    pytest.param(a, bad, id=f"{a.id}={label}")
    for a in ARGS
    for bad, label in (
        ("abc", "str"),
        (None, "None"),
        ([1.0, "x"], "list-with-str"),
        (object(), "object"),
        ([1.0 + 2.0j, 0.0], "complex"),
    )
    if not (bad is None and a.none_ok)
]


@pytest.mark.parametrize(("arg", "bad"), NON_NUMERIC)
def test_non_numeric_argument(arg: Arg, bad):
    with pytest.raises(Exception) as e:  # noqa: B017  (the class is checked below)
        arg.call(bad)
    check_error(e, smest.ShapeError, arg.name)


# --------------------------------------------------------------------------------------------
# other (non-array) arguments
# --------------------------------------------------------------------------------------------

OBJECT_ARGS = [
    pytest.param(lambda: box().intersect_strip("strip"), "strip", id="Box.intersect_strip=str"),
    pytest.param(lambda: box().intersect_strip(None), "strip", id="Box.intersect_strip=None"),
    pytest.param(lambda: par().intersect_strip(box()), "strip", id="Par.intersect_strip=Box"),
    pytest.param(lambda: box().intersect(par()), "other", id="Box.intersect=Parallelotope"),
    pytest.param(lambda: box().intersect("x"), "other", id="Box.intersect=str"),
    pytest.param(lambda: box().minkowski_sum(None), "other", id="Box.minkowski_sum=None"),
    pytest.param(lambda: par().intersect("x"), "other", id="Par.intersect=str"),
    pytest.param(lambda: par().minkowski_sum(zon()), "other", id="Par.minkowski_sum=Zonotope"),
    pytest.param(lambda: smest.sum_parallelograms("x", par()), "p", id="sum_parallelograms.p"),
    pytest.param(lambda: smest.sum_parallelograms(par(), None), "q", id="sum_parallelograms.q"),
    pytest.param(lambda: Parallelotope.from_box(par()), "b", id="Parallelotope.from_box=Par"),
    pytest.param(
        lambda: LinearSetFilter(**filter_args(initial=strip())),
        "initial",
        id="Filter.initial=Strip",
    ),
    pytest.param(
        lambda: LinearSetFilter(**filter_args(initial=None)), "initial", id="Filter.initial=None"
    ),
    pytest.param(
        lambda: LinearSetFilter(**filter_args(), shape="circle"), "shape", id="Filter.shape=circle"
    ),
    pytest.param(
        lambda: LinearSetFilter(**filter_args(), passes="2"), "passes", id="Filter.passes=str"
    ),
    pytest.param(
        lambda: box().intersect_strip(strip(), raise_on_empty="no"),
        "raise_on_empty",
        id="raise_on_empty=str",
    ),
]


@pytest.mark.parametrize(("call", "name"), OBJECT_ARGS)
def test_wrong_object_argument(call, name):
    with pytest.raises(Exception) as e:  # noqa: B017  (the class is checked below)
        call()
    check_error(e, smest.ShapeError, name)


@pytest.mark.parametrize("passes", [0, -1])
def test_invalid_passes(passes):
    with pytest.raises(Exception) as e:  # noqa: B017
        LinearSetFilter(**filter_args(), passes=passes)
    assert isinstance(e.value, smest.InvalidInputError), f"{type(e.value).__name__}: {e.value}"
    assert names_argument(str(e.value), "passes"), str(e.value)


DIMENSION_MISMATCH = [
    pytest.param(lambda: box().intersect_strip(Strip([1.0], 0.0)), "strip", id="Box.strip-dim"),
    pytest.param(lambda: par().intersect_strip(Strip([1.0, 0, 0], 0.0)), "strip", id="Par.strip"),
    pytest.param(lambda: box().intersect(Box([0.0], [1.0])), "other", id="Box.intersect-dim"),
    pytest.param(lambda: box().minkowski_sum(Box([0.0], [1.0])), "other", id="Box.sum-dim"),
    pytest.param(lambda: par().intersect(Box([0.0], [1.0])), "other", id="Par.intersect-dim"),
    pytest.param(lambda: par().minkowski_sum(Box([0.0], [1.0])), "other", id="Par.sum-dim"),
    pytest.param(
        lambda: smest.sum_parallelograms(Box([0, 0, 0], [1, 1, 1]), par()),
        "p",
        id="sum_parallelograms-3d-p",
    ),
    pytest.param(
        lambda: smest.sum_parallelograms(par(), Box([0], [1])), "q", id="sum_parallelograms-1d-q"
    ),
    pytest.param(
        lambda: LinearSetFilter(**filter_args(initial=Box([0.0], [1.0]))),
        "initial",
        id="Filter.initial-dim",
    ),
    pytest.param(lambda: Box([], []), "lower", id="Box-empty"),
    pytest.param(lambda: Parallelotope([], np.zeros((0, 0))), "center", id="Par-empty"),
    pytest.param(lambda: Strip([], 0.0), "normal", id="Strip-empty"),
    pytest.param(lambda: LinearSetFilter(**filter_args(A=np.zeros((0, 0)))), "A", id="Filter-A0"),
    pytest.param(lambda: _f("predict", None), "u", id="predict-missing-u"),
    pytest.param(lambda: _f("run", None, np.zeros((3, 2))), "U", id="run-missing-U"),
]


@pytest.mark.parametrize(("call", "name"), DIMENSION_MISMATCH)
def test_dimension_mismatch(call, name):
    with pytest.raises(smest.SmestError) as e:
        call()
    check_error(e, smest.ShapeError, name)


def test_vertices_dimension_limit():
    with pytest.raises(smest.InvalidInputError, match="16"):
        Box.from_center(np.zeros(17), np.ones(17)).vertices()
    with pytest.raises(smest.InvalidInputError):
        Zonotope(np.zeros(3), np.ones((3, 4))).vertices()  # plane only


def test_failed_call_leaves_the_filter_unchanged():
    """A call rejected for bad input must not half-apply (e.g. replace the model)."""
    f = filt()
    f.step([0.5], [0.0, 0.0])
    before = (f.A.copy(), f.C.copy(), f.set, f.steps)
    with pytest.raises(smest.ShapeError):
        f.predict("bad", A=2 * A2)
    with pytest.raises(smest.ShapeError):
        f.update("bad", C=2 * C2)
    with pytest.raises(smest.NonFiniteError):
        f.step([np.nan], [0.0, 0.0])
    with pytest.raises(smest.NonFiniteError):
        f.run(np.ones((2, 1)), [[0.0, 0.0], [np.nan, 0.0]])
    assert np.array_equal(f.A, before[0]), "predict(bad u, A=...) replaced A"
    assert np.array_equal(f.C, before[1]), "update(bad y, C=...) replaced C"
    assert f.set == before[2] and f.steps == before[3]


# --------------------------------------------------------------------------------------------
# negative bounds
# --------------------------------------------------------------------------------------------

NEGATIVE = [
    pytest.param(lambda v: Box([0.0, 0.0], [1.0, v]), "upper", id="lower>upper"),
    pytest.param(lambda v: Box.from_center([0.0, 0.0], [1.0, v]), "half_widths", id="half_widths"),
    pytest.param(lambda v: Strip([1.0, 0.0], 0.0, v), "half_width", id="Strip.half_width"),
    pytest.param(lambda v: Strip.from_measurement([1.0, 0.0], 0.0, v), "eps", id="Strip.eps"),
    pytest.param(lambda v: LinearSetFilter(**filter_args(eps_w=[0.1, v])), "eps_w", id="eps_w"),
    pytest.param(lambda v: LinearSetFilter(**filter_args(eps_v=[v, 0.1])), "eps_v", id="eps_v"),
    pytest.param(lambda v: filt().predict([0.0], eps_w=[v, 0.1]), "eps_w", id="predict.eps_w"),
    pytest.param(lambda v: filt().update([0.0, 0.0], eps_v=[v, 0.1]), "eps_v", id="update.eps_v"),
]


@pytest.mark.parametrize("value", [-1.0, -1e-300])
@pytest.mark.parametrize(("call", "name"), NEGATIVE)
def test_negative_bound(call, name, value):
    with pytest.raises(smest.SmestError) as e:
        call(value)
    check_error(e, smest.NegativeBoundError, name)


def test_zero_and_negative_zero_bounds_are_legal():
    Box.from_center([0.0, 0.0], [0.0, -0.0])
    Strip([1.0, 0.0], 0.0, -0.0)
    LinearSetFilter(**filter_args(eps_w=[0.0, -0.0], eps_v=[0.0, 0.0]))
    Box([1.0, 1.0], [1.0, 1.0])


def test_bad_filter_bounds_leave_the_model_unchanged():
    f = filt()
    with pytest.raises(smest.NegativeBoundError):
        f.predict([0.0], eps_w=[-1.0, 0.1])
    assert np.array_equal(f.eps_w, EW) and f.steps == 0


# --------------------------------------------------------------------------------------------
# singular matrices
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("a", [np.zeros((2, 2)), np.array([[1.0, 2.0], [2.0, 4.0]])])
def test_singular_a_works(shape, a):
    f = filt(shape, A=a)
    x = np.array([0.3, -0.2])
    for _ in range(20):
        x = a @ x + B2 @ [0.5]
        f.step([0.5], C2 @ x)
        assert f.set.contains(x)
        assert_finite(f.set)
    p = par().time_update(a)
    assert_finite(p)
    assert p.contains(a @ par().center)
    # The exact image of the box is flat; the sound result is flat up to its rounding bound
    # (absorbed across the flat direction, not dropped) and holds every vertex's image.
    q = box().linear_map(a)
    assert all(q.contains(a @ v) for v in box().vertices())
    assert q.volume <= 1e-12


@pytest.mark.parametrize(
    "gens",
    [np.zeros((2, 2)), np.array([[1.0, 2.0], [1.0, 2.0]]), np.array([[1.0, 0.0], [0.0, 0.0]])],
    ids=["zero", "rank1", "one-zero-column"],
)
def test_tighten_degenerate_raises_singular(gens):
    p = Parallelotope([0.0, 0.0], gens)
    assert p.is_degenerate and p.strip_form() is None
    with pytest.raises(smest.SmestError) as e:
        p.tighten([[0.0, 0.0], [0.5, 0.5]])
    check_error(e, smest.SingularMatrixError, None)
    assert "singular" in str(e.value)


def test_tighten_without_points():
    with pytest.raises(smest.EmptySetError):
        par().tighten(np.zeros((0, 2)))


# --------------------------------------------------------------------------------------------
# empty intersections
# --------------------------------------------------------------------------------------------

FAR = Strip([1.0, 0.0], 10.0, 0.5)  # x1 in [9.5, 10.5], far from the unit sets


@pytest.mark.parametrize(
    ("call", "measurement"),
    [
        pytest.param(lambda r: box().intersect_strip(FAR, raise_on_empty=r), None, id="Box-strip"),
        pytest.param(lambda r: par().intersect_strip(FAR, raise_on_empty=r), None, id="Par-strip"),
        pytest.param(
            lambda r: box().intersect(Box([5.0, 5.0], [6.0, 6.0]), raise_on_empty=r),
            None,
            id="Box-box",
        ),
        pytest.param(
            lambda r: par().intersect(Box([-1.0, 5.0], [1.0, 6.0]), raise_on_empty=r),
            1,
            id="Par-box-second-strip",
        ),
        pytest.param(
            lambda r: par().intersect(Box([5.0, -1.0], [6.0, 1.0]), raise_on_empty=r),
            0,
            id="Par-box-first-strip",
        ),
        pytest.param(
            lambda r: Box.from_center([0.0, 0.0], [0.0, 0.0]).intersect_strip(
                Strip([1.0, 1.0], 1e-9, 0.0), raise_on_empty=r
            ),
            None,
            id="point-hyperplane",
        ),
    ],
)
def test_empty_set_operations(call, measurement):
    with pytest.raises(smest.EmptySetError) as e:
        call(True)
    assert type(e.value) is smest.EmptySetError
    assert not isinstance(e.value, ValueError)
    assert e.value.measurement == measurement
    assert e.value.step is None
    assert "empty" in str(e.value)
    assert call(False) is None


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("which", [0, 1])
def test_empty_update_reports_measurement_and_step(shape, which):
    f = filt(shape)
    for _ in range(3):
        f.step([0.0], [0.0, 0.0])
    before = f.set
    y = np.zeros(2)
    y[which] = 100.0  # contradicts measurement `which` only
    with pytest.raises(smest.EmptySetError) as e:
        f.update(y)
    assert e.value.measurement == which
    assert e.value.step == f.steps == 3
    assert f"measurement {which}" in str(e.value)
    assert f.set == before, "a failed update changed the set"
    assert f.update(y, raise_on_empty=False) is False
    assert f.set == before and f.steps == 3
    assert f.update([0.0, 0.0]) is True


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
def test_empty_step_reports_measurement_and_step(shape):
    f = filt(shape)
    f.step([0.0], [0.0, 0.0])
    with pytest.raises(smest.EmptySetError) as e:
        f.step([0.0], [0.0, 100.0])
    assert e.value.measurement == 1
    assert e.value.step == f.steps == 2
    # raise_on_empty=False: False, the measurement is ignored; the prediction stands.
    g = filt(shape)
    g.step([0.0], [0.0, 0.0])
    predicted = filt(shape)
    predicted.step([0.0], [0.0, 0.0])
    predicted.predict([0.0])
    assert g.step([0.0], [0.0, 100.0], raise_on_empty=False) is False
    assert g.set == predicted.set
    assert g.steps == 2


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
@pytest.mark.parametrize("k", [0, 3])
def test_empty_run_reports_step(shape, k):
    """Row k of Y contradicts the bounds: the error names measurement 0 and the step counter of
    that step (the filter counts steps from 1: step == filter.steps at the failing step)."""
    f = filt(shape)
    ys = np.zeros((6, 2))
    ys[k, 0] = 100.0
    with pytest.raises(smest.EmptySetError) as e:
        f.run(np.zeros((6, 1)), ys)
    assert e.value.measurement == 0
    assert e.value.step == k + 1
    assert f.steps == k + 1


def test_empty_set_error_pickles():
    import pickle

    e = smest.EmptySetError("empty", measurement=2, step=7)
    r = pickle.loads(pickle.dumps(e))
    assert (type(r), r.measurement, r.step, str(r)) == (smest.EmptySetError, 2, 7, "empty")


# --------------------------------------------------------------------------------------------
# extreme magnitudes
# --------------------------------------------------------------------------------------------


def _scaled_ops(s: float):
    """(id, thunk returning a set, points of the exact result that must be inside it)."""
    c = np.array([1.0, -2.0]) * s
    t = np.array([[1.0, 0.5], [0.0, 1.0]]) * s
    h = np.array([1.0, 2.0]) * s
    p = Parallelotope(c, t)
    b = Box.from_center(c, h)
    pv = zonotope_points([c], [t])
    bv = zonotope_points([c], [np.diag(h)])
    rot = np.array([[0.8, -0.6], [0.6, 0.8]])
    st = Strip([1.0, 1.0], float(c.sum()), 0.5 * s)
    return [
        ("Box", lambda: Box(c - h, c + h), bv),
        ("Box.from_center", lambda: b, bv),
        ("Box.time_update", lambda: b.time_update(rot, c, np.diag(h)), None),
        ("Box.intersect_strip", lambda: b.intersect_strip(st), c),
        ("Box.intersect", lambda: b.intersect(b), bv),
        ("Box.minkowski_sum", lambda: b.minkowski_sum(b), 2 * bv),
        ("Box.linear_map", lambda: b.linear_map(rot), bv @ rot.T),
        ("Parallelotope", lambda: p, pv),
        ("Parallelotope.bounding_box", lambda: p.bounding_box(), pv),
        ("Parallelotope.time_update", lambda: p.time_update(rot, c, t), None),
        ("Parallelotope.absorb", lambda: p.absorb(t[:, 0]), pv),
        ("Parallelotope.intersect_strip", lambda: p.intersect_strip(st), c),
        ("Parallelotope.intersect", lambda: p.intersect(b), c),
        ("Parallelotope.tighten", lambda: p.tighten(pv), pv),
        ("Parallelotope.minkowski_sum", lambda: p.minkowski_sum(b), None),
        ("Parallelotope.linear_map", lambda: p.linear_map(rot), pv @ rot.T),
        ("sum_parallelograms", lambda: smest.sum_parallelograms(p, p), 2 * pv),
        ("Zonotope.to_parallelotope", lambda: Zonotope(c, t).to_parallelotope(), pv),
        ("Zonotope.bounding_box", lambda: Zonotope(c, t).bounding_box(), pv),
    ]


MAGNITUDES = [
    pytest.param(s, i, id=f"{name}-{s:g}")
    for s in (1e300, 1e154, 1e-105, 1e-110, 1e-154, 1e-300)
    for i, (name, _, _) in enumerate(_scaled_ops(1.0))
]


@pytest.mark.parametrize(("scale", "index"), MAGNITUDES)
def test_extreme_magnitudes(scale, index):
    name, thunk, exact = _scaled_ops(scale)[index]
    try:
        r = thunk()
    except smest.NumericalOverflowError as e:
        assert isinstance(e, ArithmeticError)
        return
    # Any other exception propagates and fails the test (not a smest error, or a wrong one).
    assert_finite(r)
    if exact is not None:
        assert_contains(r, exact, f"exact point of {name}")
        # Box.contains has a relative tolerance: this also catches a result collapsed to a
        # point that a degenerate set's absolute LP tolerance would wave through.
        assert_contains(r.bounding_box(), exact, f"exact point of {name} (bounding box)")


@pytest.mark.parametrize("scale", [1e300, 1e200, 1e155, 1e-155, 1e-200, 1e-300])
def test_parallelotope_membership_is_scale_invariant(scale):
    t = np.array([[1.0, 0.5], [0.0, 1.0]])
    p = Parallelotope(np.zeros(2), t * scale)
    assert p.contains(np.zeros(2)), "centre not contained"
    assert p.contains(np.array([0.5, 0.5]) * scale), "interior point not contained"
    assert not p.contains(np.array([3.0, 0.0]) * scale), "far outside point contained"
    assert not p.is_degenerate or p.volume == 0.0
    form = p.strip_form()
    if form is not None:
        assert np.isfinite(form[0]).all()
        assert np.allclose(form[0] @ p.generators, np.eye(2)), "strip form is not T^-1"


@pytest.mark.parametrize("scale", [1e300, 1e100, 1e-100, 1e-300])
@pytest.mark.parametrize("shape", ["box", "parallelotope"])
def test_filter_at_extreme_scale(scale, shape):
    """The whole problem scaled (state, bounds, measurements): a valid run or an overflow."""
    f = filt(
        shape,
        B=None,
        eps_w=EW * scale,
        eps_v=EV * scale,
        initial=Box.from_center(np.zeros(2), np.full(2, scale)),
    )
    x = np.array([0.5, -0.5]) * scale
    for _ in range(30):
        x = A2 @ x
        try:
            f.step(None, C2 @ x)
        except smest.NumericalOverflowError:
            return
        assert_finite(f.set)
        assert f.set.contains(x)


def test_huge_box_corners_overflow_explicitly():
    """Box.from_center with c + b beyond the largest double: the corner overflows; the library
    must refuse (NumericalOverflowError) rather than return a box with an infinite corner."""
    try:
        b = Box.from_center([1e308, 0.0], [1e308, 1.0])
    except smest.NumericalOverflowError:
        return
    assert_finite(b)


def test_zonotope_volume_huge_is_not_nan():
    z = Zonotope([0.0, 0.0], np.ones((2, 3)) * 1e300)
    v = z.volume
    assert not np.isnan(v), "Zonotope.volume is NaN"


def test_volume_underflow_and_overflow_are_not_nan():
    assert Box.from_center(np.zeros(40), np.full(40, 1e10)).volume == np.inf
    assert Box.from_center(np.zeros(40), np.full(40, 1e-10)).volume == 0.0
    p = Parallelotope(np.zeros(3), np.eye(3) * 1e200)
    assert not np.isnan(p.volume)


@pytest.mark.parametrize(
    ("gens", "segment"),
    [
        ([[3.4558]], [5e-324]),
        ([[1e10]], [1e-314]),
        ([[2.0, 0.0], [0.0, 3.0]], [5e-324, 5e-324]),
        ([[2.0, 1.0], [0.0, 3.0]], [1e-323, 0.0]),
        ([[1e200]], [1e-120]),
        ([[1e200, 0.0], [0.0, 1e200]], [1e-120, 0.0]),
        ([[1e-200, 0.0], [0.0, 1e-200]], [1e-300, 1e-300]),
    ],
    ids=[
        "1d-subnormal",
        "1d-1e10-1e-314",
        "2d-subnormal",
        "2d-tri-subnormal",
        "1d-1e200-1e-120",
        "2d-1e200-1e-120",
        "2d-1e-200-1e-300",
    ],
)
def test_absorb_a_tiny_segment_keeps_the_set(gens, segment):
    """P + seg(t) with |t| far below the size of P: the result must still contain P + seg(t)
    (or, at worst, report an overflow); it must not drop a generator of P."""
    p = Parallelotope(np.zeros(len(segment)), gens)
    try:
        r = p.absorb(segment)
    except smest.NumericalOverflowError:
        return
    assert_finite(r)
    assert_contains(r, zonotope_points([p.center], [p.generators, np.asarray(segment)]))


@pytest.mark.parametrize("x", [1e-298, 1e-200, 0.0, 5e-4])
def test_tighten_to_one_point(x):
    """The fixed-shape tightening around a single point is that point (a degenerate set)."""
    try:
        r = Parallelotope([0.0], [[1e-3]]).tighten([[x]])
    except smest.NumericalOverflowError:
        return
    assert_finite(r)
    assert r.contains([x])


@pytest.mark.parametrize("h", [1e307, 1e308, 1.7e308])
@pytest.mark.parametrize(
    "s",
    [Strip([1.0, 1.0], 0.0, 1.0), Strip([1.0, 0.5], 3.0, 0.1), Strip([1e-3, 1.0], 0.0, 1.0)],
    ids=["diagonal", "oblique", "flat"],
)
def test_box_intersect_strip_near_overflow(h, s):
    """A huge but finite box cut by a strip: the exact answer is representable (it is inside
    the box), so the result must be finite (or an explicit NumericalOverflowError)."""
    b = Box.from_center([0.0, 0.0], [h, h])
    try:
        r = b.intersect_strip(s)
    except smest.NumericalOverflowError:
        return
    assert_finite(r)
    k = int(np.argmax(np.abs(s.normal)))
    x = np.zeros(2)
    x[k] = s.value / s.normal[k]
    assert r.contains(x)
