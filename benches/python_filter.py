"""Python-level benchmark of one LinearSetFilter step (n = 12, 12 noise columns, 12 scalar
measurements): one Python call per step (`step`) versus per step inside one batched `run`
(one set object per step) and `run_arrays` (centres and generators as two arrays); and the
zonotope shape (order 3) at n = 6 with 4 dense strips and at n = 12 with 12.

Usage: python benches/python_filter.py [--steps N] [--repeats R]
Reports the median over repeats, in microseconds per step. Not part of the test gate.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

import smest


def system(n: int = 12, seed: int = 0):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    a = 0.98 * q
    b = rng.normal(size=(n, 2))
    g = np.eye(n)
    c = np.eye(n)  # full state measured: keeps the box filter bounded too
    eps_w = np.full(n, 0.02)
    eps_v = np.full(n, 0.1)
    return a, b, g, c, eps_w, eps_v


def simulate(a, b, g, c, eps_w, eps_v, steps: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    n = a.shape[0]
    x = np.zeros(n)
    us = rng.uniform(-1, 1, size=(steps, b.shape[1]))
    ys = np.empty((steps, c.shape[0]))
    for k in range(steps):
        x = a @ x + b @ us[k] + g @ rng.uniform(-eps_w, eps_w)
        ys[k] = c @ x + rng.uniform(-eps_v, eps_v)
    return us, ys


def bench(shape: str, steps: int, repeats: int) -> tuple[float, float, float]:
    a, b, g, c, eps_w, eps_v = system()
    us, ys = simulate(a, b, g, c, eps_w, eps_v, steps)
    prior = smest.Box(-np.ones(12), np.ones(12))
    per_call, batched, arrays = [], [], []
    for _ in range(repeats):
        f = smest.LinearSetFilter(a, b, g, c, eps_w, eps_v, prior, shape=shape)
        t0 = time.perf_counter()
        for k in range(steps):
            f.step(us[k], ys[k])
        per_call.append((time.perf_counter() - t0) / steps * 1e6)
        f = smest.LinearSetFilter(a, b, g, c, eps_w, eps_v, prior, shape=shape)
        t0 = time.perf_counter()
        f.run(us, ys)
        batched.append((time.perf_counter() - t0) / steps * 1e6)
        f = smest.LinearSetFilter(a, b, g, c, eps_w, eps_v, prior, shape=shape)
        t0 = time.perf_counter()
        f.run_arrays(us, ys)
        arrays.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(per_call), statistics.median(batched), statistics.median(arrays)


def bench_zonotope(n: int, m: int, steps: int, repeats: int) -> tuple[float, float]:
    """Zonotope filter (default order 3), n states, m dense strips: per call and run_arrays."""
    rng = np.random.default_rng(7)
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    a, b, g = 0.98 * q, rng.normal(size=(n, 2)), np.eye(n)
    c = np.linalg.qr(rng.normal(size=(n, n)))[0][:m]
    eps_w, eps_v = np.full(n, 0.02), np.full(m, 0.1)
    us, ys = simulate(a, b, g, c, eps_w, eps_v, steps)
    prior = smest.Box(-np.ones(n), np.ones(n))
    per_call, arrays = [], []
    for _ in range(repeats):
        f = smest.LinearSetFilter(a, b, g, c, eps_w, eps_v, prior, shape="zonotope")
        t0 = time.perf_counter()
        for k in range(steps):
            f.step(us[k], ys[k])
        per_call.append((time.perf_counter() - t0) / steps * 1e6)
        f = smest.LinearSetFilter(a, b, g, c, eps_w, eps_v, prior, shape="zonotope")
        t0 = time.perf_counter()
        f.run_arrays(us, ys)
        arrays.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(per_call), statistics.median(arrays)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=7)
    args = p.parse_args()
    machine = platform.processor() or platform.machine()
    print(f"machine: {machine}, Python {platform.python_version()}")
    print("n = 12, q = 12 noise columns, m = 12 measurements; median us per step")
    print(f"{'shape':<14} {'one call per step':>18} {'batched run':>12} {'run_arrays':>11}")
    for shape in ("box", "parallelotope"):
        call, run, arr = bench(shape, args.steps, args.repeats)
        print(f"{shape:<14} {call:>18.2f} {run:>12.2f} {arr:>11.2f}")
    print("zonotope (order 3), dense C; median us per step")
    for n, m in ((6, 4), (12, 12)):
        call, arr = bench_zonotope(n, m, args.steps, args.repeats)
        print(f"n = {n:<2} m = {m:<2}     {call:>18.2f} {'':>12} {arr:>11.2f}")


if __name__ == "__main__":
    main()
