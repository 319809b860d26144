"""The command line: ``python -m smest demo`` and ``smest --help``."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

import smest
from conftest import run_command, run_smest


def smest_script() -> str:
    """The ``smest`` console script of the interpreter running the tests."""
    found = shutil.which("smest", path=str(Path(sys.executable).parent))
    if found is None:
        pytest.fail("the smest console script is not installed next to the interpreter")
    return found


def test_demo_writes_table_and_figure(tmp_path):
    """The main job: SM-SLAM on the E6 scenario, boxes and parallelograms side by side."""
    out = tmp_path / "out"
    r = run_smest("demo", "--steps", "12", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "set-membership SLAM" in r.stdout
    assert "truth inside every set: yes" in r.stdout
    lines = r.stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.strip().startswith("step"))
    assert "robot area" in lines[header] and "lm area" in lines[header]
    rows = []
    for line in lines[header + 2 :]:
        if line.startswith("-"):
            break
        rows.append(line)
    steps = [int(row.split("|")[0]) for row in rows]
    assert steps[0] == 1 and steps[-1] == 12 and steps == sorted(steps)
    assert all(row.rstrip().endswith("yes") for row in rows)
    for shape in ("box", "parallelotope"):
        summary = next(line for line in lines if line.strip().startswith(f"{shape}:"))
        assert "mean robot area" in summary and "us per step" in summary
        assert "final mean landmark area" in summary
    png = out / "demo.png"
    assert png.is_file() and png.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"figure: {png}" in r.stdout


def test_demo_no_plot(tmp_path):
    r = run_smest(
        "demo",
        "--steps",
        "3",
        "--no-plot",
        "--out",
        str(tmp_path / "none"),
    )
    assert r.returncode == 0, r.stderr
    assert "truth inside every set: yes" in r.stdout
    assert not (tmp_path / "none").exists()


def test_demo_rejects_zero_steps(tmp_path):
    r = run_smest("demo", "--steps", "0", "--out", str(tmp_path))
    assert r.returncode != 0
    assert "--steps" in r.stderr


def test_console_script_help():
    r = run_command(smest_script(), "--help")
    assert r.returncode == 0, r.stderr
    assert "usage: smest" in r.stdout
    assert "demo" in r.stdout


def test_help_and_version_via_module():
    r = run_smest("--help")
    assert r.returncode == 0 and "demo" in r.stdout
    r = run_smest("demo", "--help")
    assert r.returncode == 0 and "--steps" in r.stdout
    r = run_smest("--version")
    assert r.returncode == 0 and smest.__version__ in r.stdout


def test_no_command_prints_help_and_fails():
    r = run_smest()
    assert r.returncode == 2
    assert "usage: smest" in r.stdout


def test_unknown_command_fails():
    r = run_smest("frobnicate")
    assert r.returncode == 2
    assert "invalid choice" in r.stderr


def test_reproduce_help_lists_every_experiment():
    """The titles reach the help as written (a "%" in a title is not a format directive)."""
    r = run_smest("reproduce", "--help")
    assert r.returncode == 0, r.stderr
    text = " ".join(r.stdout.split())
    assert "20% relative bound" in text and "'prog'" not in text
    assert all(f"E{k} (" in text for k in range(1, 10))
