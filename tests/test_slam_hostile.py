"""Hostile inputs to smest.Slam and the odometry helpers: one test per bad input, each a
clear exception of smest._errors (never a crash, never a silent NaN), nothing changed."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import smest
from smest import Box, Slam

NAN, INF = float("nan"), float("inf")


@pytest.fixture(params=["box", "parallelotope"])
def slam(request):
    s = Slam(shape=request.param, n_landmarks=3)
    s.predict([1.0, 0.0], [0.1, 0.1])
    s.update([0, 1], [2.0, 3.0], [0.5, -1.0], 0.1, 0.05)
    return s


def unchanged(s, f, exc):
    before = pickle.dumps(s)
    with pytest.raises(exc):
        f()
    assert pickle.dumps(s) == before


def test_bad_shape_name():
    with pytest.raises(smest.ShapeError, match="shape"):
        Slam(shape="ellipse")


def test_negative_n_landmarks():
    with pytest.raises(smest.NegativeBoundError):
        Slam(n_landmarks=-1)


def test_bool_n_landmarks():
    with pytest.raises(smest.ShapeError):
        Slam(n_landmarks=True)


def test_zero_nearest():
    with pytest.raises(smest.InvalidInputError):
        Slam(nearest=0)


def test_priors_length_mismatch():
    with pytest.raises(smest.ShapeError, match="landmark_priors"):
        Slam(n_landmarks=3, landmark_priors=[None, None])


def test_prior_of_wrong_dimension():
    with pytest.raises(smest.ShapeError):
        Slam(landmark_priors=[Box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])])


def test_prior_not_a_set():
    with pytest.raises(smest.ShapeError):
        Slam(landmark_priors=[[0.0, 1.0]])


def test_nan_range(slam):
    unchanged(slam, lambda: slam.update([0], [NAN], [0.0], 0.1, 0.1), smest.NonFiniteError)


def test_infinite_bearing(slam):
    unchanged(slam, lambda: slam.update([0], [1.0], [INF], 0.1, 0.1), smest.NonFiniteError)


def test_negative_range_bound(slam):
    unchanged(slam, lambda: slam.update([0], [1.0], [0.0], -0.1, 0.1), smest.NegativeBoundError)


def test_negative_bearing_bound(slam):
    unchanged(slam, lambda: slam.update([0], [1.0], [0.0], 0.1, [-0.1]), smest.NegativeBoundError)


def test_length_mismatch(slam):
    unchanged(slam, lambda: slam.update([0, 1], [1.0], [0.0, 0.0], 0.1, 0.1), smest.ShapeError)


def test_negative_id(slam):
    unchanged(slam, lambda: slam.update([-1], [1.0], [0.0], 0.1, 0.1), smest.InvalidInputError)


def test_fractional_id(slam):
    unchanged(slam, lambda: slam.update([0.5], [1.0], [0.0], 0.1, 0.1), smest.InvalidInputError)


def test_id_beyond_a_fixed_map(slam):
    unchanged(slam, lambda: slam.update([3], [1.0], [0.0], 0.1, 0.1), smest.InvalidInputError)


def test_two_dimensional_ids(slam):
    unchanged(slam, lambda: slam.update([[0]], [1.0], [0.0], 0.1, 0.1), smest.ShapeError)


def test_impossible_range_strict(slam):
    # range + eps_range < 0: no offset has that length.
    with pytest.raises(smest.EmptySetError) as e:
        slam.update([0, 2], [1.0, -1.0], [0.0, 0.0], 0.1, 0.1)
    assert e.value.measurement == 1


def test_impossible_range_robust():
    s = Slam(n_landmarks=1, robust=True)
    assert s.update([0], [-1.0], [0.0], 0.1, 0.1) == 1
    assert s.outliers == [{"step": 0, "measurement": 0, "landmark": 0, "kind": "range"}]
    assert s.landmark(0) is None


def test_nan_displacement(slam):
    unchanged(slam, lambda: slam.predict([NAN, 0.0], 0.1), smest.NonFiniteError)


def test_negative_displacement_bound(slam):
    unchanged(slam, lambda: slam.predict([0.0, 0.0], [-0.1, 0.1]), smest.NegativeBoundError)


def test_displacement_of_wrong_length(slam):
    unchanged(slam, lambda: slam.predict([0.0, 0.0, 0.0], 0.1), smest.ShapeError)


def test_displacement_set_of_wrong_dimension(slam):
    unchanged(slam, lambda: slam.predict_set(Box([0.0], [1.0])), smest.ShapeError)


def test_huge_displacement_overflows(slam):
    unchanged(slam, lambda: slam.predict([1e308, 0.0], [1e308, 0.0]), smest.SmestError)


def test_landmark_index_out_of_range(slam):
    with pytest.raises(smest.InvalidInputError):
        slam.landmark(7)


def test_run_decreasing_steps(slam):
    unchanged(
        slam,
        lambda: slam.run(np.zeros((2, 2)), 0.1, [1, 0], [0, 1], [1.0, 1.0], 0.0, 0.1, 0.1),
        smest.InvalidInputError,
    )


def test_run_step_beyond_the_log(slam):
    unchanged(
        slam,
        lambda: slam.run(np.zeros((2, 2)), 0.1, [2], [0], [1.0], 0.0, 0.1, 0.1),
        smest.InvalidInputError,
    )


def test_run_both_eps_and_generators(slam):
    unchanged(
        slam,
        lambda: slam.run(
            np.zeros((1, 2)), 0.1, [], [], [], [], [], [], generators=np.zeros((1, 2, 2))
        ),
        smest.InvalidInputError,
    )


def test_run_generators_of_wrong_shape(slam):
    unchanged(
        slam,
        lambda: slam.run(np.zeros((1, 2)), None, [], [], [], [], [], [], generators=np.zeros(4)),
        smest.ShapeError,
    )


def test_run_u_of_wrong_shape(slam):
    unchanged(slam, lambda: slam.run(np.zeros(2), 0.1, [], [], [], [], [], []), smest.ShapeError)


def test_run_inconsistent_step_keeps_previous_state():
    s = Slam(n_landmarks=1)
    s.update([0], [5.0], [0.0], 0.1, 0.01)
    u = np.zeros((3, 2))
    with pytest.raises(smest.EmptySetError) as e:
        s.run(u, 0.01, [0, 1, 2], [0, 0, 0], [5.0, 5.0, 9.0], [0.0, 0.0, 0.0], 0.1, 0.01)
    assert e.value.step == 2 and e.value.measurement == 0
    assert s.steps == 2


def test_odometry_nan_heading():
    with pytest.raises(smest.NonFiniteError):
        smest.world_displacement([0.1, 0.0], 0.01, NAN, 0.1)


def test_odometry_negative_heading_bound():
    with pytest.raises(smest.NegativeBoundError):
        smest.world_displacement([0.1, 0.0], 0.01, 0.0, -0.1)


def test_odometry_negative_dt():
    with pytest.raises(smest.NegativeBoundError):
        smest.velocity_displacement(0.1, 0.0, -1.0, 0.01, 0.01, 0.0, 0.1)


def test_odometry_batch_length_mismatch():
    with pytest.raises(smest.ShapeError):
        smest.world_displacements(np.zeros((3, 2)), 0.01, np.zeros(2), 0.1)


def test_restore_rejects_a_corrupt_state():
    with pytest.raises(smest.SmestError):
        smest._core._restore_slam(
            "box", 0, False, None, True, [0.0, 0.0, -1.0, 0.0], [], [], [], None
        )
