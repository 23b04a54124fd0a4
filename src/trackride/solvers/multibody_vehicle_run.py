"""The adapter of the multibody (Exudyn) vehicle: a vehicle over a terrain pair, into a Result.

The Exudyn vehicle returns its own outputs (hull attitude and rates from its finite
rotations, each station's arm, strut and track); they are labelled here in the layout of
the lumped vehicle models (``s1_arm_angle_rad`` ...), so the metrics, reports and the
validation compare the three models column by column.
"""

from __future__ import annotations

import contextlib
import contextvars
import math

import numpy as np

from ..errors import ParameterError
from ..models.multibody import strut_signals
from .result import Result
from .summary import summarize

__all__ = ["simulate_multibody_vehicle", "budget_switches"]

_SWITCHES = contextvars.ContextVar("multibody_vehicle_switches", default={})


@contextlib.contextmanager
def budget_switches(**switches):
    """Runs of the multibody vehicle inside this block use the error budget's switches (keyword arguments of
    :class:`~trackride.models.multibody_vehicle.MultibodyVehicle`: ``geometry``, ``load_levers``,
    ``wheels_at_cg_height``, ``level_hull``; a ``geometry`` here overrides the run's option); the run's inputs
    record them."""
    token = _SWITCHES.set(dict(switches))
    try:
        yield
    finally:
        _SWITCHES.reset(token)


class _Static:
    """The multibody vehicle's static state in the interface of :class:`trackride.statics.VehicleEquilibrium`."""

    def __init__(self, static, labels):
        self.height_m, self.pitch_rad, self.roll_rad = static.cg_height_m, static.pitch_rad, static.roll_rad
        self.static, self.labels = static, labels

    def as_dict(self, labels=None):
        labels = labels or self.labels
        s = self.static
        return {"static_height_m": s.cg_height_m, "static_pitch_deg": math.degrees(s.pitch_rad),
                "static_roll_deg": math.degrees(s.roll_rad),
                "static_arm_angle_deg": {lab: math.degrees(p) for lab, p in zip(labels, s.phi_st_rad)},
                "static_track_load_n": {lab: float(f) for lab, f in zip(labels, s.track_load_n)}}


