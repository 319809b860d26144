"""SE(2) EKF-SLAM (heading in the state, no compass): the baseline of ``smest mrclam score``.

State ``[x, y, theta, l_1, ..., l_m]`` in the robot's start frame (start pose known exactly: zero
covariance), joint Gaussian. It takes the inputs of :class:`smest.PoseSlam`: per step the
body-frame odometry (forward, lateral, turn) with bounds, then range and robot-frame bearing
measurements with bounds. Bounds become variances as if the errors were uniform within them
(``eps^2 / 3``).

- Predict: ``p <- p + R(theta) (f, l)``, ``theta <- theta + w``; ``P <- F P F^T + G Q G^T`` with
  the Jacobians of that map (only the 3 x 3 robot block and the robot rows/columns change).
- Update: sequential, one measurement at a time; ``h = (|l - p|, atan2(l - p) - theta)``, the
  bearing innovation wrapped to (-pi, pi]. A landmark is initialised at its first sighting from
  the inverse measurement, linearised (its covariance from the robot's and the measurement's).
- Gate: a measurement whose normalised innovation exceeds the chi-square (2 dof) ``gate``
  quantile is skipped and counted in :attr:`outliers`.

Cost O(n^2) per measurement and per prediction (n = 3 + 2 m). Scoring: position inside the
``prob`` ellipse ``(x - x_hat)^T P^-1 (x - x_hat) <= chi2_2(prob)``; heading inside
``|wrap(theta - theta_hat)| <= z(prob) sigma`` (normal two-sided quantile).
"""

from __future__ import annotations

import math
from statistics import NormalDist
from typing import Any

import numpy as np

from .ekf_slam import chi2_2dof

__all__ = ["EkfSe2Slam", "normal_quantile"]


