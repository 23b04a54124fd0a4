"""The solver adapter: one station over one terrain at one speed, and the Result.

The models are plain right-hand sides ``dZ/dt = model.rhs(t, Z, Y(t))``; this module
steps a SciPy ``OdeSolver`` (default DOP853, an explicit embedded Runge-Kutta of order
8) to the end of the run, samples its dense output at ``sample_hz``, and turns the
samples into labelled signals and a summary. Stepping by hand (rather than
``solve_ivp``) keeps the samples already computed when a run fails, so typed errors
carry a partial result.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK45, Radau

from . import metrics
from .errors import ParameterError, SimulationError, SolverError
from .models import SERIES_RANGE_RAD, build_model
from .station import load_station
from .terrain import load_terrain

__all__ = ["simulate", "Result", "SeriesRangeWarning", "TIMESERIES_COLUMNS", "METHODS", "DEFAULT_RTOL"]

METHODS = {"DOP853": DOP853, "RK45": RK45, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}
#: Default relative tolerances of the SciPy and the compiled engine; the convergence tests
#: show both far below model differences (< 1e-5 of the RMS acceleration).
DEFAULT_RTOL = 1e-9
FAST_RTOL = 1e-6
#: Typical magnitudes of the states [rad/s, m/s, rad, m]; atol = rtol * scale.
STATE_SCALE = np.array([1.0, 0.1, 0.1, 0.01])

#: Columns of timeseries.csv, in order, with their units in the names.
TIMESERIES_COLUMNS = (
    "time_s",
    "terrain_m",
    "bounce_m",
    "bounce_velocity_mps",
    "bounce_acceleration_mps2",
    "arm_angle_rad",
    "arm_rate_radps",
    "arm_acceleration_radps2",
    "arm_angle_from_rebound_rad",
    "wheel_rise_m",
    "strut_compression_m",
    "strut_velocity_mps",
    "gas_pressure_pa",
    "gas_force_n",
    "damper_force_n",
    "strut_force_n",
    "track_force_n",
    "stop_moment_nm",
)


class SeriesRangeWarning(UserWarning):
    """The arm left the +-30 deg range about static for which the paper's series are meant."""


@dataclass
class Result:
    """A run: labelled signals (SI units, names carry them), a summary, and the inputs.

    ``signals`` maps each name of :data:`TIMESERIES_COLUMNS` to an array over
    ``signals["time_s"]``. ``status`` is "complete" or "failed" (then ``message`` says why
    and the signals stop at the failure).
    """

    signals: dict
    summary: dict
    inputs: dict
    status: str = "complete"
    message: str = ""
    model: object = field(default=None, repr=False)

    def __getitem__(self, name):
        return self.signals[name]

    @property
    def time_s(self):
        return self.signals["time_s"]

    def spectrum(self, name="bounce_acceleration_mps2"):
        """FFT amplitude spectrum of a signal: (frequency [Hz], amplitude)."""
        return metrics.amplitude_spectrum(self.signals[name], self.inputs["sample_hz"])

    def psd(self, name="bounce_acceleration_mps2", segment_s=4.0):
        """Welch PSD of a signal: (frequency [Hz], PSD [unit^2/Hz])."""
        return metrics.welch_psd(self.signals[name], self.inputs["sample_hz"], segment_s)

    def to_csv(self, path, columns=TIMESERIES_COLUMNS):
        """Write the signals as CSV, one column per signal (header = names with units)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        data = np.column_stack([self.signals[c] for c in columns])
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(columns)
            for row in data:
                w.writerow([f"{v:.10g}" for v in row])
        return path

    def write(self, out_dir):
        """Write ``timeseries.csv`` and ``summary.json`` (summary, inputs, status) into ``out_dir``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        self.to_csv(out / "timeseries.csv")
        doc = dict(self.summary)
        doc["status"] = self.status
        doc["message"] = self.message
        doc["inputs"] = self.inputs
        (out / "summary.json").write_text(json.dumps(doc, indent=2, default=_json_default) + "\n")
        return out


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _positive(name, value, unit):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ParameterError(f"{name} = {value!r}: must be a finite number > 0 [{unit}]")
    return float(value)


