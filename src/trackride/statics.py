"""Static equilibrium of one station (MODEL_NOTES, "Static equilibrium").

Reading of [11] Sect. 5.1 (not reproduced in the paper): about the pivot O the arm
carries the track reaction ``(M + m_l) g`` minus the wheel weight ``m_l g`` at the
horizontal distance ``L sin(alpha_l + phi)``; the gas moment balances it::

    T(phi_st) = M g L sin(alpha_l + phi_st)

With the paper's constant lever (``lever="constant"``) the gas moment is
``P(x) A L_o`` (Eqs. 6-7); the mechanism itself carries ``P(x) A f1(phi)``
(``lever="mechanism"``), the virtual-work moment a multibody model sees. When the
station gives no ``lever_arm_m``, L_o is defined as f1(phi_st) and the two readings
share one equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .errors import EquilibriumError
from .gas_spring import gas_force, gas_pressure
from .kinematics import strut_compression, strut_lever

__all__ = ["Equilibrium", "equilibrium", "load_moment", "gas_moment_at", "LEVER_MODES"]

LEVER_MODES = ("constant", "mechanism")


@dataclass(frozen=True)
class Equilibrium:
    """A station at rest on flat ground.

    phi_st_rad: arm rotation from full rebound [rad]; x_st_m: strut compression [m];
    rho_l_rad: arm angle from the downward vertical, alpha_l + phi_st [rad];
    lever_arm_m: the L_o the model uses [m] (derived = f1(phi_st) when the station gave
    none); pressure_pa: static gas pressure [Pa]; moment_nm: static gas moment T_st
    [N m]; lever: "constant" or "mechanism"; lever_derived: whether L_o was derived.
    """

    phi_st_rad: float
    x_st_m: float
    rho_l_rad: float
    lever_arm_m: float
    pressure_pa: float
    moment_nm: float
    lever: str
    lever_derived: bool

    def as_dict(self) -> dict:
        """The static state as report keys with units (degrees at this boundary)."""
        return {
            "static_arm_angle_deg": math.degrees(self.phi_st_rad),
            "static_arm_angle_from_vertical_deg": math.degrees(self.rho_l_rad),
            "static_strut_compression_m": self.x_st_m,
            "static_gas_pressure_pa": self.pressure_pa,
            "lever_arm_m": self.lever_arm_m,
            "lever_arm_derived": self.lever_derived,
        }


def load_moment(phi, station):
    """Moment of the sprung load about O [N m]: M g L sin(alpha_l + phi)."""
    s = station
    return s.sprung_mass_kg * s.gravity_mps2 * s.arm_length_m * np.sin(s.arm_angle_rebound_rad + phi)


def gas_moment_at(phi, station, lever):
    """Gas moment about O [N m] at arm rotation ``phi`` [rad] for the lever reading ``lever``."""
    force = gas_force(strut_compression(phi, station), station)
    if lever == "mechanism" or station.lever_arm_m is None:
        return force * strut_lever(phi, station)
    return force * station.lever_arm_m


def equilibrium(station, lever="constant"):
    """Solve the static equilibrium (see module docstring) for one lever reading.

    The root is the first stable crossing (gas moment rising through the load moment)
    in ``[0, bump stop]``; solved with Brent's method to machine precision.
    Raises :class:`EquilibriumError` when there is none inside the stroke.
    """
    if lever not in LEVER_MODES:
        raise ValueError(f"lever = {lever!r}: allowed values are {', '.join(LEVER_MODES)}")
    s = station
    phi_max = s.bump_stop_angle_rad

    def residual(phi):
        return float(gas_moment_at(phi, s, lever) - load_moment(phi, s))

    r0 = residual(0.0)
    if r0 >= 0.0:
        raise EquilibriumError(
            f"charging_pressure_pa = {s.charging_pressure_pa:g}: at full rebound the gas moment "
            f"{gas_moment_at(0.0, s, lever):.6g} N m already carries the load moment "
            f"{load_moment(0.0, s):.6g} N m of sprung_mass_kg = {s.sprung_mass_kg:g}; the station "
            "would rest on its rebound stop (allowed: a load that compresses the strut)"
        )
    grid = np.linspace(0.0, phi_max, 4001)
    values = gas_moment_at(grid, s, lever) - load_moment(grid, s)
    crossing = np.nonzero((values[:-1] < 0.0) & (values[1:] >= 0.0))[0]
    if crossing.size == 0:
        raise EquilibriumError(
            f"sprung_mass_kg = {s.sprung_mass_kg:g}: the gas cannot carry this load "
            f"(charging_pressure_pa = {s.charging_pressure_pa:g}); its moment stays below the load "
            f"moment up to the bump stop at {np.degrees(phi_max):.2f} deg "
            "(allowed: a load whose equilibrium lies inside the stroke)"
        )
    i = int(crossing[0])
    phi_st = brentq(residual, grid[i], grid[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    x_st = float(strut_compression(phi_st, s))
    derived = s.lever_arm_m is None
    # With the mechanism lever the paper's L_o is replaced by f1; it is reported as f1(phi_st).
    lever_m = float(strut_lever(phi_st, s)) if (derived or lever == "mechanism") else s.lever_arm_m
    return Equilibrium(
        phi_st_rad=float(phi_st),
        x_st_m=x_st,
        rho_l_rad=float(s.arm_angle_rebound_rad + phi_st),
        lever_arm_m=lever_m,
        pressure_pa=float(gas_pressure(x_st, s)),
        moment_nm=float(gas_moment_at(phi_st, s, lever)),
        lever=lever,
        lever_derived=derived,
    )
