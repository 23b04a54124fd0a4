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

Each station is one row of the parameter matrix ``S`` (layout ``R_*`` below, filled by
:mod:`trackride.models.lumped`); the hull is the vector ``H`` (layout ``H_*``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel
from .gas_spring import gas_pressure, restoring_moment_exact
from .kinematics import strut_kinematics_c, wheel_lever, wheel_rise_c
from .laws import stop_moment, track_force
from .parts import SPRING_GAS, SPRING_TORSION, damper_law_force, pchip_eval, telescopic_geometry, torsion_bar_moment
from .series import gravity_series_stiffness_k, secant_factor, series_stiffness, track_series_stiffness_k

__all__ = ["rhs", "station_outputs", "track_compression", "track_compression_at", "hull_rise_at", "N_OUT", "OUT_NAMES", "OK", "FAIL_DEAD_POINT", "FAIL_VOLUME", "FAIL_STEP",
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
N_ROW = R_DTAB + 3 * MAX_DAMPER_KNOTS
VARIANT_SERIES, VARIANT_EXACT = 0, 1
LEVER_CONSTANT, LEVER_MECHANISM = 0, 1
#: Where a station's controlled damper acts (its compression coordinate and lever): along the hydro-gas strut
#: (x, lever L_o or f1), between a hull point and an arm point (telescopic), or a rotary damper on the arm,
#: carried as its equivalent at the wheel centre (travel L phi, lever L; c = c_theta / L^2).
DGEOM_STRUT, DGEOM_TELESCOPIC, DGEOM_WHEEL = 0, 1, 2
# ---- hull vector layout -------------------------------------------------------------------
H_NH, H_MASS, H_IY, H_IX, N_HULL = range(5)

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
def hull_rise_at(row, nh, z, q0):
    """a_i . q_h [m]: the hull's rise at the station, with the hull's coordinates at ``z[q0:q0 + nh]``."""
    rise = z[q0]
    if nh == 3:
        rise += -row[R_X] * z[q0 + 1] + row[R_Y] * z[q0 + 2]
    return rise


@kernel
def track_compression_at(z, w, H, S, i):
    """Station ``i``'s track compression [m] at state ``z`` (the layout of :func:`rhs`) and ground inputs ``w``."""
    n = S.shape[0]
    nh = int(H[H_NH])
    nq = n + nh
    return track_compression(S[i], z[nq + i], hull_rise_at(S[i], nh, z, nq + n), w[i])


@kernel(inline=True)
def station_forces(row, phi_l, rate, hull_rise, w, u_c, u_f, out):
    """One station's generalized forces; returns a status code.

    ``hull_rise`` = a_i . q_h [m] (the hull's rise at the station), ``w`` the ground input
    [m], ``u_c`` added damping of the controlled damper [N s/m], ``u_f`` actuator force along it [N].
    Writes out[0] = dF (track force less static) [N], out[1] = Q_i [N m],
    out[2] = L_phi [m], out[3] = m L cos(rho + phi_l) phi_l'^2 [N].
    """
    x, f1, d_spring, status = spring_state(row, phi_l)
    if status != OK:
        return status
    s_track = track_compression(row, phi_l, hull_rise, w)
    d_f = track_force(int(row[R_TRACK]), s_track, row[R_KT]) - row[R_KT] * row[R_S0]
    _, rate_lever, lever = damper_coordinate(row, phi_l, x, f1)
    strut = damper(row, row[R_C] + u_c, rate_lever * rate) + u_f
    l_phi = wheel_lever(phi_l, row[R_RHO], row[R_L])
    q = d_f * l_phi - d_spring - strut * lever - row[R_CROT] * rate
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
    """Length of the workspace :func:`rhs` needs for ``n_stations`` stations."""
    return _W_FIXED + 2 * n_stations


# workspace layout of rhs: reduced mass matrix (3x3), right-hand side, lever vector, station terms,
# hull accelerations, then the arms' generalized forces and levers (N each)
_W_M, _W_B, _W_A, _W_T, _W_ACC, _W_FIXED = 0, 9, 12, 15, 19, 22


@kernel
def rhs(z, w, u, H, S, work, out):
    """dz/dt of the hull with N stations (module docstring); returns a status code.

    ``z`` (2 (N + nh),), ``w`` (N,) ground inputs [m], ``u`` (2 N,) commands per station
    (added damping [N s/m], actuator force [N]), ``H`` hull vector, ``S`` (N, N_ROW),
    ``work`` a scratch array of :func:`work_size` (N) (no allocation per call).
    """
    n = S.shape[0]
    nh = int(H[H_NH])
    nq = n + nh
    for k in range(_W_FIXED):
        work[k] = 0.0
    work[_W_M] = H[H_MASS]
    if nh == 3:
        work[_W_M + 4] = H[H_IY]
        work[_W_M + 8] = H[H_IX]
    q_off = _W_FIXED
    l_off = _W_FIXED + n
    for i in range(n):
        row = S[i]
        _lever_vector(row, nh, work, _W_A)
        hull_rise = hull_rise_at(row, nh, z, nq + n)
        st = station_forces(row, z[nq + i], z[i], hull_rise, w[i], u[2 * i], u[2 * i + 1], work[_W_T:_W_T + 4])
        if st != OK:
            return st
        L2 = row[R_L] * row[R_L]
        d_f, q_i, l_phi, centripetal = work[_W_T], work[_W_T + 1], work[_W_T + 2], work[_W_T + 3]
        work[q_off + i] = q_i
        work[l_off + i] = l_phi
        red = row[R_ML] * (1.0 - l_phi * l_phi / L2)
        for j in range(nh):
            aj = work[_W_A + j]
            work[_W_B + j] += aj * (d_f - centripetal - l_phi / L2 * q_i)
            for k in range(nh):
                work[_W_M + 3 * j + k] += red * aj * work[_W_A + k]
    # the reduced hull system (nh <= 3) by Gaussian elimination without pivoting: it is
    # symmetric positive definite (the hull's kinetic energy with the arms free)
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
    for i in range(n):
        row = S[i]
        _lever_vector(row, nh, work, _W_A)
        aq = 0.0
        for j in range(nh):
            aq += work[_W_A + j] * work[_W_ACC + j]
        out[i] = (work[q_off + i] - row[R_ML] * work[l_off + i] * aq) / (row[R_ML] * row[R_L] * row[R_L])
    for j in range(nh):
        out[n + j] = work[_W_ACC + j]
    for k in range(nq):
        out[nq + k] = z[k]
    for k in range(2 * nq):
        if not math.isfinite(out[k]):
            return FAIL_NONFINITE
    return OK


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


@kernel
def station_outputs(row, phi_l, rate, hull_rise, w, u_c, u_f, out):
    """One station's signals at one state (the order of :data:`OUT_NAMES`); NaN where not assembled.

    The wheel rise is absolute (hull rise at the station plus X_phi) [m]. The strut columns are those of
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
    rise = hull_rise + arm_wheel_rise(row, phi_l)
    s_track = track_compression(row, phi_l, hull_rise, w)
    out[0] = row[R_PHIST] + phi_l
    out[1] = rise
    out[2] = xd
    out[3] = xdot
    out[4] = pressure
    out[5] = gas
    out[6] = damp
    out[7] = u_f
    out[8] = along + damp + u_f
    out[9] = track_force(int(row[R_TRACK]), s_track, row[R_KT])
    out[10] = stop_moment(int(row[R_STOPS]), phi_l, row[R_KSTOP], row[R_PHI_REB], row[R_PHI_BUMP])
    out[11] = -u_f * xdot
    out[12] = spring
    return status


@kernel(nrt=True)
def outputs(Z, W, U, H, S, out):
    """Signals of a run at every sample: per station (N, N_OUT) columns into ``out`` (n_samples, N, N_OUT)."""
    n = S.shape[0]
    nh = int(H[H_NH])
    nq = n + nh
    for k in range(Z.shape[0]):
        for i in range(n):
            row = S[i]
            hull_rise = hull_rise_at(row, nh, Z[k], nq + n)
            station_outputs(row, Z[k, nq + i], Z[k, i], hull_rise, W[k, i], U[k, 2 * i], U[k, 2 * i + 1], out[k, i])