def simulate(
    station,
    terrain,
    *,
    speed_kmh,
    duration_s,
    start_m=0.0,
    model="state-space",
    series_terms=5,
    contact="bilateral",
    stops=True,
    lever=None,
    gravity=None,
    sample_hz=1000.0,
    method="DOP853",
    rtol=None,
    atol=None,
    max_step=None,
    initial_state=None,
    step_s=None,
    link_mass_kg=None,
    arm_mass_fraction=None,
    engine="auto",
):
    """Simulate one station over a terrain at constant speed.

    Parameters
    ----------
    station : Station, preset name or TOML path
    terrain : Profile, shipped terrain name or CSV path
    speed_kmh : vehicle speed [km/h]
    duration_s : run length [s]; the run covers ``speed * duration`` of terrain from ``start_m``
    start_m : distance along the profile where the run starts [m]
    model : "state-space" (Eq. 20), "exact", or "multibody" (Exudyn mechanism)
    series_terms : terms of the binomial series K(phi_l) (state-space model)
    contact : "bilateral" (the paper's) or "unilateral" track (lift-off)
    stops : rebound and bump stops active
    lever : "constant" (the paper's L_o, default) or "mechanism" (f1); the multibody
        model carries the mechanism's own lever
    gravity : restore the gravity terms the paper drops (default False); the multibody
        model has gravity on every body
    sample_hz : output sample rate [Hz]
    method, rtol, atol, max_step : the SciPy integrator and its tolerances (``rtol``
        defaults to 1e-9 for SciPy, 1e-6 for the fast engine; ``atol`` to ``rtol`` times
        typical state magnitudes)
    initial_state : Z(0) = [dphi_l/dt, dX/dt, phi_l, X] (SI); default at rest at static
        (state-space and exact models)
    step_s, link_mass_kg, arm_mass_fraction : generalized-alpha step [s], rod/piston
        masses [kg] and the share of m_l in a uniform arm (default 0, lumped) of the
        multibody model (defaults in :mod:`trackride.models.multibody`)
    engine : for the state-space and exact models, "scipy" (the reference: SciPy's
        ``method`` stepped between terrain knots), "fast" (the compiled Dormand-Prince
        path of :mod:`trackride.fast`; ``method`` must stay at its default) or "auto"
        (fast where Numba is installed, else scipy)

    Returns a :class:`Result`. A physical failure raises a :class:`SimulationError`
    subclass whose ``partial_result`` holds the samples before it.
    """
    station = load_station(station)
    profile = load_terrain(terrain)
    speed_kmh = _positive("speed_kmh", speed_kmh, "km/h")
    duration_s = _positive("duration_s", duration_s, "s")
    sample_hz = _positive("sample_hz", sample_hz, "Hz")
    if isinstance(start_m, bool) or not isinstance(start_m, (int, float)) or not math.isfinite(start_m):
        raise ParameterError(f"start_m = {start_m!r}: must be a finite number [m]")
    if method not in METHODS:
        raise ParameterError(f"method = {method!r}: allowed values are {', '.join(METHODS)}")
    speed = speed_kmh / 3.6
    t_knots, y_knots = profile.base_input(speed, duration_s, float(start_m))
    if model == "multibody":
        if engine != "auto" or series_terms != 5 or method != "DOP853" or rtol is not None or atol is not None:
            raise ParameterError("engine, series_terms, method, rtol and atol do not apply to model = 'multibody' "
                                 "(its integrator is Exudyn's generalized-alpha; set step_s)")
        return _simulate_multibody(station, profile, t_knots, y_knots, speed_kmh, duration_s, start_m, contact, stops,
                                   lever, gravity, sample_hz, step_s, link_mass_kg, initial_state, arm_mass_fraction)
    if step_s is not None or link_mass_kg is not None or arm_mass_fraction is not None:
        raise ParameterError(f"step_s, link_mass_kg and arm_mass_fraction apply to model = 'multibody' only, not {model!r}")
    lever = "constant" if lever is None else lever
    gravity = False if gravity is None else gravity
    mdl = build_model(model, station, series_terms=series_terms, contact=contact, stops=stops, lever=lever, gravity=gravity)
    if max_step is None:
        max_step = np.inf
    y0 = mdl.initial_state() if initial_state is None else np.asarray(initial_state, dtype=float)
    if y0.shape != (4,):
        raise ParameterError(f"initial_state has shape {y0.shape}: must be 4 values [dphi_l/dt, dX/dt, phi_l, X]")
    engine = _engine(engine, method, max_step)
    if engine == "fast" and atol is not None:
        raise ParameterError("atol: the fast engine scales its absolute tolerance from rtol; atol applies to engine = 'scipy' only")
    if rtol is None:
        rtol = FAST_RTOL if engine == "fast" else DEFAULT_RTOL
    rtol = _positive("rtol", rtol, "-")
    atol = rtol * STATE_SCALE if atol is None else atol

    def Y(t):
        return np.interp(t, t_knots, y_knots)

    n_samples = int(math.floor(duration_s * sample_hz + 1e-9)) + 1
    t_samples = np.arange(n_samples) / sample_hz
    inputs = {
        "station": station.to_file_mapping(),
        "terrain": profile.name,
        "terrain_source": profile.source,
        "speed_kmh": speed_kmh,
        "duration_s": duration_s,
        "start_m": float(start_m),
        "model": model,
        "series_terms": series_terms,
        "contact": contact,
        "stops": stops,
        "lever": lever,
        "gravity": gravity,
        "sample_hz": sample_hz,
        "method": method,
        "rtol": rtol,
        "engine": engine,
    }
    if engine == "fast":
        return _simulate_fast(mdl, t_knots, y_knots, t_samples, y0, Y, inputs, rtol)
    return _simulate_scipy(mdl, t_knots, y_knots, t_samples, y0, Y, inputs, method, rtol, atol, max_step)


