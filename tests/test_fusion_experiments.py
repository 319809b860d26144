"""Tiny runs of E7 and E8 through the CLI: the JSON contract (keys kept stable)."""

from __future__ import annotations

import math
from pathlib import Path

from conftest import run_reproduce


def reproduce(name: str, tmp_path) -> tuple[dict, Path]:
    out = tmp_path / name
    return run_reproduce(name, out), out


def test_e7_json_contract(tmp_path):
    data, out = reproduce("E7", tmp_path)
    assert set(data) == {
        "reduction_vs_average_pct",
        "reduction_vs_best_pct",
        "truth_inside_share",
        "center_error_mean_m",
        "center_error_max_m",
        "meta",
    }
    for key in ("reduction_vs_average_pct", "reduction_vs_best_pct"):
        table = data[key]
        assert sorted(table, key=int) == [str(n) for n in range(2, 7)]
        for row in table.values():
            assert sorted(row, key=int) == [str(m) for m in range(6)]
            assert all(0.0 < v < 100.0 for v in row.values())
    assert data["truth_inside_share"] == 1.0
    # Errors of the center estimate (SPEC 8): finite, non-negative, mean <= max, and well
    # inside the 20 m area.
    for n, row in data["center_error_mean_m"].items():
        assert sorted(row, key=int) == [str(m) for m in range(6)]
        for m, mean in row.items():
            worst = data["center_error_max_m"][n][m]
            assert math.isfinite(mean) and math.isfinite(worst)
            assert 0.0 <= mean <= worst < 20.0
    assert "center_error_mean_m" in (out / "E7_reduction.csv").read_text()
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
    # Errors of the center estimate (SPEC 8): per step and overall, finite, mean <= max.
    for key in ("team_robot", "team_landmark", "alone_robot", "alone_landmark"):
        curve = data[f"{key}_center_error_m"]
        assert len(curve) == 36 and all(math.isfinite(v) and v >= 0.0 for v in curve)
        stats = data["center_error"][key]
        assert math.isfinite(stats["mean"]) and math.isfinite(stats["max"])
        assert 0.0 <= stats["mean"] <= stats["max"] < 100.0
    assert "team_robot_center_error_m" in (out / "E8_uncertainty.csv").read_text()
    assert (out / "E8_uncertainty.csv").exists() and (out / "E8_uncertainty.png").exists()
