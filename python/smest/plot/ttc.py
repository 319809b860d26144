"""Plots of time-to-contact runs (E9): bounds vs time, parallelotope volume, Kalman comparison.

Each function takes run dicts as produced by :func:`smest.apps.experiments.e9.run_one` (keys
``t``, ``tau_true``, ``tau_min``, ``tau_nominal``, ``tau_max``, ``volumes``,
``invalidated_at_step``, ``kalman``) and returns a matplotlib figure (imported lazily, Agg backend).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _arr(values: Sequence[Any], cap: float) -> np.ndarray:
    """Floats with None -> NaN (not drawn) and infinities clipped to ``cap`` (drawn at the top)."""
    out = np.array([np.nan if v is None else float(v) for v in values], dtype=float)
    return np.clip(out, -cap, cap)


def draw_tau_run(ax: Any, run: dict[str, Any], cap: float = 30.0) -> None:
    """Set-membership bounds (band), nominal estimate and true tau of one run on ``ax``."""
    t = np.asarray(run["t"], dtype=float)
    lo, hi = _arr(run["tau_min"], cap), _arr(run["tau_max"], cap)
    ax.fill_between(t, lo, hi, color="tab:blue", alpha=0.25, label="guaranteed bounds")
    ax.plot(t, _arr(run["tau_nominal"], cap), color="tab:blue", label="nominal (centre)")
    ax.plot(t, run["tau_true"], "k--", label="true tau")
    k = run.get("invalidated_at_step")
    if k is not None:
        ax.axvline(t[k], color="tab:red", lw=1.0, label=f"set empty (frame {k})")
    ax.set_ylim(0.0, cap)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tau (s)")
    ax.set_title(f"tau_hat0 = {run['tau_guess']} s")


def bounds_figure(runs: Sequence[dict[str, Any]], title: str) -> Any:
    """One panel per run (typically the three guesses)."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 3.6), squeeze=False)
    for ax, run in zip(axes[0], runs, strict=True):
        draw_tau_run(ax, run)
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def volume_figure(runs: Sequence[dict[str, Any]]) -> Any:
    """Parallelotope volume vs time (log scale), one line per run."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for run in runs:
        v = np.array(run["volumes"], dtype=float)
        v[v <= 0] = np.nan
        ax.semilogy(
            run["t"], v, label=f"{run['approach']}, {run['input']}, tau_hat0={run['tau_guess']}"
        )
    ax.set_xlabel("t (s)")
    ax.set_ylabel("parallelotope volume")
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


def kalman_figure(run: dict[str, Any], title: str, cap: float = 30.0) -> Any:
    """Kalman bounds (each matching and level) against the set-membership bounds of one run."""
    plt = _plt()
    names = list(run["kalman"])
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 3.4), squeeze=False)
    t = np.asarray(run["t"], dtype=float)
    for ax, name in zip(axes[0], names, strict=True):
        kv = run["kalman"][name]
        ax.fill_between(
            t,
            _arr(run["tau_min"], cap),
            _arr(run["tau_max"], cap),
            color="tab:blue",
            alpha=0.2,
            label="set-membership",
        )
        ax.plot(t, _arr(kv["tau_min"], cap), color="tab:orange", label="Kalman bounds")
        ax.plot(t, _arr(kv["tau_max"], cap), color="tab:orange")
        ax.plot(t, _arr(kv["tau_nominal"], cap), color="tab:orange", ls=":")
        ax.plot(t, run["tau_true"], "k--", label="true tau")
        ax.set_ylim(0.0, cap)
        ax.set_title(name.replace("_", " "))
        ax.set_xlabel("t (s)")
    axes[0][0].set_ylabel("tau (s)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
