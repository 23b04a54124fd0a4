"""The study file of ``trackride optimize`` (docs/optimize.md): plant, parameters, objectives, constraints, algorithm.

A study is read once into plain data (:func:`load_study`): the plant as its file tables
(so a worker elsewhere needs no file), the parameters with their targets resolved to station
labels, and the objectives and constraints checked. :func:`design_mapping` applies a trial's
parameter values to the plant's tables; :func:`evaluate_design` computes a design's objective
values and constraint values (on a worker).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

from ..._checks import is_finite_number
from ...errors import ParameterError
from ...io import read_toml_table

__all__ = ["load_study", "study_from_mapping", "design_mapping", "build_plant", "evaluate_design", "OBJECTIVES",
           "CONSTRAINTS", "ALGORITHMS", "GROUPS", "MAX_TRIALS"]

#: Objective kind -> (direction, what it is, unit).
OBJECTIVES = {
    "ride-speed-6w": ("maximize", "speed where the absorbed power at the driver (the hull at a station) reaches the limit",
                      "km/h"),
    "shock-speed": ("maximize", "speed where the 30 Hz low-passed shock peak reaches the limit", "km/h"),
    "absorbed-power": ("minimize", "absorbed power at a given speed", "W"),
    "rms-track-load": ("minimize", "RMS of the track force's deviation from its static load, worst station", "N"),
    "peak-strut-force": ("minimize", "peak strut force, worst station", "N"),
}
#: Constraint kinds and their keys.
CONSTRAINTS = {
    "no-bump-stop": (),
    "ride-height": ("min_m", "max_m"),
    "stroke-use": ("max_fraction",),
    "tensile-track": ("max_fraction",),
}
ALGORITHMS = ("tpe", "cmaes", "nsga2", "scipy")
#: Station groups a parameter can apply to (besides a list of station labels).
GROUPS = ("all", "left", "right", "front-pair", "rear-pair")
MAX_TRIALS = 100_000
_STUDY_KEYS = ("name", "station", "vehicle", "algorithm", "trials", "seed", "parameter", "objective", "constraint",
               "options", "workers")
_OPTION_KEYS = {"model": ("exact", "state-space"), "contact": ("unilateral", "bilateral"),
                "lever": ("mechanism", "constant"), "gravity": (True, False), "stops": (True, False),
                "sample_hz": None, "track_model": ("point", "wheel", "shoes", "fixed-footprint"),
                "check_convergence": (False, True), "geometry": ("as-built", "notes")}
_DEFAULT_SPEEDS_KMH = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)


def _err(where, key, value, allowed):
    return ParameterError(f"{where}: {key} = {value!r}: {allowed}", key=key, value=value)


def load_study(path) -> dict:
    """The study of a TOML file with one ``[study]`` table (docs/optimize.md), checked; paths relative to the file."""
    table, p = read_toml_table(path, "study", "study")
    return study_from_mapping(table, str(p), p.parent)


def _resolve_file(name: str, base_dir):
    """A plant's file named in the study, relative to the study file (:func:`trackride.io.resolve_path`)."""
    from ...io import resolve_path
    from ...params.station import PRESETS
    from ...params.vehicle import vehicle_preset_names

    return resolve_path(name, base_dir, (*PRESETS, *vehicle_preset_names()))


def _plant_tables(table, where, base_dir):
    """(kind, tables) of the study's plant: its file tables with every key, and the [track] table."""
    from ...params.station import load_station
    from ...params.vehicle import load_vehicle

    if ("station" in table) == ("vehicle" in table):
        raise ParameterError(f"{where}: give exactly one of station and vehicle (a file or a preset)", key="station",
                             value=None)
    kind = "station" if "station" in table else "vehicle"
    name = table[kind]
    if not isinstance(name, str):
        raise _err(where, kind, name, "must be a file path or a preset name (text)")
    if kind == "station":
        st = load_station(_resolve_file(name, base_dir))
        return kind, {"station": st.to_file_mapping(), **({"track": st.track.as_dict()} if st.track else {})}
    v = load_vehicle(_resolve_file(name, base_dir))
    track = v.stations[0].station.track
    return kind, {"vehicle": v.to_file_mapping(), **({"track": track.as_dict()} if track else {})}


