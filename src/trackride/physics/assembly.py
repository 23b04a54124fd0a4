"""A hull carrying N road-wheel stations: generalized forces, mass matrix and its solve.

This is the one right-hand side of every lumped model (one station or a whole vehicle,
the paper's series or the exact functions); the SciPy reference engine and the compiled
Dormand-Prince engine both call :func:`rhs`.

Coordinates (docs/vehicle.md; the single station is the case N = 1 with the hull's
bounce only). Hull: ``q_h`` = [Z] (nh = 1) or [Z, theta, psi] (nh = 3): bounce of the CG
from static [m] (up positive), pitch [rad] (nose down positive), roll [rad] (left up
positive). A hull point at (x_i, y_i) from the CG moves vertically by ``a_i . q_h`` with
``a_i = [1, -x_i, y_i]``. Station i: arm rotation from static ``phi_i`` [rad]. The state is

    z = [phi_1' .. phi_N', q_h', phi_1 .. phi_N, q_h]

which for one station is the paper's Z = [u1, u2, phi_l, X] of Eq. (20).

Equations of motion (the paper's Eqs. 12 and 16 for one station; the Lagrange equations
of docs/vehicle.md for many; the wheel mass m_i lumped at the wheel centre):

    M_hh q_h'' + sum_i m_i L_phi,i a_i phi_i''   = Q_h = sum_i a_i (dF_i - m_i L cos(rho_i + phi_i) phi_i'^2)
    m_i L_phi,i (a_i . q_h'') + m_i L^2 phi_i''  = Q_i = dF_i L_phi,i - dT_i - M_damper,i - M_act,i + M_stops,i [+ M_g,i]

with ``M_hh = diag(M_h, I_y, I_x) + sum m_i a_i a_i^T``; ``dF_i`` the track force less its
static value; ``dT_i = T_i - T_st,i`` the gas moment's variation; the damper and actuator
moments ``(c + u_c) x' lever`` and ``F_a lever`` with ``lever`` the paper's L_o or f1(phi);
``M_g,i = W_i L (sin(rho_i + phi_i) - sin rho_i)`` the variation of the static load
``W_i = F_st,i - m_i g`` carried through the arm (the paper drops it: ``gravity`` option).
The static parts balance exactly (the statics solve), so only variations appear.

The mass matrix is solved by eliminating the arms (their block is diagonal, m_i L^2):

    [M_hh - sum_i (m_i L_phi,i^2 / L^2) a_i a_i^T] q_h'' = Q_h - sum_i (L_phi,i / L^2) a_i Q_i
    phi_i'' = (Q_i - m_i L_phi,i a_i . q_h'') / (m_i L^2)

which for one station is the 2x2 solve of Eq. (20)'s M1 (``docs/misprints.md``).

The vehicle as built (``H[H_GEOM] = GEOMETRY_AS_BUILT``; docs/vehicle.md, "The vehicle as built") has its own
right-hand side, :func:`rhs_as_built`, called by :func:`rhs`: the mechanism's exact kinematics with the hull's
finite attitude from its static one, each term a function naming its item of the error budget
(:func:`swung_wheel_place`, :func:`turned_vertical`, :func:`wheel_levers`, :func:`turned_levers`,
:func:`wheel_inertia`). The notes' path does not call them.

Each station is one row of the parameter matrix ``S`` (layout ``R_*`` below, filled by
:mod:`trackride.models.lumped`); the hull is the vector ``H`` (layout ``H_*``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel
from .gas_spring import gas_pressure, restoring_moment_exact
from .belt import B_SIZE, SCRATCH_SIZE, side_tension, slack_margin
from .kinematics import strut_kinematics_c, wheel_lever, wheel_rise_c
from .laws import contact_force, contact_switch, stop_moment
from .parts import SPRING_GAS, SPRING_TORSION, damper_law_force, pchip_eval, telescopic_geometry, torsion_bar_moment
from .series import gravity_series_stiffness_k, secant_factor, series_stiffness, track_series_stiffness_k

__all__ = ["rhs", "rhs_as_built", "as_built_wheel_rise", "as_built_levers", "station_outputs", "track_compression", "track_compression_at", "hull_rise_at", "N_OUT", "OUT_NAMES", "BELT_OUT_NAMES", "belt_outputs", "belt_place", "WORK_FIXED", "WORK_PER_STATION", "OK", "FAIL_DEAD_POINT", "FAIL_VOLUME", "FAIL_STEP",
           "FAIL_NONFINITE", "N_ROW", "MAX_TERMS", "N_HULL", "work_size", "outputs"]

# ---- station row layout ------------------------------------------------------------------
(R_L, R_RHO, R_PHIST, R_ML, R_LC, R_LP, R_TH0, R_DELTA, R_AREA, R_V0, R_N, R_PREB, R_C, R_KT, R_S0, R_KSTOP,
 R_PHI_REB, R_PHI_BUMP, R_LO, R_TST, R_FST, R_L2, R_DF1, R_W, R_XST, R_X, R_Y, R_VARIANT, R_TRACK, R_STOPS,
 R_DAMPER, R_LEVER, R_GRAVITY, R_NTERMS, R_COS_TH0, R_SIN_TH0, R_LP_SIN_D, R_LP_COS_D, R_COS_RHO, R_SIN_RHO,
 R_SPRING, R_KTH, R_T0, R_CROT, R_DGEOM, R_DAX, R_DAZ, R_DHX, R_DHZ, R_CEXT, R_FBLOW, R_CBLOW, R_NTAB, R_NDTAB,
 R_COEF) = range(55)
#: Most terms of the series K(phi_l) a station row holds.
MAX_TERMS = 40
#: Most knots of a tabulated torsion-bar moment and of a tabulated damper a station row holds.
MAX_KNOTS, MAX_DAMPER_KNOTS = 32, 16
R_TAB = R_COEF + MAX_TERMS  # spring table: angles [rad], moments [N m], slopes, MAX_KNOTS each
R_DTAB = R_TAB + 3 * MAX_KNOTS  # damper table: velocities [m/s], forces [N], slopes, MAX_DAMPER_KNOTS each
# the as-built geometry (docs/vehicle.md, "The vehicle as built"): the static wheel centre's height in the hull
# frame (-cg_height_m) [m]; the static wheel height's derivatives by pitch, roll and arm rotation in the static
# attitude [m/rad]; the static wheel centre's height in space above the CG [m]
R_BZ = R_DTAB + 3 * MAX_DAMPER_KNOTS
R_H0T, R_H0P, R_H0F, R_ZW0 = range(R_BZ + 1, R_BZ + 5)
# the track system (docs/track.md): the contact's damping [N s/m] and its force at static [N]; the belt's moment on
# the arm at static [N m] (balanced by the statics); a tabulated contact's knots: its number, then deflections [m],
# forces [N] and slopes, MAX_KNOTS each
R_CT, R_FTST, R_BM0, R_NCTAB = range(R_ZW0 + 1, R_ZW0 + 5)
R_CTAB = R_NCTAB + 1
N_ROW = R_CTAB + 3 * MAX_KNOTS
VARIANT_SERIES, VARIANT_EXACT = 0, 1
LEVER_CONSTANT, LEVER_MECHANISM = 0, 1
#: Where a station's controlled damper acts (its compression coordinate and lever): along the hydro-gas strut
#: (x, lever L_o or f1), between a hull point and an arm point (telescopic), or a rotary damper on the arm,
#: carried as its equivalent at the wheel centre (travel L phi, lever L; c = c_theta / L^2).
DGEOM_STRUT, DGEOM_TELESCOPIC, DGEOM_WHEEL = 0, 1, 2
# ---- hull vector layout -------------------------------------------------------------------
#: H_GEOM: the geometry (GEOMETRY_NOTES or GEOMETRY_AS_BUILT); H_TH0, H_PSI0: the hull's static pitch and roll in
#: space [rad] (as-built: the states are measured from them); H_NBELT: the sides with a belt (0 to 2; their
#: blocks of :mod:`.belt`'s layout follow from N_HULL on, one B_SIZE each); H_RATES: 1 where a law takes the
#: ground's rate (a lossy contact's damper: the inputs then carry the rates after the heights)
H_NH, H_MASS, H_IY, H_IX, H_GEOM, H_TH0, H_PSI0, H_NBELT, H_RATES, N_HULL = range(10)
#: The lumped models' geometry: the conventions of the notes (docs/vehicle.md) or the mechanism as built.
GEOMETRY_NOTES, GEOMETRY_AS_BUILT = 0, 1

# ---- status codes -------------------------------------------------------------------------
OK, FAIL_DEAD_POINT, FAIL_VOLUME, FAIL_STEP, FAIL_NONFINITE = 0, 1, 2, 3, 4

#: Below this |phi_l| [rad] the secant (f1 - L_o) / phi_l of the mechanism lever uses its limit.
_DF1_SMALL_RAD = 1e-6


@kernel(inline=True)
def strut_state(row, phi_l):
    """Strut compression x [m] and lever f1 [m/rad] (Eqs. 1 and 3) at phi_st + phi_l, and a status code.

    FAIL_DEAD_POINT where the slider-crank is not assembled or f1 <= 0 (past its dead
    point), FAIL_VOLUME where the compression exhausts the gas volume.
    """
    x, f1 = strut_kinematics_c(row[R_PHIST] + phi_l, row[R_LC], row[R_LP], row[R_TH0], row[R_COS_TH0], row[R_SIN_TH0],
                               row[R_LP_SIN_D], row[R_LP_COS_D])
    if not (f1 > 0.0):  # also NaN: not assembled
        return x, f1, FAIL_DEAD_POINT
    if not (row[R_V0] - row[R_AREA] * x > 0.0):
        return x, f1, FAIL_VOLUME
    return x, f1, OK


@kernel(inline=True)
def arm_wheel_rise(row, phi_l):
    """X_phi [m]: Eqs. (13)-(14) series (state-space) or the exact Sect. 5.2 geometry."""
    L = row[R_L]
    if row[R_VARIANT] == VARIANT_SERIES:  # Eqs. (13)-(14): k_t(phi_l) phi_l / k_t with k1 / k_t = L cos rho ...
        return track_series_stiffness_k(phi_l, L * row[R_COS_RHO], L * row[R_SIN_RHO]) * phi_l
    return wheel_rise_c(phi_l, row[R_RHO], row[R_COS_RHO], L)


@kernel(inline=True)
def gas_series_stiffness(row, phi_l, x, f1):
    """K(phi_l) [N m/rad] of Eq. (11) with the secant factor of Eq. (2) at compression ``x``; with the
    mechanism lever its f1 counterpart: T_l - T_st = (F - F_st) f1 + F_st (f1 - f1_st), the series
    giving (F - F_st) L_o."""
    f = secant_factor(phi_l, x - row[R_XST], row[R_PHIST], row[R_LC], row[R_LP], row[R_TH0], row[R_DELTA])
    n_terms = int(row[R_NTERMS])
    k_gas = series_stiffness(phi_l, f, row[R_L2], row[R_TST], row[R_COEF:R_COEF + n_terms])
    if row[R_LEVER] == LEVER_MECHANISM:
        if abs(phi_l) < _DF1_SMALL_RAD:
            df1 = row[R_DF1]
        else:
            df1 = (f1 - row[R_LO]) / phi_l
        k_gas = k_gas * f1 / row[R_LO] + row[R_FST] * df1
    return k_gas


@kernel(inline=True)
def gas_restoring_moment(row, phi_l, x, f1):
    """T_l - T_st [N m]: Eq. (11) series, K(phi_l) phi_l, or Eq. (10) exact; with the mechanism lever F(x) f1 - T_st."""
    if row[R_VARIANT] == VARIANT_SERIES:
        return gas_series_stiffness(row, phi_l, x, f1) * phi_l
    if row[R_LEVER] == LEVER_MECHANISM:
        return gas_pressure(x, row[R_AREA], row[R_V0], row[R_N], row[R_PREB]) * row[R_AREA] * f1 - row[R_TST]
    return restoring_moment_exact(x - row[R_XST], row[R_L2], row[R_TST], row[R_N])


@kernel(inline=True)
def gravity_moment(row, phi_l):
    """W L (sin(rho + phi_l) - sin rho) [N m], the static load's moment variation (series or exact)."""
    if row[R_GRAVITY] == 0:
        return 0.0
    wl = row[R_W] * row[R_L]
    if row[R_VARIANT] == VARIANT_SERIES:
        return gravity_series_stiffness_k(phi_l, wl * row[R_SIN_RHO], wl * row[R_COS_RHO]) * phi_l
    return wl * (math.sin(row[R_RHO] + phi_l) - row[R_SIN_RHO])


