"""Turn-window bounds for :class:`smest.PoseSlam` (``turn_windows``), fitted on MRCLAM ground
truth by ``smest mrclam calibrate`` (this module READS nothing itself: it gets the per-step
turn errors of the calibration robots from :func:`.pose_calibration.calibrate`).

The per-step turn bound must hold at every step, so the filter's heading widens by the sum of
the per-step bounds between corrections. Over a run the errors partly cancel: on MRCLAM-6 the
summed turn error over 256 steps is 0.2-0.4 times the summed per-step bound. A window
``(W, a, b)`` bounds the summed error of any W consecutive steps by ``W a + b |S|`` (S the
run's net commanded turn), fitted like the per-step bounds (for every b on the grid the least
a covering the ``quantile`` share of the runs, the pair with the least mean bound) and then
multiplied by a **safety factor**: the worst ratio, over the calibration robots, of a held-out
robot's run error to the bound fitted on the others (at least 1). The factor is there because
the long runs are few (a 2000-step log has two disjoint 1024-step runs) and one robot's drift
can differ: robot 3's runs of 128-1024 steps exceed the bounds fitted on robots 1, 2, 4, 5 by
up to 1.8x without it (README "MRCLAM without a compass").
"""

from __future__ import annotations

import numpy as np

from .bound_fit import least_mean_cover

__all__ = ["TURN_WINDOW_STEPS", "fit_turn_windows"]

#: Window lengths fitted (steps; about 0.5-1 s each on MRCLAM).
TURN_WINDOW_STEPS = (32, 64, 128, 256, 512, 1024)


def _runs(err: np.ndarray, turn: np.ndarray, w: int) -> tuple[np.ndarray, np.ndarray]:
    """|summed error| and |summed commanded turn| of every run of ``w`` steps of one log."""
    ones = np.ones(w)
    return np.abs(np.convolve(err, ones, "valid")), np.abs(np.convolve(turn, ones, "valid"))


def _fit(runs: list[tuple[np.ndarray, np.ndarray]], q: float) -> tuple[float, float] | None:
    """(A, b) with ``|error| <= A + b |S|`` on the ``q`` share of the runs, least mean bound."""
    runs = [r for r in runs if len(r[0])]
    if not runs:
        return None
    se = np.concatenate([r[0] for r in runs])
    sx = np.concatenate([r[1] for r in runs])
    return least_mean_cover(se, sx, q, float(np.mean(sx)))


def fit_turn_windows(
    err: list[np.ndarray],
    turn: list[np.ndarray],
    quantile: float,
    steps: tuple[int, ...] = TURN_WINDOW_STEPS,
) -> tuple[list[list[float]], list[float]]:
    """Rows ``[W, a, b]`` for :class:`smest.PoseSlam` (``a`` per step, safety included) and
    the safety factor of each, from the per-step turn errors (true minus commanded, one array
    per calibration robot) and commanded turns. Needs 3 robots or more (the safety factor is a
    leave-one-out over them); a window no held-out robot's log covers is not fitted."""
    if len(err) != len(turn):
        raise ValueError("err and turn: one array per robot")
    rows: list[list[float]] = []
    safety: list[float] = []
    if len(err) < 3:
        return rows, safety
    for w in steps:
        runs = [_runs(e, t, w) for e, t in zip(err, turn, strict=True)]
        fit = _fit(runs, quantile)
        if fit is None:
            continue
        worst, tested = 1.0, False
        for h in range(len(runs)):
            inner = _fit([r for i, r in enumerate(runs) if i != h], quantile)
            se, sx = runs[h]
            if inner is None or not len(se):
                continue
            tested = True
            bound = inner[0] + inner[1] * sx
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(bound > 0, se / bound, np.where(se > 0, np.inf, 0.0))
            worst = max(worst, float(np.max(ratio)))
        if not tested or not np.isfinite(worst):
            continue
        rows.append([float(w), fit[0] * worst / w, fit[1] * worst])
        safety.append(worst)
    return rows, safety
