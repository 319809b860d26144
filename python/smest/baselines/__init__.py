"""Stochastic baselines to compare the guaranteed estimators with (numpy)."""

from .ekf_slam import EkfSlam, chi2_2dof

__all__ = ["EkfSlam", "chi2_2dof"]
