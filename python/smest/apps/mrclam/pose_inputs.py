"""The MRCLAM inputs of the heading-state SLAM, read *without* ground truth.

Shared by ``smest mrclam calibrate`` (which fits bounds to them), ``estimate`` (which runs the
filter on them) and ``score`` (which runs the EKF baseline on them), so all three see exactly
the same steps, odometry and measurements.

- :func:`smest.datasets.mrclam.read_inputs` (the reader) opens only ``Barcodes.dat``,
  ``RobotN_Odometry.dat`` and ``RobotN_Measurement.dat``: never a ``*Groundtruth*`` file.
- :class:`CommandPath` integrates the commanded (v, omega) exactly as piecewise-constant
  unicycle arcs, delayed by the calibrated command delay.
- :func:`step_grid` makes the SLAM steps: measurement times closer than ``merge`` seconds form
  one step (at the group's first time), and gaps longer than ``max_step`` are filled with steps
  every ``max_step`` s so the path is tracked between sightings.
- :func:`build_steps` turns those into per-step body-frame odometry (forward, lateral, turn from
  the pose at the step's start) and the measurements of each step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smest.datasets.mrclam import Inputs

__all__ = ["CommandPath", "Steps", "step_grid", "build_steps"]


class CommandPath:
    """The commanded motion as an exact piecewise-constant unicycle path.

    Command j (v_j, omega_j) acts from ``t_j + delay`` to the next command's time + delay (no
    motion before the first). :meth:`pose` gives the integrated pose (x, y, theta) at any times
    in the integration frame; vectorised, O(log n) per time."""

    def __init__(self, odometry: np.ndarray, delay: float) -> None:
        t = odometry[:, 0] + delay
        v, w = odometry[:, 1], odometry[:, 2]
        dt = np.diff(t)
        th = np.concatenate([[0.0], np.cumsum(w[:-1] * dt)])
        dx, dy = self._arc(v[:-1], w[:-1], th[:-1], dt)
        self.t, self.v, self.w, self.th = t, v, w, th
        self.x = np.concatenate([[0.0], np.cumsum(dx)])
        self.y = np.concatenate([[0.0], np.cumsum(dy)])

    @staticmethod
    def _arc(v, w, th, tau):
        half = w * tau / 2
        chord = v * tau * np.sinc(half / np.pi)
        return chord * np.cos(th + half), chord * np.sin(th + half)

    def pose(self, times: np.ndarray) -> np.ndarray:
        times = np.asarray(times, dtype=np.float64)
        j = np.searchsorted(self.t, times, side="right") - 1
        before = j < 0
        j = np.clip(j, 0, None)
        tau = np.where(before, 0.0, times - self.t[j])
        v = np.where(before, 0.0, self.v[j])
        w = np.where(before, 0.0, self.w[j])
        dx, dy = self._arc(v, w, self.th[j], tau)
        out = np.stack([self.x[j] + dx, self.y[j] + dy, self.th[j] + w * tau], axis=-1)
        out[before] = [self.x[0], self.y[0], self.th[0]]
        return out

    def steps(self, times: np.ndarray) -> np.ndarray:
        """Body-frame motion (forward, lateral, turn) from ``times[k-1]`` to ``times[k]``, in the
        frame of the commanded pose at ``times[k-1]``; row 0 is zero (the start). (K, 3)."""
        p = self.pose(times)
        out = np.zeros((len(times), 3))
        d = p[1:, :2] - p[:-1, :2]
        c, s = np.cos(p[:-1, 2]), np.sin(p[:-1, 2])
        out[1:, 0] = c * d[:, 0] + s * d[:, 1]
        out[1:, 1] = -s * d[:, 0] + c * d[:, 1]
        out[1:, 2] = p[1:, 2] - p[:-1, 2]
        return out


def step_grid(meas_t: np.ndarray, merge: float, max_step: float) -> tuple[np.ndarray, np.ndarray]:
    """SLAM step times and the step of each measurement (``meas_t`` sorted). Measurement times
    within ``merge`` s of a group's first time join that group (one step at the group's first
    time); gaps longer than ``max_step`` get extra steps every ``max_step`` s."""
    if meas_t.shape[0] == 0:
        raise ValueError("no landmark measurement")
    if merge < 0 or max_step <= 0:
        raise ValueError("merge >= 0 and max_step > 0 expected")
    starts = [float(meas_t[0])]
    group = np.zeros(meas_t.shape[0], dtype=np.int64)
    for i in range(1, meas_t.shape[0]):
        if meas_t[i] - starts[-1] > merge:
            starts.append(float(meas_t[i]))
        group[i] = len(starts) - 1
    ts = np.array(starts)
    out = [ts[:1]]
    index = np.zeros(len(ts), dtype=np.int64)
    n = 1
    for g in range(1, len(ts)):
        a, b = ts[g - 1], ts[g]
        if b - a > max_step:
            fill = np.arange(a + max_step, b - 1e-9, max_step)
            fill = fill[b - fill > 1e-3]
            out.append(fill)
            n += len(fill)
        out.append(ts[g : g + 1])
        index[g] = n
        n += 1
    return np.concatenate(out), index[group]


@dataclass
class Steps:
    """Per-step inputs: ``times`` (K,); ``motion`` (K, 3) forward, lateral, turn (row 0 zero);
    measurement rows ``step`` (N,), ``subject`` (N,), ``range`` (N,), ``bearing`` (N,)."""

    times: np.ndarray
    motion: np.ndarray
    step: np.ndarray
    subject: np.ndarray
    range: np.ndarray
    bearing: np.ndarray


def build_steps(
    inputs: Inputs, delay: float, merge: float, max_step: float, steps: int | None = None
) -> Steps:
    """The steps of a robot's log (module documentation); only the first ``steps`` if given."""
    m = inputs.measurements
    times, step = step_grid(m[:, 0], merge, max_step)
    if steps is not None:
        times = times[: max(1, steps)]
        keep = step < len(times)
        m, step = m[keep], step[keep]
    motion = CommandPath(inputs.odometry, delay).steps(times)
    return Steps(times, motion, step, m[:, 1].astype(np.int64), m[:, 2].copy(), m[:, 3].copy())
