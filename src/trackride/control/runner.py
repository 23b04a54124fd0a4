"""The closed loop: a lumped model integrated control period by control period.

The controller is sampled at its ``sample_hz`` (zero-order hold). Period j spans
[t_j, t_j+1] with t_j = j / sample_hz (the last one ends at the run's end). At t_j the
measurement is taken from the state reached (:func:`.base.measure`), the controller gives
u_j, and the compiled engine (:func:`trackride.solvers.fast.integrate_model`) integrates the
period over its knots (the terrain's knots inside it and its two ends: the ground inputs stay
exactly linear between knots) with u_j held; the state at t_j+1 starts the next period. Each
controller is called exactly once per period, in order.

Output samples (``sample_hz`` of the run) that fall on a period's start take that period's
command, as in every engine (:func:`trackride.solvers.simulate.make_result`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..solvers.inputs import MERGE_S

__all__ = ["simulate_controlled", "controlled_summary"]


def _period_bounds(duration_s, rate_hz):
    n = int(math.floor(duration_s * rate_hz + 1e-9))
    b = np.arange(n + 1) / rate_hz
    if duration_s - b[-1] > MERGE_S:
        b = np.append(b, duration_s)
    else:
        b[-1] = duration_s
    return b


def _knots(T, W, bounds):
    """The knots of every period: the terrain's (those within MERGE_S of a period end merged into it) and the ends."""
    j = np.clip(np.searchsorted(bounds, T), 1, bounds.size - 1)
    near = np.minimum(np.abs(T - bounds[j - 1]), np.abs(T - bounds[j])) <= MERGE_S
    Tall = np.union1d(T[~near], bounds)
    Wall = np.column_stack([np.interp(Tall, T, W[:, i]) for i in range(W.shape[1])])
    return Tall, Wall


def controlled_summary(result, controller, mdl):
    """The controller's figures for ``result.summary``: its description, the damper's least power
    (>= 0 for a passive damper) and, for an active one, actuator energy and peak power."""
    sig = result.signals
    t = sig["time_s"]
    labels = [f"{s}_" if s else "" for s in mdl.station_labels]
    out = {"controller": controller.describe()}
    damper_power = np.array([sig[f"{p}damper_force_n"] * sig[f"{p}strut_velocity_mps"] for p in labels])
    out["min_damper_power_w"] = float(np.min(damper_power)) if t.size else math.nan
    if controller.active:
        power = np.array([sig[f"{p}actuator_power_w"] for p in labels])
        total = power.sum(axis=0)
        out["actuator_energy_j"] = float(np.trapezoid(total, t)) if t.size > 1 else 0.0
        out["actuator_positive_energy_j"] = float(np.trapezoid(np.maximum(power, 0.0), t).sum()) if t.size > 1 else 0.0
        out["actuator_peak_power_w"] = float(np.max(np.abs(power))) if t.size else 0.0
        force = np.array([sig[f"{p}actuator_force_n"] for p in labels])
        out["actuator_peak_force_n"] = float(np.max(np.abs(force))) if t.size else 0.0
        out["actuator_rms_force_n"] = float(np.sqrt(np.mean(force**2))) if t.size else 0.0
        if hasattr(controller, "saturation_fraction"):
            out["actuator_saturation_fraction"] = controller.saturation_fraction()
    return out


