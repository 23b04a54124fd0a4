"""Uncertainty studies (trackride.apps.uq): the estimators on a closed-form function, the runner's journal,
seeds, a separate dask scheduler, and the one-line errors of a bad study."""

import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from trackride.apps.uq import run_uq, uq_study_from_mapping
from trackride.apps.uq.study import make_factor
from trackride.errors import ParameterError, TerrainError

SRC = Path(__file__).resolve().parents[1] / "src"
TRACKRIDE = [sys.executable, "-m", "trackride.apps.cli"]

# Ishigami function, a = 7, b = 0.1, x_i ~ U(-pi, pi) (Ishigami & Homma 1990; the indices in closed form as in
# Saltelli et al., Global Sensitivity Analysis: The Primer, 2008, Sect. 4.5 / Sobol' & Levitan 1999):
# V1 = (1 + b pi^4 / 5)^2 / 2, V2 = a^2 / 8, V13 = 8 b^2 pi^8 / 225, V = V1 + V2 + V13.
A_ISH, B_ISH = 7.0, 0.1
_V1 = 0.5 * (1 + B_ISH * math.pi ** 4 / 5) ** 2
_V2 = A_ISH ** 2 / 8
_V13 = 8 * B_ISH ** 2 * math.pi ** 8 / 225
_V = _V1 + _V2 + _V13
ISHIGAMI_S1 = {"x1": _V1 / _V, "x2": _V2 / _V, "x3": 0.0}
ISHIGAMI_ST = {"x1": (_V1 + _V13) / _V, "x2": _V2 / _V, "x3": _V13 / _V}


def ishigami_plant(study, samples):
    """The stub plant of the Ishigami test (the only stub of the uq tests): y of each sample's x1, x2, x3."""
    rows = []
    for s in samples:
        x = s["values"]
        y = math.sin(x["x1"]) + A_ISH * math.sin(x["x2"]) ** 2 + B_ISH * x["x3"] ** 4 * math.sin(x["x1"])
        rows.append({"case_id": s["case_id"], "index": s["index"], **{f"x.{k}": v for k, v in x.items()},
                     "status": "complete", "message": "", "ishigami": y, "runs": 1})
    return rows


def _station_study(**over):
    table = {"station": "representative-mbt", "method": "monte-carlo", "samples": 6, "seed": 3, "workers": 1,
             "options": {"model": "state-space", "contact": "bilateral", "sample_hz": 500.0},
             "parameter": [{"key": "damping_ns_per_m", "distribution": "normal", "mean": 2.5e5, "sd": 1.0e4},
                           {"key": "charging_pressure_pa", "distribution": "uniform", "low": 11.0e6, "high": 12.0e6}],
             "terrain": [{"kind": "offset", "course": "rms-course-1in", "max_offset_m": 50.0}],
             "output": [{"kind": "absorbed-power", "course": "rms-course-1in", "speed_kmh": 40.0}]}
    table.update(over)
    return table


def _ishigami_study(method, samples, **over):
    study = uq_study_from_mapping({**_station_study(), "method": method, "samples": samples, "terrain": [], **over})
    study["factors"] = [{**make_factor(n, "uniform", low=-math.pi, high=math.pi), "kind": "parameter"}
                        for n in ("x1", "x2", "x3")]
    study["outputs"] = [{"name": "ishigami", "kind": "ishigami", "course": "-", "unit": "-"}]
    return study


def test_sobol_indices_of_the_ishigami_function_match_the_closed_form(tmp_path):
    summary = run_uq(_ishigami_study("sobol", 1024, bootstrap=100), tmp_path / "out", evaluate=ishigami_plant,
                     n_workers=1, progress=False)
    res = summary["outputs"]["ishigami"]
    for name in ("x1", "x2", "x3"):
        got = res["indices"][name]
        for key, exact in (("S1", ISHIGAMI_S1[name]), ("ST", ISHIGAMI_ST[name])):
            half = 0.5 * (got[f"{key}_high"] - got[f"{key}_low"])
            # the estimate within its own bootstrap interval (plus 0.01 for the interval's own error) of the exact value
            assert abs(got[key] - exact) <= half + 0.01, (name, key, got, exact)
            assert half < 0.1  # an interval that says something
    # the statistics of the A and B matrices: E[y] = a / 2 exactly
    mean = res["statistics"]["mean"]
    assert mean["low"] < A_ISH / 2 < mean["high"]
    results = tmp_path / "out" / "results"
    for name in ("samples.csv", "samples.parquet", "summary.json", "report.md", "report.html", "indices.png",
                 "convergence.png", "distributions.png"):
        assert (results / name).is_file(), name
    assert len(pd.read_parquet(results / "samples.parquet")) == 1024 * 5


def test_pce_of_the_ishigami_function_states_its_held_out_error_and_matches_the_closed_form(tmp_path):
    summary = run_uq(_ishigami_study("pce", 900, order=8, bootstrap=50), tmp_path / "out", evaluate=ishigami_plant,
                     n_workers=1, progress=False)
    res = summary["outputs"]["ishigami"]
    assert res["holdout"]["n"] == 180 and res["surrogate"]["training_runs"] == 720
    assert res["holdout"]["q2"] > 0.98  # the surrogate predicts runs it was not fitted to
    for name in ("x1", "x2", "x3"):
        assert res["indices"][name]["S1"] == pytest.approx(ISHIGAMI_S1[name], abs=0.03)
        assert res["indices"][name]["ST"] == pytest.approx(ISHIGAMI_ST[name], abs=0.03)


