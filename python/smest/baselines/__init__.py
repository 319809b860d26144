"""Stochastic baselines to compare the guaranteed estimators with (numpy)."""

from .ekf_se2 import EkfSe2Slam
from .ekf_slam import EkfSlam, chi2_2dof

__all__ = ["EkfSlam", "EkfSe2Slam", "chi2_2dof"]
