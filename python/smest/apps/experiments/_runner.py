"""The experiment runner: registry, context (seeding, progress, process pool) and outputs."""

from __future__ import annotations

import csv
import importlib
import json
import math
import os
import pkgutil
import platform
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")
R = TypeVar("R")


@dataclass
class Result:
    """What an experiment returns.

    ``summary`` becomes ``E<k>.json`` (plus a ``meta`` entry the runner adds); ``tables`` maps a
    name to rows (dicts with the same keys), each written as ``<name>.csv``; ``figures`` lists the
    PNG files the experiment wrote through :meth:`Context.save_figure`; ``lines`` are printed.
    """

    summary: dict[str, Any]
    tables: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)


Run = Callable[["Context"], Result]


@dataclass(frozen=True)
class Spec:
    """A registered experiment: its name, title, full size (SPEC 8) and runner."""

    name: str
    title: str
    full_runs: int
    run: Run


EXPERIMENTS: dict[str, Spec] = {}


def experiment(name: str, title: str, full_runs: int) -> Callable[[Run], Run]:
    """Register ``run`` as ``smest reproduce <name>``; ``full_runs`` is the SPEC's size."""

    def wrap(run: Run) -> Run:
        EXPERIMENTS[name.upper()] = Spec(name.upper(), title, full_runs, run)
        return run

    return wrap


def load_experiments() -> dict[str, Spec]:
    """Import every ``e<k>`` module of this package (each registers itself)."""
    pkg = importlib.import_module(__package__ or "smest.apps.experiments")
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name[:1] == "e" and info.name[1:].isdigit():
            importlib.import_module(f"{pkg.__name__}.{info.name}")
    return dict(sorted(EXPERIMENTS.items(), key=lambda kv: int(kv[0][1:])))


class Progress:
    """A progress bar on stderr (redrawn at most 10 times a second; silent when ``quiet``)."""

    def __init__(self, total: int, label: str, quiet: bool = False) -> None:
        self.total, self.label, self.quiet = max(1, total), label, quiet
        self.done, self._t0, self._last = 0, time.perf_counter(), 0.0
        self._tty = sys.stderr.isatty()

    def advance(self, n: int = 1) -> None:
        self.done = min(self.total, self.done + n)
        now = time.perf_counter()
        if self.done == self.total or now - self._last >= (0.1 if self._tty else 5.0):
            self._last = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        if self.quiet:
            return
        frac = self.done / self.total
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        elapsed = now - self._t0
        eta = elapsed / frac - elapsed if frac > 0 else math.inf
        text = f"{self.label} [{bar}] {self.done}/{self.total} {elapsed:5.1f}s eta {eta:5.1f}s"
        end = "\n" if self.done == self.total or not self._tty else ""
        print(("\r" if self._tty else "") + text, end=end, file=sys.stderr, flush=True)


@dataclass
class Context:
    """Everything an experiment needs besides its own configuration.

    ``runs`` is the number of configurations / realizations (the SPEC's size unless given);
    ``rng(*keys)`` gives independent seeded generators (same seed and keys -> same draws);
    ``map`` runs a picklable function over items on ``jobs`` processes with the progress bar.
    """

    name: str
    runs: int
    seed: int
    out: Path
    plot: bool = True
    quiet: bool = False
    jobs: int = 1

    def rng(self, *keys: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, *keys])

    def progress(self, total: int, label: str | None = None) -> Progress:
        return Progress(total, label or self.name, self.quiet)

    def map(self, func: Callable[[T], R], items: Sequence[T], label: str | None = None) -> list[R]:
        """``[func(x) for x in items]`` in order, on ``jobs`` worker processes."""
        bar = self.progress(len(items), label)
        if self.jobs <= 1 or len(items) < 2:
            out = []
            for x in items:
                out.append(func(x))
                bar.advance()
            return out
        chunk = max(1, len(items) // (self.jobs * 8))
        with ProcessPoolExecutor(max_workers=self.jobs) as pool:
            results = []
            for r in _tracked(pool.map(func, items, chunksize=chunk), bar):
                results.append(r)
            return results

    def save_figure(self, fig: Any, stem: str) -> Path:
        """Write a matplotlib figure as ``out/<stem>.png`` and close it."""
        import matplotlib.pyplot as plt

        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / f"{stem}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return path


def _tracked(it: Iterable[R], bar: Progress) -> Iterator[R]:
    for r in it:
        bar.advance()
        yield r


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return _jsonable(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    return x


def write_table(path: Path, rows: list[dict[str, Any]]) -> None:
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in rows:
            w.writerow({k: _jsonable(v) for k, v in row.items()})


def run_experiment(
    name: str,
    *,
    runs: int | None = None,
    seed: int = 0,
    out: Path = Path("out"),
    plot: bool = True,
    quiet: bool = False,
    jobs: int | None = None,
) -> tuple[Result, Path]:
    """Run one experiment and write its outputs; returns the result and the JSON path."""
    specs = load_experiments()
    key = name.upper()
    if key not in specs:
        raise KeyError(f"unknown experiment {name!r}; known: {', '.join(specs)}")
    spec = specs[key]
    if runs is not None and runs < 1:
        raise ValueError("runs must be at least 1")
    ctx = Context(
        name=key,
        runs=spec.full_runs if runs is None else runs,
        seed=seed,
        out=Path(out),
        plot=plot,
        quiet=quiet,
        jobs=jobs if jobs is not None else (os.cpu_count() or 1),
    )
    ctx.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    result = spec.run(ctx)
    elapsed = time.perf_counter() - t0
    for table, rows in result.tables.items():
        write_table(ctx.out / f"{table}.csv", rows)
    meta = {
        "experiment": key,
        "title": spec.title,
        "runs": ctx.runs,
        "seed": seed,
        "elapsed_s": elapsed,
        "jobs": ctx.jobs,
        "machine": f"{platform.machine()} {platform.processor() or platform.system()}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}",
        "tables": [f"{t}.csv" for t in result.tables],
        "figures": [p.name for p in result.figures],
    }
    path = ctx.out / f"{key}.json"
    path.write_text(json.dumps(_jsonable({**result.summary, "meta": meta}), indent=2) + "\n")
    return result, path
