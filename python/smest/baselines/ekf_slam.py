"""EKF-SLAM on the inputs of :class:`smest.Slam` (compass mode), for side-by-side comparison.

State ``[p, l_1, ..., l_m]`` (robot position and landmark positions, world frame = the robot's
start), joint Gaussian. The bounded errors of the set-membership inputs are turned into
covariances as if they were uniform within their bounds (variance ``eps^2 / 3``; a uniform
displacement in the parallelogram ``P(G, c)`` has covariance ``G G^T / 3``). A landmark is
initialised at its first sighting from the inverse measurement (linearised). Measurements are
processed one at a time (the sequential EKF), each a rank-2 update ``P <- P - K (P H^T)^T`` of
the n x n covariance (n = 2 + 2 m): O(n^2) per measurement, so a step costs O(k n^2) for k
measurements. The Jacobian touches only the robot and one landmark, so ``P H^T`` is read from
four columns (O(n)); the rank-2 updates are *delayed* (a blocked, "lazy" update): the factors
``K`` and ``P H^T`` are stacked and the columns a later measurement needs are corrected from
them (O(n b) for b pending updates), and every ``block`` measurements (and at the end of each
scan; for ``n >= EkfSlam.LAZY_MIN_N``) they are applied at once as one matrix product
``P -= U V^T`` (BLAS-3). The results are those of the dense update, up to rounding; only the
memory traffic drops (one pass over P per block instead of two per measurement). Optional
Mahalanobis gating rejects a measurement whose innovation exceeds a chi-square threshold (the
EKF's "outliers").

Consistency is scored the usual way: the truth inside the ``prob`` confidence ellipse, i.e.
``(x - x_hat)^T P^-1 (x - x_hat) <= chi2_2(prob) = -2 ln(1 - prob)``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

__all__ = ["EkfSlam", "chi2_2dof"]


def chi2_2dof(prob: float) -> float:
    """The ``prob`` quantile of the chi-square law with 2 degrees of freedom."""
    if not 0.0 < prob < 1.0:
        raise ValueError("prob must be in (0, 1)")
    return -2.0 * math.log1p(-prob)


def _wrap(a: np.ndarray | float) -> Any:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class EkfSlam:
    """EKF-SLAM with a compass (position-only robot state).

    The delayed updates are used from ``LAZY_MIN_N`` state entries on (below, the direct
    rank-2 update is cheaper than the bookkeeping and multi-threaded BLAS start-up).

    Parameters: ``n_landmarks`` (fixed map size), ``start`` (the robot start, default the origin
    with zero covariance, as the SLAM frame), ``gate`` (None, or the probability of the chi-square
    gate, e.g. 0.999: a measurement whose normalised innovation exceeds it is skipped and
    counted in :attr:`outliers`).
    """

    LAZY_MIN_N = 400

    def __init__(
        self,
        n_landmarks: int,
        start: np.ndarray | None = None,
        start_cov: np.ndarray | None = None,
        gate: float | None = None,
        *,
        block: int = 64,
    ) -> None:
        if n_landmarks < 0:
            raise ValueError("n_landmarks must be non-negative")
        if block < 1:
            raise ValueError("block must be at least 1")
        self.m = int(n_landmarks)
        n = 2 + 2 * self.m
        # Delayed rank-2 updates: P_current = P - U[:, :c] V[:, :c]^T.
        self._block = int(block)
        self._u = np.empty((n, 2 * self._block))
        self._v = np.empty((n, 2 * self._block))
        self._c = 0
        self.x = np.zeros(n)
        self.P = np.zeros((n, n))
        if start is not None:
            self.x[:2] = np.asarray(start, dtype=float)
        if start_cov is not None:
            self.P[:2, :2] = np.asarray(start_cov, dtype=float)
        self.bounded = np.zeros(self.m, dtype=bool)
        self.gate = None if gate is None else chi2_2dof(gate)
        self.outliers: list[tuple[int, int, int]] = []  # (step, measurement index, landmark)
        self.steps = 0

    # ------------------------------------------------------------------ model

    def predict(self, u: np.ndarray, cov: np.ndarray) -> None:
        """p <- p + u with displacement covariance ``cov`` (2 x 2)."""
        self.x[:2] += np.asarray(u, dtype=float)
        self.P[:2, :2] += np.asarray(cov, dtype=float)
        self.steps += 1

    def predict_box(self, u: np.ndarray, eps_u: np.ndarray | float) -> None:
        """The inputs of ``Slam.predict``: ``|w_i| <= eps_u_i`` as uniform noise."""
        e = np.broadcast_to(np.asarray(eps_u, dtype=float), (2,))
        self.predict(u, np.diag(e**2 / 3.0))

    def predict_set(self, center: np.ndarray, generators: np.ndarray) -> None:
        """A displacement uniform in the parallelogram P(G, c): covariance G G^T / 3."""
        g = np.asarray(generators, dtype=float)
        self.predict(center, g @ g.T / 3.0)

    def update(
        self,
        ids: np.ndarray,
        ranges: np.ndarray,
        bearings: np.ndarray,
        eps_range: np.ndarray | float,
        eps_bearing: np.ndarray | float,
    ) -> int:
        """Range and absolute bearing of landmarks ``ids`` (as ``Slam.update``). Returns the
        number of measurements rejected by the gate."""
        ids = np.asarray(ids, dtype=int).reshape(-1)
        k = ids.shape[0]
        r = np.broadcast_to(np.asarray(ranges, dtype=float), (k,))
        b = np.broadcast_to(np.asarray(bearings, dtype=float), (k,))
        er = np.broadcast_to(np.asarray(eps_range, dtype=float), (k,))
        eb = np.broadcast_to(np.asarray(eps_bearing, dtype=float), (k,))
        if np.any((ids < 0) | (ids >= self.m)):
            raise ValueError("ids out of range")
        rejected = 0
        for j in range(k):
            R = np.diag([er[j] ** 2 / 3.0 + 1e-12, eb[j] ** 2 / 3.0 + 1e-12])
            i = int(ids[j])
            if not self.bounded[i]:
                self._initialise(i, r[j], b[j], R)
            elif not self._correct(i, r[j], b[j], R):
                rejected += 1
                self.outliers.append((self.steps, j, i))
        if k:
            self._flush()
            # Re-symmetrise once per scan (rounding of the rank-2 updates), in place.
            self.P += self.P.T
            self.P *= 0.5
        return rejected

    def _flush(self) -> None:
        """Apply the pending rank-2 updates: P -= U V^T (one BLAS-3 product)."""
        c = self._c
        if c:
            self.P -= self._u[:, :c] @ self._v[:, :c].T
            self._c = 0

    def _columns(self, idx: np.ndarray) -> np.ndarray:
        """The current columns ``idx`` of P (the pending updates applied): O(n c)."""
        cols = self.P[:, idx]
        c = self._c
        if c:
            cols -= self._u[:, :c] @ self._v[idx, :c].T
        return cols

    def _initialise(self, i: int, r: float, b: float, R: np.ndarray) -> None:
        self._flush()
        li = slice(2 + 2 * i, 4 + 2 * i)
        c, s = math.cos(b), math.sin(b)
        self.x[li] = self.x[:2] + r * np.array([c, s])
        Jz = np.array([[c, -r * s], [s, r * c]])
        # l = p + g(z): cov(l) = P_pp + Jz R Jz^T, cov(l, x) = P_px.
        self.P[li, :] = self.P[:2, :]
        self.P[:, li] = self.P[:, :2]
        self.P[li, li] = self.P[:2, :2] + Jz @ R @ Jz.T
        self.bounded[i] = True

    def _correct(self, i: int, r: float, b: float, R: np.ndarray) -> bool:
        li = 2 + 2 * i
        idx = np.array([0, 1, li, li + 1])
        q = self.x[li : li + 2] - self.x[:2]
        d2 = float(q @ q)
        d = math.sqrt(d2)
        if d < 1e-9:
            return True  # the landmark on the robot: no information on the direction
        z_hat = np.array([d, math.atan2(q[1], q[0])])
        Hl = np.array([[q[0] / d, q[1] / d], [-q[1] / d2, q[0] / d2]])
        H = np.hstack([-Hl, Hl])  # columns for p, l_i
        PHt = self._columns(idx) @ H.T  # n x 2: P H^T from the four columns H touches
        S = H @ PHt[idx] + R
        nu = np.array([r - z_hat[0], float(_wrap(b - z_hat[1]))])
        Sinv = np.linalg.inv(S)
        if self.gate is not None and float(nu @ Sinv @ nu) > self.gate:
            return False
        K = PHt @ Sinv
        self.x += K @ nu
        self._downdate(K, PHt)
        return True

    def _downdate(self, K: np.ndarray, PHt: np.ndarray) -> None:
        """P <- P - K PHt^T: directly below ``LAZY_MIN_N`` state entries, else delayed (the
        factors are stored and applied by :meth:`_flush`)."""
        if self.P.shape[0] < self.LAZY_MIN_N:
            self.P -= K @ PHt.T  # small P: the direct update is cheaper than the bookkeeping
            return
        c = self._c
        self._u[:, c : c + 2] = K
        self._v[:, c : c + 2] = PHt
        self._c = c + 2
        if self._c == self._u.shape[1]:
            self._flush()

    # ------------------------------------------------------------------ readout

    @property
    def robot_mean(self) -> np.ndarray:
        return self.x[:2].copy()

    @property
    def robot_cov(self) -> np.ndarray:
        return self.P[:2, :2].copy()

    def landmark_mean(self, i: int) -> np.ndarray:
        return self.x[2 + 2 * i : 4 + 2 * i].copy()

    def landmark_cov(self, i: int) -> np.ndarray:
        return self.P[2 + 2 * i : 4 + 2 * i, 2 + 2 * i : 4 + 2 * i].copy()

    @staticmethod
    def inside(mean: np.ndarray, cov: np.ndarray, truth: np.ndarray, prob: float = 0.99) -> bool:
        """Whether ``truth`` is inside the ``prob`` confidence ellipse of N(mean, cov)."""
        e = np.asarray(truth, dtype=float) - mean
        try:
            return bool(e @ np.linalg.solve(cov, e) <= chi2_2dof(prob))
        except np.linalg.LinAlgError:
            return bool(np.allclose(e, 0.0))

    @staticmethod
    def ellipse_area(cov: np.ndarray, prob: float = 0.99) -> float:
        """Area of the ``prob`` confidence ellipse: pi chi2 sqrt(det cov)."""
        return float(math.pi * chi2_2dof(prob) * math.sqrt(max(np.linalg.det(cov), 0.0)))

    def robot_inside(self, truth: np.ndarray, prob: float = 0.99) -> bool:
        return self.inside(self.x[:2], self.P[:2, :2], truth, prob)

    def landmark_inside(self, i: int, truth: np.ndarray, prob: float = 0.99) -> bool:
        return self.inside(self.landmark_mean(i), self.landmark_cov(i), truth, prob)

    def run(
        self,
        u: np.ndarray,
        covs: np.ndarray,
        steps: np.ndarray,
        ids: np.ndarray,
        ranges: np.ndarray,
        bearings: np.ndarray,
        eps_range: np.ndarray,
        eps_bearing: np.ndarray,
    ) -> dict[str, np.ndarray]:
        """A whole log (the layout of ``Slam.run``; ``covs`` (K, 2, 2) displacement
        covariances). Returns per-step "center" (K, 2), "cov" (K, 2, 2), "seconds" (K,)."""
        k_steps = u.shape[0]
        steps = np.asarray(steps, dtype=int)
        n = steps.shape[0]
        er = np.broadcast_to(np.asarray(eps_range, dtype=float), (n,))
        eb = np.broadcast_to(np.asarray(eps_bearing, dtype=float), (n,))
        bounds = np.searchsorted(steps, np.arange(k_steps + 1))
        center = np.empty((k_steps, 2))
        cov = np.empty((k_steps, 2, 2))
        secs = np.empty(k_steps)
        for k in range(k_steps):
            t0 = time.perf_counter()
            self.predict(u[k], covs[k])
            sl = slice(bounds[k], bounds[k + 1])
            self.update(ids[sl], ranges[sl], bearings[sl], er[sl], eb[sl])
            secs[k] = time.perf_counter() - t0
            center[k] = self.x[:2]
            cov[k] = self.P[:2, :2]
        return {"center": center, "cov": cov, "seconds": secs}