@kernel(inline=True)
def bar_moment(row, phi):
    """A torsion bar's moment resisting bump [N m] at ``phi`` from full rebound: linear T_0 + k phi, or its
    tabulated moment (PCHIP)."""
    if row[R_SPRING] == SPRING_TORSION:
        return torsion_bar_moment(phi, row[R_KTH], row[R_T0])
    n = int(row[R_NTAB])
    return pchip_eval(phi, row[R_TAB:R_TAB + n], row[R_TAB + MAX_KNOTS:R_TAB + MAX_KNOTS + n],
                      row[R_TAB + 2 * MAX_KNOTS:R_TAB + 2 * MAX_KNOTS + n], n)


@kernel(inline=True)
def damper_coordinate(row, phi_l, x, f1):
    """The controlled damper's compression coordinate [m], its rate per arm rate d/dphi [m/rad] and the lever of
    its force about the pivot [m] (``DGEOM_*``). They differ on the strut only: its rate is f1 phi' (Eq. 3), its
    lever the paper's L_o or f1 (the ``lever`` option; Eq. 16's c x' L_o)."""
    geom = row[R_DGEOM]
    if geom == DGEOM_STRUT:
        return x, f1, (f1 if row[R_LEVER] == LEVER_MECHANISM else row[R_LO])
    if geom == DGEOM_TELESCOPIC:
        xd, lev = telescopic_geometry(row[R_PHIST] + phi_l, row[R_DAX], row[R_DAZ], row[R_DHX], row[R_DHZ])
        return xd, lev, lev
    return row[R_L] * (row[R_PHIST] + phi_l), row[R_L], row[R_L]