def _simulate_scipy(mdl, t_knots, y_knots, t_samples, y0, Y, inputs, method, rtol, atol, max_step):
    """The reference engine: a SciPy OdeSolver stepped by hand between terrain knots."""
    Z = np.empty((t_samples.size, 4))
    Z[0] = y0
    k = 1
    n_rhs_calls = 0
    z_now, h = y0, None
    try:
        mdl.check_state(0.0, y0)
        # Y(t) is linear between terrain knots, so the solution is smooth inside each knot
        # interval and only its higher derivatives jump at a knot. Integrating interval by
        # interval puts every kink on a step boundary: the high-order method keeps its order
        # and no step is wasted straddling a kink.
        for ta, tb, ya, yb in zip(t_knots[:-1], t_knots[1:], y_knots[:-1], y_knots[1:]):
            if tb - ta < 1e-12:
                continue
            slope = (yb - ya) / (tb - ta)

            def fun(t, z, ta=ta, ya=ya, slope=slope):
                d = mdl.rhs(t, z, ya + slope * (t - ta))
                if not np.all(np.isfinite(d)):
                    mdl.check_state(t, z)
                    raise SolverError(f"t = {t:.6g} s: non-finite derivative at state {z.tolist()}", time_s=t)
                return d

            first = None if h is None else min(h, tb - ta)
            solver = METHODS[method](fun, ta, z_now, tb, rtol=rtol, atol=atol, max_step=max_step, first_step=first)
            while solver.status == "running":
                message = solver.step()
                if solver.status == "failed":
                    raise SolverError(f"t = {solver.t:.6g} s: the {method} integrator failed: {message}", time_s=solver.t)
                mdl.check_state(solver.t, solver.y)
                j = int(np.searchsorted(t_samples, solver.t, side="right"))
                if j > k:
                    Z[k:j] = solver.dense_output()(t_samples[k:j]).T
                    k = j
                if solver.step_size:
                    h = solver.step_size
            n_rhs_calls += solver.nfev
            z_now = solver.y
    except SimulationError as exc:
        partial = _make_result(mdl, t_samples[:k], Z[:k], Y, inputs, "failed", str(exc), n_rhs_calls)
        exc.partial_result = partial
        raise
    if k < t_samples.size:  # the last sample sits at the end time within rounding
        Z[k:] = z_now
    return _make_result(mdl, t_samples, Z, Y, inputs, "complete", "", n_rhs_calls)


