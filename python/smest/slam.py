"""Set-membership SLAM (SPEC 5) and its simulated scenario (SPEC 8, E6).

:class:`Slam` (from the compiled core) keeps one guaranteed planar set for the robot and one
per landmark, boxes (Table 4.1) or parallelograms (Table 4.2). :func:`world_displacement` and
friends turn body-frame odometry and a compass interval into world-frame displacement sets.
Without a compass: :class:`PoseSlam` (one robot, the heading as a state) and
:class:`TeamPoseSlam` (a team in robot 0's start frame, no known starts).

:func:`e6_scenario` simulates the E6 world: a robot driving three rough circles (about 100 m)
in a 20 m square with 10 random landmarks, a SLAM step every metre, every landmark seen at
every step, compass and odometry; bearing bound ``eps_theta``, range bound
``eps_d = kappa_d d^2`` (the filter receives the range interval computed from the *measured*
range, never the true distance); odometry that over-reads (per axis, the error lies in
``[0, eps_w]`` along the motion, ``eps_w = rho |u|``). :func:`run_scenario` runs a filter on it
and scores it.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._core import (
    Parallelotope,
    PoseSlam,
    Slam,
    TeamPoseSlam,
    velocity_displacement,
    world_displacement,
    world_displacements,
)
from .fusion import quadratic_range_interval

__all__ = [
    "Slam",
    "PoseSlam",
    "TeamPoseSlam",
    "world_displacement",
    "world_displacements",
    "velocity_displacement",
    "SlamScenario",
    "e6_scenario",
    "run_scenario",
    "ScenarioRun",
]


@dataclass
class SlamScenario:
    """A simulated SLAM log in the SLAM frame (the robot's start is the origin, SPEC 5.3).

    ``u[k] ± eps_u[k]`` is the filter's displacement at step k (the odometry reading corrected
    for its one-sided error: the interval of the true move); measurement j belongs to step
    ``steps[j]``. ``path`` has K + 1 rows (``path[0] = 0``); ``landmarks`` is (m, 2).
    """

    landmarks: np.ndarray
    path: np.ndarray
    u: np.ndarray
    eps_u: np.ndarray
    steps: np.ndarray
    ids: np.ndarray
    ranges: np.ndarray
    bearings: np.ndarray
    eps_range: np.ndarray
    eps_bearing: np.ndarray
    params: dict[str, float] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return int(self.u.shape[0])

    def run_arguments(self) -> tuple[np.ndarray, ...]:
        """The whole log in the order of ``Slam.run``: u, eps_u, steps, ids, ranges, bearings,
        eps_range, eps_bearing."""
        return (
            self.u,
            self.eps_u,
            self.steps,
            self.ids,
            self.ranges,
            self.bearings,
            self.eps_range,
            self.eps_bearing,
        )

    def scan(self, k: int) -> tuple[np.ndarray, ...]:
        """Measurements of step k: ids, ranges, bearings, eps_range, eps_bearing."""
        sel = self.steps == k
        return (
            self.ids[sel],
            self.ranges[sel],
            self.bearings[sel],
            self.eps_range[sel],
            self.eps_bearing[sel],
        )


def _uniform_within(rng: np.random.Generator, eps: np.ndarray) -> np.ndarray:
    """Noise uniform in [-eps, eps] (i.u.d., SPEC 8), shrunk by 1e-9 of the bound so that the
    rounding of the simulation never pushes the float truth across it."""
    return rng.uniform(-1.0, 1.0, size=np.shape(eps)) * np.asarray(eps) * (1.0 - 1e-9)


def e6_scenario(
    rng: np.random.Generator,
    *,
    m: int = 10,
    rho: float = 0.05,
    eps_theta: float = np.deg2rad(3.0),
    kappa_d: float = 0.002,
    laps: float = 3.0,
    length: float = 100.0,
    side: float = 20.0,
    step: float = 1.0,
    roughness: float = 0.15,
) -> SlamScenario:
    """The E6 world (SPEC 8): ``laps`` rough circles of total ``length`` metres centred in a
    square of side ``side`` with ``m`` landmarks drawn uniformly in it, a SLAM step every
    ``step`` metres, all landmarks seen at every step. Seeded by ``rng``."""
    if m < 0 or length <= 0 or step <= 0 or laps <= 0 or side <= 0:
        raise ValueError("e6_scenario: m >= 0 and positive length, step, laps, side expected")
    radius = length / (2 * np.pi * laps)
    n = max(1, int(round(length / step)))
    angles = np.linspace(0.0, 2 * np.pi * laps, n + 1)
    wobble = 1.0 + roughness * np.sin(angles * rng.uniform(0.5, 1.5) + rng.uniform(0, 2 * np.pi))
    wobble += rng.uniform(-roughness / 3, roughness / 3, size=n + 1)
    world = np.column_stack([np.cos(angles), np.sin(angles)]) * (radius * wobble)[:, None]
    world[0] = [radius * wobble[0], 0.0]
    start = world[0].copy()
    lm_world = rng.uniform(-side / 2, side / 2, size=(m, 2))
    landmarks = lm_world - start
    # Odometry: the reading over-reads the true move u_true by w_i in [0, rho |u_true|] along
    # the motion (SPEC 8); the filter's interval for the true move is [read - rho |read|, read]
    # per axis (|read| >= |u_true|), i.e. centre read - sign * rho |read| / 2.
    path = np.empty((n + 1, 2))
    path[0] = 0.0
    u = np.empty((n, 2))
    eps_u = np.empty((n, 2))
    for k in range(n):
        u_true = world[k + 1] - world[k]
        path[k + 1] = path[k] + u_true
        sign = np.where(u_true >= 0, 1.0, -1.0)
        w = sign * rng.uniform(0.0, 1.0, size=2) * rho * np.linalg.norm(u_true) * (1 - 1e-9)
        read = u_true + w
        bound = rho * np.linalg.norm(read)
        u[k] = read - sign * bound / 2
        eps_u[k] = bound / 2 * (1 + 1e-12) + 1e-12
    # Measurements: every landmark at every step.
    steps = np.repeat(np.arange(n), m)
    ids = np.tile(np.arange(m), n)
    q = landmarks[ids] - path[steps + 1]
    d = np.hypot(q[:, 0], q[:, 1])
    # The sensor's error bound kappa_d d^2 depends on the true distance d, which the filter does
    # not know: it gets the guaranteed interval of d computed from the measured range alone
    # (quadratic_range_interval, as E7 and E8). Measurements beyond the interval's reach
    # (4 kappa_d D >= 1: no finite bound) are dropped.
    measured = d + _uniform_within(rng, kappa_d * d**2)
    reach = 4.0 * kappa_d * measured < 1.0
    steps, ids, q, measured = steps[reach], ids[reach], q[reach], measured[reach]
    ranges, eps_range = quadratic_range_interval(measured, kappa_d)
    eps_bearing = np.full(ranges.shape, float(eps_theta))
    bearings = np.arctan2(q[:, 1], q[:, 0]) + _uniform_within(rng, eps_bearing)
    return SlamScenario(
        landmarks=landmarks,
        path=path,
        u=u,
        eps_u=eps_u,
        steps=steps,
        ids=ids,
        ranges=ranges,
        bearings=bearings,
        eps_range=eps_range,
        eps_bearing=eps_bearing,
        params={
            "m": m,
            "rho": rho,
            "eps_theta_deg": float(np.rad2deg(eps_theta)),
            "kappa_d": kappa_d,
            "length_m": length,
            "laps": laps,
            "side_m": side,
        },
    )


@dataclass
class ScenarioRun:
    """Scores of one filter on one scenario (per step k = 1..K unless said otherwise)."""

    shape: str
    robot_area: np.ndarray
    robot_error: np.ndarray
    robot_inside: np.ndarray
    landmark_area: np.ndarray  # mean area of the bounded landmarks after each step
    landmark_error: np.ndarray  # mean centre error of the bounded landmarks after each step
    landmarks_inside: bool  # every bounded landmark set contains its landmark, at every step
    us_per_step: float
    slam: Any
    trace: dict[str, np.ndarray]

    @property
    def all_inside(self) -> bool:
        return bool(self.robot_inside.all()) and self.landmarks_inside


def _inside(center: np.ndarray, gens: np.ndarray, x: np.ndarray) -> bool:
    return bool(Parallelotope(center, gens).contains(x))


def _landmark_scores(lm: Mapping[str, np.ndarray], truth: np.ndarray) -> tuple[float, float, bool]:
    """Mean area and mean centre error of the bounded landmark sets of ``lm`` (NaN when none is
    bounded), and whether every one of them holds its true landmark (a row of ``truth``)."""
    b = lm["bounded"]
    if not b.any():
        return np.nan, np.nan, True
    area = float(np.mean(lm["area"][b]))
    error = float(np.mean(np.hypot(*(lm["center"][b] - truth[b]).T)))
    inside = all(_inside(lm["center"][i], lm["generators"][i], truth[i]) for i in np.flatnonzero(b))
    return area, error, inside


def run_scenario(
    sc: SlamScenario,
    shape: str,
    *,
    per_step: bool = True,
    robust: bool = False,
    method: str = "tight",
    contract: bool = False,
) -> ScenarioRun:
    """Run ``Slam(shape, method=method, contract=contract)`` on ``sc`` (``method="table-4.2"``:
    the source's Table 4.2 taken literally, parallelotopes only; ``contract``: the exact
    contraction after each intersection). With ``per_step`` the landmark sets are scored
    after every step (one Python call per step); otherwise the log goes through one batched
    ``run`` and the landmarks are scored at the end only (their arrays then hold the final value
    only)."""
    m = sc.landmarks.shape[0]
    slam = Slam(shape=shape, n_landmarks=m, robust=robust, method=method, contract=contract)
    k_steps = sc.n_steps
    t0 = time.perf_counter()
    trace = slam.run(*sc.run_arguments())
    us = (time.perf_counter() - t0) / max(1, k_steps) * 1e6
    truth = sc.path[1:]
    err = np.hypot(*(trace["center"] - truth).T)
    inside = np.array(
        [_inside(trace["center"][k], trace["generators"][k], truth[k]) for k in range(k_steps)]
    )
    if per_step:
        slam_ps = Slam(shape=shape, n_landmarks=m, robust=robust, method=method, contract=contract)
        lm_area = np.empty(k_steps)
        lm_err = np.empty(k_steps)
        lm_in = True
        for k in range(k_steps):
            slam_ps.predict(sc.u[k], sc.eps_u[k])
            slam_ps.update(*sc.scan(k))
            lm_area[k], lm_err[k], inside_k = _landmark_scores(slam_ps.landmarks, sc.landmarks)
            lm_in &= inside_k
    else:
        lm = slam.landmarks
        area, error, lm_in = _landmark_scores(lm, sc.landmarks)
        lm_area = np.array([area])
        lm_err = np.array([error if lm["bounded"].any() else 0.0])
    return ScenarioRun(
        shape=shape,
        robot_area=np.asarray(trace["area"]),
        robot_error=err,
        robot_inside=inside,
        landmark_area=lm_area,
        landmark_error=lm_err,
        landmarks_inside=bool(lm_in),
        us_per_step=us,
        slam=slam,
        trace=trace,
    )
