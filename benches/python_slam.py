"""Python-level benchmarks of SLAM: one ``Slam`` step per Python call (predict + update)
versus per step inside one batched ``Slam.run``, on the E6 scenario (10 landmarks, all seen);
one call per step with m = 1000 landmarks all seen (the scenario of ``benches/slam.rs``); and
the EKF-SLAM baseline (numpy) at m in {10, 100, 1000} landmarks, all seen.

Usage: python benches/python_slam.py [--repeats R]
Reports medians over repeats, in microseconds per step. Not part of the test gate.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from smest import Slam
from smest.baselines import EkfSlam
from smest.slam import e6_scenario


def slam_calls(shape: str, repeats: int) -> tuple[float, float]:
    sc = e6_scenario(np.random.default_rng(0), length=300.0)
    scans = [sc.scan(k) for k in range(sc.n_steps)]
    per_call, batched = [], []
    for _ in range(repeats):
        s = Slam(shape=shape, n_landmarks=10)
        t0 = time.perf_counter()
        for k in range(sc.n_steps):
            s.predict(sc.u[k], sc.eps_u[k])
            s.update(*scans[k])
        per_call.append((time.perf_counter() - t0) / sc.n_steps * 1e6)
        s = Slam(shape=shape, n_landmarks=10)
        t0 = time.perf_counter()
        s.run(
            sc.u, sc.eps_u, sc.steps, sc.ids, sc.ranges, sc.bearings, sc.eps_range, sc.eps_bearing
        )
        batched.append((time.perf_counter() - t0) / sc.n_steps * 1e6)
    return statistics.median(per_call), statistics.median(batched)


def slam_all_seen(shape: str, m: int, repeats: int, steps: int = 200) -> float:
    """One predict + update call per step, every one of m landmarks seen: the robot stays put
    (|w_i| <= 0.05 m) among landmarks within 50 m, range bound 0.01 + 0.001 d^2, bearing bound
    0.02 rad, four pre-generated scans cycled through after a warm-up (as `benches/slam.rs`)."""
    rng = np.random.default_rng(m)
    r = 50.0 * np.sqrt(rng.random(m)) + 0.5
    a = rng.uniform(-np.pi, np.pi, m)
    q = np.c_[r * np.cos(a), r * np.sin(a)] - np.array([0.013, -0.021])
    d = np.hypot(q[:, 0], q[:, 1])
    eps_r = 0.01 + 0.001 * d**2
    scans = [
        (
            np.arange(m),
            d + rng.uniform(-1, 1, m) * eps_r * 0.999,
            np.arctan2(q[:, 1], q[:, 0]) + rng.uniform(-0.02, 0.02, m) * 0.999,
            eps_r,
            0.02,
        )
        for _ in range(4)
    ]
    s = Slam(shape=shape, n_landmarks=m)
    for _ in range(3):
        for z in scans:
            s.predict([0.0, 0.0], 0.05)
            s.update(*z)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(steps):
            s.predict([0.0, 0.0], 0.05)
            s.update(*scans[k % 4])
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(times)


def ekf_step(m: int, repeats: int, steps: int = 5) -> float:
    rng = np.random.default_rng(m)
    lms = rng.uniform(-50, 50, size=(m, 2))
    q = lms - np.array([0.01, -0.02])
    d = np.hypot(q[:, 0], q[:, 1])
    ids = np.arange(m)
    eps_r = 0.01 + 0.001 * d**2
    times = []
    for _ in range(repeats):
        e = EkfSlam(m)
        e.update(ids, d, np.arctan2(q[:, 1], q[:, 0]), eps_r, 0.02)  # initialise every landmark
        t0 = time.perf_counter()
        for _ in range(steps):
            e.predict_box([0.0, 0.0], 0.05)
            r = d + rng.uniform(-1, 1, m) * eps_r * 0.999
            b = np.arctan2(q[:, 1], q[:, 0]) + rng.uniform(-0.02, 0.02, m)
            e.update(ids, r, b, eps_r, 0.02)
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    print(
        f"machine: {platform.machine()} {platform.processor()}, Python {platform.python_version()}"
    )
    for shape in ("box", "parallelotope"):
        one, run = slam_calls(shape, args.repeats)
        print(
            f"Slam {shape:>13}, 10 landmarks: {one:7.1f} us/step one call per step, "
            f"{run:6.1f} us/step batched run"
        )
    for shape in ("box", "parallelotope"):
        one = slam_all_seen(shape, 1000, args.repeats, 200 if shape == "box" else 20)
        print(f"Slam {shape:>13}, 1000 landmarks all seen: {one:9.1f} us/step one call per step")
    for m in (10, 100, 1000):
        reps = args.repeats if m < 1000 else 1
        print(
            f"EkfSlam m = {m:>4} all seen: {ekf_step(m, reps, 5 if m < 1000 else 1):10.1f} us/step"
        )


if __name__ == "__main__":
    main()