@kernel(inline=True)
def damper(row, c, v):
    """The controlled damper's force [N] resisting compression at compression rate ``v`` [m/s] (its law's code)."""
    n = int(row[R_NDTAB])
    return damper_law_force(int(row[R_DAMPER]), c, row[R_CEXT], row[R_FBLOW], row[R_CBLOW], v,
                            row[R_DTAB:R_DTAB + n], row[R_DTAB + MAX_DAMPER_KNOTS:R_DTAB + MAX_DAMPER_KNOTS + n],
                            row[R_DTAB + 2 * MAX_DAMPER_KNOTS:R_DTAB + 2 * MAX_DAMPER_KNOTS + n], n)


@kernel(inline=True)
def spring_state(row, phi_l):
    """(x [m], f1 [m/rad], T_l - T_st [N m], status): the spring's moment variation about static; x and f1 are
    the hydro-gas strut's (Eqs. 1 and 3), NaN for a torsion bar, whose moment is exact in every variant (its
    K(phi_l) of Eq. (11) is its own secant, no series)."""
    if row[R_SPRING] == SPRING_GAS:
        x, f1, status = strut_state(row, phi_l)
        if status != OK:
            return x, f1, 0.0, status
        return x, f1, gas_restoring_moment(row, phi_l, x, f1), OK
    return math.nan, math.nan, bar_moment(row, row[R_PHIST] + phi_l) - row[R_TST], OK


@kernel(inline=True)
def track_compression(row, phi_l, hull_rise, w):
    """The track's total compression under the wheel [m]: static compression less the wheel's rise over the
    ground, ``s = s_0 - (a_i . q_h + X_phi - w)``; the argument of the track law (and, at s = 0, the contact's
    switching function: lift-off and touch-down)."""
    return row[R_S0] - (hull_rise + arm_wheel_rise(row, phi_l) - w)


@kernel(inline=True)
def contact_load(row, s, s_rate):
    """The contact's force less its static value [N] at compression ``s`` [m] and its rate ``s_rate`` [m/s] (the
    station's track law, :func:`~.laws.contact_force`)."""
    n = int(row[R_NCTAB])
    return contact_force(int(row[R_TRACK]), s, s_rate, row[R_KT], row[R_CT], row[R_CTAB:R_CTAB + n],
                         row[R_CTAB + MAX_KNOTS:R_CTAB + MAX_KNOTS + n],
                         row[R_CTAB + 2 * MAX_KNOTS:R_CTAB + 2 * MAX_KNOTS + n], n) - row[R_FTST]


@kernel(inline=True)
def contact_switch_of(row, s, s_rate):
    """The station's damped lossy contact's switching function [N] at compression ``s`` [m] and its rate
    ``s_rate`` [m/s] (:func:`~.laws.contact_switch`: touch-down and the damper's pull-off, not the lift-off)."""
    n = int(row[R_NCTAB])
    return contact_switch(int(row[R_TRACK]), s, s_rate, row[R_KT], row[R_CT], row[R_CTAB:R_CTAB + n],
                          row[R_CTAB + MAX_KNOTS:R_CTAB + MAX_KNOTS + n],
                          row[R_CTAB + 2 * MAX_KNOTS:R_CTAB + 2 * MAX_KNOTS + n], n)


@kernel(inline=True)
def hull_rise_at(row, nh, z, q0):
    """a_i . q_h [m]: the hull's rise at the station, with the hull's coordinates at ``z[q0:q0 + nh]``."""
    rise = z[q0]
    if nh == 3:
        rise += -row[R_X] * z[q0 + 1] + row[R_Y] * z[q0 + 2]
    return rise


@kernel(inline=True)
def as_built_rise_rate(z, n, i, h_t, h_p, h_f):
    """The as-built wheel centre's rate of rise in space [m/s] from the hull's rates and the arm's, with its levers
    h_t, h_p, h_f [m/rad] (:func:`wheel_levers`) at state ``z`` (the layout of :func:`rhs`)."""
    return z[n] + h_t * z[n + 1] + h_p * z[n + 2] + h_f * z[i]


@kernel(inline=True)
def wheel_rise_and_rate(z, H, S, i):
    """Station ``i``'s wheel-centre rise from static [m] and its rate [m/s] at state ``z`` (the layout of
    :func:`rhs`), either geometry: in the notes' the hull's rise at the station plus X_phi, as built
    :func:`as_built_wheel_rise`."""
    n = S.shape[0]
    nh = int(H[H_NH])
    nq = n + nh
    row = S[i]
    phi_l = z[nq + i]
    if H[H_GEOM] == GEOMETRY_AS_BUILT:
        h_t, h_p, h_f = as_built_levers(row, H, z, nq + n, phi_l)
        return as_built_wheel_rise(row, H, z, nq + n, phi_l), as_built_rise_rate(z, n, i, h_t, h_p, h_f)
    return (hull_rise_at(row, nh, z, nq + n) + arm_wheel_rise(row, phi_l),
            hull_rise_at(row, nh, z, n) + wheel_lever(phi_l, row[R_RHO], row[R_L]) * z[i])


