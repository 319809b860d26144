"""Tiny runs of the localization experiments E1-E5 through the CLI; the JSON keys are a contract."""

from __future__ import annotations

import pytest

from conftest import run_reproduce

E4_QUANTITIES = {
    "position_error_m",
    "box_area_m2",
    "heading_error_deg",
    "heading_width_deg",
    "truth_inside_share",
}


def reproduce(name: str, out, runs: int = 2) -> dict:
    data = run_reproduce(name, out, runs)
    assert data["meta"]["runs"] == runs
    for fig in data["meta"]["figures"]:
        assert (out / fig).stat().st_size > 0
    return data


def test_e1(tmp_path):
    d = reproduce("E1", tmp_path)
    for m in ("5", "10"):
        assert set(d[m]) == {f"{0.5 * k:.1f}" for k in range(1, 11)}
        for row in d[m].values():
            for meth in ("box", "parallelotope", "exact_outer"):
                assert row[meth]["truth_inside_share"] == 1.0
                assert row[meth]["area_m2"] >= 0 and row[meth]["position_error_m"] >= 0
            # The proven members span a box inside the outer bound and the box estimate.
            inner = row["exact_inner"]["area_m2"]
            assert inner <= row["exact_outer"]["area_m2"] and inner <= row["box"]["area_m2"]
            assert row["box"]["exact_area_ratio_lower"] <= (
                row["box"]["exact_area_ratio_upper"] or float("inf")
            )


def test_e2(tmp_path):
    d = reproduce("E2", tmp_path)
    for placement in ("center", "corner"):
        for shape in ("box", "parallelotope"):
            assert {"position_error_m", "area_m2"} <= set(d[placement][shape])
            assert d[placement][shape]["truth_inside_share"] == 1.0


def test_e3(tmp_path):
    d = reproduce("E3", tmp_path)
    for scen in ("abs5", "rel8"):
        for shape in ("box", "parallelotope"):
            assert len(d[scen][shape]["area_m2"]) == 17
            assert d[scen][shape]["truth_inside_share"] == 1.0


def test_e4(tmp_path):
    d = reproduce("E4", tmp_path)
    for m in ("5", "10"):
        assert set(d[m]) == {"0.5", "1.0", "1.5", "2.0", "2.5"}
        for row in d[m].values():
            assert set(row) == E4_QUANTITIES
            assert row["truth_inside_share"] == 1.0
        for modes in d["refinement"][m].values():
            # Refinement never enlarges; the LP is at least as tight as the sequential wedges.
            assert modes["sequential"]["box_area_m2"] <= modes["none"]["box_area_m2"] * (1 + 1e-12)
            assert (
                modes["lp"]["box_area_m2"] <= modes["sequential"]["box_area_m2"] * (1 + 1e-4) + 1e-9
            )


def test_e5(tmp_path):
    d = reproduce("E5", tmp_path)
    assert len(d["box_area_m2"]) == 31 and d["truth_inside_share"] == 1.0
    assert d["heading_width_deg"][-1] < 360


def _untimed(x):
    if isinstance(x, dict):
        return {k: _untimed(v) for k, v in x.items() if k != "time_us"}
    return x


@pytest.mark.parametrize("name", ["E1", "E4"])
def test_reproducible(tmp_path, name):
    a = reproduce(name, tmp_path / "a", runs=1)
    b = reproduce(name, tmp_path / "b", runs=1)
    assert _untimed(a["5"]) == _untimed(b["5"])
