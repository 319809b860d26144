"""The team filter (SPEC 6.1) from Python: soundness over random runs, per-robot and batched
updates, initialization by fusion, robust and strict modes, hostile inputs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import smest
from conftest import filter_examples


def measure_all(rng, robots, landmarks, p=1.0, kappa=0.002, eps_t=0.05235987755982988):  # 3 degrees
    """Every robot measures every other feature (prob. p): arrays of a batch."""
    n = len(robots)
    feats = np.vstack([robots, landmarks]) if len(landmarks) else robots
    obs, tgt, rng_, brg, er, eb = [], [], [], [], [], []
    for j in range(n):
        for f in range(len(feats)):
            if f == j or rng.random() > p:
                continue
            d = feats[f] - robots[j]
            r = float(np.hypot(*d))
            e = kappa * r * r + 0.01
            obs.append(j)
            tgt.append(f)
            rng_.append(r + rng.uniform(-e, e))
            brg.append(np.arctan2(d[1], d[0]) + rng.uniform(-eps_t, eps_t))
            er.append(e)
            eb.append(eps_t)
    return [np.array(v) for v in (obs, tgt, rng_, brg, er, eb)]


def inside(bounds, x, tol=1e-9):
    known = ~np.isnan(bounds[:, 0, 0])
    b = bounds[known]
    y = x[known]
    return bool(np.all(b[:, :, 0] - tol <= y) and np.all(y <= b[:, :, 1] + tol))


@settings(max_examples=filter_examples())
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 4), m=st.integers(0, 6))
def test_team_filter_is_sound(seed, n, m):
    rng = np.random.default_rng(seed)
    robots = rng.uniform(-15, 15, size=(n, 2))
    landmarks = rng.uniform(-15, 15, size=(m, 2))
    o = robots[0].copy()
    robots -= o
    landmarks -= o
    team = smest.TeamSlam(n, m)
    for _ in range(15):
        u = rng.uniform(-2, 2, size=(n, 2))
        eps = 0.1 * np.linalg.norm(u, axis=1)
        robots = robots + u - rng.uniform(-1, 1, size=(n, 2)) * eps[:, None]
        z = measure_all(rng, robots, landmarks, p=0.6)
        assert team.step(u, np.repeat(eps[:, None], 2, axis=1), *z) == 0
        assert inside(team.robots, robots) and inside(team.landmarks, landmarks)


def test_per_robot_updates_and_fused_initialization():
    rng = np.random.default_rng(7)
    n, m = 3, 4
    robots = rng.uniform(0, 20, size=(n, 2))
    landmarks = rng.uniform(0, 20, size=(m, 2))
    team = smest.TeamSlam(n, m)
    fused = team.initialize(*measure_all(rng, robots, landmarks))
    truth = np.vstack([robots, landmarks])
    assert fused.contains(truth) and fused.known.all()
    assert fused.translation_to(truth) is not None
    assert np.isfinite(team.robot_uncertainty) and np.isfinite(team.landmark_uncertainty)
    for _ in range(5):
        for i in range(n):
            u = np.array([1.0, 0.5])
            robots[i] += u - rng.uniform(-0.05, 0.05, size=2)
            team.predict(i, u, 0.05)
        obs, tgt, r, b, er, eb = measure_all(rng, robots, landmarks)
        for i in range(n):
            sel = obs == i
            team.update(i, tgt[sel], r[sel], b[sel], er[sel], eb[sel])
        both = np.vstack([team.robots, team.landmarks])
        now = np.vstack([robots, landmarks])
        assert smest.contains_up_to_translation(np.nan_to_num(both, nan=np.inf), now)
    assert team.updates == 5 * n
    assert isinstance(team.robot(0), smest.Box) and team.landmark(0) is not None
    assert team.map_bounds().shape == (n + m, 2, 2)
    assert "TeamSlam" in repr(team)


def test_robust_and_strict_modes():
    team = smest.TeamSlam(2, 1, robust=True)
    team.update(0, [2, 1], [10.0, 5.0], [0.0, 1.0], 0.1, 0.01)
    before = team.robots.copy()
    assert team.update(0, [2], [30.0], [0.0], 0.1, 0.01) == 1
    assert team.outliers == [(1, 0, 0, 2, "observer")]
    np.testing.assert_array_equal(team.robots, before)
    team.robust = False
    with pytest.raises(smest.EmptySetError) as e:
        team.step([[0, 0], [0, 0]], 0.0, [0], [2], [30.0], [0.0], 0.1, 0.01)
    assert e.value.measurement == 0 and e.value.step == 2
    np.testing.assert_array_equal(team.robots, before)


def test_initial_sets_and_defaults():
    r0 = np.array([[[0, 1], [0, 1]], [[np.nan, np.nan], [np.nan, np.nan]]])
    team = smest.TeamSlam(2, 2, robots=r0, landmarks=np.full((2, 2, 2), np.nan), robust=False)
    np.testing.assert_allclose(team.robots, r0, atol=1e-15)
    assert team.robot(1) is None and team.robot_uncertainty == np.inf
    assert np.isnan(team.landmarks).all()
    default = smest.TeamSlam(3, 0)
    assert default.robot(0).volume == 0.0 and default.n_robots == 3 and default.n_landmarks == 0


@pytest.mark.parametrize(
    "call",
    [
        lambda t: t.predict(5, [0, 0], 0.1),
        lambda t: t.predict(0, [np.nan, 0], 0.1),
        lambda t: t.predict(0, [0, 0], -0.1),
        lambda t: t.update(0, [0], [1.0], [0.0], 0.1, 0.1),  # itself
        lambda t: t.update(0, [9], [1.0], [0.0], 0.1, 0.1),
        lambda t: t.update(0, [1.5], [1.0], [0.0], 0.1, 0.1),
        lambda t: t.update(0, [1, 2], [1.0], [0.0], 0.1, 0.1),
        lambda t: t.update(0, [1], [np.inf], [0.0], 0.1, 0.1),
        lambda t: t.update(0, [1], [1.0], [0.0], -0.1, 0.1),
        lambda t: t.step(np.zeros((3, 2)), 0.1, [0], [1], [1.0], [0.0], 0.1, 0.1),
        lambda t: t.step(np.zeros((2, 2)), 0.1, [0, 1], [1], [1.0], [0.0], 0.1, 0.1),
        lambda t: t.robot(2),
        lambda t: t.landmark(3),
        lambda t: smest.TeamSlam(0, 1),
        lambda t: smest.TeamSlam(2, 1, robots=np.zeros((3, 2, 2))),
        lambda t: smest.TeamSlam(2, 1, robots=np.array([[[1, 0], [0, 0]]] * 2)),
    ],
)
def test_hostile_inputs(call):
    team = smest.TeamSlam(2, 3)
    with pytest.raises(smest.InvalidInputError):
        call(team)
    assert team.updates == 0 and team.robot(1) is None


def test_pickle_round_trip_is_exact():
    import pickle

    rng = np.random.default_rng(11)
    robots = rng.uniform(0, 20, size=(3, 2))
    landmarks = rng.uniform(0, 20, size=(4, 2))
    team = smest.TeamSlam(3, 4, robust=True)
    team.initialize(*measure_all(rng, robots, landmarks))
    team.update(0, [3], [80.0], [0.0], 0.1, 0.01)  # an outlier, recorded
    again = pickle.loads(pickle.dumps(team))
    for a, b in ((team.robots, again.robots), (team.landmarks, again.landmarks)):
        assert a.tobytes() == b.tobytes()
    assert again.outliers == team.outliers and again.updates == team.updates
    assert again.robust and again.n_landmarks == 4
    z = measure_all(rng, robots, landmarks)
    assert team.step(np.zeros((3, 2)), 0.01, *z) == again.step(np.zeros((3, 2)), 0.01, *z)
    assert team.robots.tobytes() == again.robots.tobytes()


def test_contradictory_first_measurements_raise_the_pair():
    team = smest.TeamSlam(2, 1)
    # Robot 0 sees landmark (feature 2) 10 m east; robot 1 sees it 10 m east too, but robot 0
    # claims robot 1 is 5 m east of it: the landmark cannot be 10 m from both.
    z = ([0, 1, 0], [2, 2, 1], [10.0, 10.0, 5.0], [0.0, 0.0, 0.0], 0.1, 0.01)
    with pytest.raises(smest.MapInconsistencyError) as e:
        team.initialize(*z)
    assert e.value.axis == 0 and len(e.value.features) == 2
    assert team.robot(1) is None  # unchanged


def test_self_centred_map_matches_sector_boxes():
    from smest.fusion import self_centred_map

    m = self_centred_map(2, 1, 0, [1, 2], [5.0, 8.0], [0.3, -1.0], 0.2, 0.05)
    assert m.shape == (3, 2, 2)
    np.testing.assert_array_equal(m[0], np.zeros((2, 2)))
    for f, (r, b) in zip((1, 2), ((5.0, 0.3), (8.0, -1.0)), strict=True):
        assert m[f, 0, 0] <= r * np.cos(b) <= m[f, 0, 1]
        assert m[f, 1, 0] <= r * np.sin(b) <= m[f, 1, 1]
    # Robot 1's measurements are ignored in robot 0's map.
    m1 = self_centred_map(2, 1, 1, [2], [3.0], [0.0], 0.1, 0.1)
    assert np.isinf(m1[0]).all() and (m1[1] == 0).all()