@kernel
def track_compression_at(z, w, H, S, i):
    """Station ``i``'s track compression [m] and its rate [m/s] at state ``z`` (the layout of :func:`rhs`) and
    ground inputs ``w`` (either geometry: the arguments of the track law in :func:`rhs`)."""
    n = S.shape[0]
    rise, rise_rate = wheel_rise_and_rate(z, H, S, i)
    w_rate = w[n + i] if H[H_RATES] > 0 else 0.0
    return S[i, R_S0] - (rise - w[i]), w_rate - rise_rate


# ---- the vehicle as built (docs/vehicle.md, "The vehicle as built") -----------------------------------------
# Hull frame: x forward, y left, z up from the CG. The hull's attitude in space is R = R_y(theta) R_x(psi)
# (z-y-x angles, yaw held), theta = theta_0 + the pitch state, psi = psi_0 + the roll state.


@kernel(inline=True)
def swung_wheel_place(row, phi_l):
    """Budget item 1, the arm's swing moves the contact point: the wheel centre in the hull frame [m], where the
    arm has swung it, (b_x, b_z) = (x_i, z_i) + d(rho + phi_l) - d(rho) with d(rho) = (-L sin rho, -L cos rho) the
    wheel from its pivot, and its rate per arm rotation d b / d phi = (-L cos, L sin)(rho + phi_l) [m/rad]."""
    L = row[R_L]
    s, c = math.sin(row[R_RHO] + phi_l), math.cos(row[R_RHO] + phi_l)
    return row[R_X] - L * (s - row[R_SIN_RHO]), row[R_BZ] - L * (c - row[R_COS_RHO]), -L * c, L * s


@kernel(inline=True)
def turned_vertical(H, theta, psi):
    """Budget items 2 and 4, the hull's rotation (from its static attitude, item 4) turns the loaded wheels and
    arms: the vertical e_z in the hull frame, R^T e_z = (-sin theta, cos theta sin psi, cos theta cos psi), and
    cos psi, sin psi (the pitch axis in the hull frame is (0, cos psi, -sin psi)); ``theta``, ``psi`` the pitch
    and roll states [rad]."""
    th, ps = H[H_TH0] + theta, H[H_PSI0] + psi
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    return -st, ct * sp, ct * cp, cp, sp


@kernel(inline=True)
def wheel_rise_in_space(row, bounce, rx, ry, rz, bx, bz):
    """Budget items 1, 2 and 4 in the track: the wheel centre's rise in space from static [m], Z + e_z . R b - z_w0,
    with e_z = (rx, ry, rz) in the hull frame (:func:`turned_vertical`) and the wheel at (bx, y_i, bz) there
    (:func:`swung_wheel_place`): its height moves with the hull's rotation at the wheel's current place b, not its
    static x_i."""
    return bounce + rx * bx + ry * row[R_Y] + rz * bz - row[R_ZW0]


@kernel(inline=True)
def as_built_wheel_rise(row, H, z, q0, phi_l):
    """:func:`wheel_rise_in_space` at the hull's coordinates ``z[q0:q0 + 3]`` and arm rotation ``phi_l``."""
    bx, bz, _, _ = swung_wheel_place(row, phi_l)
    rx, ry, rz, _, _ = turned_vertical(H, z[q0 + 1], z[q0 + 2])
    return wheel_rise_in_space(row, z[q0], rx, ry, rz, bx, bz)


@kernel(inline=True)
def station_forces(row, phi_l, rate, hull_rise, hull_rise_rate, w, w_rate, u_c, u_f, m_belt, out):
    """One station's generalized forces; returns a status code.

    ``hull_rise`` = a_i . q_h [m] (the hull's rise at the station) and its rate [m/s], ``w`` the ground input
    [m] and its rate [m/s], ``u_c`` added damping of the controlled damper [N s/m], ``u_f`` actuator force along
    it [N], ``m_belt`` the belt's moment on the arm less its static value [N m].
    Writes out[0] = dF (track force less static) [N], out[1] = Q_i [N m],
    out[2] = L_phi [m], out[3] = m L cos(rho + phi_l) phi_l'^2 [N].
    """
    x, f1, d_spring, status = spring_state(row, phi_l)
    if status != OK:
        return status
    l_phi = wheel_lever(phi_l, row[R_RHO], row[R_L])
    s_track = track_compression(row, phi_l, hull_rise, w)
    d_f = contact_load(row, s_track, w_rate - hull_rise_rate - l_phi * rate)
    _, rate_lever, lever = damper_coordinate(row, phi_l, x, f1)
    strut = damper(row, row[R_C] + u_c, rate_lever * rate) + u_f
    q = d_f * l_phi - d_spring - strut * lever - row[R_CROT] * rate + m_belt
    q += stop_moment(int(row[R_STOPS]), phi_l, row[R_KSTOP], row[R_PHI_REB], row[R_PHI_BUMP])
    q += gravity_moment(row, phi_l)
    out[0] = d_f
    out[1] = q
    out[2] = l_phi
    out[3] = row[R_ML] * row[R_L] * math.cos(row[R_RHO] + phi_l) * rate * rate
    return OK


@kernel(inline=True)
def _lever_vector(row, nh, a, o):
    """a_i = [1, -x_i, y_i] (or [1] for a bounce-only hull) into a[o:o + nh]."""
    a[o] = 1.0
    if nh == 3:
        a[o + 1] = -row[R_X]
        a[o + 2] = row[R_Y]


def work_size(n_stations):
    """Length of the workspace :func:`rhs` needs for ``n_stations`` stations (either geometry)."""
    return WORK_FIXED + WORK_PER_STATION * n_stations


# workspace layout of rhs: reduced mass matrix (3x3), right-hand side, lever vector, station terms,
# hull accelerations, the belt's scratch (belt.SCRATCH_SIZE), then per station: notes, the arm's generalized force
# and lever (N each); as-built, the arm's generalized force, its coupling to the hull's accelerations (3) and to
# the velocity terms (N x 5); then the belt's, per station: the wheel centre in the belt frame and its rate per
# arm rotation, the arm rate and the belt's moment (6 blocks of N)
_W_M, _W_B, _W_A, _W_T, _W_ACC, _W_BELT = 0, 9, 12, 15, 19, 22
_W_FIXED = _W_BELT + SCRATCH_SIZE
_W_PER_STATION = 5
#: The workspace of :func:`rhs`: WORK_FIXED + WORK_PER_STATION per station (the integrators allocate it).
WORK_FIXED, WORK_PER_STATION = _W_FIXED, _W_PER_STATION + 6