def test_pce_indices_from_coefficients_agree_with_chaospy_integration():
    import chaospy

    from trackride.apps.uq.methods import PCE

    factors = [make_factor("a", "normal", mean=1.0e7, sd=5e5), make_factor("b", "triangular", low=0, mode=1, high=3)]
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.normal(1e7, 5e5, 200), rng.triangular(0, 1, 3, 200)])
    y = 1e-6 * x[:, 0] + x[:, 1] ** 2 + 3e-7 * x[:, 0] * x[:, 1]
    p = PCE(factors, 3, x, y)
    s1, st = p.indices()
    np.testing.assert_allclose(s1, chaospy.Sens_m(p.polynomial(), p.dist), atol=1e-9)
    np.testing.assert_allclose(st, chaospy.Sens_t(p.polynomial(), p.dist), atol=1e-9)


def test_a_seed_decides_the_samples():
    from trackride.apps.uq.methods import design

    for method, n in (("monte-carlo", 6), ("sobol", 8), ("morris", 4)):
        a, b = (design(uq_study_from_mapping(_station_study(method=method, samples=n, seed=s)))["values"]
                for s in (3, 3))
        c = design(uq_study_from_mapping(_station_study(method=method, samples=n, seed=4)))["values"]
        np.testing.assert_array_equal(a, b)
        assert not np.array_equal(a, c)


def test_a_sample_without_rest_is_a_failed_row_with_its_reason_and_the_summary_says_so(tmp_path):
    # charging pressures down to 2 MPa: the gas spring cannot hold the hull inside the stroke
    table = _station_study(samples=8, parameter=[{"key": "charging_pressure_pa", "distribution": "uniform",
                                                  "low": 0.5e6, "high": 12.0e6}])
    summary = run_uq(uq_study_from_mapping(table), tmp_path / "out", n_workers=1, progress=False, figures=False,
                     report=False)
    rows = pd.read_csv(tmp_path / "out" / "results" / "samples.csv")
    failed = rows[rows["status"] == "failed"]
    assert len(rows) == 8 and 0 < len(failed) < 8
    assert failed["message"].str.contains("statics").all()
    assert summary["failures"]["n_failed"] == len(failed)
    assert "charging_pressure_pa" in summary["failures"]["statement"] or "weak" in summary["failures"]["statement"]
    from trackride.apps.uq.results import summary_lines

    assert f"failures: {summary['failures']['statement']}" in summary_lines(summary)  # the command prints it


def _study_file(tmp_path, samples):
    lines = ["[uq]", 'station = "representative-mbt"', 'method = "monte-carlo"', f"samples = {samples}", "seed = 5",
             "workers = 1", "[uq.options]", 'model = "state-space"', 'contact = "bilateral"', "sample_hz = 500.0",
             "[[uq.parameter]]", 'key = "damping_ns_per_m"', 'distribution = "lognormal"', "mean = 2.5e5", "sd = 2e4",
             "[[uq.output]]", 'kind = "absorbed-power"', 'course = "rms-course-1in"', "speed_kmh = 40.0"]
    path = tmp_path / "study.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _env():
    return {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}