def _labels(tables) -> list:
    if "station" in tables:
        return ["station"]
    return [f"s{i + 1}" for i in range(len(tables["vehicle"]["station"]))]


def _targets(apply_to, tables, where) -> list:
    """Station labels a parameter applies to (``s1`` ... in file order; ``station`` for a station plant)."""
    labels = _labels(tables)
    if "station" in tables:
        if apply_to != "all":
            raise _err(where, "apply_to", apply_to, "a station plant has one station: only 'all'")
        return labels
    entries = tables["vehicle"]["station"]
    xs = [e["x_m"] for e in entries]
    if isinstance(apply_to, list):
        bad = [a for a in apply_to if a not in labels]
        if not apply_to or bad or len(set(apply_to)) != len(apply_to):
            raise _err(where, "apply_to", apply_to, f"a list of distinct station labels from {labels[0]} to "
                       f"{labels[-1]}, or one of {', '.join(GROUPS)}")
        return list(apply_to)
    if apply_to not in GROUPS:
        raise _err(where, "apply_to", apply_to, f"allowed {', '.join(GROUPS)}, or a list of station labels")
    if apply_to == "all":
        return labels
    if apply_to in ("left", "right"):
        return [lab for lab, e in zip(labels, entries) if e["sides"] == [apply_to]]
    x = max(xs) if apply_to == "front-pair" else min(xs)  # the foremost (rearmost) axle position, both sides
    return [lab for lab, e in zip(labels, entries) if e["x_m"] == x]


def _parameter(i, entry, tables, base_values):
    where = f"[[study.parameter]] {i}"
    if not isinstance(entry, dict):
        raise ParameterError(f"{where}: must be a table with key, low, high")
    unknown = [k for k in entry if k not in ("key", "low", "high", "scale", "apply_to", "name")]
    if unknown:
        raise _err(where, unknown[0], entry[unknown[0]], "unknown key; allowed key, low, high, scale, apply_to, name")
    key = entry.get("key")
    if key not in base_values:
        raise _err(where, "key", key, f"not a numeric key of the plant's stations; allowed: {', '.join(sorted(base_values))}")
    low, high = entry.get("low"), entry.get("high")
    for name, v in (("low", low), ("high", high)):
        if not is_finite_number(v):
            raise _err(where, name, v, "must be a finite number (in the key's unit)")
    if not low < high:
        raise _err(where, "high", high, f"must be above low = {low!r}")
    scale = entry.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise _err(where, "scale", scale, "allowed 'linear' or 'log'")
    if scale == "log" and low <= 0:
        raise _err(where, "low", low, "a log scale needs low > 0")
    targets = _targets(entry.get("apply_to", "all"), tables, where)
    apply_to = entry.get("apply_to", "all")
    suffix = "" if apply_to == "all" else "@" + (apply_to if isinstance(apply_to, str) else "+".join(targets))
    name = entry.get("name", key + suffix)
    if not isinstance(name, str) or not name:
        raise _err(where, "name", name, "must be non-empty text")
    return {"name": name, "key": key, "low": float(low), "high": float(high), "scale": scale, "targets": targets}


def _speeds(where, value):
    if not isinstance(value, list) or not value or not all(is_finite_number(v) and v > 0 for v in value):
        raise _err(where, "speeds_kmh", value, "a non-empty list of speeds > 0 [km/h]")
    return sorted(float(v) for v in value)


def _courses(where, entry, base_dir=None):
    """The courses of an entry: shipped names, or CSV paths relative to the study file."""
    from ...io import resolve_path
    from ...terrain.profile import load_terrain, shipped_terrains

    courses = entry.get("courses", [entry["course"]] if "course" in entry else None)
    if not isinstance(courses, list) or not courses or not all(isinstance(c, str) for c in courses):
        raise _err(where, "courses", courses, "a non-empty list of shipped course names or CSV paths")
    courses = [resolve_path(c, base_dir, shipped_terrains()) for c in courses]
    for c in courses:
        load_terrain(c)  # its own one-line error
    return courses


