"""The paper's truncated series: Eqs. (2), (11), (13)-(14), and the gravity series of the same kind.

* Eq. (2) read about static equilibrium: the secant factor f = x_dyn / phi_l [m/rad],
  ``x_dyn = x(phi_st + phi_l) - x(phi_st)``; its limit at ``phi_l -> 0`` is f1(phi_st).
* Eq. (11): K(phi_l) [N m/rad], the binomial series of Eq. (10) divided by phi_l:
  ``K(phi_l) = T_st sum_{k=1..terms} c_k u^k phi_l^(k-1)``, ``u = f / l2`` [1/rad]
  (``T_st = K / l2^n``), so ``T_l - T_st = K(phi_l) phi_l``.
* Eqs. (13)-(14): k_t(phi_l) [N/rad] with ``k_t X_phi = k_t(phi_l) phi_l`` (misprint 1 of
  docs/misprints.md corrected: the cosine series is ``1 - phi^2/2 + phi^4/24``):
  ``k_t(phi) = k1 {phi/2 - phi^3/24} + k2 {1 - phi^2/6 + phi^4/120}``,
  ``k1 = k_t L cos(rho_l)``, ``k2 = k_t L sin(rho_l)``.
* The gravity variation the paper drops, ``W L (sin(rho+phi) - sin rho)``, in the same
  Sect. 5.2 series: ``k_g(phi) = W L {sin(rho) (-phi/2 + phi^3/24) + cos(rho) (1 - phi^2/6 + phi^4/120)}``.

The paper's series are meant for |phi_l| within 30 deg of static (Sect. 4.1):
:data:`SERIES_RANGE_RAD`.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel
from .kinematics import strut_lever

__all__ = [
    "SERIES_RANGE_RAD",
    "SECANT_SMALL_RAD",
    "secant_factor",
    "series_stiffness",
    "track_series_stiffness",
    "track_series_stiffness_k",
    "gravity_series_stiffness_k",
    "wheel_rise_series",
    "gravity_series_stiffness",
]

#: The paper's series are meant for |phi_l| within 30 deg of static (Sect. 4.1).
SERIES_RANGE_RAD = math.radians(30.0)
#: Below this |phi_l| [rad] the secant quotient of Eq. (2) loses digits; its limit is used.
SECANT_SMALL_RAD = 1e-7


@kernel(inline=True)
def secant_factor(phi_l, x_dyn, phi_st, lc, lp, th0, delta):
    """Eq. (2) read about static equilibrium: f = x_dyn / phi_l [m/rad] (scalars).

    ``x_dyn = x(phi_st + phi_l) - x(phi_st)`` [m]. Where ``|phi_l| < SECANT_SMALL_RAD`` the
    quotient loses digits and is replaced by f1 at the midpoint ``phi_st + phi_l / 2`` (the
    secant's second-order limit).
    """
    if abs(phi_l) < SECANT_SMALL_RAD:
        return strut_lever(phi_st + 0.5 * phi_l, lc, lp, th0, delta)
    return x_dyn / phi_l


@kernel(inline=True)
def series_stiffness(phi_l, f, l2, t_st, coeffs):
    """Eq. (11): K(phi_l) [N m/rad] = T_st sum_k c_k u^k phi_l^(k-1), u = f / l2, ``coeffs`` = c_1..c_N.

    Evaluated as T_st u sum_k c_k v^(k-1) with v = u phi_l (Horner in v).
    """
    u = f / l2
    v = u * phi_l
    acc = 0.0 * v
    for k in range(coeffs.shape[0] - 1, -1, -1):
        acc = acc * v + coeffs[k]
    return t_st * u * acc


@kernel(inline=True)
def track_series_stiffness_k(phi_l, k1, k2):
    """Eq. (14) in the paper's constants: k_t(phi_l) = k1 {phi/2 - phi^3/24} + k2 {1 - phi^2/6 + phi^4/120} [N/rad],
    k1 = k_t L cos(rho_l), k2 = k_t L sin(rho_l) (misprint 1 corrected; Eq. (13) divided by phi_l)."""
    phi2 = phi_l * phi_l
    return k1 * phi_l * (0.5 - phi2 / 24.0) + k2 * (1.0 - phi2 / 6.0 + phi2 * phi2 / 120.0)


@kernel
def track_series_stiffness(phi_l, rho_l, arm_length_m, k_t):
    """Eq. (14): k_t(phi_l) [N/rad] for the arm at rho_l [rad] of length L [m] on a track k_t [N/m]."""
    return track_series_stiffness_k(phi_l, k_t * arm_length_m * np.cos(rho_l), k_t * arm_length_m * np.sin(rho_l))


@kernel
def wheel_rise_series(phi_l, rho_l, arm_length_m):
    """Eqs. (13)-(14): X_phi = k_t(phi_l) phi_l / k_t [m], the series wheel rise relative to the hull."""
    return track_series_stiffness(phi_l, rho_l, arm_length_m, 1.0) * phi_l


@kernel(inline=True)
def gravity_series_stiffness_k(phi_l, wl_sin, wl_cos):
    """k_g(phi_l) [N m/rad] in its constants W L sin(rho), W L cos(rho) [N m]: the series of
    W L (sin(rho+phi) - sin rho) / phi, with sin(rho+phi) - sin(rho) = sin(rho)(cos phi - 1) + cos(rho) sin(phi)."""
    phi2 = phi_l * phi_l
    return wl_sin * phi_l * (-0.5 + phi2 / 24.0) + wl_cos * (1.0 - phi2 / 6.0 + phi2 * phi2 / 120.0)


@kernel
def gravity_series_stiffness(phi_l, rho_l, wl):
    """k_g(phi_l) [N m/rad]: W L (sin(rho+phi) - sin rho) / phi in the Sect. 5.2 series (``wl`` = W L [N m])."""
    return gravity_series_stiffness_k(phi_l, wl * np.sin(rho_l), wl * np.cos(rho_l))