ENGINES = ("auto", "scipy", "fast")


def _engine(engine, method, max_step):
    from . import fast

    if engine not in ENGINES:
        raise ParameterError(f"engine = {engine!r}: allowed values are {', '.join(ENGINES)}")
    if engine == "auto":
        engine = "fast" if fast.available() and method == "DOP853" and max_step in (None, np.inf) else "scipy"
    if engine == "fast" and (method != "DOP853" or max_step not in (None, np.inf)):
        raise ParameterError(f"method = {method!r}, max_step = {max_step!r}: apply to engine = 'scipy' only")
    return engine


def _simulate_fast(mdl, t_knots, y_knots, t_samples, y0, Y, inputs, rtol):
    from . import fast

    mdl.check_state(0.0, y0)
    Z, D, filled, err, n_rhs = fast.integrate(fast.FastCase(mdl, t_knots, y_knots, t_samples, y0), rtol=rtol)
    if err is not None:
        err.partial_result = _make_result(mdl, t_samples[:filled], Z[:filled], Y, inputs, "failed", str(err), n_rhs, D[:filled])
        raise err
    return _make_result(mdl, t_samples, Z, Y, inputs, "complete", "", n_rhs, D)


def _simulate_multibody(station, profile, t_knots, y_knots, speed_kmh, duration_s, start_m, contact, stops, lever,
                        gravity, sample_hz, step_s, link_mass_kg, initial_state, arm_mass_fraction=None):
    from .models.multibody import DEFAULT_LINK_MASS_KG, DEFAULT_STEP_S, MultibodyModel

    if lever not in (None, "mechanism"):
        raise ParameterError(f"lever = {lever!r}: the multibody model carries the mechanism's own lever (allowed: 'mechanism')")
    if gravity not in (None, True):
        raise ParameterError(f"gravity = {gravity!r}: the multibody model has gravity on every body (allowed: True)")
    if initial_state is not None:
        raise ParameterError("initial_state: the multibody model starts at its own static equilibrium (allowed: None)")
    step_s = DEFAULT_STEP_S if step_s is None else step_s
    link_mass_kg = DEFAULT_LINK_MASS_KG if link_mass_kg is None else link_mass_kg
    if contact not in ("bilateral", "unilateral"):
        raise ParameterError(f"contact = {contact!r}: allowed values are bilateral, unilateral")
    arm_mass_fraction = 0.0 if arm_mass_fraction is None else arm_mass_fraction
    mdl = MultibodyModel(station, contact=contact, stops=stops, step_s=step_s, link_mass_kg=link_mass_kg,
                         arm_mass_fraction=arm_mass_fraction)
    ratio = 1.0 / (sample_hz * step_s)
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise ParameterError(
            f"step_s = {step_s:g}: the multibody model samples at its steps, so 1/sample_hz = {1 / sample_hz:g} s "
            "must be a whole multiple of step_s"
        )
    inputs = {
        "station": station.to_file_mapping(), "terrain": profile.name, "terrain_source": profile.source,
        "speed_kmh": speed_kmh, "duration_s": duration_s, "start_m": float(start_m), "model": "multibody",
        "contact": contact, "stops": stops, "lever": "mechanism", "gravity": True, "sample_hz": sample_hz,
        "method": "Exudyn generalized-alpha", "step_s": step_s, "link_mass_kg": link_mass_kg,
        "arm_mass_fraction": arm_mass_fraction,
    }

    def Y(t):
        return np.interp(t, t_knots, y_knots)

    t, Z, extras, failure = mdl.run(lambda tt: float(np.interp(tt, t_knots, y_knots)), duration_s, sample_hz)
    sig = mdl.signals(t, Z, Y(t), extras)
    summary = summarize(sig, mdl, inputs)
    summary["static_arm_angle_deg"] = math.degrees(mdl.static_phi_rad)
    result = Result(signals=sig, summary=summary, inputs=inputs, model=mdl,
                    status="failed" if failure else "complete", message=str(failure) if failure else "")
    if failure is not None:
        failure.partial_result = result
        raise failure
    return result