def _entry_kind(where, entry, kinds):
    """The ``kind`` of an objective or constraint entry, one of ``kinds``."""
    if not isinstance(entry, dict) or entry.get("kind") not in kinds:
        raise _err(where, "kind", entry.get("kind") if isinstance(entry, dict) else entry,
                   f"allowed {', '.join(kinds)}")
    return entry["kind"]


def _no_unknown_keys(where, entry, kind, allowed, allowed_text):
    unknown = [k for k in entry if k not in allowed]
    if unknown:
        raise _err(where, unknown[0], entry[unknown[0]], f"unknown key for kind {kind!r}; allowed {allowed_text}")


def _objective(i, entry, base_dir=None):
    where = f"[[study.objective]] {i}"
    kind = _entry_kind(where, entry, OBJECTIVES)
    speed_kind = kind in ("ride-speed-6w", "shock-speed")
    allowed = {"kind", "courses", "course", "name"} | ({"speeds_kmh", "tol_kmh", "limit", "combine"} if speed_kind
                                                       else {"speed_kmh"})
    _no_unknown_keys(where, entry, kind, allowed, ", ".join(sorted(allowed)))
    out = {"kind": kind, "courses": _courses(where, entry, base_dir), "direction": OBJECTIVES[kind][0],
           "unit": OBJECTIVES[kind][2]}
    if speed_kind:
        out["speeds_kmh"] = _speeds(where, entry.get("speeds_kmh", list(_DEFAULT_SPEEDS_KMH)))
        out["tol_kmh"] = entry.get("tol_kmh", 0.2)
        if not (is_finite_number(out["tol_kmh"]) and 1e-3 <= out["tol_kmh"] <= 10.0):
            raise _err(where, "tol_kmh", out["tol_kmh"], "allowed 0.001 to 10 [km/h]")
        default = 6.0 if kind == "ride-speed-6w" else 2.5
        out["limit"] = entry.get("limit", default)
        if not (is_finite_number(out["limit"]) and out["limit"] > 0):
            raise _err(where, "limit", out["limit"], "must be > 0 (W for ride-speed-6w, g for shock-speed)")
        out["combine"] = entry.get("combine", "min")
        if out["combine"] not in ("min", "mean"):
            raise _err(where, "combine", out["combine"], "allowed 'min' or 'mean' (over the courses)")
    else:
        v = entry.get("speed_kmh")
        if not (is_finite_number(v) and v > 0):
            raise _err(where, "speed_kmh", v, "required: the speed of the run, > 0 [km/h]")
        out["speed_kmh"] = float(v)
    out["name"] = entry.get("name", kind if len(out["courses"]) > 1 else f"{kind}:{out['courses'][0]}")
    return out


def _constraint(i, entry):
    where = f"[[study.constraint]] {i}"
    kind = _entry_kind(where, entry, CONSTRAINTS)
    _no_unknown_keys(where, entry, kind, ("kind", *CONSTRAINTS[kind]), ", ".join(CONSTRAINTS[kind]) or "none")
    out = {"kind": kind}
    for k in CONSTRAINTS[kind]:
        v = entry.get(k)
        if not is_finite_number(v):
            raise _err(where, k, v, "required, a finite number")
        out[k] = float(v)
    if kind in ("stroke-use", "tensile-track") and not 0 <= out["max_fraction"] <= 1:
        raise _err(where, "max_fraction", out["max_fraction"], "allowed 0 to 1")
    if kind == "ride-height" and not out["min_m"] < out["max_m"]:
        raise _err(where, "max_m", out["max_m"], f"must be above min_m = {out['min_m']!r}")
    return out


def _options(table, where):
    from ...analysis.ride_limit import PHYSICAL_OPTIONS

    opts = {**PHYSICAL_OPTIONS, "sample_hz": 1000.0}
    if not isinstance(table, dict):
        raise _err(where, "options", table, "must be a table")
    for k, v in table.items():
        if k not in _OPTION_KEYS:
            raise _err(where, f"options.{k}", v, f"unknown option; allowed {', '.join(_OPTION_KEYS)}")
        allowed = _OPTION_KEYS[k]
        if allowed is None:
            if not (is_finite_number(v) and 100 <= v <= 20000):
                raise _err(where, f"options.{k}", v, "allowed 100 to 20000 [Hz]")
            v = float(v)
        elif v not in allowed or isinstance(v, bool) != isinstance(allowed[0], bool):
            raise _err(where, f"options.{k}", v, f"allowed {', '.join(map(repr, allowed))}")
        opts[k] = v
    return opts


