"""Analytic checks of Eqs. (1)-(14) and the statics."""

import math

import numpy as np
import pytest

from trackride import gas_spring as gs
from trackride import kinematics as kin
from trackride.models.state_space import gravity_series_stiffness, track_series_stiffness
from trackride.statics import equilibrium, gas_moment_at, load_moment


def test_eq1_zero_at_full_rebound(station):
    assert kin.strut_compression(0.0, station) == pytest.approx(0.0, abs=1e-15)


def test_f1_is_derivative_of_eq1(station):
    # Eq. (3) against a central difference of Eq. (1); h = 1e-5 rad gives O(h^2) ~ 1e-11 m/rad.
    phi = np.linspace(0.0, station.bump_stop_angle_rad, 50)
    h = 1e-5
    numeric = (kin.strut_compression(phi + h, station) - kin.strut_compression(phi - h, station)) / (2 * h)
    np.testing.assert_allclose(kin.strut_lever(phi, station), numeric, rtol=1e-8, atol=1e-12)


def test_secant_factor_limit_is_f1(station):
    phi_st = station.equilibrium.phi_st_rad
    f_small = kin.secant_factor(1e-9, phi_st, station)
    assert f_small == pytest.approx(kin.strut_lever(phi_st, station), rel=1e-9)
    # and f * phi_l reproduces the exact dynamic displacement
    phi_l = 0.3
    x_dyn = kin.strut_compression(phi_st + phi_l, station) - kin.strut_compression(phi_st, station)
    assert kin.secant_factor(phi_l, phi_st, station) * phi_l == pytest.approx(x_dyn, rel=1e-14)


def test_wheel_lever_is_derivative_of_wheel_rise():
    rho, L, h = 1.3, 0.5, 1e-6
    phi = np.linspace(-0.5, 0.5, 11)
    numeric = (kin.wheel_rise(phi + h, rho, L) - kin.wheel_rise(phi - h, rho, L)) / (2 * h)
    np.testing.assert_allclose(kin.wheel_lever(phi, rho, L), numeric, rtol=1e-8)


def test_eq4_polytropic_law(station):
    x = 0.05
    p = gs.gas_pressure(x, station)
    v = station.gas_volume_m3 - station.piston_area_m2 * x
    n = station.polytropic_index
    assert p * v**n == pytest.approx(station.charging_pressure_pa * station.gas_volume_m3**n, rel=1e-13)
    assert gs.gas_pressure(0.0, station) == pytest.approx(station.charging_pressure_pa)


def test_gas_energy_is_integral_of_force(station):
    from scipy.integrate import quad

    x = 0.12
    exact = quad(lambda u: float(gs.gas_force(u, station)), 0.0, x, epsrel=1e-12)[0]
    assert gs.gas_energy(x, station) == pytest.approx(exact, rel=1e-10)


def test_eq10_static_moment_consistent_with_eq7(station):
    eq = station.equilibrium
    l2, big_k = gs.series_constants(eq.x_st_m, eq.lever_arm_m, station)
    assert big_k / l2**station.polytropic_index == pytest.approx(gs.static_moment(eq.x_st_m, eq.lever_arm_m, station), rel=1e-12)
    # Eq. (10) equals Eq. (8) minus Eq. (7)
    x_dyn = 0.02
    diff = gs.dynamic_moment(eq.x_st_m, x_dyn, eq.lever_arm_m, station) - gs.static_moment(eq.x_st_m, eq.lever_arm_m, station)
    assert gs.restoring_moment_exact(x_dyn, eq.x_st_m, eq.lever_arm_m, station) == pytest.approx(diff, rel=1e-12)


def test_binomial_coefficients_match_printed_series():
    n = 1.4
    printed = [n, n * (n + 1) / 2, n * (n + 1) * (n + 2) / 6, n * (n + 1) * (n + 2) * (n + 3) / 24,
               n * (n + 1) * (n + 2) * (n + 3) * (n + 4) / 120]
    np.testing.assert_allclose(gs.binomial_coefficients(n, 5), printed, rtol=1e-15)


def test_series_converges_to_exact_eq10(station):
    eq = station.equilibrium
    phi_st = eq.phi_st_rad
    for phi_l in (-0.4, -0.2, 0.2, 0.4):
        f = kin.secant_factor(phi_l, phi_st, station)
        exact = gs.restoring_moment_exact(f * phi_l, eq.x_st_m, eq.lever_arm_m, station)
        errors = [abs(gs.restoring_moment_series(phi_l, f, eq.x_st_m, eq.lever_arm_m, station, terms=k) - exact)
                  for k in (1, 3, 5, 10, 20, 40)]
        assert all(b < a for a, b in zip(errors, errors[1:])), errors
        assert errors[-1] < 1e-10 * abs(exact)


def test_eq14_track_series_is_taylor_of_exact():
    rho, L, k_t = 1.6, 0.5, 1.8e6
    for phi in (0.01, 0.1, 0.3):
        exact = k_t * kin.wheel_rise(phi, rho, L)
        series = track_series_stiffness(phi, rho, L, k_t) * phi
        # the first dropped terms are O(phi^6) (cos) and O(phi^7) (sin)
        assert abs(series - exact) <= k_t * L * (phi**6 / 720 + phi**7 / 5040) * 1.01 + 1e-9


def test_gravity_series_matches_exact_for_small_angles():
    rho, mgl = 1.6, 18000.0
    phi = 0.05
    exact = mgl * (math.sin(rho + phi) - math.sin(rho))
    assert gravity_series_stiffness(phi, rho, mgl) * phi == pytest.approx(exact, rel=1e-8)


@pytest.mark.parametrize("lever", ["constant", "mechanism"])
def test_static_equilibrium_residual(station, lever):
    eq = equilibrium(station, lever)
    resid = gas_moment_at(eq.phi_st_rad, station, lever) - load_moment(eq.phi_st_rad, station)
    assert abs(resid) <= 1e-9 * load_moment(eq.phi_st_rad, station)
    assert 0.0 < eq.phi_st_rad < station.bump_stop_angle_rad


def test_given_lever_arm_changes_constant_but_not_mechanism_equilibrium(station):
    s2 = station.replace(lever_arm_m=0.10)
    c = equilibrium(s2, "constant")
    m = equilibrium(s2, "mechanism")
    assert c.lever_arm_m == 0.10 and not c.lever_derived
    assert m.phi_st_rad == pytest.approx(station.equilibrium.phi_st_rad, rel=1e-12)
    assert abs(c.phi_st_rad - m.phi_st_rad) > 1e-3
    resid = c.pressure_pa * s2.piston_area_m2 * 0.10 - load_moment(c.phi_st_rad, s2)
    assert abs(resid) <= 1e-9 * load_moment(c.phi_st_rad, s2)


def test_derived_lever_is_f1_at_static(station):
    eq = station.equilibrium
    assert eq.lever_derived
    assert eq.lever_arm_m == pytest.approx(float(kin.strut_lever(eq.phi_st_rad, station)), rel=1e-15)


def test_default_bump_stop_at_twenty_percent_volume(station):
    x = float(kin.strut_compression(station.bump_stop_angle_rad, station))
    assert station.gas_volume_m3 - station.piston_area_m2 * x == pytest.approx(0.2 * station.gas_volume_m3, rel=1e-10)
