"""Runs that state their own numerical error: ``check_convergence`` (issue 24).

A run rerun at a 100 times tighter tolerance writes each summary figure's relative change into its summary
(``numerical_change``) and warns where any exceeds 0.5 %; the library, the batched path, the command line and
the ride-limit search give the same figures.
"""

from __future__ import annotations

import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import trackride as tr
from trackride._jit import HAVE_NUMBA
from trackride.analysis.ride_limit import course_metrics, ride_limit
from trackride.apps.cli import main
from trackride.solvers.simulate import ConvergenceWarning, numerical_change

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed")
DATA = Path(__file__).parent / "data"
sys.path.insert(0, str(Path(__file__).parent))
import symmetric_vehicles as sv  # noqa: E402
RUN = dict(speed_kmh=20.0, duration_s=4.0, start_m=100.0, model="exact")


@needs_numba
def test_a_converged_run_states_a_small_change_and_the_tighter_tolerance(station):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)  # a converged run must not warn
        r = tr.simulate(station, "rms-course-2in", check_convergence=True, **RUN)
    s = r.summary
    assert s["numerical_check"] == {"rtol": pytest.approx(r.inputs["rtol"] / 100)}
    change = s["numerical_change"]
    assert {"rms_acceleration_mps2", "peak_acceleration_mps2", "rms_bounce_m"} <= set(change)
    # the change is the run's figure against an independent tighter run's, recomputed here
    tight = tr.simulate(station, "rms-course-2in", rtol=r.inputs["rtol"] / 100, **RUN).summary
    for key in ("rms_acceleration_mps2", "peak_acceleration_mps2"):
        assert change[key] == pytest.approx((s[key] - tight[key]) / abs(tight[key]), rel=1e-9, abs=1e-15)
    assert s["numerical_change_max"] == max(abs(v) for v in change.values())
    assert s["numerical_change_max"] < 5e-3
    assert not any(k.startswith("static_") for k in change)


@needs_numba
def test_a_loose_run_warns_and_names_its_figures():
    """The symmetric 5 x 2 torsion-bar vehicle with two undamped axles (tests/data): its hopping wheels make the
    run sensitive, so a loose tolerance changes its figures by more than 0.5 %."""
    veh = tr.load_vehicle(DATA / "symmetric-torsion-5x2.toml")
    left, right = sv.course("rms-course-2in", 1.5), sv.course("rms-course-1in", 1.5)
    with pytest.warns(ConvergenceWarning) as caught:
        r = tr.simulate(veh, left, terrain_right=right, speed_kmh=10.0, duration_s=4.0, start_m=125.0, model="exact",
                        contact="unilateral", gravity=True, lever="mechanism", rtol=1e-5, check_convergence=True)
    msg = str([w for w in caught if issubclass(w.category, ConvergenceWarning)][0].message)
    big = [k for k, v in r.summary["numerical_change"].items() if abs(v) > 5e-3]
    assert big and "\n" not in msg and "rtol = 1e-07" in msg
    worst = max(big, key=lambda k: abs(r.summary["numerical_change"][k]))
    assert worst in msg and r.summary["numerical_change_max"] == pytest.approx(abs(r.summary["numerical_change"][worst]))


def test_numerical_change_skips_what_a_tolerance_cannot_change():
    a = {"speed_kmh": 20.0, "rms_acceleration_mps2": 1.01, "static_pitch_deg": 1e-14, "rhs_evaluations": 10,
         "liftoff_count": 3, "min_track_force_n": 0.0, "stations": {"s1": {"liftoff_s": 0.2}}, "tiny": 1e-12,
         "rms_pitch_acceleration_radps2": 0.27, "rms_roll_acceleration_radps2": 2e-9}
    b = {"speed_kmh": 20.0, "rms_acceleration_mps2": 1.00, "static_pitch_deg": 3e-15, "rhs_evaluations": 20,
         "liftoff_count": 4, "min_track_force_n": 0.0, "stations": {"s1": {"liftoff_s": 0.25}}, "tiny": 3e-12,
         "rms_pitch_acceleration_radps2": 0.27, "rms_roll_acceleration_radps2": 8e-9}
    out = numerical_change(a, b)
    # the roll of a run with no roll input is rounding beside its pitch (1e-8 of it): no change to speak of
    assert out == {"rms_acceleration_mps2": pytest.approx(0.01), "min_track_force_n": 0.0,
                   "stations.s1.liftoff_s": pytest.approx(-0.2), "tiny": 0.0,
                   "rms_pitch_acceleration_radps2": 0.0, "rms_roll_acceleration_radps2": 0.0}


@needs_numba
def test_the_batched_path_gives_the_single_runs_figures(station):
    cases = [dict(plant=station, terrain="rms-course-2in", check_convergence=True, **{**RUN, "speed_kmh": v})
             for v in (15.0, 25.0)] + [dict(plant=station, terrain="rms-course-2in", **RUN)]
    many = tr.simulate_many(cases)
    for case, r in zip(cases[:2], many[:2]):
        args = {k: v for k, v in case.items() if k not in ("plant", "terrain")}
        one = tr.simulate(station, "rms-course-2in", **args)
        assert r.summary["numerical_change"] == pytest.approx(one.summary["numerical_change"], rel=1e-9, abs=1e-15)
    assert "numerical_change" not in many[2].summary


