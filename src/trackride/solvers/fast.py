"""The compiled engine: a lumped model stepped by :mod:`.dopri5`, one run or many in parallel.

:func:`integrate_model` runs one model; :func:`integrate_batch` runs many models of one
shape (the same number of stations) over the machine's cores (Numba ``prange``), the
path sweeps take (:func:`trackride.simulate_many`).
"""

from __future__ import annotations

import numpy as np

from .._jit import HAVE_NUMBA
from ..errors import ParameterError
from ..physics import assembly as asm
from . import dopri5
from .counts import RunCounts
from .systems import SYSTEM_LUMPED

__all__ = ["integrate_model", "integrate_batch", "H_FIRST", "max_steps_for"]

#: First step proposal [s]; the error control adapts it within a few steps.
H_FIRST = 1e-3


def max_steps_for(duration_s):
    """A bound on the integrator's steps (accepted + rejected): 2 million per simulated second, at least 10 million."""
    return int(max(1e7, 2e6 * duration_s))


def _h_min(T):
    return 1e-14 * max(1.0, abs(float(T[-1])))


def _require():
    if not HAVE_NUMBA:
        raise ParameterError("engine = 'fast': needs the numba package (pip install numba), or use engine = 'scipy'",
                             key="engine", value="fast")


def _counts(info, log=None):
    n_ev = int(info[dopri5.I_NEVENTS])
    return RunCounts(rhs_evaluations=int(info[dopri5.I_NRHS]), steps=int(info[dopri5.I_NSTEPS]),
                     rejected_steps=int(info[dopri5.I_NREJECT]), events_located=n_ev,
                     event_cuts=int(info[dopri5.I_NCUT]), grazes=int(info[dopri5.I_NGRAZE]),
                     events=np.zeros((0, 2)) if log is None else log[:min(n_ev, log.shape[0])].copy())


def integrate_model(model, T, W, U, z0, t_samples, rtol, *, events=True, event_log=0):
    """Run one model; returns (Z, D, n_filled, error or None, :class:`~.counts.RunCounts`), Z and D
    (n_samples, n_states).

    ``events`` locates the kinks of the force laws (:mod:`trackride.physics.switches`) and ends a step on
    each; ``event_log`` keeps the first that many events' times and indices in the counts.
    """
    _require()
    n = model.n_states
    Z = np.empty((t_samples.size, n))  # rows past the filled ones are dropped, never read
    D = np.empty((t_samples.size, n))
    info = np.zeros(dopri5.INFO_SIZE)
    log = np.zeros((int(event_log), 2))
    dopri5.integrate(SYSTEM_LUMPED, model.H, model.S, np.ascontiguousarray(T), np.ascontiguousarray(W),
                     np.ascontiguousarray(U), np.asarray(z0, dtype=float), t_samples, float(rtol),
                     rtol * model.state_scale, H_FIRST, _h_min(T), max_steps_for(T[-1]), 1 if events else 0, Z, D, log,
                     info)
    return Z, D, int(info[dopri5.I_FILLED]), _error(model, info, Z), _counts(info, log)


def _error(model, info, Z):
    status = int(info[dopri5.I_STATUS])
    if status == asm.OK:
        return None
    filled = int(info[dopri5.I_FILLED])
    z = Z[filled - 1] if filled else np.zeros(model.n_states)
    return model.failure(status, float(info[dopri5.I_TFAIL]), z)


def integrate_batch(models, knots, z0s, t_samples, rtol, *, events=True):
    """Run many models of one shape in parallel.

    ``knots`` is a list of (T, W, U) per model, ``t_samples`` a list of sample-time arrays.
    Returns one (Z, D, n_filled, error or None, :class:`~.counts.RunCounts`) per model.
    """
    _require()
    if not models:
        return []
    shapes = {(m.n_stations, m.nh) for m in models}
    if len(shapes) != 1:
        raise ParameterError(f"integrate_batch: models of {len(shapes)} shapes; a batch needs one", key="models",
                             value=sorted(shapes))
    c = len(models)
    n = models[0].n_states
    k_off = np.zeros(c + 1, dtype=np.int64)
    s_off = np.zeros(c + 1, dtype=np.int64)
    k_off[1:] = np.cumsum([k[0].size for k in knots])
    s_off[1:] = np.cumsum([t.size for t in t_samples])
    T_all = np.concatenate([k[0] for k in knots])
    W_all = np.ascontiguousarray(np.concatenate([k[1] for k in knots]))
    U_all = np.ascontiguousarray(np.concatenate([k[2] for k in knots]))
    t_all = np.concatenate(t_samples)
    H_all = np.stack([m.H for m in models])
    S_all = np.stack([m.S for m in models])
    z0_all = np.stack([np.asarray(z, dtype=float) for z in z0s])
    Z_all = np.empty((t_all.size, n))
    D_all = np.empty((t_all.size, n))
    info_all = np.zeros((c, dopri5.INFO_SIZE))
    t_end = max(float(k[0][-1]) for k in knots)
    dopri5.integrate_many(SYSTEM_LUMPED, H_all, S_all, T_all, W_all, U_all, k_off, z0_all, t_all, s_off, float(rtol),
                          rtol * models[0].state_scale, H_FIRST, 1e-14 * max(1.0, t_end), max_steps_for(t_end),
                          1 if events else 0, Z_all, D_all, info_all)
    out = []
    for i, m in enumerate(models):
        sl = slice(s_off[i], s_off[i + 1])
        Z, D = Z_all[sl], D_all[sl]
        out.append((Z, D, int(info_all[i, dopri5.I_FILLED]), _error(m, info_all[i], Z), _counts(info_all[i])))
    return out