def simulate_controlled(plant, terrain, controller, *, speed_kmh, duration_s, start_m=0.0, model="state-space",
                        terrain_right=None, sample_hz=1000.0, engine="auto", method="DOP853", rtol=None, atol=None,
                        max_step=None, initial_state=None, **options):
    """Simulate a station or a vehicle (or a built lumped model) over a terrain with a controller in the loop.

    The arguments are those of :func:`trackride.simulate` (the lumped models on the compiled
    engine only), and ``controller``: a :class:`~trackride.control.Controller`, a controller
    name, a TOML file or a mapping (:func:`~trackride.control.load_controller`). Returns a
    :class:`~trackride.solvers.result.Result` whose timeseries has the commands and, for an
    active controller, ``actuator_force_n`` and ``actuator_power_w`` per station, and whose
    summary has ``controller`` and, for an active controller, ``actuator_energy_j`` (net
    energy the actuators delivered [J]) and ``actuator_peak_power_w`` [W].
    """
    from ..solvers.counts import RunCounts
    from ..solvers.fast import integrate_model
    from ..solvers.simulate import make_result, prepare
    from .base import Controller, measure
    from .files import load_controller

    from ..models import LumpedModel

    if not isinstance(controller, Controller):
        controller = load_controller(controller)
    if isinstance(plant, LumpedModel):  # a built model: its plant and options
        plant, model = plant.plant, plant
    if model == "multibody":
        raise ParameterError("model = 'multibody': a controller drives the lumped models only (state-space, exact)",
                             key="model", value=model)
    if engine not in ("auto", "fast"):
        raise ParameterError(f"engine = {engine!r}: a controlled run steps the compiled engine period by period "
                             "(allowed: 'auto', 'fast')", key="engine", value=engine)
    job = prepare(plant, terrain, speed_kmh=speed_kmh, duration_s=duration_s, start_m=start_m, model=model,
                  terrain_right=terrain_right, sample_hz=sample_hz, engine="fast", method=method, rtol=rtol, atol=atol,
                  max_step=max_step, initial_state=initial_state, **options)
    mdl, T, W, z0, sample_hz, engine, method, rtol, atol, max_step, inputs, stamp_z0 = job
    controller.reset(mdl)
    duration = float(T[-1])
    bounds = _period_bounds(duration, controller.sample_hz)
    Tall, Wall = _knots(T, W, bounds)
    n_out = int(math.floor(duration * sample_hz + 1e-9)) + 1
    t_out = np.arange(n_out) / sample_hz
    # output samples of period j: those in [t_j, t_j+1) (a sample within MERGE_S of t_j+1 belongs to period j + 1)
    first = np.searchsorted(t_out, bounds - MERGE_S)
    k_of = np.searchsorted(Tall, bounds)
    n_u = 2 * mdl.n_stations
    U_knots = np.zeros((Tall.size, n_u))
    Z_out, D_out = np.empty((n_out, mdl.n_states)), np.empty((n_out, mdl.n_states))
    z = np.asarray(z0, dtype=float)
    u = np.zeros(n_u)
    counts, filled, err = RunCounts(), 0, None
    for j in range(bounds.size - 1):
        a, b = bounds[j], bounds[j + 1]
        u = np.asarray(controller.command(a, measure(mdl, z, Wall[k_of[j]], u)), dtype=float)
        if u.shape != (n_u,) or not np.all(np.isfinite(u)):
            raise ParameterError(f"controller {controller.type!r}: command at t = {a:g} s has shape {u.shape} or is not "
                                 f"finite; must be {n_u} finite values ({', '.join(mdl.command_labels)})",
                                 key="controller", value=controller.type)
        ks = slice(k_of[j], k_of[j + 1] + 1)
        Tk, Wk = Tall[ks], Wall[ks]
        U_knots[ks.start:ks.stop - 1] = u
        last = j == bounds.size - 2
        s_hi = n_out if last else first[j + 1]
        ts = np.clip(t_out[first[j]:s_hi], a, b)
        ts = np.append(ts, b) if not (last and ts.size and ts[-1] == b) else ts
        Zp, Dp, got, err, nr = integrate_model(mdl, Tk, Wk, np.tile(u, (Tk.size, 1)), z, ts, rtol)
        counts += nr
        keep = s_hi - first[j]
        if err is not None:
            got = min(got, keep)
            Z_out[filled:filled + got], D_out[filled:filled + got] = Zp[:got], Dp[:got]
            filled += got
            break
        Z_out[filled:filled + keep], D_out[filled:filled + keep] = Zp[:keep], Dp[:keep]
        filled += keep
        z = Zp[-1]
    U_knots[-1] = u
    inputs = {**inputs, "model": mdl.name, **mdl.options, "sample_hz": sample_hz, "engine": engine,
              "method": "Dormand-Prince 5(4) (compiled), period by period", "rtol": rtol,
              "controller": controller.describe()}
    if stamp_z0:
        inputs["initial_state"] = z0.tolist()
    status = "complete" if err is None else "failed"
    result = make_result(mdl, t_out[:filled], Z_out[:filled], D_out[:filled], Tall, Wall, U_knots, inputs, status,
                         "" if err is None else str(err), counts)
    if not np.any(U_knots):  # make_result leaves out all-zero commands; a controlled run always has them
        for p in [f"{s}_" if s else "" for s in mdl.station_labels]:
            for k in ("added_damping_ns_per_m", "actuator_force_n", "actuator_power_w"):
                result.signals[p + k] = np.zeros(filled)
    if not controller.active:  # a damper has no actuator: drop its all-zero columns
        for k in [k for k in result.signals if k.endswith(("actuator_force_n", "actuator_power_w"))]:
            del result.signals[k]
    result.summary.update(controlled_summary(result, controller, mdl))
    result.inputs["controller"] = controller.describe()  # so trackride.rerun repeats the controlled run
    if err is not None:
        err.partial_result = result
        raise err
    return result