def study_from_mapping(table: dict, where: str = "study", base_dir=None) -> dict:
    """The checked study of a ``[study]`` table (see :func:`load_study`)."""
    if not isinstance(table, dict):
        raise ParameterError(f"{where}: [study] must be a table")
    unknown = [k for k in table if k not in _STUDY_KEYS]
    if unknown:
        raise _err(where, unknown[0], table[unknown[0]], f"unknown key in [study]; allowed {', '.join(_STUDY_KEYS)}")
    kind, tables = _plant_tables(table, where, base_dir)
    stations = [tables["station"]] if kind == "station" else tables["vehicle"]["station"]
    base_values = {k: v for k, v in stations[0].items() if is_finite_number(v) and k not in ("x_m",)}
    params = [_parameter(i, e, tables, base_values) for i, e in enumerate(table.get("parameter", []), start=1)]
    if not params:
        raise ParameterError(f"{where}: no [[study.parameter]]; give at least one (key, low, high)")
    names = [p["name"] for p in params]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise _err(where, "parameter name", dup, "used twice; give each parameter its own name")
    objectives = [_objective(i, e, base_dir) for i, e in enumerate(table.get("objective", []), start=1)]
    if not objectives:
        raise ParameterError(f"{where}: no [[study.objective]]; give at least one (kind, course)")
    if len({o["name"] for o in objectives}) != len(objectives):
        raise ParameterError(f"{where}: two objectives share a name; give them distinct name keys")
    constraints = [_constraint(i, e) for i, e in enumerate(table.get("constraint", []), start=1)]
    algorithm = table.get("algorithm", "tpe" if len(objectives) == 1 else "nsga2")
    if algorithm not in ALGORITHMS:
        raise _err(where, "algorithm", algorithm, f"allowed {', '.join(ALGORITHMS)}")
    if len(objectives) > 1 and algorithm in ("cmaes", "scipy"):
        raise _err(where, "algorithm", algorithm, f"{len(objectives)} objectives need 'nsga2' or 'tpe'")
    if algorithm == "scipy" and len(params) > 2:
        raise _err(where, "algorithm", algorithm, f"SciPy is for smooth 1- or 2-parameter studies; this one has {len(params)}")
    if algorithm == "cmaes" and len(params) < 2:
        raise _err(where, "algorithm", algorithm, "CMA-ES needs at least 2 parameters; use 'scipy' or 'tpe' for one")
    trials = table.get("trials", 100)
    if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= MAX_TRIALS:
        raise _err(where, "trials", trials, f"a whole number from 1 to {MAX_TRIALS}")
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        raise _err(where, "seed", seed, "a whole number from 0 to 2**32 - 1")
    workers = table.get("workers", 2)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise _err(where, "workers", workers, "a whole number from 1 to 256 (local worker processes)")
    return {"name": table.get("name", Path(where).stem), "plant_kind": kind, "plant": tables, "parameters": params,
            "objectives": objectives, "constraints": constraints, "algorithm": algorithm, "trials": trials,
            "seed": seed, "workers": workers, "options": _options(table.get("options", {}), where)}


def design_mapping(study: dict, params: dict) -> dict:
    """The plant's file tables with ``params`` ({parameter name: value}) applied to their target stations."""
    import copy

    tables = copy.deepcopy(study["plant"])
    labels = _labels(tables)
    stations = [tables["station"]] if "station" in tables else tables["vehicle"]["station"]
    for p in study["parameters"]:
        if p["name"] not in params:
            raise ParameterError(f"design: parameter {p['name']!r} has no value", key=p["name"], value=None)
        for lab, entry in zip(labels, stations):
            if lab in p["targets"]:
                entry[p["key"]] = float(params[p["name"]])
    if "vehicle" in tables:
        tables["vehicle"]["name"] = f"{tables['vehicle'].get('name', 'vehicle')}-optimized"
    else:
        tables["station"]["name"] = f"{tables['station'].get('name', 'station')}-optimized"
    return tables