@needs_numba
def test_cli_check_convergence_writes_the_change(tmp_path, station):
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["simulate", "--station", "representative-mbt", "--terrain", "rms-course-2in",
                                    "--speed-kmh", "20", "--duration-s", "3", "--start-m", "100",
                                    "--check-convergence", "--out", str(out)])
    assert res.exit_code == 0, res.output
    doc = json.loads((out / "summary.json").read_text())
    assert doc["numerical_change_max"] < 5e-3 and doc["numerical_check"]["rtol"] == pytest.approx(1e-9)
    assert "numerical_change_max" in res.output


def test_bad_check_convergence_value_is_one_line():
    with pytest.raises(tr.ParameterError) as info:
        tr.simulate("representative-mbt", "rms-course-2in", speed_kmh=20, duration_s=1, start_m=100,
                    check_convergence="yes")
    assert "check_convergence" in str(info.value) and "\n" not in str(info.value)


@needs_numba
def test_ride_limit_states_its_speeds_numerical_change(station):
    lim = ride_limit(station, "halfround-8in", speeds_kmh=[5.0, 15.0, 25.0, 35.0], tol_kmh=0.5,
                        check_convergence=True)
    assert lim.shock_status == "crossed"
    n = lim.numerical
    assert set(n) == {"shock_metric_change", "shock_speed_change_kmh", "check_rtol"}
    assert abs(n["shock_metric_change"]) < 5e-3 and math.isfinite(n["shock_speed_change_kmh"])
    assert abs(n["shock_speed_change_kmh"]) < 0.5
    # the metric's change is the traverse rerun at the tighter tolerance, recomputed here
    opts = {k: v for k, v in lim.options.items()}
    base = course_metrics(station, "halfround-8in", lim.shock_speed_kmh, **opts)[1]
    tight = course_metrics(station, "halfround-8in", lim.shock_speed_kmh, rtol=n["check_rtol"],
                                                  **opts)[1]
    assert n["shock_metric_change"] == pytest.approx((base - tight) / tight, rel=1e-6, abs=1e-12)
    assert np.isfinite(base)


@needs_numba
def test_a_sweep_row_carries_its_numerical_change_and_old_case_ids_stay():
    from trackride.apps.sweep import expand, run_cases

    base = {"station": "representative-mbt", "terrain": "rms-course-2in", "speed_kmh": [15.0, 25.0],
            "duration_s": 3.0, "start_m": 100.0}
    plain = expand(dict(base))
    checked = expand({**base, "check_convergence": True})
    # off by default, and then not part of a case's id: journals written before the key keep their ids
    assert [c["case_id"] for c in plain] == [c["case_id"] for c in expand({**base, "check_convergence": False})]
    assert not {c["case_id"] for c in plain} & {c["case_id"] for c in checked}
    rows = run_cases(checked, time_limit_s=None)
    for row, case in zip(rows, checked):
        assert row["status"] == "complete", row["message"]
        one = tr.simulate("representative-mbt", "rms-course-2in", speed_kmh=case["speed_kmh"], duration_s=3.0,
                          start_m=100.0, check_convergence=True)
        assert row["numerical_change_max"] == pytest.approx(one.summary["numerical_change_max"], rel=1e-9)
        assert row["numerical_change_rms_acceleration_mps2"] == pytest.approx(
            one.summary["numerical_change"]["rms_acceleration_mps2"], rel=1e-9, abs=1e-15)
    assert "numerical_change_max" not in run_cases(plain[:1], time_limit_s=None)[0]


def test_a_sweeps_check_convergence_must_be_true_or_false():
    from trackride.apps.sweep import expand, validate_case

    case = expand({"station": "representative-mbt", "terrain": "rms-course-2in", "speed_kmh": 20.0,
                   "duration_s": 3.0, "start_m": 100.0, "check_convergence": "yes"})[0]
    with pytest.raises(tr.ParameterError) as info:
        validate_case(case)
    assert "check_convergence" in str(info.value)


@needs_numba
def test_a_studys_trials_carry_the_numerical_change():
    pytest.importorskip("optuna")
    from trackride.apps.optimize import study_from_mapping
    from trackride.apps.optimize.study import evaluate_design

    table = {
        "name": "check", "station": "representative-mbt", "algorithm": "nsga2", "trials": 1, "workers": 1,
        "parameter": [{"key": "damping_ns_per_m", "low": 1e5, "high": 4e5}],
        "objective": [{"kind": "absorbed-power", "course": "rms-course-2in", "speed_kmh": 20.0},
                      {"kind": "shock-speed", "course": "halfround-8in", "speeds_kmh": [5.0, 15.0, 25.0, 35.0],
                       "tol_kmh": 0.5}],
        "options": {"check_convergence": True}}
    out = evaluate_design(study_from_mapping(table), {"damping_ns_per_m": 2.5e5})
    m = out["metrics"]
    run_key = next(k for k in m if k.endswith("rms-course-2in.numerical_change_max"))
    assert 0.0 <= m[run_key] < 5e-3
    assert any(k.endswith("halfround-8in.numerical_shock_speed_change_kmh") for k in m)
    with pytest.raises(tr.ParameterError) as info:
        study_from_mapping({**table, "options": {"check_convergence": 1}})
    assert "check_convergence" in str(info.value)
