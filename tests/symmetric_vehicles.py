"""Left-right symmetric vehicles as users build them, for the event-location, convergence and mirror checks.

:func:`vehicle_table` builds a ``[vehicle]`` table from plain numbers, so a hypothesis strategy
(``tests/test_events.py``) and a seeded benchmark (``benchmarks/convergence.py``) draw the same family. Both
suspension families: the hydro-gas station of ``representative-mbt`` and the torsion-bar station of
``torsion-bar-mbt-station``. Every axle is a pair, left and right alike, so the vehicle is its own mirror image
about its centre plane; dampers, charge pressures, masses and bar rates vary from axle to axle, and light damping
on some axles makes their wheels lift off on rough ground.
"""

from __future__ import annotations

import numpy as np

from trackride.terrain.profile import Profile, load_terrain

FAMILIES = ("hydro-gas", "torsion-bar")


def vehicle_table(family, axles, spacing_m, cg_share, hull_per_station_kg, name="symmetric"):
    """A symmetric [vehicle] table. ``axles`` is a list of dicts per axle (front first) with ``damping`` (a share of
    the template's damper, 0 = none but a trace), ``mass`` (a share of the template's unsprung mass) and
    ``spring`` (a share of the template's charge pressure or bar rate)."""
    n = len(axles)
    base = 0.5 * (n - 1) * spacing_m
    shift = cg_share * 2 * base
    entries = []
    for k, ax in enumerate(axles):
        e = {"x_m": base - k * spacing_m - shift, "sides": ["left", "right"],
             "unsprung_mass_kg": 300.0 * ax["mass"]}
        if family == "hydro-gas":
            e["damping_ns_per_m"] = max(2.5e5 * ax["damping"], 1.0e3)
            e["charging_pressure_pa"] = 11.4e6 * ax["spring"]
        else:
            e["rotary_damping_nms_per_rad"] = 2.95e3 * ax["damping"]
            e["torsion_stiffness_nm_per_rad"] = 3.79e4 * ax["spring"]
        entries.append(e)
    n_st = 2 * n
    return {"name": name, "hull_mass_kg": hull_per_station_kg * n_st, "pitch_inertia_kgm2": 1.6e4 * n_st * spacing_m ** 2,
            "roll_inertia_kgm2": 6.0e3 * n_st, "track_width_m": 3.0, "driver_x_m": base, "driver_y_m": 0.0,
            "station_file": "representative-mbt" if family == "hydro-gas" else "torsion-bar-mbt-station",
            "station": entries}


def rng_axles(rng, n_axles):
    """Axles drawn with a NumPy generator: every third one (at random) lightly damped."""
    out = []
    for _ in range(n_axles):
        light = rng.random() < 0.35
        out.append({"damping": rng.uniform(0.0, 0.08) if light else rng.uniform(0.4, 1.2),
                    "mass": rng.uniform(0.8, 1.3), "spring": rng.uniform(0.9, 1.1)})
    return out


def course(name, scale, label=None):
    """A shipped course with its elevations scaled by ``scale`` (e.g. the 2-in course x 1.5: a 3-in one)."""
    p = load_terrain(name)
    return Profile(p.distance_m, p.elevation_m * scale, name=label or f"{name} x {scale:g}",
                   source=f"{p.source} (elevations x {scale:g})")


def mirror_keys(summary):
    """The figures a mirror image keeps (bounce, pitch; roll with its sign turned: its RMS and peak are kept)."""
    keys = ("rms_acceleration_mps2", "peak_acceleration_mps2", "rms_pitch_acceleration_radps2",
            "rms_roll_acceleration_radps2", "rms_pitch_rad", "peak_pitch_rad", "peak_roll_rad")
    return {k: summary[k] for k in keys if k in summary}


def relative(a, b):
    return float(a / b - 1.0) if b else float(np.sign(abs(a)))
