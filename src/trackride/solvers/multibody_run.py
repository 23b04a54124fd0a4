"""The adapter of the multibody (Exudyn) model: a station over a terrain, into a Result."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .result import Result
from .summary import summarize

__all__ = ["simulate_multibody"]


def simulate_multibody(plant, wheels, left, right, speed_kmh, duration_s, start_m, sample_hz, options, terrain_stamp,
                       version):
    """Run the multibody model of a station (``options``: contact, stops, step_s, link_mass_kg, arm_mass_fraction);
    ``wheels`` are the profiles each wheel's centre follows (the terrain through its track filter)."""
    from ..models.multibody import DEFAULT_LINK_MASS_KG, DEFAULT_STEP_S, MultibodyModel
    from .inputs import ground_inputs

    if not hasattr(plant, "sprung_mass_kg"):
        from .multibody_vehicle_run import simulate_multibody_vehicle

        return simulate_multibody_vehicle(plant, wheels, left, right, speed_kmh, duration_s, start_m, sample_hz,
                                          options, terrain_stamp, version)
    if options.get("geometry") not in (None, "notes"):
        raise ParameterError(f"geometry = {options['geometry']!r}: applies to a vehicle (a single station has no hull "
                             "rotation or lever arms; allowed: 'notes')", key="geometry", value=options["geometry"])
    contact = options.get("contact") or "bilateral"
    stops = True if options.get("stops") is None else options["stops"]
    step_s = options.get("step_s") or DEFAULT_STEP_S
    link_mass_kg = options.get("link_mass_kg") or DEFAULT_LINK_MASS_KG
    arm_mass_fraction = options.get("arm_mass_fraction") or 0.0
    mdl = MultibodyModel(plant, contact=contact, stops=stops, step_s=step_s, link_mass_kg=link_mass_kg,
                         arm_mass_fraction=arm_mass_fraction)
    ratio = 1.0 / (sample_hz * step_s)
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise ParameterError(
            f"step_s = {step_s:g}: the multibody model samples at its steps, so 1/sample_hz = {1 / sample_hz:g} s "
            "must be a whole multiple of step_s", key="step_s", value=step_s)
    T, W = ground_inputs(wheels, [0.0], speed_kmh / 3.6, duration_s, start_m)
    inputs = {
        "trackride_version": version, "station": plant.to_file_mapping(), "terrain": left.name,
        "terrain_source": left.source, "terrain_sha256": terrain_stamp["sha256"], "speed_kmh": speed_kmh,
        "duration_s": duration_s, "start_m": float(start_m), "model": "multibody", "contact": contact, "stops": stops,
        "lever": "mechanism", "gravity": True, "sample_hz": sample_hz, "method": "Exudyn generalized-alpha",
        "step_s": step_s, "link_mass_kg": link_mass_kg, "arm_mass_fraction": arm_mass_fraction,
    }
    t, Z, extras, failure = mdl.run(lambda tt: float(np.interp(tt, T, W[:, 0])), duration_s, sample_hz)
    sig = mdl.signals(t, Z, np.interp(t, T, W[:, 0]), extras)
    summary = summarize(sig, mdl, inputs)
    summary["static_arm_angle_deg"] = math.degrees(mdl.static_phi_rad)
    result = Result(signals=sig, summary=summary, inputs=inputs, model=mdl,
                    status="failed" if failure else "complete", message=str(failure) if failure else "",
                    state_labels=("arm_rate_radps", "bounce_velocity_mps", "arm_angle_rad", "bounce_m"),
                    input_labels=("terrain_m",))
    if failure is not None:
        failure.partial_result = result
        raise failure
    return result
