"""Trailing-arm and strut kinematics, Eqs. (1)-(3) of the paper and the arm geometry of Sect. 5.2.

Conventions (stated here once, used everywhere):

* ``phi`` [rad] is the arm rotation from full rebound; it grows as the wheel rises
  relative to the hull (bump). ``phi_l`` [rad] is the rotation from static
  equilibrium, ``phi = phi_st + phi_l``.
* The arm makes the angle ``alpha_l + phi`` with the downward vertical through the
  pivot O; the wheel centre sits ``L cos(alpha_l + phi)`` below O and
  ``L sin(alpha_l + phi)`` behind it.
* ``x`` [m] is the strut compression (piston displacement from full rebound along the
  cylinder axis); it is zero at ``phi = 0`` and grows with ``phi``.

Eq. (1) is a slider-crank. In the cylinder frame (axis ``a`` along the direction of
compression, ``b`` normal to it) the crank point on the arm sits at radius ``L_c`` with
crank angle ``theta = beta + gamma - phi``; the rod of length ``L_p`` joins it to the
piston, whose line of travel is offset so that the rod makes the angle ``delta`` with
the axis at full rebound. ``h(phi)`` below is the rod's offset normal to the axis and
``sqrt(L_p^2 - h^2)`` its length along the axis; the mechanism is assembled only where
``|h| < L_p``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "rod_offset",
    "strut_compression",
    "strut_lever",
    "secant_factor",
    "wheel_rise",
    "wheel_lever",
]


def rod_offset(phi, station):
    """Normal offset h [m] of the connecting rod in Eq. (1) at arm rotation ``phi`` [rad]."""
    s = station
    theta0 = s.crank_angle_beta_rad + s.crank_angle_gamma_rad
    return s.crank_radius_m * (np.cos(theta0) - np.cos(theta0 - phi)) + s.rod_length_m * np.sin(
        s.rod_angle_delta_rad
    )


def strut_compression(phi, station):
    """Eq. (1): strut compression x [m] at arm rotation ``phi`` [rad] from full rebound.

    Returns NaN where the slider-crank cannot be assembled (``|h| >= L_p``).
    """
    s = station
    theta0 = s.crank_angle_beta_rad + s.crank_angle_gamma_rad
    h = rod_offset(phi, s)
    with np.errstate(invalid="ignore"):
        axial = np.sqrt(s.rod_length_m**2 - h**2)
    return (
        axial
        + s.crank_radius_m * (np.sin(theta0) - np.sin(theta0 - phi))
        - s.rod_length_m * np.cos(s.rod_angle_delta_rad)
    )


def strut_lever(phi, station):
    """Eq. (3): f1 = dx/dphi [m/rad], the exact derivative of Eq. (1).

    It is the true lever arm of the strut force about the pivot O (virtual work:
    the strut moment is F * f1).
    """
    s = station
    theta = s.crank_angle_beta_rad + s.crank_angle_gamma_rad - phi
    h = rod_offset(phi, s)
    with np.errstate(invalid="ignore", divide="ignore"):
        axial = np.sqrt(s.rod_length_m**2 - h**2)
    return h * s.crank_radius_m * np.sin(theta) / axial + s.crank_radius_m * np.cos(theta)


def secant_factor(phi_l, phi_st, station):
    """Eq. (2) read about static equilibrium: f = x_dyn / phi_l [m/rad].

    ``x_dyn = x(phi_st + phi_l) - x(phi_st)`` is the dynamic piston displacement
    (MODEL_NOTES, "Gas spring"); the limit at ``phi_l -> 0`` is f1(phi_st), used where
    ``|phi_l|`` is too small for the quotient to be accurate.
    """
    phi_l = np.asarray(phi_l, dtype=float)
    x_dyn = strut_compression(phi_st + phi_l, station) - strut_compression(phi_st, station)
    small = np.abs(phi_l) < 1e-7
    safe = np.where(small, 1.0, phi_l)
    return np.where(small, strut_lever(phi_st + 0.5 * phi_l, station), x_dyn / safe)


def wheel_rise(phi_l, rho_l, arm_length_m):
    """Sect. 5.2: X_phi = L cos(rho_l) - L cos(rho_l + phi_l) [m], the wheel's rise relative to the hull."""
    return arm_length_m * (np.cos(rho_l) - np.cos(rho_l + phi_l))


def wheel_lever(phi_l, rho_l, arm_length_m):
    """Sect. 5.2: L_phi = L sin(rho_l + phi_l) = dX_phi/dphi_l [m], the horizontal arm length."""
    return arm_length_m * np.sin(rho_l + phi_l)
