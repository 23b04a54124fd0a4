"""The validation report on a short case: outputs, pairs, and an error budget that adds up."""

import pytest

from trackride.report.validate import Case, validate
from trackride.terrain import half_sine_bump

pytest.importorskip("exudyn")


def test_validate_short_case(tmp_path):
    case = Case("bump", half_sine_bump(0.08, 1.0, at_m=3.0, length_m=40.0), 20.0, 2.0, budget=True)
    res = validate(tmp_path, cases=[case])
    assert (tmp_path / "validation.md").exists() and (tmp_path / "budget.csv").exists()
    assert list(tmp_path.glob("spectrum_bump.png"))
    assert {r["model"] for r in res["models"]} == {"state-space", "exact", "multibody", "state-space best"}
    steps = [r for r in res["budget"] if not r["step"].startswith(("total", "outside"))]
    total = [r for r in res["budget"] if r["step"].startswith("total")][0]
    # one simplification at a time: the steps add up to the whole state-space vs multibody difference
    assert sum(r["rms_change_pct_of_multibody"] for r in steps) == pytest.approx(total["rms_change_pct_of_multibody"], abs=1e-9)
    assert sum(r["peak_change_pct_of_multibody"] for r in steps) == pytest.approx(total["peak_change_pct_of_multibody"], abs=1e-9)
    best = [r for r in res["pairs"] if r["pair"] == "state-space best vs multibody"][0]
    paper = [r for r in res["pairs"] if r["pair"] == "state-space vs multibody"][0]
    assert best["nrms_difference"] < paper["nrms_difference"]
    assert abs(best["rms_difference_pct"]) < 2.0 and abs(best["peak_difference_pct"]) < 3.0
    lumping = [r for r in res["budget"] if r["step"].startswith("outside")]
    assert len(lumping) == 1 and lumping[0]["nrms_difference_between_runs"] > 0
