"""smest.Slam (SPEC 5): soundness on random worlds (boxes and parallelograms, all seen and
partial visibility, unbounded landmarks and priors), batched run == step by step, robust mode
on injected outliers, pickling (exact resume), the odometry helpers."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import smest
from conftest import same_bits
from smest import Box, Parallelotope, Slam
from smest.slam import SlamScenario, e6_scenario, run_scenario

SHAPES = ["box", "parallelotope"]


def random_world(seed: int, m: int, steps: int, visibility: float) -> SlamScenario:
    """A random world with partial visibility (E6-like noise, random parameters)."""
    rng = np.random.default_rng(seed)
    sc = e6_scenario(
        rng,
        m=m,
        rho=float(rng.uniform(0.0, 0.15)),
        eps_theta=float(rng.choice([0.0, rng.uniform(0.001, 0.1), rng.uniform(1.6, 3.0)])),
        kappa_d=float(rng.uniform(0.0, 0.01)),
        length=float(steps),
        side=float(rng.uniform(4.0, 40.0)),
    )
    keep = rng.random(sc.ids.shape[0]) < visibility
    for name in ("steps", "ids", "ranges", "bearings", "eps_range", "eps_bearing"):
        setattr(sc, name, getattr(sc, name)[keep])
    return sc


def assert_sound(slam: Slam, sc: SlamScenario, k: int) -> None:
    assert slam.robot.contains(sc.path[k]), f"robot outside at step {k}"
    lm = slam.landmarks
    for i in np.flatnonzero(lm["bounded"]):
        s = slam.landmark(int(i))
        assert s is not None and s.contains(sc.landmarks[i]), f"landmark {i} outside at {k}"


@pytest.mark.parametrize("shape", SHAPES)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 12),
    steps=st.integers(1, 40),
    visibility=st.sampled_from([1.0, 0.5, 0.2]),
)
def test_soundness_random_worlds(shape, seed, m, steps, visibility):
    sc = random_world(seed, m, steps, visibility)
    slam = Slam(shape=shape, n_landmarks=m)
    for k in range(sc.n_steps):
        slam.predict(sc.u[k], sc.eps_u[k])
        assert slam.update(*sc.scan(k)) == 0
        assert_sound(slam, sc, k + 1)
    assert slam.steps == sc.n_steps
    assert isinstance(slam.robot, Box if shape == "box" else Parallelotope)


@pytest.mark.parametrize("shape", SHAPES)
@given(seed=st.integers(0, 2**32 - 1))
def test_priors_and_growing_map(shape, seed):
    sc = random_world(seed, 8, 20, 0.5)
    rng = np.random.default_rng(seed)
    priors = []
    for i, lm in enumerate(sc.landmarks):
        if i % 3 == 0:
            priors.append(None)
        else:
            h = rng.uniform(0.0, 3.0, size=2)
            priors.append(Box.from_center(lm + rng.uniform(-1, 1, 2) * h * (1 - 1e-9), h))
    room = Box([-50.0, -50.0], [50.0, 50.0])
    for s in (Slam(shape=shape, landmark_priors=priors), Slam(shape=shape, landmark_priors=room)):
        for k in range(sc.n_steps):
            s.predict(sc.u[k], sc.eps_u[k])
            s.update(*sc.scan(k))
            assert_sound(s, sc, k + 1)
    # A shared prior bounds every landmark, even those the map grew to include.
    grown = Slam(shape=shape, landmark_priors=room)
    grown.update([5], [1.0], [0.0], 0.1, 0.1)
    assert grown.n_landmarks == 6 and all(grown.landmarks["bounded"])


@pytest.mark.parametrize("shape", SHAPES)
def test_batched_run_equals_step_by_step(shape):
    sc = random_world(3, 10, 60, 0.7)
    a = Slam(shape=shape, n_landmarks=10)
    trace = a.run(
        sc.u, sc.eps_u, sc.steps, sc.ids, sc.ranges, sc.bearings, sc.eps_range, sc.eps_bearing
    )
    b = Slam(shape=shape, n_landmarks=10)
    for k in range(sc.n_steps):
        b.predict(sc.u[k], sc.eps_u[k])
        b.update(*sc.scan(k))
        rb = b.robot
        assert same_bits(trace["center"][k], rb.center)
        assert trace["area"][k] == rb.volume
    la, lb = a.landmarks, b.landmarks
    for key in la:
        assert same_bits(la[key], lb[key]), key
    assert set(trace) == {"center", "lower", "upper", "area", "generators", "outliers"}
    assert trace["generators"].shape == (sc.n_steps, 2, 2)


@pytest.mark.parametrize("shape", SHAPES)
def test_nearest_uses_at_most_m_bar(shape):
    sc = random_world(5, 10, 30, 1.0)
    s = Slam(shape=shape, n_landmarks=10, nearest=3)
    s.predict(sc.u[0], sc.eps_u[0])
    s.update(*sc.scan(0))
    assert int(s.landmarks["bounded"].sum()) == 3
    ids, ranges = sc.scan(0)[:2]
    nearest = set(ids[np.argsort(ranges)[:3]].tolist())
    assert set(np.flatnonzero(s.landmarks["bounded"]).tolist()) == nearest
    for k in range(1, sc.n_steps):
        s.predict(sc.u[k], sc.eps_u[k])
        s.update(*sc.scan(k))
        assert_sound(s, sc, k + 1)


def inject_outliers(sc: SlamScenario, rng: np.random.Generator, count: int, first_step: int):
    """Gross outliers (range off by metres or bearing off by about pi) at measurements after
    ``first_step`` (every landmark is bounded by then). Returns {(step, index in step)}."""
    cand = np.flatnonzero(sc.steps >= first_step)
    chosen = rng.choice(cand, size=count, replace=False)
    injected = set()
    for j in chosen:
        if rng.random() < 0.5:
            sc.ranges[j] += rng.uniform(3.0, 6.0)
        else:
            sc.bearings[j] += np.pi + rng.uniform(-0.5, 0.5)
        k = int(sc.steps[j])
        injected.add((k, int(j - np.flatnonzero(sc.steps == k)[0])))
    return injected


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("seed", range(6))
def test_robust_mode_flags_the_injected_outliers(shape, seed):
    rng = np.random.default_rng(100 + seed)
    sc = e6_scenario(rng)
    injected = inject_outliers(sc, rng, 12, first_step=5)
    s = Slam(shape=shape, n_landmarks=10, robust=True)
    for k in range(sc.n_steps):
        s.predict(sc.u[k], sc.eps_u[k])
        s.update(*sc.scan(k))
        assert_sound(s, sc, k + 1)
    flagged = {(o["step"] - 1, o["measurement"]) for o in s.outliers}
    assert flagged == injected
    assert all(o["kind"] in ("robot", "landmark") for o in s.outliers)
    # The batched run flags the same ones and counts them per step.
    b = Slam(shape=shape, n_landmarks=10, robust=True)
    trace = b.run(
        sc.u, sc.eps_u, sc.steps, sc.ids, sc.ranges, sc.bearings, sc.eps_range, sc.eps_bearing
    )
    assert b.outliers == s.outliers and int(trace["outliers"].sum()) == len(injected)


@pytest.mark.parametrize("shape", SHAPES)
def test_strict_mode_reports_and_changes_nothing(shape):
    sc = e6_scenario(np.random.default_rng(7))
    s = Slam(shape=shape, n_landmarks=10)
    for k in range(5):
        s.predict(sc.u[k], sc.eps_u[k])
        s.update(*sc.scan(k))
    before = pickle.dumps(s)
    ids, r, b, er, eb = sc.scan(5)
    s.predict(sc.u[5], sc.eps_u[5])
    after_predict = pickle.dumps(s)
    r = r.copy()
    r[3] += 5.0
    with pytest.raises(smest.EmptySetError) as e:
        s.update(ids, r, b, er, eb)
    assert e.value.measurement == 3 and e.value.step == 6
    assert pickle.dumps(s) == after_predict != before


@pytest.mark.parametrize("shape", SHAPES)
def test_pickle_resumes_exactly(shape):
    sc = random_world(11, 9, 50, 0.8)
    a = Slam(shape=shape, n_landmarks=9, robust=True, nearest=5)
    for k in range(25):
        a.predict(sc.u[k], sc.eps_u[k])
        a.update(*sc.scan(k))
    for b in (pickle.loads(pickle.dumps(a)), copy.deepcopy(a), copy.copy(a)):
        assert (b.shape, b.robust, b.nearest, b.steps) == (shape, True, 5, 25)
        x, y = copy.deepcopy(a), b
        for k in range(25, sc.n_steps):
            for s in (x, y):
                s.predict(sc.u[k], sc.eps_u[k])
                s.update(*sc.scan(k))
        assert same_bits(x.robot.center, y.robot.center)
        for key in x.landmarks:
            assert same_bits(x.landmarks[key], y.landmarks[key])
        assert x.outliers == y.outliers


def test_growable_map_and_accessors():
    s = Slam()
    assert s.shape == "box" and s.n_landmarks == 0 and s.robot.volume == 0.0
    s.predict([1.0, 0.0], 0.1)
    s.update([2, 0], [3.0, 4.0], [0.0, np.pi / 2], [0.1, 0.2], 0.05)
    assert s.n_landmarks == 3
    lm = s.landmarks
    assert lm["bounded"].tolist() == [True, False, True]
    assert np.isnan(lm["center"][1]).all() and np.isinf(lm["lower"][1]).all()
    assert s.landmark(1) is None and isinstance(s.landmark(2), Box)
    assert "Slam(" in repr(s)


@pytest.mark.parametrize("shape", SHAPES)
def test_run_scenario_scores(shape):
    sc = e6_scenario(np.random.default_rng(2), length=30.0)
    r = run_scenario(sc, shape)
    assert r.all_inside and r.robot_area.shape == (sc.n_steps,)
    assert np.all(r.robot_error < 1.0)


# -------------------------------------------------------------------------- odometry helpers


def rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


@given(
    body=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    eps=st.tuples(st.floats(0, 0.5), st.floats(0, 0.5)),
    heading=st.floats(-10, 10),
    eps_heading=st.sampled_from([0.0, 0.01, 0.3, 2.0, 4.0]),
)
def test_world_displacement_contains_the_true_move(body, eps, heading, eps_heading):
    body, eps = np.array(body), np.array(eps)
    p = smest.world_displacement(body, eps, heading, eps_heading)
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, size=(300, 2))
    a[:16] = np.array([[sx, sy] for sx in (-1, 1) for sy in (-1, 1)] * 4)
    th = heading + eps_heading * rng.uniform(-1, 1, 300)
    th[:8] = heading + eps_heading * np.array([-1, 1] * 4)
    pts = np.array([rot(t) @ (body + eps * ai) for t, ai in zip(th, a, strict=True)])
    assert np.all(p.contains(pts))


def test_world_displacement_is_tight_in_the_heading_frame():
    p = smest.world_displacement([1.0, 0.0], [0.1, 0.05], 0.7, 0.2)
    # In the heading frame: the far corners' arcs cross the heading axis (x' up to
    # hypot(1.1, 0.05)); the near corners rotated by 0.2 give the least x'.
    g = rot(-0.7) @ p.generators
    c = rot(-0.7) @ p.center
    half = np.abs(g).sum(axis=1)
    lo, hi = c - half, c + half
    exp_lo_x = min(0.9 * np.cos(0.2) - 0.05 * np.sin(0.2), 0.9 * np.cos(0.2))
    assert hi[0] == pytest.approx(np.hypot(1.1, 0.05), abs=1e-9)
    assert lo[0] == pytest.approx(exp_lo_x, abs=1e-9)
    exp_hi_y = 1.1 * np.sin(0.2) + 0.05 * np.cos(0.2)
    assert hi[1] == pytest.approx(exp_hi_y, abs=1e-9) and lo[1] == pytest.approx(-exp_hi_y)


@given(
    v=st.floats(-1, 1),
    omega=st.floats(-3, 3),
    dt=st.floats(0, 2),
    eps_v=st.floats(0, 0.2),
    eps_omega=st.floats(0, 0.5),
    heading=st.floats(-4, 4),
    eps_heading=st.floats(0, 0.3),
)
def test_velocity_displacement_contains_the_unicycle_move(
    v, omega, dt, eps_v, eps_omega, heading, eps_heading
):
    p = smest.velocity_displacement(v, omega, dt, eps_v, eps_omega, heading, eps_heading)
    rng = np.random.default_rng(1)
    pick = [-1.0, 1.0, float(rng.uniform(-1, 1))]
    vv, ww, th = (
        x + e * rng.choice(pick, size=40)
        for x, e in ((v, eps_v), (omega, eps_omega), (heading, eps_heading))
    )
    # The unicycle arc as 64 exact sub-chords (independent of the helper's single chord).
    n = 64
    h = dt / n
    t = th[:, None] + ww[:, None] * h * (np.arange(n)[None, :] + 0.5)
    chord = (vv * h * np.sinc(ww * h / 2 / np.pi))[:, None]
    x = np.stack([(chord * np.cos(t)).sum(axis=1), (chord * np.sin(t)).sum(axis=1)], axis=1)
    for xi in x:
        assert p.contains(xi) or _near(p, xi, 1e-12)


def _near(p, x, tol):
    """x within ``tol`` (metres) of the set: the reference integration has its own rounding
    (hundreds of steps), larger than the helper's few-ulp margin across a thin set."""
    a = np.clip(np.linalg.lstsq(p.generators, x - p.center, rcond=None)[0], -1, 1)
    return bool(np.linalg.norm(p.center + p.generators @ a - x) <= tol)


