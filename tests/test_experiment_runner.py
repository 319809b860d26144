"""The experiment runner behind ``smest reproduce``: registry, seeding, outputs, errors."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from smest.apps.experiments import EXPERIMENTS, Context, Result, experiment, run_experiment
from smest.apps.experiments._runner import Progress, _jsonable


def _square(x: int) -> int:
    return x * x


@experiment("E990", "runner self-test", full_runs=7)
def _selftest(ctx: Context) -> Result:
    draws = ctx.rng(1).uniform(size=ctx.runs)
    squares = ctx.map(_square, list(range(ctx.runs)))
    rows = [
        {"k": k, "draw": float(d), "square": s}
        for k, (d, s) in enumerate(zip(draws, squares, strict=True))
    ]
    return Result(
        summary={"mean_draw": float(np.mean(draws)), "squares": squares, "inf": math.inf},
        tables={"E990_rows": rows},
        lines=["self-test done"],
    )


def test_outputs_and_meta(tmp_path):
    result, path = run_experiment("e990", seed=3, out=tmp_path, quiet=True, jobs=1)
    data = json.loads(path.read_text())
    assert path.name == "E990.json"
    assert data["squares"] == [k * k for k in range(7)]
    assert data["inf"] == "inf"
    assert data["meta"]["runs"] == 7 and data["meta"]["seed"] == 3
    with (tmp_path / "E990_rows.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["square"]) for r in rows] == data["squares"]
    assert result.lines == ["self-test done"]


def test_seeded_and_sized(tmp_path):
    a, _ = run_experiment("E990", runs=4, seed=5, out=tmp_path / "a", quiet=True, jobs=1)
    b, _ = run_experiment("E990", runs=4, seed=5, out=tmp_path / "b", quiet=True, jobs=2)
    c, _ = run_experiment("E990", runs=4, seed=6, out=tmp_path / "c", quiet=True, jobs=1)
    assert a.summary == b.summary
    assert a.summary["mean_draw"] != c.summary["mean_draw"]
    assert len(a.summary["squares"]) == 4


def test_bad_requests(tmp_path):
    with pytest.raises(KeyError, match="unknown experiment"):
        run_experiment("E0", out=tmp_path)
    with pytest.raises(ValueError, match="at least 1"):
        run_experiment("E990", runs=0, out=tmp_path)
    assert "E990" in EXPERIMENTS


def test_jsonable_and_progress(capsys):
    assert _jsonable({1: np.float64(2.5), "a": np.arange(2), "n": math.nan}) == {
        "1": 2.5,
        "a": [0, 1],
        "n": None,
    }
    bar = Progress(3, "x")
    for _ in range(3):
        bar.advance()
    assert "3/3" in capsys.readouterr().err
    quiet = Progress(2, "y", quiet=True)
    quiet.advance(5)
    assert quiet.done == 2 and capsys.readouterr().err == ""