@kernel(inline=True)
def belt_place(row, phi_l, as_built):
    """The wheel centre in the belt frame (x from the CG, z from the wheel centres' line at static) [m] and its
    rate per arm rotation [m/rad]: as built, where the arm has swung it (:func:`swung_wheel_place`); in the notes'
    geometry at its static x, risen by the exact X_phi of Sect. 5.2 (the belt's geometry is exact in both
    variants: its energy is that of the wheels' true places)."""
    if as_built:
        bx, bz, dbx, dbz = swung_wheel_place(row, phi_l)
        return belt_place_as_built(row, bx, bz, dbx, dbz)
    return belt_place_notes(row, phi_l, wheel_lever(phi_l, row[R_RHO], row[R_L]))


@kernel(inline=True)
def belt_place_notes(row, phi_l, l_phi):
    """:func:`belt_place` in the notes' geometry with the wheel's lever L_phi = dX_phi/dphi [m] given: the
    right-hand side passes the one its station's forces computed (one sine a wheel, not two)."""
    return row[R_X], wheel_rise_c(phi_l, row[R_RHO], row[R_COS_RHO], row[R_L]), 0.0, l_phi


@kernel(inline=True)
def belt_place_as_built(row, bx, bz, dbx, dbz):
    """:func:`belt_place` as built from :func:`swung_wheel_place`'s wheel centre (bx, bz) in the hull frame and its
    rate (dbx, dbz): the right-hand side passes the one its station's loads computed (no trigonometry of its own)."""
    return bx, bz - row[R_BZ], dbx, dbz


@kernel(inline=True)
def belt_store_place(work, n, i, row, bx, bz, dbx, dbz, rate):
    """Station ``i``'s wheel place in the belt frame [m], its rate per arm rotation [m/rad] and its arm rate [rad/s]
    into work's belt block, and its belt moment reset to less its static value, -M_b0 [N m] (for
    :func:`belt_tensions`)."""
    o = _W_FIXED + _W_PER_STATION * n
    work[o + i], work[o + n + i], work[o + 2 * n + i], work[o + 3 * n + i] = bx, bz, dbx, dbz
    work[o + 4 * n + i] = rate
    work[o + 5 * n + i] = -row[R_BM0]


@kernel(inline=True)
def belt_tensions(H, n, work):
    """The belts' tensions (:func:`~.belt.side_tension`) from the wheel places in work's belt block
    (:func:`belt_store_place`, every station's), and each arm's belt moment less its static value [N m] added into
    it (:func:`belt_moment_of`). Returns FAIL_NONFINITE where a belt cannot close."""
    o = _W_FIXED + _W_PER_STATION * n
    for side in range(int(H[H_NBELT])):
        b0 = N_HULL + side * B_SIZE
        tension, _, _, _ = side_tension(H[b0:b0 + B_SIZE], work[o:o + n], work[o + n:o + 2 * n], work[o + 2 * n:o + 3 * n],
                                        work[o + 3 * n:o + 4 * n], work[o + 4 * n:o + 5 * n],
                                        work[_W_BELT:_W_BELT + SCRATCH_SIZE], work[o + 5 * n:o + 6 * n])
        if not math.isfinite(tension):
            return FAIL_NONFINITE
    return OK


@kernel(inline=True)
def belt_moments(z, H, S, work, as_built):
    """Every arm's belt moment less its static value [N m] into work's belt block (:func:`belt_moment_of`) at state
    ``z``: :func:`belt_place` of every station, then :func:`belt_tensions` (the right-hand side stores the places
    from its own station loop instead). Returns FAIL_NONFINITE where a belt cannot close."""
    n = S.shape[0]
    nq = n + int(H[H_NH])
    for i in range(n):
        bx, bz, dbx, dbz = belt_place(S[i], z[nq + i], as_built)
        belt_store_place(work, n, i, S[i], bx, bz, dbx, dbz, z[i])
    return belt_tensions(H, n, work)


@kernel(inline=True)
def belt_moment_of(work, n, i):
    """Station ``i``'s belt moment less its static value [N m], from work (after :func:`belt_moments`)."""
    return work[_W_FIXED + _W_PER_STATION * n + 5 * n + i]


@kernel(inline=True)
def _solve_hull(work, nh):
    """The reduced hull system (nh <= 3) in ``work`` by Gaussian elimination without pivoting: it is symmetric
    positive definite (the hull's kinetic energy with the arms free)."""
    for j in range(nh):
        for k in range(j + 1, nh):
            f = work[_W_M + 3 * k + j] / work[_W_M + 4 * j]
            for c in range(j, nh):
                work[_W_M + 3 * k + c] -= f * work[_W_M + 3 * j + c]
            work[_W_B + k] -= f * work[_W_B + j]
    for j in range(nh - 1, -1, -1):
        v = work[_W_B + j]
        for c in range(j + 1, nh):
            v -= work[_W_M + 3 * j + c] * work[_W_ACC + c]
        work[_W_ACC + j] = v / work[_W_M + 4 * j]


@kernel(inline=True)
def _finish(z, work, n, nh, out):
    """The hull's accelerations from ``work`` and the coordinates' rates from ``z`` into ``out``; the status
    (FAIL_NONFINITE where a derivative is not finite)."""
    nq = n + nh
    for j in range(nh):
        out[n + j] = work[_W_ACC + j]
    for k in range(nq):
        out[nq + k] = z[k]
    for k in range(2 * nq):
        if not math.isfinite(out[k]):
            return FAIL_NONFINITE
    return OK


@kernel(inline=True)
def arm_moment(row, phi_l, rate, u_c, u_f):
    """(moment [N m], status): the suspension's moments on the arm about static, less the track's: the spring's
    variation, the controlled damper and actuator, the arm's rotary damping and the stops (as in
    :func:`station_forces`)."""
    x, f1, d_spring, status = spring_state(row, phi_l)
    if status != OK:
        return 0.0, status
    _, rate_lever, lever = damper_coordinate(row, phi_l, x, f1)
    strut = damper(row, row[R_C] + u_c, rate_lever * rate) + u_f
    q = -d_spring - strut * lever - row[R_CROT] * rate
    q += stop_moment(int(row[R_STOPS]), phi_l, row[R_KSTOP], row[R_PHI_REB], row[R_PHI_BUMP])
    return q, OK


