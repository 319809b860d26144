"""What the single-robot and the team runs share: the odometry integration, the simulated
compass, the world-frame displacement sets and the argument checks of ``smest mrclam``."""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from smest import world_displacements
from smest.datasets import mrclam as loader

#: The commands take effect this many seconds after their time stamps (0.2-0.3 s in the data).
DELAY = 0.25


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


def integrate_commands(
    odo: np.ndarray, t0: float, t1: float, delay: float = DELAY
) -> tuple[np.ndarray, float]:
    """Body-frame displacement (forward, left) and turn from ``t0`` to ``t1`` of the
    piecewise-constant commands ``odo`` (t, v, omega) taking effect ``delay`` s late (exact
    unicycle arcs)."""
    t = odo[:, 0] + delay
    inner = t[(t > t0) & (t < t1)]
    edges = np.concatenate([[t0], inner, [t1]])
    idx = np.searchsorted(t, edges[:-1], side="right") - 1
    ok = idx >= 0
    j = np.clip(idx, 0, None)
    v = np.where(ok, odo[j, 1], 0.0)
    w = np.where(ok, odo[j, 2], 0.0)
    dt = np.diff(edges)
    th = np.concatenate([[0.0], np.cumsum(w * dt)])[:-1]
    half = w * dt / 2
    chord = v * dt * np.sinc(half / np.pi)
    d = np.array([np.sum(chord * np.cos(th + half)), np.sum(chord * np.sin(th + half))])
    return d, float(np.sum(w * dt))


def step_times(meas_t: np.ndarray, max_gap: float = 1.0) -> np.ndarray:
    """SLAM step times: every distinct measurement time, plus steps every ``max_gap`` s in
    longer gaps (so that the path is tracked between sightings)."""
    ts = np.unique(meas_t)
    out = [ts[:1]]
    for a, b in zip(ts[:-1], ts[1:], strict=True):
        if b - a > max_gap:
            out.append(np.arange(a + max_gap, b - 1e-9, max_gap))
        out.append(np.array([b]))
    return np.concatenate(out)


def body_displacements(odo: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(K, 2) body-frame displacements of the commands over each step ``times[k-1]..times[k]``
    (row 0, the start, is zero)."""
    body = np.zeros((len(times), 2))
    for k in range(1, len(times)):
        body[k], _ = integrate_commands(odo, times[k - 1], times[k], DELAY)
    return body


def compass_readings(heading: np.ndarray, compass: float, rng: np.random.Generator) -> np.ndarray:
    """The SIMULATED compass: the true ``heading`` plus noise uniform within ``±compass`` (shrunk
    by 1e-9 of the bound so that rounding never pushes the truth across it)."""
    noise = rng.uniform(-1.0, 1.0, size=len(heading))
    return heading + noise * compass * (1 - 1e-9)


def world_steps(
    body: np.ndarray, eps_body: np.ndarray, heading: np.ndarray, compass: float
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame displacement sets (centres (K, 2), generators (K, 2, 2)) of the body-frame
    steps ``body ± eps_body`` turned by the compass reading at each step's start (step 0, the
    start, has no motion)."""
    eps_body = eps_body.copy()
    eps_body[0] = 0.0
    start_heading = np.concatenate([heading[:1], heading[:-1]])
    return world_displacements(body, eps_body, start_heading, compass)


def check_arguments(args: argparse.Namespace) -> None:
    """The checks both modes of ``smest mrclam`` make (SystemExit naming the argument)."""
    if args.steps is not None and args.steps < 1:
        raise SystemExit("smest mrclam: --steps must be at least 1")
    if not 0.5 <= args.quantile <= 1.0 or not 0.5 <= args.odo_quantile <= 1.0:
        raise SystemExit("smest mrclam: quantiles must be in [0.5, 1]")


@contextmanager
def exit_on(prefix: str, *errors: type[Exception], name: bool = False) -> Iterator[None]:
    """Turn the ``errors`` raised inside into ``SystemExit("PREFIX: message")`` (with ``name``:
    ``"PREFIX: ClassName: message"``)."""
    try:
        yield
    except errors as e:
        why = f"{type(e).__name__}: {e}" if name else str(e)
        raise SystemExit(f"{prefix}: {why}") from None


def load_dataset(path: Path) -> loader.Dataset:
    """The data set in ``path`` (read in place), or SystemExit saying why not."""
    with exit_on("smest mrclam", FileNotFoundError, ValueError):
        ds = loader.load(path)
    return ds


def print_table(
    columns: Sequence[tuple[str, str, str]], rows: Sequence[tuple[str, Mapping[str, Any]]]
) -> None:
    """Print ``label | cell | ...`` under a header, each column right-aligned to its widest
    entry. ``columns``: (header, key, format) with format a format spec, or ``"%"`` for a share
    printed as a percentage with one decimal; ``rows``: (label, report)."""
    cells = [
        [f"{100 * r[k]:.1f} %" if spec == "%" else format(r[k], spec) for _, k, spec in columns]
        for _, r in rows
    ]
    names = [c[0] for c in columns]
    widths = [max(len(n), *(len(c[i]) for c in cells)) for i, n in enumerate(names)]
    for label, vals in [("", names), *zip((label for label, _ in rows), cells, strict=True)]:
        padded = (v.rjust(w) for v, w in zip(vals, widths, strict=True))
        print(f"  {label:>10} | " + " | ".join(padded))


def write_report(path: Path | None, report: dict[str, Any], indent: int) -> None:
    """Write the JSON report (when ``--json`` was given) and say where."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=indent) + "\n")
    print(f"report: {path}")


def save_figure(fig: Any, out: Path, name: str) -> None:
    """Write a matplotlib figure as ``out/name``, close it and say where."""
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"figure: {path}")
