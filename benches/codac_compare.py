"""Static range-bearing localization: smest's exact contraction against Codac's CtcPolar.

Not part of the gate (Codac is not a dependency): ``pip install codac==2.1.2`` into the venv,
then ``python benches/codac_compare.py [--repeats R] [--seeds S]``.

Setup: known heading (0), exact landmarks, range bound 0.1 m, bearing
bound 0.02 rad, a 40 x 40 m prior box; N landmarks uniform in the prior, the truth uniform in
[-15, 15]^2, noise uniform within the bounds. Both tools contract the same box with the same
measurements until a fixed point (Codac: the forward-backward CtcPolar on the offset
`l - p`, then `p = l - offset`, for every landmark, passes until no bound moves by more than
1e-12; smest: `PoseSlam.update` with up to 20 passes). Prints the areas, whether the truth is
inside, and the median times of the contraction alone (set-up excluded).
"""

from __future__ import annotations

import os

# Spinning worker threads (OpenMP, OpenBLAS) left behind by one tool would steal the CPU of
# the other on a small machine: single-threaded, passive waits, for both.
for _var, _value in (
    ("OMP_NUM_THREADS", "1"),
    ("OMP_WAIT_POLICY", "PASSIVE"),
    ("OPENBLAS_NUM_THREADS", "1"),
):
    os.environ.setdefault(_var, _value)

import argparse  # noqa: E402
import gc  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import smest  # noqa: E402


def scenario(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lms = rng.uniform(-20.0, 20.0, size=(n, 2))
    truth = rng.uniform(-15.0, 15.0, size=2)
    q = lms - truth
    ranges = np.hypot(q[:, 0], q[:, 1]) + rng.uniform(-1, 1, n) * 0.1 * 0.999
    bearings = np.arctan2(q[:, 1], q[:, 0]) + rng.uniform(-1, 1, n) * 0.02 * 0.999
    return lms, truth, ranges, bearings


def smest_localize(lms, ranges, bearings, repeats: int) -> tuple[smest.Box, float]:
    n = len(lms)
    filters = []
    for _ in range(repeats):
        s = smest.PoseSlam(
            outliers="strict",
            passes=20,
            start=smest.Box([-20.0, -20.0], [20.0, 20.0]),
            start_heading=(0.0, 0.0),
        )
        for i, lm in enumerate(lms):
            s.set_landmark(i, smest.Box(lm, lm))
        filters.append(s)
    ids = np.arange(n)
    times = []
    gc.disable()
    for s in filters:
        t0 = time.perf_counter()
        s.update(ids, ranges, bearings, 0.1, 0.02)
        times.append(time.perf_counter() - t0)
    gc.enable()
    return filters[0].position, statistics.median(times)


def codac_localize(lms, ranges, bearings, repeats: int):
    from codac import CtcPolar, Interval

    ctc = CtcPolar()
    rho = [Interval(r - 0.1, r + 0.1) for r in ranges]
    theta = [Interval(b - 0.02, b + 0.02) for b in bearings]
    lx = [Interval(float(v)) for v in lms[:, 0]]
    ly = [Interval(float(v)) for v in lms[:, 1]]
    times = []
    result = None
    gc.disable()
    for _ in range(repeats):
        t0 = time.perf_counter()
        px, py = Interval(-20.0, 20.0), Interval(-20.0, 20.0)
        for _pass in range(50):
            before = (px.lb(), px.ub(), py.lb(), py.ub())
            for i in range(len(lms)):
                dx, dy, _, _ = ctc.contract(lx[i] - px, ly[i] - py, rho[i], theta[i])
                px = px & (lx[i] - dx)
                py = py & (ly[i] - dy)
            after = (px.lb(), px.ub(), py.lb(), py.ub())
            if max(abs(a - b) for a, b in zip(before, after, strict=True)) <= 1e-12:
                break
        times.append(time.perf_counter() - t0)
        result = (px, py)
    gc.enable()
    return result, statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    print(
        "N     seed  smest area (m^2)  codac area (m^2)  area ratio  "
        "smest time     codac time    speed-up  truth in (smest/codac)"
    )
    for n in (100, 1000):
        for seed in range(args.seeds):
            lms, truth, ranges, bearings = scenario(n, seed)
            box, ts = smest_localize(lms, ranges, bearings, args.repeats)
            (px, py), tc = codac_localize(lms, ranges, bearings, max(1, args.repeats // 2))
            a_s = float(box.volume)
            a_c = px.diam() * py.diam()
            in_s = bool(box.contains(truth))
            in_c = px.contains(float(truth[0])) and py.contains(float(truth[1]))
            print(
                f"{n:<5} {seed:<5} {a_s:<17.9g} {a_c:<17.9g} {a_s / a_c:<11.6f} "
                f"{ts * 1e6:9.1f} us  {tc * 1e6:11.1f} us  {tc / ts:7.1f}x  {in_s}/{in_c}"
            )


if __name__ == "__main__":
    main()
