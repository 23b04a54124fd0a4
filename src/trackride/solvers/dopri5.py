"""The compiled Dormand-Prince 5(4) integrator, stepped between input knots.

The method is SciPy's ``RK45`` (Dormand and Prince 1980, with Shampine's 4th-order dense
output): its Butcher tableau, error weights and dense-output matrix are read from SciPy,
so the two share one set of coefficients, and its step-size control is SciPy's
(safety 0.9, factors between 0.2 and 10, error exponent -1/5, RMS error norm with
``atol_i + rtol max(|z_i|, |z_new,i|)``). The integrator is unaware of the physics: it
steps :func:`trackride.solvers.systems.evaluate` with a system code and its data.

Inputs are given at knots ``T`` (strictly increasing): ground inputs ``W`` (K, n_w) are
linear between knots (a terrain profile is piecewise linear) and commands ``U`` (K, n_u)
are held from one knot to the next (zero-order hold). The integration runs knot interval
by knot interval, so every kink of the inputs lies on a step boundary and the method keeps
its order. A step that would end within rounding of a knot ends on the knot.

The force laws have kinks of their own (a wheel lifting off, a stop met, a damper's knee): with
``events`` on, the system's switching functions (:mod:`trackride.physics.switches`) are compared
at both ends of every accepted step, and at three interior points of its dense output where a
function is within the step's change of its zero at both ends (a contact that touches and leaves
inside the step). The first crossing is located on the dense output by the Illinois variant of
regula falsi (to 1e-13 s) and the step is retaken from its start to end on it, so that no step
straddles a kink; a crossing within 5e-4 of the step's length from either end counts as on its
boundary. The events are counted, and the first ones logged.

A step shortened to end on a knot or a kink says nothing of the next step's size: the growth limit
of the next proposal counts from the step that was planned.

A trial stage that leaves the system's domain (the slider-crank past its dead point, the
gas volume exhausted, a non-finite derivative) rejects the step like a large error does.
Only when the step size then falls below ``h_min`` does the run stop: with the physical
cause where every recent rejection had one (the trajectory itself reaches the limit), with
``FAIL_STEP`` otherwise. The number of steps is bounded (``max_steps``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel, parallel_kernel, prange
from ..physics.assembly import FAIL_STEP, OK, WORK_FIXED, WORK_PER_STATION
from ..physics.switches import N_MODE, N_SWITCH, SW_DAMPER_KNOT
from .systems import evaluate, input_rates, switch_count, switch_modes, switch_value, switches

__all__ = ["integrate", "integrate_many", "TABLEAU", "INFO_SIZE", "I_STATUS", "I_FILLED", "I_TFAIL", "I_NRHS",
           "I_H", "I_NSTEPS", "I_NREJECT", "I_CAUSE", "I_NEVENTS", "I_NCUT"]


def _tableau():
    from scipy.integrate._ivp.rk import RK45

    return tuple(np.ascontiguousarray(m, dtype=np.float64) for m in (RK45.A, RK45.B, RK45.C, RK45.E, RK45.P))


#: (A, B, C, E, P) of SciPy's RK45.
TABLEAU = _tableau()
_A, _B, _C, _E, _P = TABLEAU

# info vector: status, samples filled, time of failure, rhs evaluations, last proposed step,
# accepted steps, rejected steps, cause of the last rejection, events located, steps cut at an event
I_STATUS, I_FILLED, I_TFAIL, I_NRHS, I_H, I_NSTEPS, I_NREJECT, I_CAUSE, I_NEVENTS, I_NCUT, I_NGRAZE, INFO_SIZE = range(12)

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
#: Event location: the bracket's width in time at which a crossing counts as found [s], the iterations allowed,
#: the share of a step within which a crossing at either end is taken as on the step's boundary (there the
#: kink's part of the local error is (5e-4 h)^3 of the jump in the third derivative: nothing), and the
#: retakes allowed for one crossing (a retaken step's own solution may put it a little earlier).
_LOCATE_TOL_S, _LOCATE_ITER, _EDGE, _MAX_RETAKE = 1e-13, 100, 5e-4, 3
_GRAZE_POINTS = 3


@kernel(inline=True)
def _inputs_at(W, k, slope, dt, w):
    """The inputs at ``dt`` into knot interval ``k``: the heights, then (where ``w`` has room) their rates, the
    interval's slopes (one interpolant: the rates are exactly the heights' derivatives)."""
    nw = W.shape[1]
    for c in range(nw):
        w[c] = W[k, c] + slope[c] * dt
    if w.shape[0] > nw:
        for c in range(nw):
            w[nw + c] = slope[c]


@kernel(inline=True)
def _dense_state(z, h, Q, sig, out):
    """The dense output at ``t + sig h`` of a step from ``z`` (Shampine's quartic, coefficients ``Q``)."""
    for i in range(z.shape[0]):
        acc = 0.0
        pw = sig
        for c in range(4):
            acc += Q[i, c] * pw
            pw *= sig
        out[i] = z[i] + h * acc


@kernel(inline=True)
def _dense_coefficients(K, Q):
    for i in range(Q.shape[0]):
        for c in range(4):
            acc = 0.0
            for m in range(7):
                acc += K[m, i] * _P[m, c]
            Q[i, c] = acc


@kernel(inline=True)
def _locate(kind, k, s0, s1, g0, g1, z, h, Q, W, seg, slope, t, ta, u, H, S, mode, zs, w, scratch):
    """The crossing of switching function ``k`` inside a step: (sigma, sigma_hi), by the Illinois variant of
    regula falsi on the dense output, bracketed by (``s0``, ``g0``) and (``s1``, ``g1``) of opposite signs
    (sigma the share of the step); ``sigma`` the root's estimate, ``sigma_hi`` the bracket's end on the far
    side of the crossing."""
    lo, hi = s0, s1
    f_lo, f_hi = g0, g1
    side = 0
    sig = 0.5
    for _ in range(_LOCATE_ITER):
        sig = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not (lo < sig < hi):
            sig = 0.5 * (lo + hi)
        _dense_state(z, h, Q, sig, zs)
        _inputs_at(W, seg, slope, t + sig * h - ta, w)
        f = switch_value(kind, zs, w, u, H, S, mode, k, scratch)
        if (f >= 0.0) == (f_lo >= 0.0):
            lo, f_lo = sig, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = sig, f
            if side == 1:
                f_lo *= 0.5
            side = 1
        if (hi - lo) * h <= _LOCATE_TOL_S:
            break
    return 0.5 * (lo + hi), hi


@kernel(nrt=True)
def integrate(kind, H, S, T, W, U, z0, t_samples, rtol, atol, h_first, h_min, max_steps, events, Z_out, D_out, E_out,
              info):
    """Integrate from T[0] to T[-1]; fill Z_out and dz/dt D_out at ``t_samples``; status in ``info``.

    ``t_samples`` must lie in [T[0], T[-1]] and increase. ``events`` (0 or 1) turns event location on:
    a step across a kink of the force laws is cut at it (module docstring); the first ``E_out.shape[0]``
    events are logged in ``E_out`` as (time [s], switching-function index). ``info`` (INFO_SIZE,)
    receives the status code, the samples filled, the time of a failure, the rhs count, the last
    proposed step (to continue with), the accepted and rejected steps, the last rejection's
    cause, the events located and the steps cut at one. Returns the status code.

    This allocates the run's scratch and hands it to :func:`_steps`, which is compiled without Numba's
    reference-counted runtime: with the runtime, every array passed into an inlined function in the step loop
    (the right-hand side's call through ``systems.evaluate``, the inputs' interpolation) was counted in and out
    at every stage, 18 atomic operations a stage, which the runtime's pruning does not remove across their
    branches.
    """
    n = z0.shape[0]
    nw = W.shape[1]
    work = np.empty(WORK_FIXED + WORK_PER_STATION * S.shape[0])
    w = np.zeros(2 * nw) if input_rates(kind, H) else np.zeros(nw)
    n_g = switch_count(kind, H, S) if events else 0
    K = np.empty((7, n))
    Q = np.empty((n, 4))
    act = np.empty(n_g, dtype=np.int64)
    mode = np.zeros(S.shape[0] * N_MODE)
    return _steps(kind, H, S, T, W, U, z0.copy(), t_samples, rtol, atol, h_first, h_min, max_steps, n_g, Z_out, D_out,
                  E_out, info, work, K, np.empty(n), np.empty(n), np.empty(n), np.empty(n), Q, w, np.zeros(nw),
                  np.empty(U.shape[1]), np.empty(n_g), np.empty(n_g), act, mode, np.empty(N_SWITCH))


@kernel
def _steps(kind, H, S, T, W, U, z, t_samples, rtol, atol, h_first, h_min, max_steps, n_g, Z_out, D_out, E_out, info,
           work, K, znew, ztmp, dz, stage, Q, w, slope, u, g_old, g_new, act, mode, scratch):
    """The step loop of :func:`integrate` on its scratch: ``z`` the state (the initial one, overwritten), ``n_g``
    the switching functions to watch (0: events off), the rest as :func:`integrate` allocates them (``stage`` a
    stage's derivative, copied into its row of ``K``: a row view of K passed to the right-hand side would be
    a view made at every stage)."""
    n = z.shape[0]
    nw = W.shape[1]
    nu = U.shape[1]
    rates = w.shape[0] > nw
    n_act = 0
    tables = False  # any function whose mode (a table's interval) can change
    n_log = E_out.shape[0]
    n_s = t_samples.shape[0]
    j = 0
    n_rhs = 0
    n_steps = 0
    n_reject = 0
    n_events = 0
    n_cut = 0
    n_retake = 0
    n_graze = 0
    h_force = 0.0  # > 0: the next step is retaken to end at a located crossing
    h_keep = 0.0  # the step proposal before a retake, resumed after it
    cause = OK
    h_prop = h_first
    t = T[0]
    for c in range(nu):
        u[c] = U[0, c]
    for c in range(nw):
        w[c] = W[0, c]
    status = evaluate(kind, z, w, u, H, S, work, K[0])
    n_rhs += 1
    info[I_TFAIL] = t
    if status != OK:
        info[I_STATUS] = status
        info[I_FILLED] = 0
        info[I_NRHS] = n_rhs
        return status
    if n_g > 0:
        switch_modes(kind, z, H, S, mode)
        switches(kind, z, w, u, H, S, mode, g_old)
        for k in range(n_g):
            if g_old[k] != math.inf:
                act[n_act] = k
                n_act += 1
                if k % N_SWITCH >= SW_DAMPER_KNOT:
                    tables = True
        if n_act == 0:
            n_g = 0
    while j < n_s and t_samples[j] <= t:
        for i in range(n):
            Z_out[j, i] = z[i]
            D_out[j, i] = K[0, i]
        j += 1
    status = OK
    for seg in range(T.shape[0] - 1):
        ta, tb = T[seg], T[seg + 1]
        span = tb - ta
        for c in range(nw):
            slope[c] = (W[seg + 1, c] - W[seg, c]) / span
        changed = rates  # the inputs' rates jump at every knot: the first stage anew
        for c in range(nu):
            if U[seg, c] != u[c]:
                changed = True
            u[c] = U[seg, c]
        t = ta
        if changed:
            _inputs_at(W, seg, slope, 0.0, w)
            status = evaluate(kind, z, w, u, H, S, work, K[0])
            n_rhs += 1
            if status != OK:
                break
            if n_g > 0:  # a command enters the damper's blow-off knee: its kink moves with it
                switches(kind, z, w, u, H, S, mode, g_old)
        # else K[0] is the last stage of the previous step (W continuous, U unchanged)
        snap = 1e-12 * max(1.0, abs(tb))
        # samples on this knot: the state reached, the derivative with the command held from here
        while j < n_s and t_samples[j] <= ta + snap:
            for i in range(n):
                Z_out[j, i] = z[i]
                D_out[j, i] = K[0, i]
            j += 1
        last_seg = seg == T.shape[0] - 2
        # samples on the far knot belong to the next interval (its command), except at the end of the run
        t_fill = tb + snap if last_seg else tb - snap
        h_force = 0.0
        while tb - t > snap:
            if n_steps + n_reject >= max_steps:
                status = FAIL_STEP
                break
            if h_force > 0.0:
                h = min(h_force, tb - t)
                last = t + h >= tb - snap
                if last:
                    h = tb - t
            else:
                last = t + h_prop >= tb - snap
                h = tb - t if last else h_prop
            if h < h_min:
                status = cause if cause != OK else FAIL_STEP
                break
            ok = True
            for s_ in range(1, 7):
                if s_ < 6:
                    for i in range(n):
                        acc = 0.0
                        for m in range(s_):
                            acc += _A[s_, m] * K[m, i]
                        ztmp[i] = z[i] + h * acc
                    _inputs_at(W, seg, slope, t + _C[s_] * h - ta, w)
                    st = evaluate(kind, ztmp, w, u, H, S, work, stage)
                else:
                    for i in range(n):
                        acc = 0.0
                        for m in range(6):
                            acc += _B[m] * K[m, i]
                        znew[i] = z[i] + h * acc
                    _inputs_at(W, seg, slope, (tb if last else t + h) - ta, w)
                    st = evaluate(kind, znew, w, u, H, S, work, stage)
                n_rhs += 1
                for i in range(n):
                    K[s_, i] = stage[i]
                if st != OK:
                    ok = False
                    cause = st
                    break
            if not ok:  # a trial point left the system's domain: reject, smaller step
                n_reject += 1
                h_prop = 0.25 * h
                h_force = 0.0
                continue
            err = 0.0
            for i in range(n):
                e = 0.0
                for m in range(7):
                    e += _E[m] * K[m, i]
                sc = atol[i] + rtol * max(abs(z[i]), abs(znew[i]))
                err += (h * e / sc) ** 2
            err = math.sqrt(err / n)
            if not (err < 1.0):
                n_reject += 1
                cause = OK
                if math.isfinite(err):
                    h_prop = h * max(_MIN_FACTOR, _SAFETY * err ** -0.2)
                else:
                    h_prop = 0.25 * h
                h_force = 0.0
                continue
            cause = OK
            t_new = tb if last else t + h
            have_q = False
            if n_g > 0:
                # the kinks this step crossed (w at its end is still set by the last stage)
                switches(kind, znew, w, u, H, S, mode, g_new)
                first = 2.0
                first_hi = 1.0
                k_first = -1
                for a in range(n_act):
                    k = act[a]
                    if (g_old[k] >= 0.0) != (g_new[k] >= 0.0) and math.isfinite(g_new[k]) and math.isfinite(g_old[k]):
                        if not have_q:
                            _dense_coefficients(K, Q)
                            have_q = True
                        sig, sig_hi = _locate(kind, k, 0.0, 1.0, g_old[k], g_new[k], z, h, Q, W, seg, slope, t, ta,
                                              u, H, S, mode, ztmp, w, scratch)
                        if sig < first:
                            first, first_hi, k_first = sig, sig_hi, k
                    elif abs(g_new[k] - g_old[k]) > min(abs(g_old[k]), abs(g_new[k])):
                        # within a step's change of its kink at both ends: it may touch and leave inside (a
                        # grazing contact the end points do not see); look at interior points of the step
                        if not have_q:
                            _dense_coefficients(K, Q)
                            have_q = True
                        for q in range(1, _GRAZE_POINTS + 1):
                            sq = q / (_GRAZE_POINTS + 1.0)
                            _dense_state(z, h, Q, sq, ztmp)
                            _inputs_at(W, seg, slope, t + sq * h - ta, w)
                            gq = switch_value(kind, ztmp, w, u, H, S, mode, k, scratch)
                            if (g_old[k] >= 0.0) != (gq >= 0.0):
                                sig, sig_hi = _locate(kind, k, 0.0, sq, g_old[k], gq, z, h, Q, W, seg, slope, t,
                                                      ta, u, H, S, mode, ztmp, w, scratch)
                                if sig < first:
                                    first, first_hi, k_first = sig, sig_hi, k
                                n_graze += 1
                                break
                if k_first >= 0:
                    margin = _EDGE * h + _LOCATE_TOL_S
                    if n_retake < _MAX_RETAKE and first * h > margin and (1.0 - first) * h > margin:
                        # the kink lies inside: the step does not count; retake it to end on the kink
                        if h_force == 0.0:
                            h_keep = h_prop
                        h_force = first_hi * h
                        n_retake += 1
                        n_cut += 1
                        continue
                    if n_events < n_log:
                        E_out[n_events, 0] = t + first * h
                        E_out[n_events, 1] = k_first
                    n_events += 1
                    n_retake = 0
            n_steps += 1
            t_cut = min(t_new + snap, t_fill)
            if j < n_s and t_samples[j] <= t_cut:
                if not have_q:
                    _dense_coefficients(K, Q)
                while j < n_s and t_samples[j] <= t_cut:
                    _dense_state(z, h, Q, (t_samples[j] - t) / h, ztmp)
                    for i in range(n):
                        Z_out[j, i] = ztmp[i]
                    _inputs_at(W, seg, slope, t_samples[j] - ta, w)
                    evaluate(kind, ztmp, w, u, H, S, work, dz)
                    n_rhs += 1
                    for i in range(n):
                        D_out[j, i] = dz[i]
                    j += 1
            t = t_new
            for i in range(n):
                z[i] = znew[i]
                K[0, i] = K[6, i]
            growth = _MAX_FACTOR if err == 0.0 else _SAFETY * err ** -0.2
            plan = h_keep if h_force > 0.0 else h_prop  # the step this one was cut from
            h_force = 0.0
            if h < plan:
                # shortened to end on a knot or a kink: its size says nothing of the next step's, so the
                # growth limit counts from the step planned (the error estimate still bounds it)
                h_prop = min(h * growth, max(_MAX_FACTOR * h, plan))
            else:
                h_prop = h * min(_MAX_FACTOR, growth)
            if n_g > 0:
                for a in range(n_act):
                    g_old[act[a]] = g_new[act[a]]
                if tables and switch_modes(kind, z, H, S, mode):  # a table's interval changed: its distances anew
                    _inputs_at(W, seg, slope, t - ta, w)
                    switches(kind, z, w, u, H, S, mode, g_old)
        if status != OK:
            break
        t = tb
    info[I_STATUS] = status
    info[I_FILLED] = j
    info[I_TFAIL] = t
    info[I_NRHS] = n_rhs
    info[I_H] = h_prop
    info[I_NSTEPS] = n_steps
    info[I_NREJECT] = n_reject
    info[I_CAUSE] = cause
    info[I_NEVENTS] = n_events
    info[I_NCUT] = n_cut
    info[I_NGRAZE] = n_graze
    return status


@parallel_kernel
def integrate_many(kind, H_all, S_all, T_all, W_all, U_all, k_off, z0_all, t_all, s_off, rtol, atol, h_first, h_min,
                   max_steps, events, Z_all, D_all, info_all):
    """:func:`integrate` for many cases of one shape in parallel (``prange``); ragged arrays by offsets.

    Case c uses ``H_all[c]``, ``S_all[c]``, knots ``T_all[k_off[c]:k_off[c+1]]`` (and the
    same rows of ``W_all``, ``U_all``), samples ``t_all[s_off[c]:s_off[c+1]]`` (and the same
    rows of ``Z_all``, ``D_all``), and writes ``info_all[c]``.
    """
    no_log = np.empty((0, 2))
    for c in prange(z0_all.shape[0]):
        ka, kb = k_off[c], k_off[c + 1]
        sa, sb = s_off[c], s_off[c + 1]
        integrate(kind, H_all[c], S_all[c], T_all[ka:kb], W_all[ka:kb], U_all[ka:kb], z0_all[c], t_all[sa:sb], rtol,
                  atol, h_first, h_min, max_steps, events, Z_all[sa:sb], D_all[sa:sb], no_log, info_all[c])
