"""The delayed (blocked) rank-2 updates of EkfSlam give the dense sequential EKF's results."""

from __future__ import annotations

import numpy as np
import pytest

from smest.baselines import EkfSlam
from smest.slam import e6_scenario


class DenseEkf(EkfSlam):
    """The former dense formulation, kept as the reference: P <- P - K (P H^T)^T in full after
    every measurement (O(n^2) memory traffic per measurement), P H^T from P itself."""

    def _columns(self, idx: np.ndarray) -> np.ndarray:
        return self.P[:, idx]

    def _downdate(self, K: np.ndarray, PHt: np.ndarray) -> None:
        self.P -= K @ PHt.T


def _scan_world(m: int, seed: int):
    rng = np.random.default_rng(seed)
    lms = rng.uniform(-20, 20, size=(m, 2))
    return rng, lms


@pytest.fixture(autouse=True)
def _always_lazy(monkeypatch):
    """Exercise the delayed updates at every size (they start at LAZY_MIN_N by default)."""
    monkeypatch.setattr(EkfSlam, "LAZY_MIN_N", 0)


@pytest.mark.parametrize("m", [1, 3, 12])
@pytest.mark.parametrize("block", [1, 2, 5, 64])
@pytest.mark.parametrize("gate", [None, 0.99])
def test_blocked_update_matches_dense(m, block, gate):
    rng, lms = _scan_world(m, 7 * m + block)
    fast = EkfSlam(m, gate=gate, block=block)
    ref = DenseEkf(m, gate=gate)
    p = np.zeros(2)
    for step in range(15):
        u = rng.uniform(-1, 1, 2)
        p = p + u + rng.uniform(-0.05, 0.05, 2)
        for e in (fast, ref):
            e.predict_box(u, 0.05)
        # every landmark, some twice, in a shuffled order; one gross outlier now and then
        ids = np.concatenate([rng.permutation(m), rng.integers(0, m, size=m // 2)])
        q = lms[ids] - p
        d = np.hypot(q[:, 0], q[:, 1])
        er = 0.02 + 0.001 * d**2
        r = d + rng.uniform(-1, 1, d.shape) * er
        b = np.arctan2(q[:, 1], q[:, 0]) + rng.uniform(-0.03, 0.03, d.shape)
        if step % 5 == 4:
            r[0] += 50.0
        n_fast = fast.update(ids, r, b, er, 0.03)
        n_ref = ref.update(ids, r, b, er, 0.03)
        assert n_fast == n_ref
        np.testing.assert_allclose(fast.x, ref.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(fast.P, ref.P, rtol=1e-8, atol=1e-10)
    assert fast.outliers == ref.outliers


def test_blocked_run_matches_dense_on_e6():
    sc = e6_scenario(np.random.default_rng(3))
    covs = np.array([np.diag(e**2 / 3) for e in sc.eps_u])
    args = (sc.u, covs, sc.steps, sc.ids, sc.ranges, sc.bearings, sc.eps_range, sc.eps_bearing)
    fast = EkfSlam(10, block=4).run(*args)
    ref = DenseEkf(10).run(*args)
    np.testing.assert_allclose(fast["center"], ref["center"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast["cov"], ref["cov"], rtol=1e-8, atol=1e-12)


def test_direct_update_below_the_threshold_matches_too(monkeypatch):
    monkeypatch.setattr(EkfSlam, "LAZY_MIN_N", 10**9)
    test_blocked_run_matches_dense_on_e6()


def test_bad_block():
    with pytest.raises(ValueError):
        EkfSlam(3, block=0)
