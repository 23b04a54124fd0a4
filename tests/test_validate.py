"""The validation report on a short case: outputs, pairs, and an error budget checked against runs made here."""

import numpy as np
import pytest

import trackride as tr

from trackride.apps.report.validate import Case, validate
from trackride.terrain.profile import half_sine_bump

pytest.importorskip("exudyn")


def test_validate_short_case(tmp_path):
    case = Case("bump", half_sine_bump(0.08, 1.0, at_m=3.0, length_m=40.0), 20.0, 1.25, budget=True)
    res = validate(tmp_path, cases=[case])
    assert (tmp_path / "validation.md").exists() and (tmp_path / "budget.csv").exists()
    assert list(tmp_path.glob("spectrum_bump.png"))
    assert {r["model"] for r in res["models"]} == {"state-space", "exact", "multibody", "state-space best"}
    # The budget rows telescope by construction (each is the difference of two runs' differences to the
    # multibody run), so their sum says nothing. Instead, rows are recomputed here from runs made
    # independently of validate(), with the options each row claims, and plain NumPy RMS and peak.
    budget = {r["step"]: r for r in res["budget"]}

    def run(model, **options):
        return tr.simulate(tr.load_station("representative-mbt"), case.terrain, speed_kmh=case.speed_kmh,
                           duration_s=case.duration_s, start_m=case.start_m, model=model, **options)["bounce_acceleration_mps2"]

    def rms(a):
        return float(np.sqrt(np.mean(a**2)))

    def peak(a):
        return float(np.max(np.abs(a)))

    mb, ss = run("multibody"), run("state-space")
    ex_f1, ex_f1_g = run("exact", lever="mechanism"), run("exact", lever="mechanism", gravity=True)
    total = budget["total: state-space (paper) vs multibody"]
    assert total["rms_change_pct_of_multibody"] == pytest.approx(100 * (rms(ss) - rms(mb)) / rms(mb), rel=1e-6, abs=1e-9)
    assert total["peak_change_pct_of_multibody"] == pytest.approx(100 * (peak(ss) - peak(mb)) / peak(mb), rel=1e-6, abs=1e-9)
    gravity = budget["dropped gravity terms"]
    assert (gravity["from"], gravity["to"]) == ("exact, lever f1", "exact, lever f1, gravity")
    assert gravity["rms_change_pct_of_multibody"] == pytest.approx(100 * (rms(ex_f1) - rms(ex_f1_g)) / rms(mb), rel=1e-6, abs=1e-9)
    assert gravity["peak_change_pct_of_multibody"] == pytest.approx(100 * (peak(ex_f1) - peak(ex_f1_g)) / peak(mb), rel=1e-6, abs=1e-9)
    assert gravity["nrms_difference_between_runs"] == pytest.approx(rms(ex_f1 - ex_f1_g) / rms(ex_f1_g), rel=1e-6)
    # a real effect, not a zero row: gravity changes the run
    assert gravity["nrms_difference_between_runs"] > 1e-4
    best = [r for r in res["pairs"] if r["pair"] == "state-space best vs multibody"][0]
    paper = [r for r in res["pairs"] if r["pair"] == "state-space vs multibody"][0]
    assert best["nrms_difference"] < paper["nrms_difference"]
    assert abs(best["rms_difference_pct"]) < 2.0 and abs(best["peak_difference_pct"]) < 3.0
    lumping = [r for r in res["budget"] if r["step"].startswith("outside")]
    assert len(lumping) == 1 and lumping[0]["nrms_difference_between_runs"] > 0