def test_world_displacements_batch_matches_single():
    body = np.array([[0.1, 0.0], [0.5, -0.1], [0.0, 0.0]])
    heading = np.array([0.0, 2.0, -3.0])
    c, g = smest.world_displacements(body, [0.01, 0.02], heading, 0.05)
    for k in range(3):
        p = smest.world_displacement(body[k], [0.01, 0.02], heading[k], 0.05)
        assert same_bits(c[k], p.center) and same_bits(g[k], p.generators)
    s = Slam(shape="parallelotope", n_landmarks=0)
    trace = s.run(c, None, [], [], [], [], [], [], generators=g)
    assert trace["area"].shape == (3,)


def test_table42_method_is_sound_wider_and_pickled():
    """``method="table-4.2"`` (Table 4.2 literally) keeps the truth inside, is never tighter on
    average than the default here, survives pickling, and is refused for boxes."""
    sc = e6_scenario(np.random.default_rng(42))
    lit = run_scenario(sc, "parallelotope", method="table-4.2")
    tight = run_scenario(sc, "parallelotope")
    assert lit.all_inside and tight.all_inside
    assert np.mean(tight.robot_area) < np.mean(lit.robot_area)
    s = Slam(shape="parallelotope", n_landmarks=3, method="table-4.2")
    assert s.method == "table-4.2" and Slam(shape="parallelotope").method == "tight"
    assert pickle.loads(pickle.dumps(s)).method == "table-4.2"
    with pytest.raises(smest.InvalidInputError):
        Slam(shape="box", method="table-4.2")
    with pytest.raises(smest.InvalidInputError):
        Slam(shape="parallelotope", method="literal")


