"""Small-motion linearisation of a station model about static equilibrium.

From the leading terms of the paper's series at phi_l = 0 (Eqs. 11, 14, 18-19), in
coordinates q = [X, phi_l]:

    M0 = [[M + m_l,        m_l L sin rho],      K0 = [[k_t,            k_t L sin rho],
          [m_l L sin rho,  m_l L^2     ]]             [k_t L sin rho,  k_gas + k_t L^2 sin^2 rho - k_g]]

    C0 = [[0, 0], [0, c f1 L_o]]

with k_gas = K(0) = T_st n f1 / l2 (the first term of Eq. 11) for the constant lever,
k_g = M g L cos rho when gravity is restored. With the mechanism lever the gas
stiffness is d(F f1)/dphi = F' f1^2 + F f1'. The two modes are the hull bounce (low)
and the wheel hop (high).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eig, eigh

from .gas_spring import series_constants
from .kinematics import strut_lever

__all__ = ["LinearModel", "linearize", "finite_difference_jacobian"]


@dataclass(frozen=True)
class LinearModel:
    """Mass M0 [kg, kg m, kg m^2], damping C0 and stiffness K0 (SI) in q = [X, phi_l]."""

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies [Hz], ascending (bounce, wheel hop)."""
        w2 = eigh(self.stiffness, self.mass, eigvals_only=True)
        return np.sqrt(w2) / (2 * np.pi)

    def state_matrix(self) -> np.ndarray:
        """The linear state matrix in the paper's state order Z = [u1, u2, phi_l, X]."""
        minv = np.linalg.inv(self.mass)
        # q = [X, phi], qdot = [u2, u1]; build in [qdot, q] then permute
        a = np.block([[-minv @ self.damping, -minv @ self.stiffness], [np.eye(2), np.zeros((2, 2))]])
        order = [1, 0, 3, 2]  # [u1, u2, phi, X] from [u2, u1, X, phi]
        return a[np.ix_(order, order)]

    def damped_modes(self):
        """(damped natural frequency [Hz], damping ratio [-]) of each oscillatory mode, ascending."""
        lam = eig(self.state_matrix(), right=False)
        lam = lam[lam.imag > 0]
        wn = np.abs(lam)
        order = np.argsort(wn)
        return lam.imag[order] / (2 * np.pi), (-lam.real / wn)[order]


def linearize(model) -> LinearModel:
    """Analytic linearisation of a :class:`~trackride.models.base.StationModel` (module docstring)."""
    s = model.station
    rho, L, m_l, k_t = model.rho, model.L, model.m_l, model.k_t
    f1 = float(strut_lever(model.phi_st, s))
    l2, _ = series_constants(model.x_st, model.lever_arm, s)
    n = s.polytropic_index
    force_st = model.eq.pressure_pa * s.piston_area_m2
    if model.lever_mode == "constant":
        k_gas = model.eq.moment_nm * n * f1 / l2
        c_rot = s.damping_ns_per_m * f1 * model.lever_arm
    else:
        h = 1e-6
        df1 = float(strut_lever(model.phi_st + h, s) - strut_lever(model.phi_st - h, s)) / (2 * h)
        k_gas = force_st * n / l2 * f1**2 + force_st * df1
        c_rot = s.damping_ns_per_m * f1**2
    ls = L * np.sin(rho)
    k_g = model.mgl * np.cos(rho) if model.gravity else 0.0
    mass = np.array([[model.m_total, m_l * ls], [m_l * ls, m_l * L**2]])
    stiffness = np.array([[k_t, k_t * ls], [k_t * ls, k_gas + k_t * ls**2 - k_g]])
    damping = np.array([[0.0, 0.0], [0.0, c_rot]])
    return LinearModel(mass, damping, stiffness)


def finite_difference_jacobian(model, step=1e-7) -> np.ndarray:
    """d(dZ/dt)/dZ at static equilibrium by central differences of the model's own right-hand side."""
    z0 = model.initial_state()
    jac = np.empty((4, 4))
    scale = np.array([1.0, 0.1, 0.1, 0.01])
    for j in range(4):
        dz = np.zeros(4)
        dz[j] = step * scale[j]
        jac[:, j] = (model.rhs(0.0, z0 + dz, 0.0) - model.rhs(0.0, z0 - dz, 0.0)) / (2 * dz[j])
    return jac