@kernel(inline=True)
def hull_jacobian(bx, by, bz, cp, sp):
    """The wheel centre's velocity per pitch and roll rate in the hull frame, e_theta x b and e_x x b with
    e_theta = (0, cos psi, -sin psi): (t_x, t_y, t_z, p_y, p_z) [m/rad] (p_x = 0); per bounce rate it is e_z."""
    return cp * bz + sp * by, -sp * bx, -cp * bx, -bz, by


@kernel(inline=True)
def wheel_levers(rx, ry, rz, tx, ty, tz, py, pz, dbx, dbz):
    """Budget items 1, 2 and 4: the wheel centre's rise per pitch, roll and arm rotation [m/rad], e_z . (J
    column), with e_z = (rx, ry, rz) in the hull frame: the levers of its vertical loads about the CG and the
    pivot, where the arm has swung it and the hull has turned it."""
    return rx * tx + ry * ty + rz * tz, ry * py + rz * pz, rx * dbx + rz * dbz


@kernel
def as_built_levers(row, H, z, q0, phi_l):
    """(d z_w / d theta, d z_w / d psi, d z_w / d phi) [m/rad] of one station's wheel centre as built at the hull
    coordinates ``z[q0:q0 + 3]`` and arm rotation ``phi_l`` (:func:`wheel_levers`)."""
    bx, bz, dbx, dbz = swung_wheel_place(row, phi_l)
    rx, ry, rz, cp, sp = turned_vertical(H, z[q0 + 1], z[q0 + 2])
    tx, ty, tz, py, pz = hull_jacobian(bx, row[R_Y], bz, cp, sp)
    return wheel_levers(rx, ry, rz, tx, ty, tz, py, pz, dbx, dbz)


@kernel(inline=True)
def turned_levers(row, W, d_f, h_t, h_p, h_f):
    """Budget items 1, 2 and 4 in the loads: the generalized forces of the track force F = W + dF and the wheel's
    weight (W = F_st - m g) with the levers where the arm has swung the wheel and the hull has turned it, less the
    static balance (W times the static levers, balanced by the hull's weight and the spring's static moment):
    (pitch [N m], roll [N m], arm [N m]); the bounce force is dF (its lever is 1)."""
    return (d_f * h_t + W * (h_t - row[R_H0T]), d_f * h_p + W * (h_p - row[R_H0P]),
            d_f * h_f + W * (h_f - row[R_H0F]))


@kernel(inline=True)
def wheel_inertia(bx, by, bz, dbx, dbz, cp, sp, thd, psd, rate):
    """Budget item 3, the wheels' fore-aft and lateral inertia: the velocity-product part c of the wheel centre's
    acceleration in the hull frame, a = J q'' + b_phi phi'' + c with J = [e_z, e_theta x b, e_x x b] (the
    columns of :func:`rhs_as_built`), omega = (psi', theta' cos psi, -theta' sin psi) the hull's angular
    velocity in its own frame:

        c = (d e_theta / dt) theta' x b + b_phiphi phi'^2 + 2 omega x b_phi phi' + omega x (omega x b)

    with d e_theta / dt = (0, -sin psi, -cos psi) psi' and b_phiphi = (L sin, 0, L cos)(rho + phi) = (b_phi,z, 0,
    -b_phi,x). Returns (c_x, c_y, c_z) [m/s^2]."""
    tp = thd * psd
    cx = (-sp * bz + cp * by) * tp + dbz * rate * rate
    cy = -cp * bx * tp
    cz = sp * bx * tp - dbx * rate * rate
    wx, wy, wz = psd, thd * cp, -thd * sp
    cx += 2.0 * wy * dbz * rate
    cy += 2.0 * (wz * dbx - wx * dbz) * rate
    cz += -2.0 * wy * dbx * rate
    vx, vy, vz = wy * bz - wz * by, wz * bx - wx * bz, wx * by - wy * bx
    cx += wy * vz - wz * vy
    cy += wz * vx - wx * vz
    cz += wx * vy - wy * vx
    return cx, cy, cz


