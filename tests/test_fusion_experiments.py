"""Tiny runs of E7 and E8 through the CLI: the JSON contract (keys kept stable)."""

from __future__ import annotations

import json
import subprocess
import sys


def reproduce(name: str, tmp_path) -> dict:
    out = tmp_path / name
    cmd = [sys.executable, "-m", "smest", "reproduce", name, "--runs", "2", "--out", str(out)]
    subprocess.run([*cmd, "--quiet", "--jobs", "1"], check=True, capture_output=True)
    return json.loads((out / f"{name}.json").read_text()), out


def test_e7_json_contract(tmp_path):
    data, out = reproduce("E7", tmp_path)
    assert set(data) == {
        "reduction_vs_average_pct",
        "reduction_vs_best_pct",
        "truth_inside_share",
        "meta",
    }
    for key in ("reduction_vs_average_pct", "reduction_vs_best_pct"):
        table = data[key]
        assert sorted(table, key=int) == [str(n) for n in range(2, 7)]
        for row in table.values():
            assert sorted(row, key=int) == [str(m) for m in range(6)]
            assert all(0.0 < v < 100.0 for v in row.values())
    assert data["truth_inside_share"] == 1.0
    assert (out / "E7_reduction.csv").exists() and (out / "E7_tables.png").exists()
    assert (out / "E7_example.png").exists()


def test_e8_json_contract(tmp_path):
    data, out = reproduce("E8", tmp_path)
    assert data["steps"] == list(range(36))
    for key in (
        "team_robot_uncertainty_m2",
        "team_landmark_uncertainty_m2",
        "alone_robot_uncertainty_m2",
    ):
        assert len(data[key]) == 36
    assert len(data["alone_landmark_uncertainty_m2"]) == 4
    assert data["truth_inside_share"] == {"team": 1.0, "alone": 1.0}
    assert data["outliers"] == 0
    assert data["team_landmark_uncertainty_m2"][-1] < min(
        c[-1] for c in data["alone_landmark_uncertainty_m2"]
    )
    assert (out / "E8_uncertainty.csv").exists() and (out / "E8_uncertainty.png").exists()