@pytest.mark.slow
def test_a_killed_study_resumes_without_losing_or_repeating_a_sample(tmp_path):
    study = _study_file(tmp_path, 40)
    out = tmp_path / "out"
    journal = out / "rows.jsonl"
    proc = subprocess.Popen([*TRACKRIDE, "uq", str(study), "--out", str(out), "--workers", "1"], env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            if journal.exists() and journal.read_text().count("\n") >= 1:
                break
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its local workers
        proc.wait(30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    before = [json.loads(x) for x in journal.read_text().splitlines() if x.strip()]
    assert 0 < len(before) < 40, "the kill came too late to test a resume"
    result = subprocess.run([*TRACKRIDE, "uq", str(study), "--out", str(out), "--workers", "1"], env=_env(),
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    after = [json.loads(x) for x in journal.read_text().splitlines() if x.strip()]
    ids = [r["case_id"] for r in after]
    assert len(ids) == len(set(ids)) == 40  # none lost, none run twice
    assert after[: len(before)] == before  # the finished ones kept as they were
    summary = json.loads((out / "results" / "summary.json").read_text())
    assert summary["resumed_samples"] == len(before) and summary["rows"] == 40


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_the_same_study_runs_on_a_separately_started_dask_scheduler_sample_for_sample(tmp_path):
    """Seeds make a study reproducible: a local run and a run on a separate scheduler give the same rows."""
    study = uq_study_from_mapping(_station_study(samples=4))
    local = run_uq(study, tmp_path / "local", n_workers=1, progress=False, figures=False, report=False)
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = Path(sys.executable).with_name("dask")
    procs = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 120  # a loaded machine takes seconds to start the scheduler; bounded
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.2)
        procs.append(subprocess.Popen([str(dask), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--no-dashboard"], env=_env(), stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
        remote = run_uq(study, tmp_path / "remote", scheduler=address, progress=False, figures=False, report=False)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
    a = pd.read_csv(tmp_path / "local" / "results" / "samples.csv")
    b = pd.read_csv(tmp_path / "remote" / "results" / "samples.csv")
    pd.testing.assert_frame_equal(a, b)
    assert (a["status"] == "complete").all() and a["absorbed-power:rms-course-1in"].nunique() == 4
    assert remote["outputs"].keys() == local["outputs"].keys()


@pytest.mark.parametrize("change, match", [
    ({"parameter": [{"key": "damping_ns_per_m", "distribution": "normal", "mean": 1.0, "sd": 0.0}]}, "sd = 0.0"),
    ({"parameter": [{"key": "damping_ns_per_m", "distribution": "uniform", "low": 2.0, "high": 1.0}]}, "high = 1.0"),
    ({"parameter": [{"key": "wheel_colour", "distribution": "uniform", "low": 1.0, "high": 2.0}]}, "wheel_colour"),
    ({"method": "sobol", "samples": 100}, "power of two .* use 128 or 64"),
    ({"method": "pce", "samples": 20, "terrain": []}, "training runs"),
    ({"method": "pce"}, "smooth factors"),
    ({"method": "sobol", "samples": 64, "correlation": {"parameters": ["a", "b"], "matrix": [[1, 0], [0, 1]]}},
     "only for method 'monte-carlo'"),
    ({"colour": 1}, "unknown key"),
    ({"options": {"geometry": "as-built"}}, "options.geometry = 'as-built': a vehicle's option"),
    ({"output": [{"kind": "ride-speed-6w", "course": "no-such-course"}]},
     r"\[\[uq.output\]\] 1: course = 'no-such-course': .*no such file"),
    ({"terrain": [{"kind": "offset", "course": "no-such-course", "max_offset_m": 1.0}]},
     r"\[\[uq.terrain\]\] 1: course = 'no-such-course': .*no such file"),
    ({"terrain": [{"kind": "offset", "course": "halfround-8in", "max_offset_m": 500.0}]},
     r"\[\[uq.terrain\]\] 1: max_offset_m = 500.0: must be below the [0-9.]+ m traverse of halfround-8in"),
])
def test_bad_studies_get_one_line_errors(change, match):
    with pytest.raises((ParameterError, TerrainError), match=match) as info:
        uq_study_from_mapping(_station_study(**change))
    assert "\n" not in str(info.value)


def _h2_absorbed_power(station, road_class, speed_kmh, options, band_cycles_per_m=(0.011, 2.83)):
    """Absorbed power [W] of the linearised station on an ISO 8608 road of ``road_class``: the H2 norm of its
    road-to-filtered-acceleration response against the road's spectrum,
    E[y^2] = int |H_ap(f) H_acc(f)|^2 G(f) df / ft^2, with G(f) = Gd(f / V) / V the road's one-sided elevation
    PSD at speed V [m^2/Hz] (Gd(n) = Gd(n0) (n / n0)^-2 over the band the generator draws, ISO 8608) and
    H_acc = C (j w I - A)^-1 B_w + D_w the hull acceleration's response to the ground (model.linearize())."""
    from scipy.integrate import quad

    from trackride.analysis.ride import ABSORBED_POWER_FILTER, FT
    from trackride.models import build_model
    from trackride.terrain.profile import ISO8608_CLASSES, ISO8608_N0

    lin = build_model(options["model"], station, lever=options["lever"], gravity=options["gravity"]).linearize()
    row = lin.output_labels.index("bounce_acceleration_mps2")
    eye = np.eye(lin.A.shape[0])
    v = speed_kmh / 3.6

    def density(f):
        h_acc = lin.C[row] @ np.linalg.solve(2j * np.pi * f * eye - lin.A, lin.B_w[:, 0]) + lin.D[row, 0]
        g = ISO8608_CLASSES[road_class] * (f / v / ISO8608_N0) ** -2 / v
        return abs(ABSORBED_POWER_FILTER.response(f) * h_acc) ** 2 * g / FT ** 2

    edges = np.geomspace(band_cycles_per_m[0] * v, band_cycles_per_m[1] * v, 40)  # the integrand spans decades
    return sum(quad(density, a, b, limit=200)[0] for a, b in zip(edges[:-1], edges[1:]))


def test_monte_carlo_mean_and_variance_of_absorbed_power_on_an_iso8608_road_agree_with_the_linearised_h2_norm(
        tmp_path):
    """Small parameter spreads on a class C road drawn afresh for every sample (its seed a factor): the first-order
    estimate from the linear model's H2 norm against the road's spectrum (mean P(theta0), variance
    sum (dP/dtheta_i)^2 sd_i^2, the derivatives by central differences of the H2 norm; the norm does not depend on
    the realisation) against Monte Carlo of the non-linear model through the uq runner."""
    import dataclasses

    import trackride as tr

    speed_kmh = 36.0
    options = {"model": "state-space", "contact": "bilateral", "lever": "constant", "gravity": False,
               "sample_hz": 500.0}
    base = tr.load_station("representative-mbt")
    spreads = {"damping_ns_per_m": 0.03 * base.damping_ns_per_m, "charging_pressure_pa": 0.03 * base.charging_pressure_pa}
    study = uq_study_from_mapping({
        "station": "representative-mbt", "method": "monte-carlo", "sampler": "sobol", "samples": 64, "seed": 2,
        "options": options, "terrain": [{"kind": "iso8608", "class": "C", "name": "road", "length_m": 300.0,
                                         "lead_in_m": 10.0}],
        "output": [{"kind": "absorbed-power", "course": "road", "speed_kmh": speed_kmh}],
        "parameter": [{"key": k, "distribution": "normal", "mean": getattr(base, k), "sd": sd}
                      for k, sd in spreads.items()]})
    summary = run_uq(study, tmp_path / "out", n_workers=1, progress=False, figures=False, report=False)
    stats = summary["outputs"]["absorbed-power:road"]["statistics"]
    p0 = _h2_absorbed_power(base, "C", speed_kmh, options)
    var = 0.0
    for k, sd in spreads.items():
        h = 0.5 * sd
        hi = _h2_absorbed_power(dataclasses.replace(base, **{k: getattr(base, k) + h}), "C", speed_kmh, options)
        lo = _h2_absorbed_power(dataclasses.replace(base, **{k: getattr(base, k) - h}), "C", speed_kmh, options)
        var += ((hi - lo) / (2 * h) * sd) ** 2
    assert stats["sd"]["value"] > 0.03 * stats["mean"]["value"]  # the spreads do move the output
    assert stats["mean"]["value"] == pytest.approx(p0, rel=0.03)
    assert stats["sd"]["value"] == pytest.approx(math.sqrt(var), rel=0.15)


def test_the_shipped_example_study_loads():
    from trackride.apps.uq import load_uq_study

    study = load_uq_study(Path(__file__).resolve().parents[1] / "examples" / "uq_station.toml")
    assert study["method"] == "sobol" and len(study["factors"]) == 4


def test_an_iso8608_factor_draws_a_realisation_per_sample_and_outputs_on_one_run_share_it():
    from trackride.apps.uq.methods import design
    from trackride.apps.uq.plant import evaluate_samples

    study = uq_study_from_mapping(_station_study(
        samples=3, parameter=[], terrain=[{"kind": "iso8608", "class": "C", "name": "iso-C", "length_m": 120.0}],
        output=[{"kind": "absorbed-power", "course": "iso-C", "speed_kmh": 40.0},
                {"kind": "driver-rms", "course": "iso-C", "speed_kmh": 40.0}]))
    plan = design(study)
    samples = [{"case_id": str(i), "index": i, "values": {"seed:iso-C": float(v[0])}} for i, v in enumerate(plan["values"])]
    rows = evaluate_samples(study, samples)
    again = evaluate_samples(study, samples[:1])
    assert [r["runs"] for r in rows] == [1, 1, 1]  # both outputs read the one run of their course and speed
    powers = [r["absorbed-power:iso-C"] for r in rows]
    assert len(set(powers)) == 3 and all(p > 0 for p in powers)  # a new realisation per seed
    assert again[0]["absorbed-power:iso-C"] == powers[0]


def test_morris_elementary_effects_of_a_linear_function_are_its_slopes():
    """y = sum c_i x_i with x_i ~ U(0, 1): every elementary effect of x_i is c_i per unit x, and Morris's grid
    spans the 0.5-99.5 % quantiles, so mu*_i = |c_i| (0.995 - 0.005) and sigma_i = 0."""
    from trackride.apps.uq.methods import MORRIS_QUANTILES, design, morris_indices

    slopes = {"damping_ns_per_m": 3.0, "charging_pressure_pa": -1.5, "track_stiffness_n_per_m": 0.25}
    study = uq_study_from_mapping(_station_study(method="morris", samples=10, terrain=[], parameter=[
        {"key": k, "distribution": "uniform", "low": 0.0, "high": 1.0} for k in slopes]))
    plan = design(study)
    y = plan["values"] @ np.array(list(slopes.values()))
    res = morris_indices(study["factors"], plan["u"], y, bootstrap=50, levels=study["levels"])
    span = MORRIS_QUANTILES[1] - MORRIS_QUANTILES[0]
    for k, c in slopes.items():
        assert res[k]["mu_star"] == pytest.approx(abs(c) * span, rel=1e-9)
        assert res[k]["mu"] == pytest.approx(c * span, rel=1e-9)
        assert res[k]["sigma"] == pytest.approx(0.0, abs=1e-9)


def test_a_censored_speed_is_reported_as_a_bound_never_as_a_value(tmp_path):
    """Speeds known only to lie above the grid's top (not reached): the figures that depend on them are bounds,
    those that do not are the plain sample's, and the study gives no indices of them."""
    from trackride.apps.uq.methods import design, statistics
    from trackride.apps.uq.results import analyse, _report_text

    y = np.arange(1.0, 101.0)  # 1..100; the top 10 censored: only known to be above 90
    above = y > 90
    got = statistics(np.where(above, 90.0, y), bootstrap=200, seed=1, above=above)
    plain = statistics(y, bootstrap=200, seed=1)
    assert got["q05"] == plain["q05"] and got["q50"] == plain["q50"]  # below the censored ranks: unchanged
    assert got["q95"]["value"] is None and got["q95"]["at_least"] == pytest.approx(90.0)
    assert "at_most" not in got["q95"]
    assert got["mean"]["value"] is None and got["mean"]["at_least"] == pytest.approx((90 * 91 / 2 + 900) / 100)
    assert got["sd"]["value"] is None and "at_least" not in got["sd"]
    assert got["censored"] == {"above": 10, "below": 0}
    every = statistics(np.full(90, 80.0), bootstrap=50, above=np.ones(90, bool))  # all censored at one bound
    assert every["sd"]["value"] is None and every["mean"] == {"value": None, "low": None, "high": None,
                                                              "censored": True, "at_least": 80.0}

    study = uq_study_from_mapping(_station_study(samples=4, method="sobol", terrain=[], output=[
        {"kind": "ride-speed-6w", "course": "rms-course-1in", "speeds_kmh": [10.0, 20.0]}]))
    name = study["outputs"][0]["name"]
    plan = design(study)
    rows = [{"status": "complete", "runs": 2, **{f"x.{f['name']}": v for f, v in zip(study["factors"], u)},
             name: math.nan, f"{name}.bound": 20.0, f"{name}.status": "not reached"} for u in plan["values"]]
    rows[0].update({name: 15.0, f"{name}.status": "crossed"})
    rows[0].pop(f"{name}.bound")
    res = analyse(study, plan, rows)["outputs"][name]
    assert res["censored"] == {"not reached": len(rows) - 1, "at or below": 0}
    assert res["censored_samples"] == len(rows) - 1 and res["failed"] == 0
    assert "indices" not in res and "censored" in res["indices_note"]
    assert res["statistics"]["q50"]["value"] is None and res["statistics"]["q50"]["at_least"] == 20.0
    assert "above it: a lower bound" in res["censored_note"]
    text = _report_text(study, {"rows": len(rows), "runs": 0, "confidence": 0.95, "outputs": {name: res},
                                "failures": {"n_failed": 0, "statement": "-"}})
    assert "censored (>= 20)" in text and "| 20 [" not in text


def test_a_vehicle_on_a_generated_road_starts_at_rest_on_its_lead_in():
    """The vehicle's ISO 8608 road has its level lead-in: at t = 0 every wheel stands on level ground with the
    front wheel where the roughness begins, so the run starts without a transient, and it covers the whole
    rough length."""
    from trackride import simulate
    from trackride.apps.uq.plant import _case, _terrains, sample_plant
    from trackride.terrain.two_track import iso8608_two_track

    study = uq_study_from_mapping({"vehicle": "representative-mbt-vehicle", "samples": 2, "workers": 1,
                                   "options": {"model": "state-space", "contact": "bilateral"},
                                   "terrain": [{"kind": "iso8608", "class": "D", "name": "iso-D", "length_m": 40.0,
                                                "lead_in_m": 20.0}],
                                   "output": [{"kind": "driver-rms", "course": "iso-D", "speed_kmh": 36.0}]})
    values = {"seed:iso-D": 11.0}
    plant = sample_plant(study, values)
    terrain = _terrains(study, plant, values)["iso-D"]
    left, right = terrain[:2]
    expect = iso8608_two_track("D", 40.0, plant.track_width_m, seed=11, lead_in_m=20.0)
    np.testing.assert_array_equal(left.elevation_m, expect[0].elevation_m)
    np.testing.assert_array_equal(right.elevation_m, expect[1].elevation_m)
    case = _case(plant, terrain, 36.0, dict(study["options"]))
    xs = [p.x_m for p in plant.stations]
    assert case["start_m"] + max(xs) == pytest.approx(20.0)  # the front wheel at the end of the lead-in
    for prof in (left, right):
        assert np.all(np.interp([case["start_m"] + x for x in xs], prof.distance_m, prof.elevation_m) == 0.0)
    assert case["duration_s"] * 10.0 == pytest.approx(left.distance_m[-1] - 20.0)  # the whole rough length
    r = simulate(**{**case, "duration_s": 1.0})
    acc = np.abs(r["driver_acceleration_mps2"])
    assert acc[:5].max() < 1e-3 * acc.max() and acc.max() > 0.1  # no jolt at the start, then the road's


def test_check_convergence_carries_each_outputs_numerical_change_into_the_results_and_warns(tmp_path, monkeypatch):
    import warnings

    from trackride import options as run_options
    from trackride import simulate
    from trackride.analysis.ride import absorbed_power
    from trackride.apps.uq.plant import _case, _terrains, sample_plant
    from trackride.solvers.simulate import ConvergenceWarning, tighter_settings

    table = _station_study(samples=2, options={"model": "state-space", "contact": "bilateral", "sample_hz": 500.0,
                                               "check_convergence": True},
                           output=[{"kind": "absorbed-power", "course": "rms-course-1in", "speed_kmh": 40.0},
                                   {"kind": "ride-speed-6w", "course": "rms-course-1in", "limit": 2.0,
                                    "speeds_kmh": [20.0, 40.0, 80.0], "tol_kmh": 1.0}])
    study = uq_study_from_mapping(table)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)  # converged at the default tolerance: no warning
        summary = run_uq(study, tmp_path / "a", n_workers=1, progress=False, figures=False, report=False)
    rows = pd.read_csv(tmp_path / "a" / "results" / "samples.csv")
    power, speed = (o["name"] for o in study["outputs"])
    assert rows[f"{speed}.status"].eq("crossed").all()
    # the change of the fixed-speed output is its metric against the same run at the tighter tolerance
    r0 = rows.iloc[0]
    values = {f["name"]: r0[f"x.{f['name']}"] for f in study["factors"]}
    plant = sample_plant(study, values)
    opts = {k: v for k, v in study["options"].items() if k != "check_convergence"}
    case = _case(plant, _terrains(study, plant, values)["rms-course-1in"], 40.0, opts)
    tight = absorbed_power(simulate(**{**case, **tighter_settings("state-space")})["bounce_acceleration_mps2"], 500.0)
    assert r0[f"{power}.numerical_change"] == pytest.approx((r0[power] - tight) / tight, rel=1e-6, abs=1e-12)
    for name in (power, speed):
        check = summary["outputs"][name]["numerical_check"]
        assert check["checked_samples"] == 2 and check["samples_above_threshold"] == 0
        assert check["max_abs_change"] == pytest.approx(rows[f"{name}.numerical_change"].abs().max())
    assert np.isfinite(rows[f"{speed}.numerical_speed_change_kmh"]).all()
    # a threshold below the changes found: the study warns and says so in its summary
    monkeypatch.setattr(run_options, "CONVERGENCE_WARN", 0.1 * summary["outputs"][power]["numerical_check"]["max_abs_change"])
    with pytest.warns(ConvergenceWarning, match="not converged"):
        again = run_uq(study, tmp_path / "a", n_workers=1, progress=False, figures=False, report=False)
    assert again["resumed_samples"] == 2 and "not converged" in again["outputs"][power]["numerical_note"]


@pytest.mark.parametrize("chunk", [0, 2.5, True])
def test_a_bad_chunk_size_is_refused_before_any_run(tmp_path, chunk):
    from trackride.apps.uq.runner import run_uq

    with pytest.raises(ParameterError, match=f"chunk_size = {chunk!r}") as info:
        run_uq(uq_study_from_mapping(_station_study()), tmp_path / "out", chunk_size=chunk, progress=False)
    assert "\n" not in str(info.value) and not (tmp_path / "out").exists()


def test_trackride_uq_from_another_folder_finds_the_files_beside_its_study_and_prints_a_censored_speed(
        tmp_path, monkeypatch):
    """The command as a user meets it: the study names a course beside it and is run from another folder; a
    speed the grid does not reach is printed as its bound (the command failed formatting its null mean); the
    progress bar counts the samples and gives the time left."""
    from click.testing import CliRunner

    from trackride.apps.cli import main
    from trackride.terrain.profile import sinusoid

    (tmp_path / "inputs" / "sub").mkdir(parents=True)
    prof = sinusoid(0.005, 10.0, 150.0, spacing_m=0.05)
    (tmp_path / "inputs" / "sub" / "gentle.csv").write_text(
        "distance_m,elevation_m\n" + "".join(f"{d:.3f},{z:.8f}\n" for d, z in zip(prof.distance_m, prof.elevation_m)))
    lines = ["[uq]", 'station = "representative-mbt"', "samples = 2", "seed = 1", "bootstrap = 50",
             "[uq.options]", 'model = "state-space"', 'contact = "bilateral"', "sample_hz = 500.0",
             "[[uq.parameter]]", 'key = "damping_ns_per_m"', 'distribution = "uniform"', "low = 2.2e5", "high = 2.8e5",
             "[[uq.output]]", 'kind = "absorbed-power"', 'course = "sub/gentle.csv"', "speed_kmh = 10.0",
             "[[uq.output]]", 'kind = "ride-speed-6w"', 'course = "sub/gentle.csv"', "speeds_kmh = [5.0, 10.0]"]
    (tmp_path / "inputs" / "study.toml").write_text("\n".join(lines) + "\n")
    (tmp_path / "cwd").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    r = CliRunner().invoke(main, ["uq", "../inputs/study.toml", "--out", "out", "--workers", "1"])
    assert r.exit_code == 0, r.output + repr(r.exception)
    # the progress bar on stderr: samples done of all and the time left ([elapsed<left])
    assert re.search(r"uq: 100%\|.*\| 2/2 \[\d\d:\d\d<00:00", r.stderr), r.stderr
    assert "ride-speed-6w:gentle [km/h]: mean censored (>= 10)" in r.output and "(2 censored)" in r.output
    assert re.search(r"absorbed-power:gentle \[W\]: mean [0-9.e-]+ \[", r.output)
    rows = pd.read_csv(tmp_path / "cwd" / "out" / "results" / "samples.csv")
    assert (rows["status"] == "complete").all() and len(rows) == 2


def test_a_study_is_the_same_study_from_any_folder_so_a_resume_from_elsewhere_keeps_its_samples(tmp_path, monkeypatch):
    """Sample ids hash the study: named by another path from another folder, the same file must give the same
    study (its course paths absolute), or a resume from there would run every finished sample again."""
    from trackride.apps.uq import load_uq_study
    from trackride.apps.uq.runner import study_digest

    (tmp_path / "inputs" / "sub").mkdir(parents=True)
    (tmp_path / "other").mkdir()
    course = tmp_path / "inputs" / "sub" / "course.csv"
    course.write_text("distance_m,elevation_m\n" + "".join(f"{0.5 * i:.1f},{0.01 * math.sin(i / 5):.6f}\n"
                                                            for i in range(400)))
    path = tmp_path / "inputs" / "uq.toml"
    path.write_text('[uq]\nstation = "representative-mbt"\nsamples = 4\n'
                    '[[uq.terrain]]\nkind = "offset"\ncourse = "sub/course.csv"\nmax_offset_m = 10.0\n'
                    '[[uq.output]]\nkind = "absorbed-power"\ncourse = "sub/course.csv"\nspeed_kmh = 20.0\n')
    monkeypatch.chdir(tmp_path / "inputs")
    here = load_uq_study("uq.toml")
    monkeypatch.chdir(tmp_path / "other")
    there = load_uq_study("../inputs/uq.toml")
    assert study_digest(here) == study_digest(there)
    assert [f["name"] for f in there["factors"]] == ["offset:sub/course.csv"]
    assert there["outputs"][0]["course"] == str(course) and there["factors"][0]["course"] == str(course)
    (tmp_path / "other" / "uq.toml").symlink_to(path)  # through a link: beside the link, as sweep files are read
    with pytest.raises(TerrainError, match=str(tmp_path / "other" / "sub" / "course.csv")):
        load_uq_study("uq.toml")


def test_each_distribution_truncation_and_the_gaussian_copula_give_the_asked_marginals_and_correlation():
    """Monte Carlo values of each distribution against its moments computed here from scipy.stats (the lognormal's
    mean and sd are of the value itself), a truncated normal inside its bounds, and the copula's correlation of
    the normal scores 0.6 between two parameters while the marginals stay as asked."""
    n = 4000
    params = [{"key": "damping_ns_per_m", "distribution": "normal", "mean": 2.5e5, "sd": 3e4, "truncate": [2.2e5, 3.1e5]},
              {"key": "charging_pressure_pa", "distribution": "lognormal", "mean": 11.4e6, "sd": 1.5e6},
              {"key": "track_stiffness_n_per_m", "distribution": "triangular", "low": 1.4e6, "mode": 1.8e6, "high": 2.0e6},
              {"key": "sprung_mass_kg", "distribution": "uniform", "low": 3500.0, "high": 3900.0}]
    study = uq_study_from_mapping({"station": "representative-mbt", "samples": n, "seed": 7, "parameter": params,
                                   "correlation": {"parameters": ["damping_ns_per_m", "charging_pressure_pa"],
                                                   "matrix": [[1.0, 0.6], [0.6, 1.0]]},
                                   "output": [{"kind": "absorbed-power", "course": "rms-course-1in", "speed_kmh": 20.0}]})
    from scipy import stats

    from trackride.apps.uq.methods import design

    x = design(study)["values"]
    s2 = math.log1p((1.5e6 / 11.4e6) ** 2)
    expected = [stats.truncnorm(-1.0, 2.0, loc=2.5e5, scale=3e4),
                stats.lognorm(math.sqrt(s2), scale=11.4e6 * math.exp(-0.5 * s2)),
                stats.triang(2.0 / 3.0, loc=1.4e6, scale=0.6e6), stats.uniform(3500.0, 400.0)]
    assert expected[1].mean() == pytest.approx(11.4e6) and expected[1].std() == pytest.approx(1.5e6)
    for j, dist in enumerate(expected):
        lo, hi = dist.support()
        assert np.all((x[:, j] >= lo) & (x[:, j] <= hi)), params[j]["key"]
        # the Latin hypercube's points fill each marginal's quantiles: a Kolmogorov-Smirnov test cannot tell them
        assert stats.kstest(x[:, j], dist.cdf).statistic < 1.5 / math.sqrt(n), params[j]["key"]
    scores = np.column_stack([stats.norm.ppf(d.cdf(x[:, j])) for j, d in enumerate(expected)])
    r = np.corrcoef(scores.T)
    assert r[0, 1] == pytest.approx(0.6, abs=0.03)
    assert np.all(np.abs(r[np.triu_indices(4, 1)][1:]) < 0.05)  # every other pair independent


def test_the_shared_grid_refined_in_batched_rounds_finds_the_speeds_ride_limit_finds():
    """Each sample's 6 W and 2.5 g speeds from the study's shared grid, refined in batched rounds, against
    trackride.ride_limit's own search of the same plant on the same course: the same status, and a crossed
    speed within both searches' tolerance (each within tol_kmh of the crossing)."""
    from trackride.analysis.ride_limit import ride_limit
    from trackride.apps.uq.plant import evaluate_samples, sample_plant

    options = {"model": "state-space", "contact": "bilateral", "sample_hz": 500.0}
    grids = {"rms-course-2in": [5.0, 10.0, 20.0, 40.0], "halfround-8in": [10.0, 20.0, 40.0]}
    study = uq_study_from_mapping({
        "station": "representative-mbt", "samples": 2, "options": options,
        "parameter": [{"key": "damping_ns_per_m", "distribution": "uniform", "low": 1.5e5, "high": 3.5e5}],
        "output": [{"kind": "ride-speed-6w", "course": "rms-course-2in", "speeds_kmh": grids["rms-course-2in"],
                    "tol_kmh": 0.05},
                   {"kind": "shock-speed", "course": "halfround-8in", "speeds_kmh": grids["halfround-8in"],
                    "tol_kmh": 0.05}]})
    samples = [{"case_id": str(i), "index": i, "values": {"damping_ns_per_m": v}} for i, v in enumerate((1.6e5, 3.4e5))]
    rows = evaluate_samples(study, samples)
    six, shock = (o["name"] for o in study["outputs"])
    statuses = []
    for s, row in zip(samples, rows):
        plant = sample_plant(study, s["values"])
        a = ride_limit(plant, "rms-course-2in", speeds_kmh=grids["rms-course-2in"], tol_kmh=0.05, **options)
        b = ride_limit(plant, "halfround-8in", speeds_kmh=grids["halfround-8in"], tol_kmh=0.05, **options)
        for name, speed, status in ((six, a.absorbed_power_speed_kmh, a.absorbed_power_status),
                                    (shock, b.shock_speed_kmh, b.shock_status)):
            assert row[f"{name}.status"] == status, (name, row)
            statuses.append(status)
            if status == "crossed":
                assert row[name] == pytest.approx(speed, abs=0.1), name
            else:
                assert math.isnan(row[name]) and row[f"{name}.bound"] == speed
    assert statuses.count("crossed") == 3 and "at or below" in statuses  # the stiff damper: 2.5 g at 10 km/h already


def test_a_uq_study_finds_its_vehicle_beside_it_and_the_vehicle_its_station_beside_itself(tmp_path, monkeypatch):
    """A path chain from another folder: the study names sub/vehicle.toml (relative to the study), which names
    station_b.toml (relative to the vehicle file, in sub/), with a charging pressure the preset does not have."""
    import trackride

    from trackride.apps.uq import load_uq_study

    sub = tmp_path / "inputs" / "sub"
    sub.mkdir(parents=True)
    (tmp_path / "cwd").mkdir()
    preset = Path(trackride.__file__).parent / "data"
    station = (preset / "presets" / "representative-mbt.toml").read_text()
    (sub / "station_b.toml").write_text(station.replace("charging_pressure_pa = 11.4e6", "charging_pressure_pa = 12.3e6"))
    vehicle = (preset / "vehicles" / "representative-mbt-vehicle.toml").read_text()
    assert 'station_file = "representative-mbt"' in vehicle and "charging_pressure_pa = 11.4e6" in station
    (sub / "vehicle.toml").write_text(vehicle.replace('station_file = "representative-mbt"',
                                                      'station_file = "station_b.toml"'))
    (tmp_path / "inputs" / "uq.toml").write_text(
        '[uq]\nvehicle = "sub/vehicle.toml"\nsamples = 4\n'
        '[[uq.parameter]]\nkey = "hull_mass_kg"\ndistribution = "uniform"\nlow = 5.0e4\nhigh = 5.2e4\n'
        '[[uq.output]]\nkind = "absorbed-power"\ncourse = "rms-course-2in"\nspeed_kmh = 20.0\n')
    monkeypatch.chdir(tmp_path / "cwd")
    study = load_uq_study("../inputs/uq.toml")
    assert {e["charging_pressure_pa"] for e in study["plant"]["vehicle"]["station"]} == {12.3e6}


def test_the_bump_stop_time_output_is_the_time_the_arm_spends_beyond_its_bump_stop():
    """bump-stop-time against a count made here from the same run's arm angle: the time [s] the arm is at or
    beyond the bump-stop angle, on a course and damper soft enough that it gets there."""
    from trackride import simulate
    from trackride.apps.uq.plant import _case, _terrains, evaluate_samples, sample_plant

    study = uq_study_from_mapping(_station_study(samples=2, terrain=[], output=[
        {"kind": "bump-stop-time", "course": "rms-course-4in", "speed_kmh": 40.0}]))
    values = {"damping_ns_per_m": 1.2e5, "charging_pressure_pa": 11.4e6}
    (row,) = evaluate_samples(study, [{"case_id": "0", "index": 0, "values": values}])
    plant = sample_plant(study, values)
    run = simulate(**_case(plant, _terrains(study, plant, values)["rms-course-4in"], 40.0, dict(study["options"])))
    beyond = np.count_nonzero(run["arm_angle_from_rebound_rad"] >= plant.bump_stop_angle_rad) / 500.0
    assert beyond > 0.01  # the stop is reached
    assert row["bump-stop-time:rms-course-4in"] == pytest.approx(beyond, abs=1.5 / 500.0)


def test_a_vehicle_road_has_the_coherence_its_terrain_entry_asks_for():
    """coherence = "identical" gives both tracks one profile; "independent" and the default isotropic surface two,
    the isotropic ones the two-track generator's for the vehicle's track width."""
    from trackride.apps.uq.plant import _terrains, sample_plant
    from trackride.terrain.two_track import iso8608_two_track

    tracks = {}
    for coherence in ("identical", "independent", "isotropic"):
        study = uq_study_from_mapping({"vehicle": "representative-mbt-vehicle", "samples": 2, "terrain": [
            {"kind": "iso8608", "class": "D", "name": "road", "length_m": 40.0, "lead_in_m": 20.0,
             "coherence": coherence}], "output": [{"kind": "driver-rms", "course": "road", "speed_kmh": 36.0}]})
        values = {"seed:road": 5.0}
        left, right = _terrains(study, sample_plant(study, values), values)["road"][:2]
        tracks[coherence] = (left.elevation_m, right.elevation_m)
    np.testing.assert_allclose(*tracks["identical"], rtol=0, atol=1e-12)  # to round-off of the FFT
    for c in ("independent", "isotropic"):
        assert np.corrcoef(*tracks[c])[0, 1] < 0.999
    expect = iso8608_two_track("D", 40.0, 3.1, seed=5, coherence="isotropic", lead_in_m=20.0)
    np.testing.assert_array_equal(tracks["isotropic"][1], expect[1].elevation_m)
    assert not np.array_equal(tracks["independent"][1], tracks["isotropic"][1])


def test_a_station_study_with_the_notes_geometry_runs_as_one_without_it():
    """options.geometry = "notes" is what a station runs anyway: its samples complete with the same outputs (they
    failed with a TypeError, the station's statics called with a vehicle's geometry argument)."""
    from trackride.apps.uq.plant import evaluate_samples

    sample = [{"case_id": "0", "index": 0, "values": {"damping_ns_per_m": 2.5e5, "charging_pressure_pa": 11.4e6}}]
    rows = []
    for extra in ({}, {"geometry": "notes"}):
        study = uq_study_from_mapping(_station_study(terrain=[], options={**_station_study()["options"], **extra}))
        rows.append(evaluate_samples(study, sample)[0])
    assert rows[1]["status"] == "complete", rows[1]["message"]
    assert rows[1]["absorbed-power:rms-course-1in"] == rows[0]["absorbed-power:rms-course-1in"]


def test_a_vehicle_study_may_vary_the_cg_height_its_file_gives():
    """cg_height_m, a numeric key of the vehicle's file (the as-built geometry's), is a parameter like the others:
    the sample's plant carries the value, and the driver's ride on a half-round moves with it."""
    from trackride.apps.uq.plant import evaluate_samples, sample_plant

    study = uq_study_from_mapping({"vehicle": "representative-mbt-vehicle", "samples": 2,
                                   "options": {"model": "state-space", "contact": "bilateral", "sample_hz": 500.0},
                                   "parameter": [{"key": "cg_height_m", "distribution": "uniform", "low": 0.9,
                                                  "high": 1.5}],
                                   "output": [{"kind": "driver-rms", "course": "halfround-6in", "speed_kmh": 20.0}]})
    samples = [{"case_id": str(i), "index": i, "values": {"cg_height_m": h}} for i, h in enumerate((0.9, 1.5))]
    assert [sample_plant(study, s["values"]).cg_height_m for s in samples] == [0.9, 1.5]
    rows = evaluate_samples(study, samples)
    assert [r["status"] for r in rows] == ["complete"] * 2, rows
    a, b = (r["driver-rms:halfround-6in"] for r in rows)
    assert abs(a - b) > 1e-3 * max(a, b)


def test_an_offset_factor_moves_the_start_on_the_measured_course_and_every_sample_rides_as_far():
    """A measured course's traverse (the ride limits') started the sample's offset later and shortened by the
    offset's range, so every sample's run has the same length and stays on the course."""
    from trackride.analysis.ride_limit import _traverse
    from trackride.apps.uq.plant import _terrains, sample_plant
    from trackride.terrain.profile import load_terrain

    study = uq_study_from_mapping(_station_study())  # offset 0 to 50 m on rms-course-1in
    base_values = {"damping_ns_per_m": 2.5e5, "charging_pressure_pa": 11.4e6}
    plant = sample_plant(study, base_values)
    prof = load_terrain("rms-course-1in")
    start, dist = _traverse(plant, prof, None, None)
    for offset in (0.0, 12.5, 49.9):
        got = _terrains(study, plant, {**base_values, "offset:rms-course-1in": offset})["rms-course-1in"]
        assert got[2:] == (pytest.approx(start + offset), pytest.approx(dist - 50.0))
        assert got[2] + got[3] <= prof.distance_m[-1]