def build_plant(tables: dict):
    """A Station or Vehicle from file tables (``{"station": ..., "track": ...}`` or ``{"vehicle": ..., "track": ...}``)."""
    from ...params.station import load_station
    from ...params.vehicle import load_vehicle

    return load_vehicle(tables) if "vehicle" in tables else load_station(tables)


def _traverse_case(plant, course, speed_kmh, options):
    """The ride-limit traverse of ``course`` at ``speed_kmh`` as :func:`trackride.simulate_many` keywords."""
    from ...analysis.ride_limit import _traverse
    from ...terrain.profile import load_terrain

    prof = load_terrain(course)
    start, dist = _traverse(plant, prof, None, None)
    return dict(plant=plant, terrain=prof, speed_kmh=speed_kmh, duration_s=dist / (speed_kmh / 3.6), start_m=start,
                **options)


def _labelled(plant):
    return [(p.label, p.station) for p in plant.stations] if hasattr(plant, "stations") else [("", plant)]


def _signal(result, label, name):
    return result[f"{label}_{name}" if label else name]


def _static_loads(result, plant):
    loads = result.summary["static_track_load_n"]
    return loads if isinstance(loads, dict) else {"": loads}


def _run_metrics(result, plant, sample_hz):
    """The figures of one run that objectives and constraints read (SI units in the names)."""
    import numpy as np

    from ...analysis import ride
    from ...analysis.ride_limit import _ride_signal

    acc = _ride_signal(result)
    static = _static_loads(result, plant)
    track_rms, strut_peak, stroke, bump_s = [], [], [], []
    for lab, st in _labelled(plant):
        f = _signal(result, lab, "track_force_n")
        track_rms.append(float(np.sqrt(np.mean((f - static[lab]) ** 2))))
        strut_peak.append(float(np.max(np.abs(_signal(result, lab, "strut_force_n")))))
        stroke.append(float(np.max(_signal(result, lab, "arm_angle_from_rebound_rad"))) / st.bump_stop_angle_rad)
        summ = result.summary["stations"][lab] if lab else result.summary
        bump_s.append(float(summ["bump_stop_s"]))
    return {"absorbed_power_w": float(ride.absorbed_power(acc, sample_hz)),
            "shock_peak_g": float(ride.shock_peak_g(acc, sample_hz)),
            "rms_track_load_n": max(track_rms), "peak_strut_force_n": max(strut_peak),
            "stroke_use_fraction": max(stroke), "bump_stop_s": max(bump_s),
            "tensile_track_time_fraction": float(result.summary["tensile_track_time_fraction"])}


def _ride_height_m(plant, lever):
    """Static height [m] of the hull (a vehicle's CG) above its height at full rebound with unloaded tracks."""
    if hasattr(plant, "stations"):
        return plant.equilibrium_for(lever).height_m
    eq = plant.equilibrium_for(lever)
    s = plant
    rise = s.arm_length_m * (math.cos(s.arm_angle_rebound_rad) - math.cos(s.arm_angle_rebound_rad + eq.phi_st_rad))
    return -(rise + eq.track_load_n / s.track_stiffness_n_per_m)


