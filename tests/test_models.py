"""The two models against each other, against physics and against their own linearisation."""

import math

import numpy as np
import pytest

import trackride as tr
from trackride import terrain as trn
from trackride.linear import finite_difference_jacobian, linearize
from trackride.metrics import rms, rms_difference
from trackride.models import ExactModel, StateSpaceModel, StationModel, build_model


def test_eq20_matrices_equal_generalized_force_form(station):
    # Eq. (20) through M1, A, B and G against the base class's mass-matrix / generalized-force
    # form with the same series pieces: two implementations of one model.
    rng = np.random.default_rng(1)
    for contact in ("bilateral", "unilateral"):
        m = StateSpaceModel(station, contact=contact, gravity=True)
        Z = rng.normal(scale=[2.0, 0.5, 0.3, 0.05], size=(50, 4))
        Y = rng.normal(scale=0.1, size=50)
        np.testing.assert_allclose(m.derivatives(Z, Y), StationModel.derivatives(m, Z, Y), rtol=1e-10, atol=1e-9)


def test_matrices_shapes_and_rest(station):
    m = StateSpaceModel(station)
    z = m.initial_state()
    assert m.M1(z).shape == (4, 4) and m.A(z).shape == (4, 4) and m.B(z).shape == (4,)
    np.testing.assert_allclose(m.rhs(0.0, z, 0.0), 0.0, atol=1e-12)
    np.testing.assert_allclose(ExactModel(station).rhs(0.0, z, 0.0), 0.0, atol=1e-12)


@pytest.mark.parametrize("name", ["state-space", "exact"])
@pytest.mark.parametrize("lever", ["constant", "mechanism"])
@pytest.mark.parametrize("gravity", [False, True])
def test_linearised_frequencies_match_finite_differences(station, name, lever, gravity):
    m = build_model(name, station, lever=lever, gravity=gravity)
    freq, zeta = linearize(m).damped_modes()
    lam = np.linalg.eigvals(finite_difference_jacobian(m))
    lam = lam[lam.imag > 0]
    order = np.argsort(np.abs(lam))
    np.testing.assert_allclose(freq, lam.imag[order] / (2 * np.pi), rtol=1e-6)
    np.testing.assert_allclose(zeta, (-lam.real / np.abs(lam))[order], rtol=1e-5)


def test_preset_modes_are_bounce_and_wheel_hop(station):
    f = linearize(build_model("state-space", station)).natural_frequencies_hz
    # bounce: hull on the strut; wheel hop: the 300 kg wheel on the 1.8 MN/m track (~12 Hz)
    assert 0.3 < f[0] < 2.0
    assert f[1] == pytest.approx(math.sqrt(1.8e6 / 300) / (2 * math.pi), rel=0.1)


def test_exact_model_conserves_energy(station):
    s = station.replace(damping_ns_per_m=0.0)
    z0 = np.array([0.0, 0.0, math.radians(8.0), 0.01])
    r = tr.simulate(s, trn.flat(100.0), speed_kmh=10.0, duration_s=10.0, model="exact", stops=False,
                    initial_state=z0, sample_hz=50, rtol=1e-12)
    m = r.model
    Z = np.column_stack([r["arm_rate_radps"], r["bounce_velocity_mps"], r["arm_angle_rad"], r["bounce_m"]])
    e = m.energy(Z, r["terrain_m"])
    assert e[0] > 100.0  # a real displacement, not a trivial one
    assert np.max(np.abs(e - e[0])) <= 1e-6 * e[0]


def test_damping_only_dissipates(station):
    z0 = np.array([0.0, 0.0, math.radians(8.0), 0.01])
    r = tr.simulate(station, trn.flat(100.0), speed_kmh=10.0, duration_s=3.0, model="exact", stops=False,
                    initial_state=z0, sample_hz=200)
    Z = np.column_stack([r["arm_rate_radps"], r["bounce_velocity_mps"], r["arm_angle_rad"], r["bounce_m"]])
    e = r.model.energy(Z, r["terrain_m"])
    assert np.all(np.diff(e) <= 1e-9 * e[0])
    assert e[-1] < 0.1 * e[0]


def test_state_space_and_exact_agree_on_small_bump(station):
    bump = trn.half_sine_bump(0.02, 1.0, at_m=5.0, length_m=60.0)
    runs = {m: tr.simulate(station, bump, speed_kmh=20.0, duration_s=5.0, model=m) for m in ("state-space", "exact")}
    a = runs["state-space"]["bounce_acceleration_mps2"]
    b = runs["exact"]["bounce_acceleration_mps2"]
    assert rms(b) > 0.1
    assert rms_difference(a, b) < 0.005


def test_series_terms_converge_to_exact(station):
    bump = trn.half_sine_bump(0.15, 1.0, at_m=5.0, length_m=60.0)
    ex = tr.simulate(station, bump, speed_kmh=20.0, duration_s=3.0, model="exact")["bounce_acceleration_mps2"]
    diffs = [rms_difference(tr.simulate(station, bump, speed_kmh=20.0, duration_s=3.0, model="state-space",
                                        series_terms=k)["bounce_acceleration_mps2"], ex) for k in (1, 2, 5)]
    assert diffs[0] > diffs[1] > diffs[2]


def test_integrator_tolerance_convergence(station):
    # the default tolerance is converged: tightening it 100x changes the acceleration by < 1e-5 RMS
    args = dict(speed_kmh=20.0, duration_s=4.0, start_m=100.0, model="state-space")
    ref = tr.simulate(station, "rms-course-2in", rtol=1e-11, **args)["bounce_acceleration_mps2"]
    dflt = tr.simulate(station, "rms-course-2in", **args)["bounce_acceleration_mps2"]
    loose = tr.simulate(station, "rms-course-2in", rtol=1e-5, **args)["bounce_acceleration_mps2"]
    assert rms_difference(dflt, ref) < 1e-5
    assert rms_difference(dflt, ref) < rms_difference(loose, ref)