def _make_result(mdl, t, Z, Y, inputs, status, message, n_rhs_calls, dZ=None):
    sig = mdl.signals(t, Z, Y(t), dZ)
    summary = summarize(sig, mdl, inputs)
    summary["rhs_evaluations"] = int(n_rhs_calls)
    if mdl.name == "state-space" and summary["series_range_exceeded_s"] > 0:
        warnings.warn(
            f"{mdl.name} model: |phi_l| exceeded 30 deg for {summary['series_range_exceeded_s']:.3g} s "
            f"(max {summary['max_abs_arm_angle_deg']:.1f} deg); the paper's series are meant for 30 deg about static",
            SeriesRangeWarning,
            stacklevel=3,
        )
    return Result(signals=sig, summary=summary, inputs=inputs, status=status, message=message, model=mdl)


def summarize(sig, mdl, inputs):
    """The summary dict of a run (keys carry their units)."""
    hz = inputs["sample_hz"]
    acc = sig["bounce_acceleration_mps2"]
    phi_l = sig["arm_angle_rad"]
    phi = sig["arm_angle_from_rebound_rad"]
    track = sig["track_force_n"]
    eq = mdl.eq
    rebound = episodes_dict(phi < 0.0, hz, "rebound_stop") if mdl.stops else episodes_dict(np.zeros(0), hz, "rebound_stop")
    bump = (
        episodes_dict(phi > mdl.station.bump_stop_angle_rad, hz, "bump_stop")
        if mdl.stops
        else episodes_dict(np.zeros(0), hz, "bump_stop")
    )
    series = episodes_dict(np.abs(phi_l) > SERIES_RANGE_RAD, hz, "series_range_exceeded")
    liftoff = episodes_dict(track <= 0.0, hz, "liftoff") if mdl.contact == "unilateral" else episodes_dict(np.zeros(0), hz, "liftoff")
    tensile = np.count_nonzero(track < 0.0) / max(track.size, 1)
    out = {
        "model": mdl.name,
        "speed_kmh": inputs["speed_kmh"],
        "duration_s": float(sig["time_s"][-1]) if sig["time_s"].size else 0.0,
        "terrain": inputs["terrain"],
        "contact": mdl.contact,
        "lever": mdl.lever_mode,
        "gravity": mdl.gravity,
        **eq.as_dict(),
        "peak_acceleration_mps2": metrics.peak(acc),
        "rms_acceleration_mps2": metrics.rms(acc),
        "peak_bounce_m": metrics.peak(sig["bounce_m"]),
        "rms_bounce_m": metrics.rms(sig["bounce_m"]),
        "arm_angle_range_deg": [math.degrees(float(np.min(phi_l))), math.degrees(float(np.max(phi_l)))] if phi_l.size else [],
        "max_abs_arm_angle_deg": math.degrees(metrics.peak(phi_l)) if phi_l.size else 0.0,
        "max_gas_pressure_pa": float(np.max(sig["gas_pressure_pa"])) if phi_l.size else float("nan"),
        "min_track_force_n": float(np.min(track)) if track.size else float("nan"),
        "tensile_track_time_fraction": float(tensile),
    }
    for d in (rebound, bump, liftoff, series):
        out.update(d)
    return out


def episodes_dict(mask, hz, key):
    count, time = metrics.episodes(mask, hz)
    return {f"{key}_count": count, f"{key}_s": time}