@pytest.mark.parametrize("shape", ["box", "parallelotope"])
def test_contract_is_sound_never_larger_and_pickled(shape):
    """``contract=True`` (the exact contraction after each intersection) keeps the truth
    inside, never has a larger robot set or final landmark set than the plain method on the
    same data (the contraction only cuts and every update is monotone in its sets), and
    survives pickling mid-run."""
    sc = e6_scenario(np.random.default_rng(7))
    plain = run_scenario(sc, shape, per_step=False)
    cut = run_scenario(sc, shape, per_step=False, contract=True)
    assert cut.all_inside and plain.all_inside
    assert np.all(cut.robot_area <= plain.robot_area * (1 + 1e-9) + 1e-12)
    assert cut.landmark_area[-1] <= plain.landmark_area[-1] * (1 + 1e-9)
    assert np.mean(cut.robot_area) < np.mean(plain.robot_area)
    s = Slam(shape=shape, n_landmarks=sc.landmarks.shape[0], contract=True)
    assert s.contract is True and Slam(shape=shape).contract is False
    for k in range(5):
        s.predict(sc.u[k], sc.eps_u[k])
        s.update(*sc.scan(k))
    r = pickle.loads(pickle.dumps(s))
    assert r.contract is True
    for t in (s, r):
        t.predict(sc.u[5], sc.eps_u[5])
        t.update(*sc.scan(5))
    assert same_bits(s.robot.center, r.robot.center)


def test_contract_must_be_a_bool():
    with pytest.raises(smest.ShapeError):
        Slam(contract="yes")
