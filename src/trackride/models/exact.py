"""The exact counterpart of the state-space model: the same physics, no series.

The equations of :mod:`trackride.models.base` with

* T_l - T_st from Eq. (10) exactly (constant lever), or F(x) f1(phi) - T_st with the
  mechanism lever, x from Eq. (1) exactly;
* X_phi = L cos(rho_l) - L cos(rho_l + phi_l) exactly (Sect. 5.2, no Eq. 13 series);
* the gravity variation M g L (sin(rho_l + phi_l) - sin rho_l) exactly when restored.

With the paper's options (bilateral track, constant L_o, gravity dropped) it is what
Eq. (20) becomes as ``series_terms -> infinity`` and the Sect. 5.2 trigonometric series
are replaced by their functions. With c = 0 and the stops clear it is conservative;
:meth:`ExactModel.energy` gives the conserved energy.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad

from ..gas_spring import gas_energy, gas_force, restoring_moment_exact
from ..kinematics import strut_compression, strut_lever, wheel_lever, wheel_rise
from .base import StationModel

__all__ = ["ExactModel"]


class ExactModel(StationModel):
    """Eqs. (12) and (16) with exact Eq. (10) and exact trigonometry (see module docstring)."""

    name = "exact"

    def wheel_rise(self, phi_l):
        return wheel_rise(phi_l, self.rho, self.L)

    def gas_restoring_moment(self, phi_l):
        phi = self.phi_st + np.asarray(phi_l, dtype=float)
        x = strut_compression(phi, self.station)
        if self.lever_mode == "constant":
            return restoring_moment_exact(x - self.x_st, self.x_st, self.lever_arm, self.station)
        return gas_force(x, self.station) * strut_lever(phi, self.station) - self.eq.moment_nm

    def gravity_moment(self, phi_l):
        phi = np.asarray(phi_l, dtype=float)
        return self.mgl * (np.sin(self.rho + phi) - np.sin(self.rho))

    def energy(self, Z, Y):
        """Mechanical energy about static equilibrium [J] at states Z (N, 4) and inputs Y (N,).

        Kinetic energy of hull and lumped wheel, the track's potential relative to its
        static compression, the gas potential int_0^phi_l (T_l - T_st) dphi, the stops'
        potential, and with ``gravity=True`` the potential of the restored gravity
        moment. Conserved when c = 0 and Y is constant.
        """
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        Y = np.broadcast_to(np.asarray(Y, dtype=float), Z.shape[:1])
        u1, u2, phi_l, X = Z.T
        L_phi = wheel_lever(phi_l, self.rho, self.L)
        kinetic = 0.5 * self.m_total * u2**2 + self.m_l * L_phi * u2 * u1 + 0.5 * self.m_l * self.L**2 * u1**2
        rise = X + self.wheel_rise(phi_l) - Y  # wheel rise relative to the ground, from static
        s0 = self.preload_m
        if self.contact == "bilateral":
            track = 0.5 * self.k_t * rise**2
        else:
            track = np.where(rise <= s0, 0.5 * self.k_t * rise**2, 0.5 * self.k_t * s0**2 + self.k_t * s0 * (rise - s0))
        if self.lever_mode == "mechanism":
            x = strut_compression(self.phi_st + phi_l, self.station)
            gas = gas_energy(x, self.station) - gas_energy(self.x_st, self.station) - self.eq.moment_nm * phi_l
        else:
            gas = np.array(
                [quad(lambda p: float(self.gas_restoring_moment(p)), 0.0, pl, epsabs=1e-9, epsrel=1e-12, limit=200)[0] for pl in phi_l]
            )
        stops = 0.0
        if self.stops:
            k = self.station.stop_stiffness
            stops = 0.5 * k * (np.maximum(self.phi_rebound - phi_l, 0.0) ** 2 + np.maximum(phi_l - self.phi_bump, 0.0) ** 2)
        grav = 0.0
        if self.gravity:
            grav = self.mgl * (np.cos(self.rho + phi_l) - np.cos(self.rho) + phi_l * np.sin(self.rho))
        return kinetic + track + gas + stops + grav
