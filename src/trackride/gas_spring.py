"""Polytropic hydro-gas spring, Eqs. (4)-(11) of the paper.

Conventions: ``x`` [m] is the strut compression from full rebound, ``A = pi d^2 / 4``
[m^2] the piston area, ``V_o`` [m^3] the gas volume at full rebound, so the gas volume
is ``V_o - A x`` and must stay positive (``x < V_o / A``). Pressures are absolute [Pa].

Reading of Eqs. (8)-(11) (MODEL_NOTES, "Gas spring"): the ``x`` of Eq. (10) is the
*dynamic* piston displacement from static, ``x_dyn = f * phi_l`` with ``f`` the secant
factor of Eq. (2), so the only approximation of the state-space gas moment is the
truncation of the binomial series. ``series_terms`` counts the terms of K(phi_l)
(powers ``x^1 .. x^N`` of the expansion of ``(1 - x/l2)^-n``); the paper uses 5.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "piston_area",
    "gas_pressure",
    "gas_force",
    "gas_moment",
    "static_moment",
    "dynamic_moment",
    "series_constants",
    "restoring_moment_exact",
    "binomial_coefficients",
    "series_stiffness",
    "restoring_moment_series",
    "gas_energy",
]


def piston_area(station):
    """Piston area A = pi d^2 / 4 [m^2] (Eq. 5)."""
    return math.pi * station.piston_diameter_m**2 / 4.0


def gas_pressure(x, station, charging_pressure_pa=None):
    """Eq. (4): gas pressure P [Pa] at strut compression ``x`` [m].

    ``P_reb V_o^n = P (V_o - A x)^n``. ``charging_pressure_pa`` overrides the station's
    P_reb (Fig. 3 compares two charging pressures). Returns ``inf`` where the volume is
    exhausted; callers that integrate in time check the volume first.
    """
    p_reb = station.charging_pressure_pa if charging_pressure_pa is None else charging_pressure_pa
    volume = station.gas_volume_m3 - piston_area(station) * np.asarray(x, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(
            volume > 0.0,
            p_reb * (station.gas_volume_m3 / np.where(volume > 0.0, volume, 1.0)) ** station.polytropic_index,
            np.inf,
        )


def gas_force(x, station, charging_pressure_pa=None):
    """Eq. (5): gas force on the piston F_p = P A [N] at compression ``x`` [m]."""
    return gas_pressure(x, station, charging_pressure_pa) * piston_area(station)


def gas_moment(x, lever_m, station):
    """Eq. (6): gas moment about the pivot T = F_p L_o [N m]; ``lever_m`` may vary (f1)."""
    return gas_force(x, station) * lever_m


def static_moment(x_st, lever_m, station):
    """Eq. (7): gas moment T_st [N m] at the static compression ``x_st`` [m]."""
    return gas_moment(x_st, lever_m, station)


def dynamic_moment(x_st, x_dyn, lever_m, station):
    """Eqs. (8)-(9): gas moment T_l [N m] at compression ``x_st + x_dyn`` [m]."""
    return gas_moment(x_st + x_dyn, lever_m, station)


def series_constants(x_st, lever_m, station):
    """The constants of Eq. (10): ``l2 = V_o/A - x_st`` [m] and ``K = P_reb (V_o/A)^n A L_o`` [N m^(1+n)].

    K is printed as ``P_reb V_o^n / A^n * A * L_o``; ``K / l2^n`` is the static moment T_st.
    """
    area = piston_area(station)
    l_0 = station.gas_volume_m3 / area
    l2 = l_0 - x_st
    big_k = station.charging_pressure_pa * l_0**station.polytropic_index * area * lever_m
    return l2, big_k


def restoring_moment_exact(x_dyn, x_st, lever_m, station):
    """Eq. (10), exact: T_l - T_st = K / l2^n * [(1 - x_dyn/l2)^-n - 1] [N m]."""
    l2, big_k = series_constants(x_st, lever_m, station)
    n = station.polytropic_index
    return big_k / l2**n * ((1.0 - np.asarray(x_dyn, dtype=float) / l2) ** (-n) - 1.0)


def binomial_coefficients(n, terms):
    """Coefficients c_k of (1 - u)^-n = 1 + sum_k c_k u^k for k = 1..terms (Eq. 10 expansion).

    c_k = n (n+1) ... (n+k-1) / k!
    """
    if int(terms) != terms or terms < 1:
        raise ValueError(f"series_terms = {terms!r}: must be a whole number >= 1")
    coeffs = np.empty(int(terms))
    c = 1.0
    for k in range(1, int(terms) + 1):
        c *= (n + k - 1) / k
        coeffs[k - 1] = c
    return coeffs


def series_stiffness(phi_l, f, x_st, lever_m, station, terms=5):
    """Eq. (11): K(phi_l) [N m/rad], the binomial series of Eq. (10) divided by phi_l.

    K(phi_l) = K/l2^n * sum_{k=1..terms} c_k f^k phi_l^(k-1) / l2^k, with ``f`` [m/rad]
    the secant factor of Eq. (2) at ``phi_l``.
    """
    l2, big_k = series_constants(x_st, lever_m, station)
    coeffs = binomial_coefficients(station.polytropic_index, terms)
    u = np.asarray(f, dtype=float) / l2  # per radian
    phi_l = np.asarray(phi_l, dtype=float)
    # Horner in phi_l: sum_k c_k u^k phi^(k-1)
    acc = np.zeros(np.broadcast(u, phi_l).shape)
    for k in range(len(coeffs), 0, -1):
        acc = acc * phi_l + coeffs[k - 1] * u**k
    return big_k / l2**station.polytropic_index * acc


def restoring_moment_series(phi_l, f, x_st, lever_m, station, terms=5):
    """Eq. (11): T_l - T_st = K(phi_l) * phi_l [N m] with the truncated series."""
    return series_stiffness(phi_l, f, x_st, lever_m, station, terms) * np.asarray(phi_l, dtype=float)


def gas_energy(x, station):
    """Polytropic gas potential energy U(x) - U(0) = int_0^x P A dx' [J] (for energy checks)."""
    n = station.polytropic_index
    v0 = station.gas_volume_m3
    v = v0 - piston_area(station) * np.asarray(x, dtype=float)
    pv = station.charging_pressure_pa * v0**n
    if n == 1.0:
        return pv * np.log(v0 / v)
    return pv / (n - 1.0) * (v ** (1.0 - n) - v0 ** (1.0 - n))