@kernel
def rhs_as_built(z, w, u, H, S, work, out):
    """dz/dt of the vehicle as built (docs/vehicle.md, "The vehicle as built"); :func:`rhs`'s arguments and
    state layout, the hull's pitch and roll measured from its static attitude H[H_TH0], H[H_PSI0].

    Kane's form of Lagrange's equations for the hull (mass M_h, inertias I_y, I_x; x, y and yaw held) and point
    wheels of mass m_i at b_i(phi_i) in the hull frame, every vector in the hull frame:

        diag(M_h, I_y, I_x) q'' + sum_i m_i J_i^T a_i = Q_h,    m_i b_phi,i . a_i = Q_i,
        a_i = J_i q'' + b_phi,i phi_i'' + c_i

    J_i = [e_z, e_theta x b_i, e_x x b_i], Q the generalized forces of :func:`turned_levers` and
    :func:`arm_moment`. The arms are eliminated as in :func:`rhs` (|b_phi| = L):

        [D + sum m_i J_i^T P_i J_i] q'' = Q_h - sum_i [m_i J_i^T P_i c_i + k_i Q_i / L^2],   P_i = I - b_phi b_phi^T / L^2
        phi_i'' = (Q_i - m_i (k_i . q'' + b_phi . c_i)) / (m_i L^2),   k_i = J_i^T b_phi,i
    """
    n = S.shape[0]
    nq = n + 3
    q0 = nq + n
    for k in range(_W_BELT):  # the sums; the belt's scratch after them is written before it is read
        work[k] = 0.0
    work[_W_M] = H[H_MASS]
    work[_W_M + 4] = H[H_IY]
    work[_W_M + 8] = H[H_IX]
    thd, psd = z[n + 1], z[n + 2]
    rx, ry, rz, cp, sp = turned_vertical(H, z[q0 + 1], z[q0 + 2])
    belts = H[H_NBELT] > 0
    for i in range(n):
        row = S[i]
        phi_l, rate = z[nq + i], z[i]
        q_arm, status = arm_moment(row, phi_l, rate, u[2 * i], u[2 * i + 1])
        if status != OK:
            return status
        bx, bz, dbx, dbz = swung_wheel_place(row, phi_l)
        if belts:  # the belt's wheel place is this one (its moment is added below, once every wheel is placed)
            px, pz, pdx, pdz = belt_place_as_built(row, bx, bz, dbx, dbz)
            belt_store_place(work, n, i, row, px, pz, pdx, pdz, rate)
        by = row[R_Y]
        rise = wheel_rise_in_space(row, z[q0], rx, ry, rz, bx, bz)
        tx, ty, tz, py, pz = hull_jacobian(bx, by, bz, cp, sp)
        h_t, h_p, h_f = wheel_levers(rx, ry, rz, tx, ty, tz, py, pz, dbx, dbz)
        w_rate = w[n + i] if H[H_RATES] > 0 else 0.0
        d_f = contact_load(row, row[R_S0] - (rise - w[i]), w_rate - as_built_rise_rate(z, n, i, h_t, h_p, h_f))
        m_t, m_p, m_f = turned_levers(row, row[R_W], d_f, h_t, h_p, h_f)
        q_arm += m_f
        cx, cy, cz = wheel_inertia(bx, by, bz, dbx, dbz, cp, sp, thd, psd, rate)
        L2 = row[R_L] * row[R_L]
        m = row[R_ML]
        k0, k1, k2 = h_f, tx * dbx + tz * dbz, pz * dbz  # J^T b_phi (p_x = 0)
        kc = dbx * cx + dbz * cz
        base = _W_FIXED + _W_PER_STATION * i
        work[base], work[base + 1], work[base + 2], work[base + 3], work[base + 4] = q_arm, k0, k1, k2, kc
        # J^T c and J^T J (r . r = 1)
        jc0, jc1, jc2 = rx * cx + ry * cy + rz * cz, tx * cx + ty * cy + tz * cz, py * cy + pz * cz
        jj01, jj02 = h_t, h_p
        jj11, jj12, jj22 = tx * tx + ty * ty + tz * tz, ty * py + tz * pz, py * py + pz * pz
        work[_W_B] += d_f - m * (jc0 - k0 * kc / L2) - k0 * q_arm / L2
        work[_W_B + 1] += m_t - m * (jc1 - k1 * kc / L2) - k1 * q_arm / L2
        work[_W_B + 2] += m_p - m * (jc2 - k2 * kc / L2) - k2 * q_arm / L2
        work[_W_M] += m * (1.0 - k0 * k0 / L2)
        work[_W_M + 1] += m * (jj01 - k0 * k1 / L2)
        work[_W_M + 2] += m * (jj02 - k0 * k2 / L2)
        work[_W_M + 4] += m * (jj11 - k1 * k1 / L2)
        work[_W_M + 5] += m * (jj12 - k1 * k2 / L2)
        work[_W_M + 8] += m * (jj22 - k2 * k2 / L2)
    if belts:  # the belts' moments on the arms, in the arms' forces as q_arm above
        status = belt_tensions(H, n, work)
        if status != OK:
            return status
        for i in range(n):
            base = _W_FIXED + _W_PER_STATION * i
            m_b = belt_moment_of(work, n, i)
            L2 = S[i, R_L] * S[i, R_L]
            work[base] += m_b
            for j in range(3):
                work[_W_B + j] -= work[base + 1 + j] * m_b / L2
    work[_W_M + 3], work[_W_M + 6], work[_W_M + 7] = work[_W_M + 1], work[_W_M + 2], work[_W_M + 5]
    _solve_hull(work, 3)
    for i in range(n):
        row = S[i]
        base = _W_FIXED + _W_PER_STATION * i
        kq = work[base + 1] * work[_W_ACC] + work[base + 2] * work[_W_ACC + 1] + work[base + 3] * work[_W_ACC + 2]
        out[i] = (work[base] - row[R_ML] * (kq + work[base + 4])) / (row[R_ML] * row[R_L] * row[R_L])
    return _finish(z, work, n, 3, out)


@kernel
def rhs(z, w, u, H, S, work, out):
    """dz/dt of the hull with N stations (module docstring); returns a status code.

    ``z`` (2 (N + nh),), ``w`` (N,) ground inputs [m], ``u`` (2 N,) commands per station
    (added damping [N s/m], actuator force [N]), ``H`` hull vector, ``S`` (N, N_ROW),
    ``work`` a scratch array of :func:`work_size` (N) (no allocation per call).
    """
    if H[H_GEOM] == GEOMETRY_AS_BUILT:
        return rhs_as_built(z, w, u, H, S, work, out)
    n = S.shape[0]
    nh = int(H[H_NH])
    nq = n + nh
    for k in range(_W_BELT):  # the sums; the belt's scratch after them is written before it is read
        work[k] = 0.0
    work[_W_M] = H[H_MASS]
    if nh == 3:
        work[_W_M + 4] = H[H_IY]
        work[_W_M + 8] = H[H_IX]
    q_off = _W_FIXED
    l_off = _W_FIXED + n
    belts = H[H_NBELT] > 0
    rates = H[H_RATES] > 0
    for i in range(n):
        row = S[i]
        _lever_vector(row, nh, work, _W_A)
        hull_rise = hull_rise_at(row, nh, z, nq + n)
        st = station_forces(row, z[nq + i], z[i], hull_rise, hull_rise_at(row, nh, z, n), w[i],
                            w[n + i] if rates else 0.0, u[2 * i], u[2 * i + 1], 0.0, work[_W_T:_W_T + 4])
        if st != OK:
            return st
        L2 = row[R_L] * row[R_L]
        d_f, q_i, l_phi, centripetal = work[_W_T], work[_W_T + 1], work[_W_T + 2], work[_W_T + 3]
        work[q_off + i] = q_i
        work[l_off + i] = l_phi
        if belts:  # the belt's wheel place from this wheel's lever (its moment is added below, every wheel placed)
            px, pz, pdx, pdz = belt_place_notes(row, z[nq + i], l_phi)
            belt_store_place(work, n, i, row, px, pz, pdx, pdz, z[i])
        red = row[R_ML] * (1.0 - l_phi * l_phi / L2)
        for j in range(nh):
            aj = work[_W_A + j]
            work[_W_B + j] += aj * (d_f - centripetal - l_phi / L2 * q_i)
            for k in range(nh):
                work[_W_M + 3 * j + k] += red * aj * work[_W_A + k]
    if belts:  # the belts' moments on the arms, in Q_i and the hull's share of it as station_forces' m_belt
        status = belt_tensions(H, n, work)
        if status != OK:
            return status
        for i in range(n):
            row = S[i]
            m_b = belt_moment_of(work, n, i)
            work[q_off + i] += m_b
            _lever_vector(row, nh, work, _W_A)
            share = work[l_off + i] / (row[R_L] * row[R_L]) * m_b
            for j in range(nh):
                work[_W_B + j] -= work[_W_A + j] * share
    _solve_hull(work, nh)
    for i in range(n):
        row = S[i]
        _lever_vector(row, nh, work, _W_A)
        aq = 0.0
        for j in range(nh):
            aq += work[_W_A + j] * work[_W_ACC + j]
        out[i] = (work[q_off + i] - row[R_ML] * work[l_off + i] * aq) / (row[R_ML] * row[R_L] * row[R_L])
    return _finish(z, work, n, nh, out)


