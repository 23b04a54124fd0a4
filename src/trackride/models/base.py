"""What the single-station models share: state layout, options, force laws, signals.

State ``Z = [u1, u2, phi_l, X] = [dphi_l/dt, dX/dt, phi_l, X]`` (the paper's Eq. 20
order), SI units (rad/s, m/s, rad, m), about static equilibrium, X positive up.

Every model writes the two equations of motion of the 2-DOF station (hull bounce X,
arm rotation phi_l; wheel mass lumped at the wheel centre) as

    (M + m_l) X'' + m_l L_phi phi_l''      = Q_X
    m_l L_phi X'' + m_l L^2 phi_l''         = Q_phi

with (Eqs. 12 and 16 and MODEL_NOTES "Gravity and the multibody model")

    Q_X   = -m_l L phi_l'^2 cos(rho_l + phi_l) + dF_track
    Q_phi = dF_track L_phi - (T_l - T_st) - c f1 phi_l' * lever + M_stops [+ M_gravity]

where ``dF_track = F_track(s) - k_t s_0`` is the track force on the wheel less its
static value (``s`` = track compression, ``s_0 = (M + m_l) g / k_t``), bilateral:
``-k_t (X + X_phi - Y)``. ``lever`` is the paper's constant L_o (``lever="constant"``)
or the true f1(phi) (``lever="mechanism"``, the strut moment a mechanism carries).
``M_gravity = M g L (sin(rho_l + phi_l) - sin rho_l)`` is the variation of the static
load's moment that the paper's Eqs. (12)-(20) drop (``gravity=False``, the paper's
form); ``gravity=True`` restores it. The static load itself is carried exactly.

The models differ in how they evaluate X_phi (track deflection), T_l - T_st and
M_gravity: the state-space model uses the paper's series (Eqs. 11, 13-14), the exact
model the exact functions.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import GasVolumeExhaustedError, KinematicsError, ParameterError
from ..forces import CONTACT_MODES, ElasticStop, LinearDamper, track_law
from ..gas_spring import gas_pressure
from ..kinematics import strut_compression, strut_lever, wheel_lever
from ..statics import LEVER_MODES

__all__ = ["StationModel", "STATE_LABELS", "SERIES_RANGE_RAD", "signal_layout"]

STATE_LABELS = ("arm_rate_radps", "bounce_velocity_mps", "arm_angle_rad", "bounce_m")
#: The paper's series are meant for |phi_l| within 30 deg of static (Sect. 4.1).
SERIES_RANGE_RAD = math.radians(30.0)


class StationModel:
    """Base class: options, force laws and the generalized-force assembly of the module docstring.

    Parameters
    ----------
    station : Station
    contact : "bilateral" (the paper's linear track) or "unilateral" (no tension: lift-off)
    stops : whether the rebound and bump stops act (elastic, see :mod:`trackride.station`)
    lever : "constant" (the paper's L_o) or "mechanism" (f1(phi), the true strut lever)
    gravity : restore the gravity terms the paper drops (False = the paper's form)
    """

    name = "base"

    def __init__(self, station, *, contact="bilateral", stops=True, lever="constant", gravity=False):
        if contact not in CONTACT_MODES:
            raise ParameterError(f"contact = {contact!r}: allowed values are {', '.join(CONTACT_MODES)}")
        if lever not in LEVER_MODES:
            raise ParameterError(f"lever = {lever!r}: allowed values are {', '.join(LEVER_MODES)}")
        if not isinstance(stops, bool):
            raise ParameterError(f"stops = {stops!r}: must be True or False")
        if not isinstance(gravity, bool):
            raise ParameterError(f"gravity = {gravity!r}: must be True or False")
        s = station
        self.station = s
        self.contact = contact
        self.stops = stops
        self.lever_mode = lever
        self.gravity = gravity
        self.eq = s.equilibrium_for(lever)
        self.phi_st = self.eq.phi_st_rad
        self.x_st = self.eq.x_st_m
        self.rho = self.eq.rho_l_rad
        self.lever_arm = self.eq.lever_arm_m
        self.track = track_law(contact, s.track_stiffness_n_per_m)
        self.stop = ElasticStop(s.stop_stiffness)
        self.damper = LinearDamper(s.damping_ns_per_m)
        self.preload_m = (s.sprung_mass_kg + s.unsprung_mass_kg) * s.gravity_mps2 / s.track_stiffness_n_per_m
        self.m_total = s.sprung_mass_kg + s.unsprung_mass_kg
        self.m_l = s.unsprung_mass_kg
        self.L = s.arm_length_m
        self.k_t = s.track_stiffness_n_per_m
        self.phi_rebound = -self.phi_st  # phi_l at full rebound
        self.phi_bump = s.bump_stop_angle_rad - self.phi_st  # phi_l at the bump stop
        self.mgl = s.sprung_mass_kg * s.gravity_mps2 * s.arm_length_m

    # ---- pieces each model defines -------------------------------------------------

    def wheel_rise(self, phi_l):
        """X_phi [m] as the model evaluates it."""
        raise NotImplementedError

    def gas_restoring_moment(self, phi_l):
        """T_l - T_st [N m] as the model evaluates it (lever included)."""
        raise NotImplementedError

    def gravity_moment(self, phi_l):
        """M g L (sin(rho+phi_l) - sin rho) [N m] as the model evaluates it."""
        raise NotImplementedError

    # ---- shared pieces --------------------------------------------------------------

    def initial_state(self):
        """At rest at static equilibrium: Z = 0."""
        return np.zeros(4)

    def lever(self, phi_l):
        """The strut lever about O [m]: L_o, or f1(phi_st + phi_l) with the mechanism lever."""
        if self.lever_mode == "mechanism":
            return strut_lever(self.phi_st + phi_l, self.station)
        return self.lever_arm + 0.0 * np.asarray(phi_l, dtype=float)

    def strut_rate(self, phi_l, u1):
        """Eq. (3): piston velocity dx/dt = f1 dphi/dt [m/s]."""
        return strut_lever(self.phi_st + phi_l, self.station) * u1

    def damper_moment(self, phi_l, u1):
        """Damper moment about O [N m]: c f1 phi_l' times the lever (Eq. 16: c x' L_o)."""
        return self.damper(None, self.strut_rate(phi_l, u1)) * self.lever(phi_l)

    def track_compression(self, phi_l, X, Y):
        """Total track compression s [m] = s_0 - (X + X_phi - Y)."""
        return self.preload_m - (X + self.wheel_rise(phi_l) - Y)

    def track_force(self, phi_l, X, Y):
        """Track force on the wheel [N], positive up (compressive)."""
        return self.track(self.track_compression(phi_l, X, Y))

    def stop_moment(self, phi_l):
        """Moment of the rebound and bump stops on the arm [N m], positive towards bump."""
        if not self.stops:
            return 0.0 * np.asarray(phi_l, dtype=float)
        return self.stop(self.phi_rebound - phi_l) - self.stop(phi_l - self.phi_bump)

    def contact_correction(self, phi_l, X, Y):
        """F_track(s) - k_t s [N]: the departure of the track law from the linear spring."""
        s = self.track_compression(phi_l, X, Y)
        return self.track(s) - self.k_t * s

    def check_state(self, t, z):
        """Raise a typed error if the strut left its physical range at time ``t`` [s]."""
        phi = self.phi_st + z[2]
        x = strut_compression(phi, self.station)
        if not np.isfinite(x) or not strut_lever(phi, self.station) > 0.0:
            raise KinematicsError(
                f"t = {t:.6g} s: the arm reached {math.degrees(phi):.2f} deg from full rebound, past the dead "
                "point of the slider-crank of Eq. (1) (f1 <= 0 or not assembled): arm past its stops",
                time_s=t,
            )
        if self.station.gas_volume_m3 - self.station.piston_area_m2 * x <= 0.0:
            raise GasVolumeExhaustedError(
                f"t = {t:.6g} s: strut compression {x:.4g} m exhausts the gas volume "
                f"(gas_volume_m3 = {self.station.gas_volume_m3:g}) at arm rotation {math.degrees(phi):.2f} deg",
                time_s=t,
            )

    def generalized_forces(self, z, Y):
        """(Q_X, Q_phi) of the module docstring [N, N m] at states ``z`` (..., 4) and input Y [m]."""
        u1, phi_l, X = z[..., 0], z[..., 2], z[..., 3]
        L_phi = wheel_lever(phi_l, self.rho, self.L)
        dF = self.track_force(phi_l, X, Y) - self.k_t * self.preload_m
        q_x = -self.m_l * self.L * u1**2 * np.cos(self.rho + phi_l) + dF
        q_phi = (
            dF * L_phi
            - self.gas_restoring_moment(phi_l)
            - self.damper_moment(phi_l, u1)
            + self.stop_moment(phi_l)
        )
        if self.gravity:
            q_phi = q_phi + self.gravity_moment(phi_l)
        return q_x, q_phi

    def accelerations(self, z, Y):
        """(X'', phi_l'') [m/s^2, rad/s^2] from the 2x2 mass matrix, vectorized over states."""
        q_x, q_phi = self.generalized_forces(z, Y)
        L_phi = wheel_lever(z[..., 2], self.rho, self.L)
        a, b, d = self.m_total, self.m_l * L_phi, self.m_l * self.L**2
        det = a * d - b * b
        return (d * q_x - b * q_phi) / det, (a * q_phi - b * q_x) / det

    def derivatives(self, Z, Y):
        """dZ/dt [rad/s^2, m/s^2, rad/s, m/s] at states Z (..., 4) and inputs Y [m], vectorized."""
        x_dd, phi_dd = self.accelerations(Z, Y)
        return np.stack(np.broadcast_arrays(phi_dd, x_dd, Z[..., 0], Z[..., 1]), axis=-1)

    def rhs(self, t, z, Y):
        """dZ/dt at one state (4,) and input Y [m] at time ``t`` [s] (the integrator's call)."""
        return self.derivatives(z, Y)

    def signals(self, t, Z, Y, dZ=None):
        """Labelled time series of a run from sampled states Z (N, 4) and inputs Y (N,).

        ``dZ`` are the derivatives at the samples when the integrator already has them.
        """
        u1, phi_l, X = Z[:, 0], Z[:, 2], Z[:, 3]
        if dZ is None:
            dZ = self.derivatives(Z, Y)
        phi = self.phi_st + phi_l
        x_rate = self.strut_rate(phi_l, u1)
        return signal_layout(
            self.station, self.damper, t, Y, Z, dZ[:, 1], dZ[:, 0], phi, X + self.wheel_rise(phi_l),
            strut_compression(phi, self.station), x_rate, self.track_force(phi_l, X, Y), self.stop_moment(phi_l),
        )


def signal_layout(station, damper, t, Y, Z, bounce_acc, arm_acc, phi, wheel_rise, x, x_rate, track_force, stop_moment):
    """The labelled signals of a run (the columns of timeseries.csv), from what every model provides.

    The gas pressure comes from Eq. (4) at the strut compression ``x`` [m]; the damper force
    from the ``damper`` law at the strut velocity ``x_rate`` [m/s].
    """
    pressure = gas_pressure(x, station)
    gas = pressure * station.piston_area_m2
    damping = damper(x, x_rate)
    return {
        "time_s": t,
        "terrain_m": Y,
        "bounce_m": Z[:, 3],
        "bounce_velocity_mps": Z[:, 1],
        "bounce_acceleration_mps2": bounce_acc,
        "arm_angle_rad": Z[:, 2],
        "arm_rate_radps": Z[:, 0],
        "arm_acceleration_radps2": arm_acc,
        "arm_angle_from_rebound_rad": phi,
        "wheel_rise_m": wheel_rise,
        "strut_compression_m": x,
        "strut_velocity_mps": x_rate,
        "gas_pressure_pa": pressure,
        "gas_force_n": gas,
        "damper_force_n": damping,
        "strut_force_n": gas + damping,
        "track_force_n": track_force,
        "stop_moment_nm": stop_moment,
    }