def normal_quantile(prob: float) -> float:
    """z with P(|N(0,1)| <= z) = prob."""
    return NormalDist().inv_cdf(0.5 + prob / 2)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class EkfSe2Slam:
    """EKF-SLAM with the heading as a state. ``n_landmarks`` fixes the map size; ``gate`` is
    None or the chi-square probability of the innovation gate (e.g. 0.999)."""

    def __init__(self, n_landmarks: int, gate: float | None = 0.999) -> None:
        if n_landmarks < 0:
            raise ValueError("n_landmarks must be >= 0")
        n = 3 + 2 * n_landmarks
        self.x = np.zeros(n)
        self.P = np.zeros((n, n))
        self.bounded = np.zeros(n_landmarks, dtype=bool)
        self.gate = None if gate is None else chi2_2dof(gate)
        self.outliers: list[tuple[int, int]] = []
        self.step_count = 0

    def predict(self, motion: np.ndarray, eps: np.ndarray) -> None:
        """Body-frame ``motion`` (forward, lateral, turn) with bounds ``eps`` (uniform errors)."""
        f, lat, w = (float(v) for v in motion)
        th = self.x[2]
        c, s = math.cos(th), math.sin(th)
        self.x[0] += c * f - s * lat
        self.x[1] += s * f + c * lat
        self.x[2] += w
        F = np.eye(3)
        F[0, 2] = -s * f - c * lat
        F[1, 2] = c * f - s * lat
        G = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        Q = np.diag(np.asarray(eps, dtype=np.float64) ** 2 / 3.0)
        P = self.P
        P[:3, :] = F @ P[:3, :]
        P[:, :3] = P[:, :3] @ F.T
        P[:3, :3] += G @ Q @ G.T
        self.step_count += 1

    def update(self, i: int, r: float, b: float, eps_r: float, eps_b: float) -> bool:
        """One measurement of landmark ``i``: range ``r``, robot-frame bearing ``b``. False when
        gated out."""
        R = np.diag([eps_r**2 / 3.0, eps_b**2 / 3.0])
        j = 3 + 2 * i
        if not self.bounded[i]:
            self._initialise(i, r, b, R)
            return True
        x = self.x
        dx, dy = x[j] - x[0], x[j + 1] - x[1]
        q = dx * dx + dy * dy
        if q < 1e-12:
            return False
        d = math.sqrt(q)
        innov = np.array([r - d, _wrap(b - (math.atan2(dy, dx) - x[2]))])
        # H is non-zero on the robot (3 columns) and landmark i (2 columns) only.
        Hr = np.array([[-dx / d, -dy / d, 0.0], [dy / q, -dx / q, -1.0]])
        Hl = np.array([[dx / d, dy / d], [-dy / q, dx / q]])
        PHt = self.P[:, :3] @ Hr.T + self.P[:, j : j + 2] @ Hl.T
        S = Hr @ PHt[:3] + Hl @ PHt[j : j + 2] + R
        Sinv = np.linalg.inv(S)
        if self.gate is not None and float(innov @ Sinv @ innov) > self.gate:
            self.outliers.append((self.step_count, i))
            return False
        K = PHt @ Sinv
        self.x += K @ innov
        self.P -= K @ PHt.T
        self.P = 0.5 * (self.P + self.P.T)
        return True

    def _initialise(self, i: int, r: float, b: float, R: np.ndarray) -> None:
        x, P = self.x, self.P
        j = 3 + 2 * i
        a = x[2] + b
        c, s = math.cos(a), math.sin(a)
        x[j], x[j + 1] = x[0] + r * c, x[1] + r * s
        Gr = np.array([[1.0, 0.0, -r * s], [0.0, 1.0, r * c]])
        Gz = np.array([[c, -r * s], [s, r * c]])
        P[j : j + 2, :] = Gr @ P[:3, :]
        P[:, j : j + 2] = P[j : j + 2, :].T
        P[j : j + 2, j : j + 2] = Gr @ P[:3, :3] @ Gr.T + Gz @ R @ Gz.T
        self.bounded[i] = True

    def run(
        self,
        motion: np.ndarray,
        eps_motion: np.ndarray,
        step: np.ndarray,
        ids: np.ndarray,
        ranges: np.ndarray,
        bearings: np.ndarray,
        eps_range: np.ndarray,
        eps_bearing: np.ndarray,
    ) -> dict[str, Any]:
        """K steps (predict with row k, then the measurements of step k; row 0 of a log from
        the start pose is zero). Returns ``mean`` (K, 3), ``cov`` (K, 2, 2) of the position,
        ``heading_var`` (K,)."""
        k_steps = motion.shape[0]
        mean = np.zeros((k_steps, 3))
        cov = np.zeros((k_steps, 2, 2))
        hvar = np.zeros(k_steps)
        order = np.argsort(step, kind="stable")
        bounds = np.searchsorted(step[order], np.arange(k_steps + 1))
        for k in range(k_steps):
            self.predict(motion[k], eps_motion[k])
            for n in order[bounds[k] : bounds[k + 1]]:
                self.update(int(ids[n]), ranges[n], bearings[n], eps_range[n], eps_bearing[n])
            mean[k] = self.x[:3]
            cov[k] = self.P[:2, :2]
            hvar[k] = self.P[2, 2]
        return {"mean": mean, "cov": cov, "heading_var": hvar}

    def landmark_mean(self, i: int) -> np.ndarray:
        return self.x[3 + 2 * i : 5 + 2 * i].copy()

    def landmark_cov(self, i: int) -> np.ndarray:
        j = 3 + 2 * i
        return self.P[j : j + 2, j : j + 2].copy()

    @staticmethod
    def inside(mean: np.ndarray, cov: np.ndarray, truth: np.ndarray, prob: float = 0.99) -> bool:
        """Truth inside the ``prob`` confidence ellipse of (mean, cov)."""
        e = np.asarray(truth) - np.asarray(mean)
        try:
            m = float(e @ np.linalg.solve(cov, e))
        except np.linalg.LinAlgError:
            return bool(np.allclose(e, 0.0))
        return m <= chi2_2dof(prob)

    @staticmethod
    def ellipse_area(cov: np.ndarray, prob: float = 0.99) -> float:
        """Area of the ``prob`` confidence ellipse: pi chi2_2(prob) sqrt(det cov)."""
        return math.pi * chi2_2dof(prob) * math.sqrt(max(float(np.linalg.det(cov)), 0.0))