def evaluate_design(study: dict, params: dict) -> dict:
    """Objective values, constraint values (<= 0 feasible) and the figures behind them of one design.

    Returns ``{"values": [...], "constraints": [...], "metrics": {...}, "reason": text}``;
    ``reason`` says which constraint failed (empty when feasible). Raises the design's own
    error (bad parameter value, no static equilibrium, a failed run) for the caller to record.
    """
    from ...analysis.ride_limit import physical_options, ride_limit
    from ...errors import SimulationError
    from ...solvers.batch import simulate_many
    from ...solvers.simulate import SeriesRangeWarning

    plant = build_plant(design_mapping(study, params))
    opts = physical_options(plant, study["options"])  # a vehicle with cg_height_m as built, unless the study says
    sample_hz = opts["sample_hz"]
    metrics, values, at = {}, [], []  # at: (objective, course, speed) of every run the constraints judge
    for obj in study["objectives"]:
        if obj["kind"] in ("ride-speed-6w", "shock-speed"):
            speeds = []
            for course in obj["courses"]:
                criterion = "absorbed-power" if obj["kind"] == "ride-speed-6w" else "shock"
                limit_kw = {"limit_w": obj["limit"]} if criterion == "absorbed-power" else {"shock_limit_g": obj["limit"]}
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    lim = ride_limit(plant, course, speeds_kmh=obj["speeds_kmh"], tol_kmh=obj["tol_kmh"],
                                     criterion=criterion, **limit_kw, **opts)
                speed, status = ((lim.absorbed_power_speed_kmh, lim.absorbed_power_status)
                                 if criterion == "absorbed-power" else (lim.shock_speed_kmh, lim.shock_status))
                if speed is None:  # not reached on the grid: at least its top speed (status kept)
                    speed = obj["speeds_kmh"][-1]
                metrics[f"{obj['name']}.{course}.speed_kmh"] = float(speed)
                metrics[f"{obj['name']}.{course}.status"] = status
                for k, v in lim.numerical.items():  # check_convergence: the limit's numerical change
                    metrics[f"{obj['name']}.{course}.numerical_{k}"] = v
                speeds.append(float(speed))
                at.append((obj["name"], course, float(speed)))
            values.append(min(speeds) if obj["combine"] == "min" else sum(speeds) / len(speeds))
        else:
            for course in obj["courses"]:
                at.append((obj["name"], course, obj["speed_kmh"]))
            values.append(None)  # from the runs below
    cases = [_traverse_case(plant, c, v, opts) for _, c, v in at]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SeriesRangeWarning)
        results = simulate_many(cases)
    runs = []
    for (name, course, speed), r in zip(at, results):
        if isinstance(r, SimulationError):
            raise type(r)(f"{name} on {course} at {speed:.4g} km/h: {r}", r.time_s, r.partial_result) from r
        if isinstance(r, Exception):
            raise r
        m = _run_metrics(r, plant, sample_hz)
        if "numerical_change_max" in r.summary:  # check_convergence: the run's numerical change
            metrics[f"{name}.{course}.numerical_change_max"] = r.summary["numerical_change_max"]
        runs.append((name, course, speed, m))
        for k, v in m.items():
            metrics[f"{name}.{course}.{k}"] = v
    key = {"absorbed-power": "absorbed_power_w", "rms-track-load": "rms_track_load_n",
           "peak-strut-force": "peak_strut_force_n"}
    for i, obj in enumerate(study["objectives"]):
        if values[i] is None:
            values[i] = max(m[key[obj["kind"]]] for name, _, _, m in runs if name == obj["name"])
    constraints, reasons = [], []
    for c in study["constraints"]:
        if c["kind"] == "ride-height":
            h = _ride_height_m(plant, opts["lever"])
            metrics["ride_height_m"] = h
            value = max(c["min_m"] - h, h - c["max_m"])
            if value > 0:
                reasons.append(f"static ride height {h:.4g} m outside {c['min_m']:g} to {c['max_m']:g} m")
        else:
            field, limit = {"no-bump-stop": ("bump_stop_s", 0.0),
                            "stroke-use": ("stroke_use_fraction", c.get("max_fraction")),
                            "tensile-track": ("tensile_track_time_fraction", c.get("max_fraction"))}[c["kind"]]
            name, course, speed, m = max(runs, key=lambda run: run[3][field])
            value = m[field] - limit
            if value > 0:
                what = {"bump_stop_s": f"bump-stop contact for {m[field]:.3g} s",
                        "stroke_use_fraction": f"stroke use {m[field]:.3g} above {limit:g}",
                        "tensile_track_time_fraction": f"tensile track {m[field]:.3g} of the time, above {limit:g}"}[field]
                reasons.append(f"{what} ({name} on {course} at {speed:.4g} km/h)")
        constraints.append(float(value))
    return {"values": [float(v) for v in values], "constraints": constraints, "metrics": metrics,
            "reason": "; ".join(reasons)}
