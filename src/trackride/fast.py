"""The compiled fast path for the state-space and exact models (Numba).

The reference path (:mod:`trackride.models`, stepped by SciPy) stays the specification;
this module is its compiled twin, for sweeps and real-time use:

* :func:`_rhs` evaluates the same equations as
  :meth:`trackride.models.base.StationModel.generalized_forces` with the pieces of
  :mod:`trackride.models.state_space` (Eqs. 11, 13-14, 20) or
  :mod:`trackride.models.exact`, for every option (series order, stops, contact, lever,
  gravity). ``tests/test_fast.py`` checks it against the reference right-hand side state
  by state, and whole runs against the SciPy path;
* the integrator is the Dormand-Prince 5(4) pair with SciPy's step-size control and
  its 4th-order dense output (SciPy's own ``RK45`` tableau, read from SciPy so the two
  share one set of coefficients), stepped interval by interval between terrain knots as
  the reference path does, with the terrain interpolation inside the compiled loop;
* :func:`integrate_batch` runs many cases at once, in parallel over the machine's cores.

Compiled code is cached on disk (``cache=True``), so a second process does not compile
again. Without Numba, :func:`available` is False and :func:`trackride.simulate` uses the
SciPy path.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate._ivp.rk import RK45 as _RK45

from .errors import GasVolumeExhaustedError, KinematicsError, ParameterError, SolverError
from .gas_spring import binomial_coefficients
from .kinematics import strut_lever

try:  # pragma: no cover - exercised by the fallback test through monkeypatching
    import numba

    _HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    numba = None
    _HAVE_NUMBA = False

__all__ = ["available", "pack", "integrate", "integrate_batch", "FastCase"]

# parameter vector layout
(P_M, P_ML, P_L, P_RHO, P_PHIST, P_XST, P_LO, P_LC, P_LP, P_TH0, P_DELTA, P_AREA, P_V0, P_N, P_PREB, P_C, P_KT,
 P_S0, P_KSTOP, P_PBUMP, P_PREB_L, P_MGL, P_TST, P_FST, P_L2, P_DF1, N_PARAMS) = range(27)
# flag vector layout
F_MODEL, F_CONTACT, F_STOPS, F_LEVER, F_GRAVITY, N_FLAGS = range(6)

_A = np.ascontiguousarray(_RK45.A, dtype=np.float64)
_B = np.ascontiguousarray(_RK45.B, dtype=np.float64)
_C = np.ascontiguousarray(_RK45.C, dtype=np.float64)
_E = np.ascontiguousarray(_RK45.E, dtype=np.float64)
_P = np.ascontiguousarray(_RK45.P, dtype=np.float64)
_SCALE = np.array([1.0, 0.1, 0.1, 0.01])

# status codes of the compiled integrator
OK, FAIL_DEAD_POINT, FAIL_VOLUME, FAIL_STEP = 0, 1, 2, 3


def available() -> bool:
    """Whether the compiled path can run here (Numba importable)."""
    return _HAVE_NUMBA


def pack(model):
    """(params, flags, coeffs) arrays of a reference model, for the compiled kernels."""
    s = model.station
    eq = model.eq
    p = np.zeros(N_PARAMS)
    p[P_M], p[P_ML], p[P_L] = s.sprung_mass_kg, s.unsprung_mass_kg, s.arm_length_m
    p[P_RHO], p[P_PHIST], p[P_XST], p[P_LO] = eq.rho_l_rad, eq.phi_st_rad, eq.x_st_m, eq.lever_arm_m
    p[P_LC], p[P_LP] = s.crank_radius_m, s.rod_length_m
    p[P_TH0], p[P_DELTA] = s.crank_angle_beta_rad + s.crank_angle_gamma_rad, s.rod_angle_delta_rad
    p[P_AREA], p[P_V0], p[P_N], p[P_PREB] = s.piston_area_m2, s.gas_volume_m3, s.polytropic_index, s.charging_pressure_pa
    p[P_C], p[P_KT], p[P_S0] = s.damping_ns_per_m, s.track_stiffness_n_per_m, model.preload_m
    p[P_KSTOP], p[P_PBUMP], p[P_PREB_L] = s.stop_stiffness, model.phi_bump, model.phi_rebound
    p[P_MGL], p[P_TST] = model.mgl, eq.moment_nm
    p[P_FST] = eq.pressure_pa * s.piston_area_m2
    p[P_L2] = s.gas_volume_m3 / s.piston_area_m2 - eq.x_st_m
    h = 1e-6
    p[P_DF1] = float(strut_lever(eq.phi_st_rad + h, s) - strut_lever(eq.phi_st_rad - h, s)) / (2 * h)
    flags = np.zeros(N_FLAGS, dtype=np.int64)
    flags[F_MODEL] = 0 if model.name == "state-space" else 1
    flags[F_CONTACT] = 0 if model.contact == "bilateral" else 1
    flags[F_STOPS] = 1 if model.stops else 0
    flags[F_LEVER] = 0 if model.lever_mode == "constant" else 1
    flags[F_GRAVITY] = 1 if model.gravity else 0
    terms = getattr(model, "series_terms", 5)
    return p, flags, binomial_coefficients(s.polytropic_index, terms)


def _kernels():
    """Compile (or load from cache) the kernels; returns the namespace of compiled functions."""
    jit = numba.njit(cache=True, fastmath=False, nogil=True)

    @jit
    def strut_f1(phi, p):
        # Eq. (3), for the secant's small-angle limit (rhs evaluates Eqs. 1 and 3 together)
        th = p[P_TH0] - phi
        h = p[P_LC] * (math.cos(p[P_TH0]) - math.cos(th)) + p[P_LP] * math.sin(p[P_DELTA])
        r = p[P_LP] * p[P_LP] - h * h
        if r <= 0.0:
            return math.nan
        return h * p[P_LC] * math.sin(th) / math.sqrt(r) + p[P_LC] * math.cos(th)

    @jit
    def rhs(z, y, p, flags, coeffs, out):
        """dZ/dt; returns a status code (dead point or exhausted volume)."""
        u1, u2, phi, X = z[0], z[1], z[2], z[3]
        rho, L, ml = p[P_RHO], p[P_L], p[P_ML]
        phi_abs = p[P_PHIST] + phi
        # Eqs. (1) and (3) at once (one set of trigonometric calls)
        th = p[P_TH0] - phi_abs
        sin_th, cos_th = math.sin(th), math.cos(th)
        h_rod = p[P_LC] * (math.cos(p[P_TH0]) - cos_th) + p[P_LP] * math.sin(p[P_DELTA])
        r_rod = p[P_LP] * p[P_LP] - h_rod * h_rod
        if r_rod <= 0.0:
            return FAIL_DEAD_POINT
        axial = math.sqrt(r_rod)
        x = axial + p[P_LC] * (math.sin(p[P_TH0]) - sin_th) - p[P_LP] * math.cos(p[P_DELTA])
        f1 = h_rod * p[P_LC] * sin_th / axial + p[P_LC] * cos_th
        if not (f1 > 0.0):
            return FAIL_DEAD_POINT
        if p[P_V0] - p[P_AREA] * x <= 0.0:
            return FAIL_VOLUME
        l_phi = L * math.sin(rho + phi)
        ss = flags[F_MODEL] == 0
        # wheel rise X_phi: Eqs. (13)-(14) series or exact
        phi2 = phi * phi
        if ss:
            xphi = (L * math.cos(rho) * phi * (0.5 - phi2 / 24.0) + L * math.sin(rho) * (1.0 - phi2 / 6.0 + phi2 * phi2 / 120.0)) * phi
        else:
            xphi = L * (math.cos(rho) - math.cos(rho + phi))
        s_track = p[P_S0] - (X + xphi - y)
        if flags[F_CONTACT] == 1 and s_track < 0.0:
            f_track = 0.0
        else:
            f_track = p[P_KT] * s_track
        d_f = f_track - p[P_KT] * p[P_S0]
        # gas restoring moment T_l - T_st
        x_dyn = x - p[P_XST]
        if ss:
            if abs(phi) < 1e-7:
                f_sec = strut_f1(p[P_PHIST] + 0.5 * phi, p)
            else:
                f_sec = x_dyn / phi
            # Eq. (11): K(phi_l) = T_st sum_k c_k u^k phi^(k-1), u = f / l2 (K / l2^n = T_st)
            u = f_sec / p[P_L2]
            acc = 0.0
            term = u
            for k in range(coeffs.shape[0]):
                acc += coeffs[k] * term
                term *= u * phi
            k_gas = p[P_TST] * acc
            if flags[F_LEVER] == 1:
                if abs(phi) < 1e-6:
                    df1 = p[P_DF1]
                else:
                    df1 = (f1 - p[P_LO]) / phi
                k_gas = k_gas * f1 / p[P_LO] + p[P_FST] * df1
            d_t = k_gas * phi
        else:
            pressure = p[P_PREB] * (p[P_V0] / (p[P_V0] - p[P_AREA] * x)) ** p[P_N]
            if flags[F_LEVER] == 1:
                d_t = pressure * p[P_AREA] * f1 - p[P_TST]
            else:
                d_t = p[P_TST] * ((1.0 - x_dyn / p[P_L2]) ** (-p[P_N]) - 1.0)  # Eq. (10)
        lever = f1 if flags[F_LEVER] == 1 else p[P_LO]
        damper = p[P_C] * f1 * u1 * lever
        q_phi = d_f * l_phi - d_t - damper
        if flags[F_STOPS] == 1:
            pen_r = p[P_PREB_L] - phi
            pen_b = phi - p[P_PBUMP]
            if pen_r > 0.0:
                q_phi += p[P_KSTOP] * pen_r
            if pen_b > 0.0:
                q_phi -= p[P_KSTOP] * pen_b
        if flags[F_GRAVITY] == 1:
            if ss:
                q_phi += p[P_MGL] * (math.sin(rho) * phi * (-0.5 + phi2 / 24.0) + math.cos(rho) * (1.0 - phi2 / 6.0 + phi2 * phi2 / 120.0)) * phi
            else:
                q_phi += p[P_MGL] * (math.sin(rho + phi) - math.sin(rho))
        q_x = -ml * L * u1 * u1 * math.cos(rho + phi) + d_f
        a = p[P_M] + ml
        b = ml * l_phi
        d = ml * L * L
        det = a * d - b * b
        out[0] = (a * q_phi - b * q_x) / det
        out[1] = (d * q_x - b * q_phi) / det
        out[2] = u1
        out[3] = u2
        return OK

    @jit
    def integrate_one(tk, yk, z0, p, flags, coeffs, t_samples, rtol, atol, Z_out, D_out):
        """Integrate one run; fill Z_out and its derivative D_out at t_samples. Returns (status, n_filled, t_fail, n_rhs)."""
        n = 4
        K = np.empty((7, n))
        z = z0.copy()
        znew = np.empty(n)
        ztmp = np.empty(n)
        dz = np.empty(n)
        Q = np.empty((n, 4))
        n_s = t_samples.shape[0]
        j = 0
        n_rhs = 0
        # the first sample is the initial state
        st = rhs(z, 0.0, p, flags, coeffs, dz)
        n_rhs += 1
        if st != OK:
            return st, 0, 0.0, n_rhs
        if j < n_s and t_samples[0] <= 0.0:
            for i in range(n):
                Z_out[0, i] = z[i]
                D_out[0, i] = dz[i]
            j = 1
        h_prop = 1e-3  # the step the error control proposes; the taken step h may be cut at a knot
        h = h_prop
        t = 0.0
        for seg in range(tk.shape[0] - 1):
            ta, tb = tk[seg], tk[seg + 1]
            if tb - ta < 1e-12:
                continue
            ya = yk[seg]
            slope = (yk[seg + 1] - ya) / (tb - ta)
            t = ta
            if seg == 0:
                st = rhs(z, ya, p, flags, coeffs, K[0])
                n_rhs += 1
                if st != OK:
                    return st, j, t, n_rhs
            # else K[0] is the last stage of the previous step (Y is continuous at the knot)
            while t < tb:
                last = h_prop >= tb - t
                h = tb - t if last else h_prop
                if h < 1e-14 * max(1.0, tb):
                    return FAIL_STEP, j, t, n_rhs
                # Dormand-Prince stages
                for s_ in range(1, 6):
                    for i in range(n):
                        acc = 0.0
                        for m in range(s_):
                            acc += _A[s_, m] * K[m, i]
                        ztmp[i] = z[i] + h * acc
                    tt = t + _C[s_] * h
                    st = rhs(ztmp, ya + slope * (tt - ta), p, flags, coeffs, K[s_])
                    n_rhs += 1
                    if st != OK:
                        return st, j, tt, n_rhs
                for i in range(n):
                    acc = 0.0
                    for m in range(6):
                        acc += _B[m] * K[m, i]
                    znew[i] = z[i] + h * acc
                st = rhs(znew, ya + slope * (t + h - ta), p, flags, coeffs, K[6])
                n_rhs += 1
                if st != OK:
                    # treat like a rejected step: the trial point left the mechanism's range
                    h_prop = 0.2 * h
                    continue
                err = 0.0
                for i in range(n):
                    e = 0.0
                    for m in range(7):
                        e += _E[m] * K[m, i]
                    e *= h
                    sc = atol[i] + rtol * max(abs(z[i]), abs(znew[i]))
                    err += (e / sc) ** 2
                err = math.sqrt(err / n)
                if err < 1.0:
                    # dense output at the samples inside (t, t + h]
                    t_new = tb if last else t + h
                    if j < n_s and t_samples[j] <= t_new + 1e-12:
                        for i in range(n):
                            for c in range(4):
                                acc = 0.0
                                for m in range(7):
                                    acc += K[m, i] * _P[m, c]
                                Q[i, c] = acc
                        while j < n_s and t_samples[j] <= t_new + 1e-12:
                            sig = (t_samples[j] - t) / h
                            for i in range(n):
                                acc = 0.0
                                pw = sig
                                for c in range(4):
                                    acc += Q[i, c] * pw
                                    pw *= sig
                                ztmp[i] = z[i] + h * acc
                                Z_out[j, i] = ztmp[i]
                            st = rhs(ztmp, ya + slope * (t_samples[j] - ta), p, flags, coeffs, dz)
                            n_rhs += 1
                            for i in range(n):
                                D_out[j, i] = dz[i]
                            j += 1
                    t = t_new
                    for i in range(n):
                        z[i] = znew[i]
                        K[0, i] = K[6, i]
                    h_prop = h * (10.0 if err == 0.0 else min(10.0, 0.9 * err ** -0.2))
                else:
                    h_prop = h * max(0.2, 0.9 * err ** -0.2)
        return OK, j, t, n_rhs

    @numba.njit(cache=True, parallel=True, nogil=True)
    def integrate_many(tk_all, yk_all, k_off, z0s, ps, flags_all, coeffs_all, c_off, t_samples, s_off, rtol, atol,
                       Z_all, D_all, status, filled, t_fail, n_rhs):
        for c in numba.prange(z0s.shape[0]):
            st, nf, tf, nr = integrate_one(
                tk_all[k_off[c]:k_off[c + 1]], yk_all[k_off[c]:k_off[c + 1]], z0s[c], ps[c], flags_all[c],
                coeffs_all[c_off[c]:c_off[c + 1]], t_samples[s_off[c]:s_off[c + 1]], rtol, atol,
                Z_all[s_off[c]:s_off[c + 1]], D_all[s_off[c]:s_off[c + 1]])
            status[c] = st
            filled[c] = nf
            t_fail[c] = tf
            n_rhs[c] = nr

    return {"rhs": rhs, "integrate_one": integrate_one, "integrate_many": integrate_many, "strut_f1": strut_f1}


_COMPILED = None


def kernels():
    """The compiled kernels (compiled, or loaded from the on-disk cache, on first use)."""
    global _COMPILED
    if not _HAVE_NUMBA:
        raise ParameterError("engine = 'fast': needs the numba package (pip install numba), or use engine = 'scipy'")
    if _COMPILED is None:
        _COMPILED = _kernels()
    return _COMPILED


def rhs(model, z, y):
    """The compiled right-hand side at one state, for tests: dZ/dt (4,)."""
    p, flags, coeffs = pack(model)
    out = np.empty(4)
    status = kernels()["rhs"](np.asarray(z, dtype=float), float(y), p, flags, coeffs, out)
    if status != OK:
        raise KinematicsError("state outside the mechanism's range")
    return out


class FastCase:
    """One run for the compiled integrator: a model, the base-input knots and the sample times."""

    __slots__ = ("model", "t_knots", "y_knots", "t_samples", "z0")

    def __init__(self, model, t_knots, y_knots, t_samples, z0=None):
        self.model = model
        self.t_knots = np.ascontiguousarray(t_knots, dtype=float)
        self.y_knots = np.ascontiguousarray(y_knots, dtype=float)
        self.t_samples = np.ascontiguousarray(t_samples, dtype=float)
        self.z0 = np.zeros(4) if z0 is None else np.asarray(z0, dtype=float)


def _error(status, t_fail, model):
    if status == FAIL_DEAD_POINT:
        return KinematicsError(
            f"t = {t_fail:.6g} s: the arm passed the dead point of the slider-crank of Eq. (1) "
            "(f1 <= 0 or not assembled): arm past its stops", time_s=t_fail)
    if status == FAIL_VOLUME:
        return GasVolumeExhaustedError(
            f"t = {t_fail:.6g} s: the strut compression exhausts the gas volume "
            f"(gas_volume_m3 = {model.station.gas_volume_m3:g})", time_s=t_fail)
    return SolverError(f"t = {t_fail:.6g} s: the compiled Dormand-Prince integrator's step size underflowed", time_s=t_fail)


def integrate(case: FastCase, rtol=1e-6):
    """Run one case; returns (Z (N, 4), dZ/dt (N, 4), n filled, error or None, rhs count).

    dZ/dt[:, 1] is the bounce acceleration [m/s^2] from the model's right-hand side.
    """
    p, flags, coeffs = pack(case.model)
    Z = np.full((case.t_samples.size, 4), np.nan)
    D = np.full((case.t_samples.size, 4), np.nan)
    status, filled, t_fail, n_rhs = kernels()["integrate_one"](
        case.t_knots, case.y_knots, case.z0, p, flags, coeffs, case.t_samples, float(rtol), rtol * _SCALE, Z, D)
    err = None if status == OK else _error(int(status), float(t_fail), case.model)
    return Z, D, int(filled), err, int(n_rhs)


def integrate_batch(cases, rtol=1e-6):
    """Run many cases in parallel (Numba prange); one (Z, dZ/dt, n_filled, error, n_rhs) per case."""
    k = kernels()
    n = len(cases)
    packs = [pack(c.model) for c in cases]
    k_off = np.zeros(n + 1, dtype=np.int64)
    s_off = np.zeros(n + 1, dtype=np.int64)
    c_off = np.zeros(n + 1, dtype=np.int64)
    for i, c in enumerate(cases):
        k_off[i + 1] = k_off[i] + c.t_knots.size
        s_off[i + 1] = s_off[i] + c.t_samples.size
        c_off[i + 1] = c_off[i] + packs[i][2].size
    tk_all = np.concatenate([c.t_knots for c in cases])
    yk_all = np.concatenate([c.y_knots for c in cases])
    t_all = np.concatenate([c.t_samples for c in cases])
    z0s = np.stack([c.z0 for c in cases])
    ps = np.stack([pk[0] for pk in packs])
    flags_all = np.stack([pk[1] for pk in packs])
    coeffs_all = np.concatenate([pk[2] for pk in packs])
    Z_all = np.full((t_all.size, 4), np.nan)
    D_all = np.full((t_all.size, 4), np.nan)
    status = np.zeros(n, dtype=np.int64)
    filled = np.zeros(n, dtype=np.int64)
    t_fail = np.zeros(n)
    n_rhs = np.zeros(n, dtype=np.int64)
    atol = rtol * _SCALE
    k["integrate_many"](tk_all, yk_all, k_off, z0s, ps, flags_all, coeffs_all, c_off, t_all, s_off, float(rtol), atol,
                        Z_all, D_all, status, filled, t_fail, n_rhs)
    out = []
    for i, c in enumerate(cases):
        sl = slice(s_off[i], s_off[i + 1])
        err = None if status[i] == OK else _error(int(status[i]), float(t_fail[i]), c.model)
        out.append((Z_all[sl], D_all[sl], int(filled[i]), err, int(n_rhs[i])))
    return out
