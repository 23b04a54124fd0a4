"""The compiled fast path against the SciPy reference: right-hand side, whole runs, failures, fallback."""

import itertools
import math

import numpy as np
import pytest

import trackride as tr
from trackride import fast
from trackride import terrain as trn
from trackride.metrics import rms_difference
from trackride.models import build_model

pytestmark = pytest.mark.skipif(not fast.available(), reason="numba not installed")

OPTIONS = list(itertools.product(("state-space", "exact"), ("bilateral", "unilateral"), (True, False),
                                 ("constant", "mechanism"), (False, True)))


@pytest.mark.parametrize("model,contact,stops,lever,gravity", OPTIONS)
def test_compiled_rhs_equals_reference(station, model, contact, stops, lever, gravity):
    m = build_model(model, station, contact=contact, stops=stops, lever=lever, gravity=gravity, series_terms=4)
    rng = np.random.default_rng(7)
    # states across the stroke, including both stops and a lifted wheel
    Z = rng.normal(scale=[2.0, 0.5, 0.4, 0.05], size=(40, 4))
    Z[:, 2] = np.clip(Z[:, 2], m.phi_rebound - 0.05, m.phi_bump + 0.05)
    Y = rng.normal(scale=0.1, size=40)
    for z, y in zip(Z, Y):
        np.testing.assert_allclose(fast.rhs(m, z, y), m.rhs(0.0, z, y), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("model", ["state-space", "exact"])
@pytest.mark.parametrize("speed,duration", [(20.0, 20.0), (30.0, 14.0)])
def test_fast_matches_scipy_on_reproduction_runs(station, model, speed, duration):
    args = dict(speed_kmh=speed, duration_s=duration, start_m=100.0, model=model)
    a = tr.simulate(station, "rms-course-2in", engine="fast", **args)
    b = tr.simulate(station, "rms-course-2in", engine="scipy", **args)
    assert a.inputs["engine"] == "fast" and b.inputs["engine"] == "scipy"
    assert rms_difference(a["bounce_acceleration_mps2"], b["bounce_acceleration_mps2"]) < 1e-3
    assert rms_difference(a["bounce_m"], b["bounce_m"]) < 1e-3


BIG_BUMP = trn.half_sine_bump(0.6, 1.5, at_m=5.0, length_m=60.0)


@pytest.mark.parametrize("model,contact,stops,lever,gravity", [o for o in OPTIONS if o[2]] + [("exact", "unilateral", False, "constant", False)])
def test_fast_matches_scipy_on_a_bump_for_every_option(station, model, contact, stops, lever, gravity):
    # a bump that reaches the bump stop and lifts the wheel off (unilateral)
    args = dict(speed_kmh=30.0, duration_s=2.0, model=model, contact=contact, stops=stops, lever=lever, gravity=gravity)
    with _no_check():
        a = tr.simulate(station, BIG_BUMP, engine="fast", **args)
        # rtol 1e-7 keeps the reference's own error ~1e-6, far below the 1e-3 asserted
        b = tr.simulate(station, BIG_BUMP, engine="scipy", rtol=1e-7, **args)
    assert rms_difference(a["bounce_acceleration_mps2"], b["bounce_acceleration_mps2"]) < 1e-3
    assert a.summary["bump_stop_count"] == b.summary["bump_stop_count"]
    assert a.summary["liftoff_count"] == b.summary["liftoff_count"]


@pytest.mark.parametrize("terms", [1, 3, 8])
def test_fast_matches_scipy_for_series_orders(station, terms):
    bump = trn.half_sine_bump(0.15, 1.0, at_m=5.0, length_m=60.0)
    args = dict(speed_kmh=20.0, duration_s=3.0, model="state-space", series_terms=terms)
    a = tr.simulate(station, bump, engine="fast", **args)
    b = tr.simulate(station, bump, engine="scipy", rtol=1e-7, **args)
    assert rms_difference(a["bounce_acceleration_mps2"], b["bounce_acceleration_mps2"]) < 1e-3


def test_fast_failure_is_typed_with_partial_result(station):
    soft = station.replace(gas_volume_m3=4e-3, bump_stop_rad=math.radians(100.0), charging_pressure_pa=17e6)
    z0 = np.array([120.0, 0.0, 0.0, 0.0])
    with pytest.raises(tr.KinematicsError) as info:
        tr.simulate(soft, trn.flat(100.0), speed_kmh=30.0, duration_s=1.0, model="exact", stops=False,
                    initial_state=z0, engine="fast")
    part = info.value.partial_result
    assert part.status == "failed" and part.time_s.size > 10 and part.time_s[-1] <= info.value.time_s


def test_batch_equals_single_runs(station):
    prof = tr.load_terrain("rms-course-1in")
    cases = []
    for v, model in ((10.0, "state-space"), (20.0, "exact"), (30.0, "state-space")):
        t, y = prof.base_input(v / 3.6, 5.0, 100.0)
        cases.append(fast.FastCase(build_model(model, station), t, y, np.arange(5001) / 1000.0))
    batch = fast.integrate_batch(cases, rtol=1e-7)
    for c, (Zb, Db, nb, eb, _) in zip(cases, batch):
        Z1, D1, n1, e1, _ = fast.integrate(c, rtol=1e-7)
        assert eb is None and nb == n1 == 5001
        np.testing.assert_allclose(Zb, Z1, rtol=0, atol=0)


def test_auto_engine_falls_back_to_scipy_without_numba(station, monkeypatch):
    monkeypatch.setattr(fast, "_HAVE_NUMBA", False)
    r = tr.simulate(station, trn.flat(50.0), speed_kmh=20.0, duration_s=0.5)
    assert r.inputs["engine"] == "scipy"
    with pytest.raises(tr.ParameterError, match="numba"):
        tr.simulate(station, trn.flat(50.0), speed_kmh=20.0, duration_s=0.5, engine="fast")


class _no_check:
    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", tr.SeriesRangeWarning)

    def __exit__(self, *exc):
        self._w.__exit__(*exc)