#: Per-station output columns of :func:`station_outputs`, in order, with their units.
OUT_NAMES = (
    "arm_angle_from_rebound_rad",
    "wheel_rise_m",
    "strut_compression_m",
    "strut_velocity_mps",
    "gas_pressure_pa",
    "gas_force_n",
    "damper_force_n",
    "actuator_force_n",
    "strut_force_n",
    "track_force_n",
    "stop_moment_nm",
    "actuator_power_w",
    "spring_moment_nm",
)
N_OUT = len(OUT_NAMES)


@kernel(inline=True)
def station_outputs(row, phi_l, rate, rise, rise_rate, w, w_rate, u_c, u_f, out):
    """One station's signals at one state (the order of :data:`OUT_NAMES`); NaN where not assembled.

    ``rise`` is the wheel centre's rise from static [m] (notes: the hull's rise at the station plus X_phi; as
    built: :func:`as_built_wheel_rise`), an output as it is and the track's compression with ``w``; ``rise_rate``
    and ``w_rate`` their rates [m/s] (a lossy contact's damper). The strut columns are those of
    the controlled damper's line (the hydro-gas strut; a telescopic damper's compression from full rebound;
    a rotary damper's equivalent at the wheel centre, L phi); gas pressure and gas force are NaN on a
    torsion-bar station. The actuator power is the power the actuator delivers to the damper's motion,
    -F_a x' [W] (positive when it drives it; the damper's power is always dissipated). The spring moment is
    the gas strut's or the bar's moment about the pivot [N m].
    """
    x, f1, d_spring, status = spring_state(row, phi_l)
    xd, rate_lever, _ = damper_coordinate(row, phi_l, x, f1)
    xdot = rate_lever * rate
    if row[R_SPRING] == SPRING_GAS:
        pressure = gas_pressure(x, row[R_AREA], row[R_V0], row[R_N], row[R_PREB])
        gas = pressure * row[R_AREA]
        spring = gas * (f1 if row[R_LEVER] == LEVER_MECHANISM else row[R_LO])
        along = gas
    else:
        pressure, gas, along = math.nan, math.nan, 0.0
        spring = bar_moment(row, row[R_PHIST] + phi_l)
    damp = damper(row, row[R_C] + u_c, xdot)
    s_track = row[R_S0] - (rise - w)
    out[0] = row[R_PHIST] + phi_l
    out[1] = rise
    out[2] = xd
    out[3] = xdot
    out[4] = pressure
    out[5] = gas
    out[6] = damp
    out[7] = u_f
    out[8] = along + damp + u_f
    out[9] = contact_load(row, s_track, w_rate - rise_rate) + row[R_FTST]
    out[10] = stop_moment(int(row[R_STOPS]), phi_l, row[R_KSTOP], row[R_PHI_REB], row[R_PHI_BUMP])
    out[11] = -u_f * xdot
    out[12] = spring
    return status


@kernel
def outputs(Z, W, U, H, S, out):
    """Signals of a run at every sample: per station (N, N_OUT) columns into ``out`` (n_samples, N, N_OUT)."""
    n = S.shape[0]
    nh = int(H[H_NH])
    nq = n + nh
    rates = H[H_RATES] > 0
    for k in range(Z.shape[0]):
        for i in range(n):
            row = S[i]
            phi_l = Z[k, nq + i]
            rise, rise_rate = wheel_rise_and_rate(Z[k], H, S, i)
            station_outputs(row, phi_l, Z[k, i], rise, rise_rate, W[k, i], W[k, n + i] if rates else 0.0,
                            U[k, 2 * i], U[k, 2 * i + 1], out[k, i])


@kernel(nrt=True)  # a belt's function allocates its scratch
def belt_slack_margins(z, H, S, out):
    """Each belt's :func:`~.belt.slack_margin` [N] at state ``z`` into ``out`` (one per side): the belts' switching
    functions (a belt going slack or taut), from :func:`belt_outputs` at that state."""
    nb = int(H[H_NBELT])
    sig = np.empty((1, nb, 4))
    belt_outputs(z.reshape((1, z.shape[0])), H, S, sig)
    for side in range(nb):
        b0 = N_HULL + side * B_SIZE
        out[side] = slack_margin(H[b0:b0 + B_SIZE], sig[0, side, 1], sig[0, side, 2], sig[0, side, 3])


#: Per-side belt output columns of :func:`belt_outputs`, with their units.
BELT_OUT_NAMES = ("belt_tension_n", "idler_travel_m", "idler_rate_mps", "belt_length_m")


@kernel(nrt=True)
def belt_outputs(Z, H, S, out):
    """The belts' signals at every sample (:data:`BELT_OUT_NAMES`) into ``out`` (n_samples, sides, 4)."""
    n = S.shape[0]
    nq = n + int(H[H_NH])
    as_built = H[H_GEOM] == GEOMETRY_AS_BUILT
    b = np.empty((4, n))
    rates = np.empty(n)
    moments = np.zeros(n)
    scratch = np.empty(SCRATCH_SIZE)
    for k in range(Z.shape[0]):
        for i in range(n):
            b[0, i], b[1, i], b[2, i], b[3, i] = belt_place(S[i], Z[k, nq + i], as_built)
            rates[i] = Z[k, i]
        for side in range(int(H[H_NBELT])):
            b0 = N_HULL + side * B_SIZE
            out[k, side, 0], out[k, side, 1], out[k, side, 2], out[k, side, 3] = side_tension(
                H[b0:b0 + B_SIZE], b[0], b[1], b[2], b[3], rates, scratch, moments)