def simulate_multibody_vehicle(vehicle, wheels, left, right, speed_kmh, duration_s, start_m, sample_hz, options,
                               terrain_stamp, version):
    """Run the multibody vehicle (``options``: contact, stops, step_s, link_mass_kg, geometry)."""
    from ..models.multibody import DEFAULT_LINK_MASS_KG, DEFAULT_STEP_S
    from ..models.multibody_vehicle import MultibodyVehicle
    from .inputs import ground_inputs, rates_before

    if options.get("arm_mass_fraction"):
        raise ParameterError("arm_mass_fraction: the multibody vehicle lumps each wheel mass at its centre (allowed: 0)",
                             key="arm_mass_fraction", value=options["arm_mass_fraction"])
    contact = options.get("contact") or "bilateral"
    stops = True if options.get("stops") is None else options["stops"]
    step_s = options.get("step_s") or DEFAULT_STEP_S
    link_mass_kg = options.get("link_mass_kg") or DEFAULT_LINK_MASS_KG
    ratio = 1.0 / (sample_hz * step_s)
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise ParameterError(f"step_s = {step_s:g}: the multibody model samples at its steps, so 1/sample_hz = "
                             f"{1 / sample_hz:g} s must be a whole multiple of step_s", key="step_s", value=step_s)
    T, W = ground_inputs(wheels, [p.x_m for p in vehicle.stations], speed_kmh / 3.6, duration_s, start_m)
    switches = dict(_SWITCHES.get())
    geometry = switches.pop("geometry", None) or options.get("geometry") or "notes"
    mdl = MultibodyVehicle(vehicle, contact=contact, stops=stops, step_s=step_s, link_mass_kg=link_mass_kg,
                           geometry=geometry, **switches)
    labels = [p.label for p in vehicle.stations]
    t, out, failure = mdl.run(lambda tt: np.array([np.interp(tt, T, W[:, i]) for i in range(W.shape[1])]),
                              duration_s, sample_hz, rates_of_t=lambda tt: rates_before(T, W, tt))
    sig = {"time_s": t}
    for c in ("bounce_m", "bounce_velocity_mps", "bounce_acceleration_mps2", "pitch_rad", "pitch_rate_radps",
              "pitch_acceleration_radps2", "roll_rad", "roll_rate_radps", "roll_acceleration_radps2"):
        sig[c] = out[c]
    v = vehicle
    sig["driver_acceleration_mps2"] = v.point_motion(out["bounce_acceleration_mps2"], out["pitch_acceleration_radps2"],
                                                     out["roll_acceleration_radps2"])
    sig["driver_velocity_mps"] = v.point_motion(out["bounce_velocity_mps"], out["pitch_rate_radps"], out["roll_rate_radps"])
    for i, (lab, p) in enumerate(zip(labels, vehicle.stations)):
        st = p.station
        phi = out["arm_angle_from_rebound_rad"][:, i]
        x = out["strut_compression_m"][:, i]
        xdot, pressure, gas, damper, strut = strut_signals(st, phi, out["arm_rate_radps"][:, i], x)
        sig[f"{lab}_terrain_m"] = out["terrain_m"][:, i]
        sig[f"{lab}_arm_angle_rad"] = phi - mdl.static.phi_st_rad[i]
        sig[f"{lab}_arm_rate_radps"] = out["arm_rate_radps"][:, i]
        sig[f"{lab}_arm_acceleration_radps2"] = out["arm_acceleration_radps2"][:, i]
        sig[f"{lab}_arm_angle_from_rebound_rad"] = phi
        sig[f"{lab}_wheel_rise_m"] = out["wheel_rise_m"][:, i]
        sig[f"{lab}_strut_compression_m"] = x
        sig[f"{lab}_strut_velocity_mps"] = xdot
        sig[f"{lab}_gas_pressure_pa"] = pressure
        sig[f"{lab}_gas_force_n"] = gas
        sig[f"{lab}_damper_force_n"] = damper
        sig[f"{lab}_strut_force_n"] = strut
        sig[f"{lab}_track_force_n"] = out["track_force_n"][:, i]
        sig[f"{lab}_stop_moment_nm"] = out["stop_moment_nm"][:, i]
    inputs = {
        "trackride_version": version, "vehicle": vehicle.to_file_mapping(), "terrain": left.name,
        "terrain_source": left.source, "terrain_sha256": terrain_stamp["sha256"], "speed_kmh": speed_kmh,
        "duration_s": duration_s, "start_m": float(start_m), "model": "multibody", "contact": contact, "stops": stops,
        "lever": "mechanism", "gravity": True, "sample_hz": sample_hz, "method": "Exudyn generalized-alpha",
        "step_s": step_s, "link_mass_kg": link_mass_kg, "geometry": geometry,
    }
    if switches:
        inputs["budget_switches"] = dict(switches)
    if right is not left:
        inputs["terrain_right"] = right.name
    view = _View(vehicle, labels, contact, stops, _Static(mdl.static, labels))
    summary = summarize(sig, view, inputs)
    state_labels = tuple(f"{s}_arm_rate_radps" for s in labels) + ("bounce_velocity_mps", "pitch_rate_radps",
                                                                      "roll_rate_radps") \
        + tuple(f"{s}_arm_angle_rad" for s in labels) + ("bounce_m", "pitch_rad", "roll_rad")
    result = Result(signals=sig, summary=summary, inputs=inputs, model=mdl, status="failed" if failure else "complete",
                    message=str(failure) if failure else "", state_labels=state_labels,
                    input_labels=tuple(f"{s}_terrain_m" for s in labels))
    if failure is not None:
        failure.partial_result = result
        raise failure
    return result


class _View:
    """What the summary reads of a model, for the multibody vehicle."""

    name = "multibody"
    lever_mode = "mechanism"
    gravity = True
    is_vehicle = True

    def __init__(self, vehicle, labels, contact, stops, static):
        self.vehicle, self.station_labels, self.contact, self.stops, self.static = vehicle, labels, contact, stops, static
        self.stations = [p.station for p in vehicle.stations]
