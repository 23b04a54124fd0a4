"""The paper's non-linear state-space model, Eq. (20) as corrected in MODEL_NOTES.

    M1(Z) dZ/dt = A(phi_l, u1) Z + B(phi_l) U + G(Z, U),   Z = [u1, u2, phi_l, X], U = [Y]

with (MODEL_NOTES, misprints 2 and 3)

    M1 = [[m_l L_phi, M + m_l, 0, 0],
          [m_l L^2,   m_l L_phi, 0, 0],
          [0, 0, 1, 0],
          [0, 0, 0, 1]]
    A  = [[-m_l L u1 cos(rho_l + phi_l), 0, -k_t(phi_l),                 -k_t],
          [-c f1 L_o,                     0, -{K(phi_l) + k_t1(phi_l)},   -k_t L_phi],
          [1, 0, 0, 0],
          [0, 1, 0, 0]]
    B  = [k_t, k_t L_phi, 0, 0]^T

K(phi_l) is the truncated binomial series of Eq. (11) (``series_terms``, default 5),
k_t(phi_l) the Taylor series of Eq. (14) with the cosine-series sign of misprint 1,
k_t1 = k_t(phi_l) L_phi. Row 0 is Eq. (18), row 1 Eq. (19).

``G`` is not in the paper: it carries what its linear form cannot, and is zero in the
paper's configuration (bilateral track, stops clear): the departure of a unilateral
track from the linear spring, and the stop moments. The options of
:class:`~trackride.models.base.StationModel` stay inside the paper's form: with
``lever="mechanism"`` the gas and damper terms of row 1 use f1(phi) for L_o; with
``gravity=True`` row 1 gains the dropped gravity stiffness k_g(phi_l) (Taylor series
like Eq. 14), A[1, 2] = -{K + k_t1 - k_g}.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..gas_spring import series_stiffness
from ..kinematics import secant_factor, strut_lever, wheel_lever
from .base import StationModel

__all__ = ["StateSpaceModel", "track_series_stiffness", "gravity_series_stiffness"]


def _cos_series(phi):
    """Taylor series of cos(phi) as printed in Sect. 5.2: 1 - phi^2/2 + phi^4/24."""
    return 1.0 - phi**2 / 2.0 + phi**4 / 24.0


def _sin_series(phi):
    """Taylor series of sin(phi) as printed in Sect. 5.2: phi - phi^3/6 + phi^5/120."""
    return phi - phi**3 / 6.0 + phi**5 / 120.0


def track_series_stiffness(phi_l, rho_l, arm_length_m, k_t):
    """Eq. (14): k_t(phi_l) [N/rad] with k_t X_phi = k_t(phi_l) phi_l (misprint 1 corrected).

    k_t(phi) = k1 {phi/2 - phi^3/24} + k2 {1 - phi^2/6 + phi^4/120},
    k1 = k_t L cos(rho_l), k2 = k_t L sin(rho_l). It is Eq. (13),
    k1 (1 - cos_series) + k2 sin_series, divided by phi.
    """
    phi = np.asarray(phi_l, dtype=float)
    k1 = k_t * arm_length_m * np.cos(rho_l)
    k2 = k_t * arm_length_m * np.sin(rho_l)
    return k1 * (phi / 2.0 - phi**3 / 24.0) + k2 * (1.0 - phi**2 / 6.0 + phi**4 / 120.0)


def gravity_series_stiffness(phi_l, rho_l, mgl):
    """k_g(phi_l) [N m/rad]: M g L (sin(rho+phi) - sin rho) / phi with the Sect. 5.2 series.

    sin(rho+phi) - sin(rho) = sin(rho)(cos phi - 1) + cos(rho) sin(phi).
    """
    phi = np.asarray(phi_l, dtype=float)
    return mgl * (np.sin(rho_l) * (-phi / 2.0 + phi**3 / 24.0) + np.cos(rho_l) * (1.0 - phi**2 / 6.0 + phi**4 / 120.0))


class StateSpaceModel(StationModel):
    """Eq. (20): the paper's non-linear state-space model (see module docstring)."""

    name = "state-space"

    def __init__(self, station, *, series_terms=5, **options):
        if isinstance(series_terms, bool) or not isinstance(series_terms, int) or series_terms < 1:
            raise ParameterError(f"series_terms = {series_terms!r}: must be a whole number >= 1")
        super().__init__(station, **options)
        self.series_terms = series_terms

    # ---- the pieces of Eqs. (11) and (14) --------------------------------------------

    def wheel_rise(self, phi_l):
        """Eqs. (13)-(14): X_phi = k_t(phi_l) phi_l / k_t [m]."""
        return track_series_stiffness(phi_l, self.rho, self.L, 1.0) * phi_l

    def gas_stiffness(self, phi_l):
        """K(phi_l) of Eq. (11) [N m/rad] (with the mechanism lever: its f1 counterpart)."""
        f = secant_factor(phi_l, self.phi_st, self.station)
        k = series_stiffness(phi_l, f, self.x_st, self.lever_arm, self.station, self.series_terms)
        if self.lever_mode == "constant":
            return k
        # T_l - T_st = (F - F_st) f1 + F_st (f1 - f1_st); the series gives (F - F_st) L_o.
        f1 = strut_lever(self.phi_st + phi_l, self.station)
        f_st = self.eq.moment_nm / self.lever_arm
        phi = np.asarray(phi_l, dtype=float)
        small = np.abs(phi) < 1e-6
        h = 1e-6
        df1 = np.where(
            small,
            (strut_lever(self.phi_st + h, self.station) - strut_lever(self.phi_st - h, self.station)) / (2 * h),
            (f1 - self.lever_arm) / np.where(small, 1.0, phi),
        )
        return k * f1 / self.lever_arm + f_st * df1

    def gas_restoring_moment(self, phi_l):
        """Eq. (11): T_l - T_st = K(phi_l) phi_l [N m]."""
        return self.gas_stiffness(phi_l) * phi_l

    def gravity_moment(self, phi_l):
        return gravity_series_stiffness(phi_l, self.rho, self.mgl) * phi_l

    # ---- Eq. (20) -----------------------------------------------------------------------

    def M1(self, z):
        """M1 of Eq. (20) at state(s) ``z`` (..., 4): shape (..., 4, 4)."""
        z = np.asarray(z, dtype=float)
        L_phi = wheel_lever(z[..., 2], self.rho, self.L)
        out = np.zeros(z.shape[:-1] + (4, 4))
        out[..., 0, 0] = self.m_l * L_phi
        out[..., 0, 1] = self.m_total
        out[..., 1, 0] = self.m_l * self.L**2
        out[..., 1, 1] = self.m_l * L_phi
        out[..., 2, 2] = 1.0
        out[..., 3, 3] = 1.0
        return out

    def A(self, z):
        """A(phi_l) of Eq. (20) at state(s) ``z`` (..., 4): shape (..., 4, 4)."""
        z = np.asarray(z, dtype=float)
        u1, phi_l = z[..., 0], z[..., 2]
        L_phi = wheel_lever(phi_l, self.rho, self.L)
        k_t_phi = track_series_stiffness(phi_l, self.rho, self.L, self.k_t)
        k_t1 = k_t_phi * L_phi
        stiffness = self.gas_stiffness(phi_l) + k_t1
        if self.gravity:
            stiffness = stiffness - gravity_series_stiffness(phi_l, self.rho, self.mgl)
        f1 = strut_lever(self.phi_st + phi_l, self.station)
        out = np.zeros(z.shape[:-1] + (4, 4))
        out[..., 0, 0] = -self.m_l * self.L * u1 * np.cos(self.rho + phi_l)
        out[..., 0, 2] = -k_t_phi
        out[..., 0, 3] = -self.k_t
        out[..., 1, 0] = -self.station.damping_ns_per_m * f1 * self.lever(phi_l)
        out[..., 1, 2] = -stiffness
        out[..., 1, 3] = -self.k_t * L_phi
        out[..., 2, 0] = 1.0
        out[..., 3, 1] = 1.0
        return out

    def B(self, z):
        """B(phi_l) of Eq. (20) at state(s) ``z`` (..., 4): shape (..., 4) (one input, Y)."""
        z = np.asarray(z, dtype=float)
        L_phi = wheel_lever(z[..., 2], self.rho, self.L)
        out = np.zeros(z.shape[:-1] + (4,))
        out[..., 0] = self.k_t
        out[..., 1] = self.k_t * L_phi
        return out

    def G(self, z, Y):
        """Non-smooth forces outside the paper's form (unilateral contact, stops): shape (..., 4)."""
        z = np.asarray(z, dtype=float)
        phi_l, X = z[..., 2], z[..., 3]
        L_phi = wheel_lever(phi_l, self.rho, self.L)
        dF = self.contact_correction(phi_l, X, Y)
        out = np.zeros(z.shape[:-1] + (4,))
        out[..., 0] = dF
        out[..., 1] = dF * L_phi + self.stop_moment(phi_l)
        return out

    def derivatives(self, Z, Y):
        """Eq. (20): dZ/dt = M1^-1 (A Z + B U + G), a linear solve at each state."""
        Z = np.asarray(Z, dtype=float)
        Y = np.asarray(Y, dtype=float)
        rhs = (self.A(Z) @ Z[..., None])[..., 0] + self.B(Z) * Y[..., None] + self.G(Z, Y)
        return np.linalg.solve(self.M1(Z), rhs[..., None])[..., 0]
