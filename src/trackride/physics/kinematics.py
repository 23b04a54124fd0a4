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
crank angle ``theta = beta + gamma - phi`` (``th0 = beta + gamma``); the rod of length
``L_p`` joins it to the piston, whose line of travel is offset so that the rod makes the
angle ``delta`` with the axis at full rebound. ``h(phi)`` is the rod's offset normal to
the axis and ``sqrt(L_p^2 - h^2)`` its length along the axis; the mechanism is assembled
only where ``|h| < L_p`` (elsewhere the functions return NaN).

Each function is compiled (scalars) and runs as NumPy on arrays (see :mod:`trackride._jit`);
the ``*_of`` helpers take a :class:`~trackride.station.Station` and arrays.
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel, vectorized

__all__ = [
    "rod_offset",
    "strut_kinematics",
    "strut_kinematics_c",
    "strut_compression",
    "strut_lever",
    "wheel_rise",
    "wheel_rise_c",
    "wheel_lever",
    "crank",
    "rod_offset_of",
    "strut_compression_of",
    "strut_lever_of",
]


@kernel
def rod_offset(phi, lc, lp, th0, delta):
    """Normal offset h [m] of the connecting rod in Eq. (1) at arm rotation ``phi`` [rad] (assembled where |h| < L_p)."""
    return lc * (np.cos(th0) - np.cos(th0 - phi)) + lp * np.sin(delta)


@kernel(inline=True)
def strut_kinematics_c(phi, lc, lp, th0, cos_th0, sin_th0, lp_sin_delta, lp_cos_delta):
    """Eqs. (1) and (3) together: (x [m], f1 = dx/dphi [m/rad]) at arm rotation ``phi`` [rad].

    Eq. (1): ``x = sqrt(L_p^2 - h^2) + L_c (sin th0 - sin(th0 - phi)) - L_p cos(delta)`` with
    ``h = L_c (cos th0 - cos(th0 - phi)) + L_p sin(delta)``; Eq. (3), its exact derivative:
    ``f1 = h L_c sin(th0 - phi) / sqrt(L_p^2 - h^2) + L_c cos(th0 - phi)``, the true lever arm
    of the strut force about the pivot O (virtual work: the strut moment is F * f1). Both
    are NaN where the slider-crank is not assembled. The constant trigonometry of the crank
    (cos th0, sin th0, L_p sin delta, L_p cos delta) is passed in, computed once per station.
    """
    th = th0 - phi
    sin_th = np.sin(th)
    cos_th = np.cos(th)
    h = lc * (cos_th0 - cos_th) + lp_sin_delta
    axial = np.sqrt(lp * lp - h * h)
    return axial + lc * (sin_th0 - sin_th) - lp_cos_delta, h * lc * sin_th / axial + lc * cos_th


@kernel
def strut_kinematics(phi, lc, lp, th0, delta):
    """Eqs. (1) and (3): (x [m], f1 [m/rad]) at ``phi`` [rad] for the crank (L_c, L_p, th0 = beta + gamma, delta)."""
    return strut_kinematics_c(phi, lc, lp, th0, np.cos(th0), np.sin(th0), lp * np.sin(delta), lp * np.cos(delta))


@kernel
def strut_compression(phi, lc, lp, th0, delta):
    """Eq. (1): strut compression x [m] at arm rotation ``phi`` [rad] from full rebound (NaN if not assembled)."""
    return strut_kinematics(phi, lc, lp, th0, delta)[0]


@kernel
def strut_lever(phi, lc, lp, th0, delta):
    """Eq. (3): f1 = dx/dphi [m/rad], the exact derivative of Eq. (1) (the strut's lever about O)."""
    return strut_kinematics(phi, lc, lp, th0, delta)[1]


@kernel(inline=True)
def wheel_rise_c(phi_l, rho_l, cos_rho_l, arm_length_m):
    """Sect. 5.2: X_phi = L cos(rho_l) - L cos(rho_l + phi_l) [m], the wheel's rise relative to the hull
    (``cos_rho_l`` = cos(rho_l), the static arm's constant, passed in)."""
    return arm_length_m * (cos_rho_l - np.cos(rho_l + phi_l))


@kernel
def wheel_rise(phi_l, rho_l, arm_length_m):
    """Sect. 5.2: X_phi = L cos(rho_l) - L cos(rho_l + phi_l) [m], the wheel's rise relative to the hull."""
    return wheel_rise_c(phi_l, rho_l, np.cos(rho_l), arm_length_m)


@kernel(inline=True)
def wheel_lever(phi_l, rho_l, arm_length_m):
    """Sect. 5.2: L_phi = L sin(rho_l + phi_l) = dX_phi/dphi_l [m], the horizontal arm length."""
    return arm_length_m * np.sin(rho_l + phi_l)


def crank(station):
    """The slider-crank parameters (L_c, L_p, beta + gamma, delta) of a station [m, m, rad, rad]."""
    s = station
    return s.crank_radius_m, s.rod_length_m, s.crank_angle_beta_rad + s.crank_angle_gamma_rad, s.rod_angle_delta_rad


def _arrays(fn, phi, station):
    with np.errstate(invalid="ignore", divide="ignore"):
        return vectorized(fn)(np.asarray(phi, dtype=float), *crank(station))


def rod_offset_of(phi, station):
    """:func:`rod_offset` of a station over an array of ``phi`` [rad]."""
    return _arrays(rod_offset, phi, station)


def strut_compression_of(phi, station):
    """Eq. (1), :func:`strut_compression`, of a station over an array of ``phi`` [rad]."""
    return _arrays(strut_compression, phi, station)


def strut_lever_of(phi, station):
    """Eq. (3), :func:`strut_lever`, of a station over an array of ``phi`` [rad]."""
    return _arrays(strut_lever, phi, station)
