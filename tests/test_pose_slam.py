"""smest.PoseSlam: SE(2) set-membership SLAM without a compass (heading as a state).

Soundness on simulated worlds (hypothesis), run() against step-by-step calls, pickling,
records of outliers and recoveries, and one test per bad argument.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smest
from conftest import examples
from smest import (
    Box,
    EmptySetError,
    HeadingInterval,
    InvalidInputError,
    NegativeBoundError,
    NonFiniteError,
    Parallelotope,
    PoseSlam,
    ShapeError,
    SmestError,
)

EXAMPLES = examples(25)


def simulate(seed: int, m: int = 6, steps: int = 20, eps_b: float = 0.03, eps_r: float = 0.1):
    """Truth, body-frame odometry with bounds and robot-frame measurements (bounded noise)."""
    rng = np.random.default_rng(seed)
    lm = rng.uniform(-10, 10, size=(m, 2))
    p, th = np.zeros(2), 0.0
    path, heads = [p.copy()], [th]
    odo, bnd, rows = [], [], []
    for k in range(steps):
        f, lat, t = rng.uniform(0, 1.2), rng.uniform(-0.1, 0.1), rng.uniform(-0.5, 0.5)
        b = np.array([0.05 + 0.05 * f, 0.03, 0.02 + 0.05 * abs(t)])
        n = rng.uniform(-1, 1, 3) * b * (1 - 1e-9)
        c, s = np.cos(th), np.sin(th)
        d = np.array([f + n[0], lat + n[1]])
        p = p + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
        th = th + t + n[2]
        path.append(p.copy())
        heads.append(th)
        odo.append([f, lat, t])
        bnd.append(b)
        for i in range(m):
            if rng.random() < 0.3:
                continue
            q = lm[i] - p
            r = np.hypot(*q) + rng.uniform(-1, 1) * eps_r * (1 - 1e-9)
            be = np.arctan2(q[1], q[0]) - th + rng.uniform(-1, 1) * eps_b * (1 - 1e-9)
            rows.append((k, i, r, be))
    steps_, ids, r, be = (np.array(x) for x in zip(*rows, strict=True))
    return {
        "landmarks": lm,
        "path": np.array(path),
        "theta": np.array(heads),
        "odometry": np.array(odo),
        "bounds": np.array(bnd),
        "meas_step": steps_.astype(np.int64),
        "meas_id": ids.astype(np.int64),
        "meas_range": r,
        "meas_bearing": be,
        "eps_range": np.full(len(r), eps_r),
        "eps_bearing": np.full(len(r), eps_b),
    }


RUN_KEYS = (
    "odometry",
    "bounds",
    "meas_step",
    "meas_id",
    "meas_range",
    "meas_bearing",
    "eps_range",
    "eps_bearing",
)


def run_arguments(w: dict) -> list[np.ndarray]:
    """The arguments of ``PoseSlam.run`` for the simulated world ``w``, in order."""
    return [w[k] for k in RUN_KEYS]


def step_by_step(s: PoseSlam, w: dict, check: bool = True) -> None:
    for k in range(len(w["odometry"])):
        o, b = w["odometry"][k], w["bounds"][k]
        s.predict(*o, *b)
        sel = w["meas_step"] == k
        s.update(
            w["meas_id"][sel],
            w["meas_range"][sel],
            w["meas_bearing"][sel],
            w["eps_range"][sel],
            w["eps_bearing"][sel],
        )
        if check:
            assert s.position.contains(w["path"][k + 1])
            assert s.heading.contains(w["theta"][k + 1])
            for i, lset in s.landmarks.items():
                assert lset.contains(w["landmarks"][i])


@settings(max_examples=EXAMPLES, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.sampled_from(["box", "parallelotope"]),
    cells=st.booleans(),
    pairs=st.booleans(),
)
def test_truth_inside_every_step(seed: int, shape: str, cells: bool, pairs: bool) -> None:
    w = simulate(seed)
    s = PoseSlam(shape=shape, outliers="strict", cells=cells, pairs=pairs)
    assert s.options["cells"] is cells and s.options["pairs"] is pairs
    step_by_step(s, w)
    assert s.step_count == len(w["odometry"])


def test_run_matches_step_by_step_and_releases_arrays() -> None:
    w = simulate(3, steps=30)
    a = PoseSlam()
    out = a.run(*run_arguments(w))
    b = PoseSlam()
    step_by_step(b, w, check=False)
    k = len(w["odometry"])
    assert out["robot_lower"].shape == (k, 2) and out["heading_upper"].shape == (k,)
    np.testing.assert_array_equal(out["robot_lower"][-1], b.position.lower)
    assert out["heading_lower"][-1] == b.heading.lower
    assert (out["heading_lower"] <= w["theta"][1:] + 1e-12).all()
    assert (out["heading_upper"] >= w["theta"][1:] - 1e-12).all()
    inside = (out["robot_lower"] <= w["path"][1:] + 1e-12) & (
        w["path"][1:] <= out["robot_upper"] + 1e-12
    )
    assert inside.all()
    assert list(out["landmark_ids"]) == sorted(b.landmarks)
    assert out["outliers"] == 0 and out["recoveries"] == 0
    assert np.all(out["robot_area"] > 0)


def test_heading_interval_is_unwrapped() -> None:
    s = PoseSlam()
    for _ in range(100):
        s.predict(0.1, 0.0, 0.1, 0.01, 0.01, 0.001)
    h = s.heading
    assert isinstance(h, HeadingInterval) and h.is_unwrapped
    assert h.lower <= h.upper and h.lower > 9.8
    assert h.center == pytest.approx(10.0) and h.width == pytest.approx(0.2, abs=1e-9)
    assert h.contains(10.0) and not h.contains(10.0 - 2 * np.pi)


def test_pickle_and_copy_continue_identically() -> None:
    w = simulate(5)
    s = PoseSlam(shape="parallelotope", q=0.2, landmark_prior=Box([-30, -30], [30, 30]))
    step_by_step(s, w, check=False)
    assert pickle.loads(pickle.dumps(PoseSlam(cells=True))).options["cells"] is True
    assert pickle.loads(pickle.dumps(PoseSlam(pairs=True))).options["pairs"] is True
    t = pickle.loads(pickle.dumps(s))
    c = copy.deepcopy(s)
    for x in (s, t, c):
        x.predict(0.5, 0.0, 0.1, 0.05, 0.05, 0.02)
        x.update([0, 1], [5.0, 6.0], [0.3, -1.0], 5.0, 0.5)
    assert t.position == s.position == c.position
    assert t.heading == s.heading
    assert t.landmarks.keys() == s.landmarks.keys()
    assert t.options == s.options and t.step_count == s.step_count
    assert t.outliers == s.outliers and t.recoveries == s.recoveries


def test_turn_windows_bound_the_heading_and_pickle() -> None:
    """A window bounds the turn error over a run: after 4 steps of turn 0.1 +- 0.05 the
    heading is within 0.4 +- 0.04 (window 4 x 0.01), not +- 0.2; pickles keep the history."""
    s = PoseSlam(turn_windows=[[4, 0.01, 0.0]])
    assert s.turn_windows.shape == (1, 3) and s.turn_windows[0, 0] == 4
    plain = PoseSlam()
    for _ in range(4):
        for x in (s, plain):
            x.predict(0.0, 0.0, 0.1, 0.0, 0.0, 0.05)
    assert plain.heading.width == pytest.approx(0.4)
    assert s.heading.width == pytest.approx(0.08) and s.heading.contains(0.4)
    t = pickle.loads(pickle.dumps(s))
    assert np.array_equal(t.turn_windows, s.turn_windows)
    for x in (s, t):
        x.predict(0.0, 0.0, 0.1, 0.0, 0.0, 0.05)
    # from the heading after step 1 ([0.05, 0.15]) plus 0.4 +- 0.04
    assert t.heading == s.heading and s.heading.width == pytest.approx(0.18)
    assert PoseSlam().turn_windows.shape == (0, 3) and s.turn_window_conflicts == 0


def test_cells_tolerate_one_gross_outlier_per_step() -> None:
    """The cell phase keeps what all but one measurement allow: one gross outlier per step
    among measurements of known landmarks never loses the truth (positions and headings)."""
    w = simulate(11, m=6, steps=20)
    rng = np.random.default_rng(11)
    s = PoseSlam(outliers="reject", cells=True)
    for i, p in enumerate(w["landmarks"]):
        s.set_landmark(i, Box(p, p))
    for k in range(len(w["odometry"])):
        s.predict(*w["odometry"][k], *w["bounds"][k])
        sel = np.flatnonzero(w["meas_step"] == k)
        r, b = w["meas_range"][sel].copy(), w["meas_bearing"][sel].copy()
        if len(sel) >= 3:
            j = rng.integers(len(sel))
            r[j] += 3.0
            b[j] += 1.5
        s.update(w["meas_id"][sel], r, b, w["eps_range"][sel], w["eps_bearing"][sel])
        h = s.heading
        assert s.position.contains(w["path"][k + 1])
        assert (w["theta"][k + 1] - h.lower) % (2 * np.pi) <= h.upper - h.lower + 1e-9


def test_outliers_and_recoveries_are_reported() -> None:
    lm = np.array([[5.0, 0.0], [0.0, 6.0], [-4.0, -3.0], [3.0, -5.0]])
    s = PoseSlam()
    for i, point in enumerate(lm):
        s.set_landmark(int(i) + 10, Box(point, point))
    truth = np.array([3.0, 0.5])  # kidnapped: the odometry says it stood still
    q = lm - truth
    s.predict(0.0, 0.0, 0.0, 0.01, 0.01, 0.01)
    ok = s.update(
        np.arange(4) + 10, np.hypot(q[:, 0], q[:, 1]), np.arctan2(q[:, 1], q[:, 0]), 0.05, 0.01
    )
    assert ok is False
    (rec,) = s.recoveries
    assert {"step", "reason", "inflation"} <= rec.keys() and rec["resolved"]
    assert rec["reason"] == "majority"
    assert s.position.contains(truth)
    assert all({"step", "id", "kind"} <= o.keys() for o in s.outliers)
    assert {o["id"] for o in s.outliers} <= {10, 11, 12, 13}
    # An impossible range is flagged with kind "range".
    assert s.update([10], [-1.0], [0.0], 0.5, 0.1) is False
    assert s.outliers[-1]["kind"] == "range" and s.outliers[-1]["id"] == 10


def test_strict_raises_and_changes_nothing() -> None:
    s = PoseSlam(outliers="strict")
    s.set_landmark(0, Box([5.0, 0.0], [5.0, 0.0]))
    before = s.position
    with pytest.raises(EmptySetError):
        s.update([0], [1.0], [0.0], 0.1, 0.01)
    assert s.position == before and s.landmark(0) == Box([5.0, 0.0], [5.0, 0.0])


def test_landmark_lookup_and_shapes() -> None:
    s = PoseSlam(shape="parallelotope", start=Box([-1, -1], [1, 1]), start_heading=(-0.1, 0.1))
    assert isinstance(s.position, Parallelotope) and s.shape == "parallelotope"
    assert s.landmark(99) is None
    s.update([99], [3.0], [0.0], 0.1, 0.05)
    assert isinstance(s.landmark(99), Parallelotope) and list(s.landmarks) == [99]
    assert smest.PoseSlam is PoseSlam
    assert "PoseSlam(" in repr(s)


# -- one test per bad argument --


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"shape": "zonotope"}, ShapeError),
        ({"shape": 3}, ShapeError),
        ({"outliers": "ignore"}, InvalidInputError),
        ({"q": -1.0}, NegativeBoundError),
        ({"q": 1.5}, InvalidInputError),
        ({"q": float("nan")}, NonFiniteError),
        ({"passes": 0}, InvalidInputError),
        ({"passes": True}, ShapeError),
        ({"recovery": "yes"}, ShapeError),
        ({"recovery_inflation": -0.5}, NegativeBoundError),
        ({"recovery_heading_inflation": float("inf")}, NonFiniteError),
        ({"landmark_prior": [1, 2]}, SmestError),
        ({"start": "origin"}, SmestError),
        ({"start_heading": (0.0,)}, ShapeError),
        ({"start_heading": (1.0, 0.0)}, InvalidInputError),
        ({"turn_windows": [4, 0.01, 0.1]}, ShapeError),
        ({"turn_windows": [[4, 0.01]]}, ShapeError),
        ({"turn_windows": [[0, 0.01, 0.1]]}, InvalidInputError),
        ({"turn_windows": [[2.5, 0.01, 0.1]]}, InvalidInputError),
        ({"turn_windows": [[4, -0.01, 0.1]]}, NegativeBoundError),
        ({"turn_windows": [[4, 0.01, float("nan")]]}, NonFiniteError),
        ({"turn_windows": [[4, 0.01, 0.1]] * 17}, InvalidInputError),
    ],
)
def test_bad_constructor_argument(kwargs: dict, error: type) -> None:
    with pytest.raises(error):
        PoseSlam(**kwargs)


@pytest.mark.parametrize(
    ("args", "error"),
    [
        ((float("nan"), 0, 0, 0.1, 0.1, 0.1), NonFiniteError),
        ((1.0, 0, 0, -0.1, 0.1, 0.1), NegativeBoundError),
        (("a", 0, 0, 0.1, 0.1, 0.1), ShapeError),
        ((1.0, 0, 0, 0.1, 0.1, float("inf")), NonFiniteError),
    ],
)
def test_bad_predict_argument(args: tuple, error: type) -> None:
    s = PoseSlam()
    with pytest.raises(error):
        s.predict(*args)
    assert s.step_count == 0


@pytest.mark.parametrize(
    ("args", "error"),
    [
        (([0.5], [1.0], [0.0], 0.1, 0.1), InvalidInputError),  # non-integer id
        (([0, 1], [1.0], [0.0, 0.0], 0.1, 0.1), ShapeError),  # ranges length
        (([0], [1.0], [0.0, 1.0], 0.1, 0.1), ShapeError),  # bearings length
        (([0], [float("nan")], [0.0], 0.1, 0.1), NonFiniteError),
        (([0], [1.0], [0.0], -0.1, 0.1), NegativeBoundError),
        (([0], [1.0], [0.0], 0.1, [0.1, 0.2]), ShapeError),  # eps_bearing length
        (([[0]], [1.0], [0.0], 0.1, 0.1), ShapeError),  # ids 2-D
    ],
)
def test_bad_update_argument(args: tuple, error: type) -> None:
    s = PoseSlam()
    with pytest.raises(error):
        s.update(*args)
    assert s.landmarks == {} and s.landmark(0) is None


def test_bad_run_arguments() -> None:
    w = simulate(1, steps=5)
    good = run_arguments(w)
    bad_cases = [
        (0, w["odometry"][:, :2], ShapeError),
        (1, w["bounds"][:-1], ShapeError),
        (1, -w["bounds"], NegativeBoundError),
        (2, w["meas_step"][::-1].copy(), InvalidInputError),
        (2, w["meas_step"] + 100, InvalidInputError),
        (3, w["meas_id"][:-1], ShapeError),
        (4, np.full_like(w["meas_range"], np.nan), NonFiniteError),
        (7, w["eps_bearing"][:-1], ShapeError),
    ]
    for i, value, error in bad_cases:
        args = list(good)
        args[i] = value
        s = PoseSlam()
        with pytest.raises(error):
            s.run(*args)
        assert s.step_count == 0 and s.landmarks == {}
