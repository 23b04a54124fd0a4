"""The ``[uq]`` study file of ``trackride uq`` (docs/uq.md): plant, uncertain factors, outputs, method.

A study is read once into plain data (:func:`load_uq_study`), so a worker elsewhere needs
no file: the plant as its file tables (the optimiser's loader,
:mod:`trackride.apps.optimize.study`), the factors (uncertain parameters and terrain) each
with its distribution, the outputs with their courses, and the method's settings. Every
path in the file is relative to the file (:func:`trackride.io.resolve_path`).

A factor maps a unit coordinate u in (0, 1) to its value by its inverse CDF, so every
sampler (Latin hypercube, Sobol' sequence, Saltelli, Morris, the PCE's design) draws in the
unit hypercube and :func:`to_values` makes the physical sample.
"""

from __future__ import annotations

import math

from ..._checks import is_finite_number
from ...errors import ParameterError, TerrainError
from ...io import read_toml_table, resolve_path

__all__ = ["load_uq_study", "uq_study_from_mapping", "make_factor", "to_values", "METHODS", "DISTRIBUTIONS",
           "OUTPUTS", "TERRAIN_KINDS", "VEHICLE_KEYS", "MAX_SAMPLES"]

METHODS = ("monte-carlo", "sobol", "morris", "pce")
#: Distribution -> its keys (required, optional).
DISTRIBUTIONS = {
    "normal": (("mean", "sd"), ("truncate",)),
    "uniform": (("low", "high"), ()),
    "lognormal": (("mean", "sd"), ()),
    "triangular": (("low", "mode", "high"), ()),
}
#: Output kind -> (unit, what it is).
OUTPUTS = {
    "ride-speed-6w": ("km/h", "speed where absorbed power at the driver (the hull at a station) reaches the limit"),
    "shock-speed": ("km/h", "speed where the 30 Hz low-passed shock peak reaches the limit"),
    "absorbed-power": ("W", "absorbed power at the driver (the hull at a station) at a given speed"),
    "driver-rms": ("m/s^2", "ISO 2631-1 Wk-weighted RMS acceleration at the driver (the hull) at a given speed"),
    "bump-stop-time": ("s", "time in bump-stop contact, worst station, at a given speed"),
}
TERRAIN_KINDS = ("iso8608", "offset")
#: Vehicle-level keys a parameter may vary (besides every numeric station key): the [vehicle] table's
#: numeric keys (``cg_height_m`` where the vehicle's file gives it), and ``cg_shift_m``: the CG moved
#: forward by that much [m] within the hull, so every station and the driver sit that much further aft
#: of it (the hull's mass and inertia about the CG are held).
VEHICLE_KEYS = ("hull_mass_kg", "pitch_inertia_kgm2", "roll_inertia_kgm2", "track_width_m", "driver_x_m", "driver_y_m",
                "cg_height_m", "cg_shift_m")
MAX_SAMPLES = 1_000_000
_KEYS = ("name", "station", "vehicle", "method", "samples", "seed", "sampler", "order", "holdout", "bootstrap",
         "confidence", "levels", "parameter", "terrain", "output", "correlation", "options", "workers")
_DEFAULT_SPEEDS_KMH = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 80.0)


def _err(where, key, value, allowed):
    return ParameterError(f"{where}: {key} = {value!r}: {allowed}", key=key, value=value)


def load_uq_study(path) -> dict:
    """The study of a TOML file with one ``[uq]`` table (docs/uq.md), checked; paths relative to the file.

    The paths are made absolute, so the study (and the sample ids hashed from it, the journal's
    keys) is the same from whatever folder, by whatever path, the file is named: a study resumed
    from another folder keeps its finished samples."""
    import os
    from pathlib import Path

    table, p = read_toml_table(path, "uq", "uq study")
    # normalised, not resolved: a study reached through a symbolic link names its files beside the link, as the
    # sweep's and the optimiser's files do
    return uq_study_from_mapping(table, str(p), Path(os.path.abspath(p)).parent)


def make_factor(name, distribution, where="factor", **spec) -> dict:
    """A factor ``{"name", "distribution", ...}`` checked: its parameters make a distribution (one-line errors)."""
    if distribution not in DISTRIBUTIONS:
        raise _err(where, "distribution", distribution, f"allowed {', '.join(DISTRIBUTIONS)}")
    required, optional = DISTRIBUTIONS[distribution]
    for k in required:
        if not is_finite_number(spec.get(k)):
            raise _err(where, k, spec.get(k), f"required for a {distribution} distribution, a finite number")
    unknown = [k for k in spec if k not in required + optional]
    if unknown:
        raise _err(where, unknown[0], spec[unknown[0]], f"not a key of a {distribution} distribution; allowed "
                   f"{', '.join(required + optional)}")
    f = {"name": name, "distribution": distribution, **{k: float(spec[k]) for k in required}}
    if distribution in ("normal", "lognormal") and not f["sd"] > 0:
        raise _err(where, "sd", spec["sd"], "must be > 0 (the standard deviation, in the key's unit)")
    if distribution == "lognormal" and not f["mean"] > 0:
        raise _err(where, "mean", spec["mean"], "a lognormal value is positive: mean must be > 0")
    if distribution == "uniform" and not f["low"] < f["high"]:
        raise _err(where, "high", spec["high"], f"must be above low = {spec['low']!r}")
    if distribution == "triangular" and not (f["low"] <= f["mode"] <= f["high"] and f["low"] < f["high"]):
        raise _err(where, "mode", spec["mode"], f"need low <= mode <= high and low < high (low = {spec['low']!r}, "
                   f"high = {spec['high']!r})")
    if "truncate" in spec:
        t = spec["truncate"]
        if not (isinstance(t, list) and len(t) == 2 and all(is_finite_number(v) for v in t) and t[0] < t[1]):
            raise _err(where, "truncate", t, "a list [low, high] with low < high")
        if not t[0] < f["mean"] < t[1]:
            raise _err(where, "truncate", t, f"must contain mean = {f['mean']!r}")
        f["truncate"] = [float(t[0]), float(t[1])]
    return f


def _frozen(f):
    """The scipy.stats frozen distribution of a factor."""
    from scipy import stats

    d = f["distribution"]
    if d == "normal":
        if "truncate" in f:
            lo, hi = ((v - f["mean"]) / f["sd"] for v in f["truncate"])
            return stats.truncnorm(lo, hi, loc=f["mean"], scale=f["sd"])
        return stats.norm(f["mean"], f["sd"])
    if d == "uniform":
        return stats.uniform(f["low"], f["high"] - f["low"])
    if d == "lognormal":  # mean and sd of the value itself: sigma^2 = ln(1 + (sd/mean)^2), mu = ln(mean) - sigma^2/2
        s2 = math.log1p((f["sd"] / f["mean"]) ** 2)
        return stats.lognorm(math.sqrt(s2), scale=math.exp(math.log(f["mean"]) - 0.5 * s2))
    if d == "triangular":
        w = f["high"] - f["low"]
        return stats.triang((f["mode"] - f["low"]) / w, loc=f["low"], scale=w)
    if d == "seed":  # a terrain realisation: u in [0, 1) to a seed in [0, 2**31)
        return None
    raise AssertionError(d)


def to_values(factors, u):
    """Physical values (n, d) of unit-hypercube points ``u`` (n, d) by each factor's inverse CDF.

    A terrain seed factor maps u to the whole number floor(u 2**31).
    """
    import numpy as np

    u = np.asarray(u, dtype=float)
    out = np.empty_like(u)
    for j, f in enumerate(factors):
        if f["distribution"] == "seed":
            out[:, j] = np.floor(np.clip(u[:, j], 0.0, 1.0 - 1e-12) * 2 ** 31)
        else:
            out[:, j] = _frozen(f).ppf(u[:, j])
    return out


def _plant_keys(study_tables):
    """{key: where it lives} of the numeric keys a parameter may vary: "station" (per station, apply_to) or "vehicle"."""
    stations = [study_tables["station"]] if "station" in study_tables else study_tables["vehicle"]["station"]
    keys = {k: "station" for k, v in stations[0].items() if is_finite_number(v) and k != "x_m"}
    if "vehicle" in study_tables:
        vehicle = study_tables["vehicle"]
        keys.update({k: "vehicle" for k in VEHICLE_KEYS if k == "cg_shift_m" or is_finite_number(vehicle.get(k))})
    return keys


def _parameter(i, entry, tables, keys):
    from ..optimize.study import _targets

    where = f"[[uq.parameter]] {i}"
    if not isinstance(entry, dict):
        raise ParameterError(f"{where}: must be a table with key, distribution and its parameters")
    key = entry.get("key")
    if key not in keys:
        raise _err(where, "key", key, f"not a numeric key of the plant; allowed: {', '.join(sorted(keys))}")
    spec = {k: v for k, v in entry.items() if k not in ("key", "distribution", "apply_to", "name")}
    apply_to = entry.get("apply_to", "all")
    if keys[key] == "vehicle":
        if apply_to != "all":
            raise _err(where, "apply_to", apply_to, f"{key} is a key of the vehicle, not of a station: leave it out")
        targets = []
    else:
        targets = _targets(apply_to, tables, where)
    suffix = "" if apply_to == "all" else "@" + (apply_to if isinstance(apply_to, str) else "+".join(targets))
    name = entry.get("name", key + suffix)
    if not isinstance(name, str) or not name:
        raise _err(where, "name", name, "must be non-empty text")
    f = make_factor(name, entry.get("distribution"), where, **spec)
    return {**f, "kind": "parameter", "key": key, "level": keys[key], "targets": targets}


def _course(where, value, base_dir, generated):
    from ...terrain.profile import load_terrain, shipped_terrains

    if not isinstance(value, str) or not value:
        raise _err(where, "course", value, "a shipped course name, a CSV path or the name of a [[uq.terrain]] iso8608 entry")
    if value in generated:
        return value
    course = resolve_path(value, base_dir, shipped_terrains())
    try:
        load_terrain(course)
    except TerrainError as exc:  # the loader's one line names the file looked at; this says which entry named it
        raise TerrainError(f"{where}: course = {value!r}: {str(exc).splitlines()[0]}", key="course",
                           value=value) from None
    return course


def _terrain(i, entry, base_dir, plant_kind):
    where = f"[[uq.terrain]] {i}"
    if not isinstance(entry, dict) or entry.get("kind") not in TERRAIN_KINDS:
        raise _err(where, "kind", entry.get("kind") if isinstance(entry, dict) else entry,
                   f"allowed {', '.join(TERRAIN_KINDS)}")
    kind = entry["kind"]
    allowed = {"iso8608": ("kind", "name", "class", "length_m", "lead_in_m", "coherence"),
               "offset": ("kind", "course", "max_offset_m")}[kind]
    unknown = [k for k in entry if k not in allowed]
    if unknown:
        raise _err(where, unknown[0], entry[unknown[0]], f"unknown key for kind {kind!r}; allowed {', '.join(allowed)}")
    if kind == "iso8608":
        from ...terrain.profile import ISO8608_CLASSES

        cls = entry.get("class")
        if cls not in ISO8608_CLASSES:
            raise _err(where, "class", cls, f"allowed {', '.join(ISO8608_CLASSES)}")
        length = entry.get("length_m", 304.8)
        if not (is_finite_number(length) and 10.0 <= length <= 20000.0):
            raise _err(where, "length_m", length, "allowed 10 to 20000 [m]")
        lead = entry.get("lead_in_m", 100.0)
        if not (is_finite_number(lead) and 0.0 < lead <= 1000.0):
            raise _err(where, "lead_in_m", lead, "allowed above 0 to 1000 [m] (level ground before the roughness, "
                       "so the run starts at rest on it)")
        from .plant import COHERENCE

        coherence = entry.get("coherence", "isotropic")
        if coherence not in COHERENCE:
            raise _err(where, "coherence", coherence, "allowed 'isotropic', 'identical', 'independent'")
        name = entry.get("name", f"iso8608-{cls}")
        if not isinstance(name, str) or not name:
            raise _err(where, "name", name, "must be non-empty text")
        return {"name": f"seed:{name}", "distribution": "seed", "kind": "iso8608", "course": name, "class": cls,
                "length_m": float(length), "lead_in_m": float(lead), "coherence": coherence}
    mx = entry.get("max_offset_m")
    if not (is_finite_number(mx) and mx > 0):
        raise _err(where, "max_offset_m", mx, "required, > 0 [m]: the start offset is uniform from 0 to it")
    course = _course(where, entry.get("course"), base_dir, ())
    # named by the course as the file writes it (a column x.offset:<course> the same from any folder)
    return {**make_factor(f"offset:{entry['course']}", "uniform", where, low=0.0, high=float(mx)), "kind": "offset",
            "course": course, "max_offset_m": float(mx)}


def _output(i, entry, base_dir, generated):
    where = f"[[uq.output]] {i}"
    if not isinstance(entry, dict) or entry.get("kind") not in OUTPUTS:
        raise _err(where, "kind", entry.get("kind") if isinstance(entry, dict) else entry, f"allowed {', '.join(OUTPUTS)}")
    kind = entry["kind"]
    search = kind in ("ride-speed-6w", "shock-speed")
    allowed = ("kind", "course", "name") + (("speeds_kmh", "tol_kmh", "limit") if search else ("speed_kmh",))
    unknown = [k for k in entry if k not in allowed]
    if unknown:
        raise _err(where, unknown[0], entry[unknown[0]], f"unknown key for kind {kind!r}; allowed {', '.join(allowed)}")
    out = {"kind": kind, "course": _course(where, entry.get("course"), base_dir, generated), "unit": OUTPUTS[kind][0]}
    if search:
        speeds = entry.get("speeds_kmh", list(_DEFAULT_SPEEDS_KMH))
        if not (isinstance(speeds, list) and len(speeds) >= 2 and all(is_finite_number(v) and v > 0 for v in speeds)
                and len(set(speeds)) == len(speeds)):
            raise _err(where, "speeds_kmh", speeds, "a list of at least two distinct speeds > 0 [km/h]")
        out["speeds_kmh"] = sorted(float(v) for v in speeds)
        tol = entry.get("tol_kmh", 0.1)
        if not (is_finite_number(tol) and 1e-3 <= tol <= 10.0):
            raise _err(where, "tol_kmh", tol, "allowed 0.001 to 10 [km/h]")
        out["tol_kmh"] = float(tol)
        limit = entry.get("limit", 6.0 if kind == "ride-speed-6w" else 2.5)
        if not (is_finite_number(limit) and limit > 0):
            raise _err(where, "limit", limit, "must be > 0 (W for ride-speed-6w, g for shock-speed)")
        out["limit"] = float(limit)
    else:
        v = entry.get("speed_kmh")
        if not (is_finite_number(v) and v > 0):
            raise _err(where, "speed_kmh", v, "required: the speed of the run, > 0 [km/h]")
        out["speed_kmh"] = float(v)
    course_name = out["course"].rsplit("/", 1)[-1].removesuffix(".csv")
    out["name"] = entry.get("name", f"{kind}:{course_name}")
    if not isinstance(out["name"], str) or not out["name"]:
        raise _err(where, "name", out["name"], "must be non-empty text")
    return out


def _correlation(table, factors, where):
    import numpy as np

    if not isinstance(table, dict) or set(table) - {"parameters", "matrix"}:
        raise _err(where, "correlation", table, "a table with parameters (names) and matrix (a list of rows)")
    names = table.get("parameters")
    known = [f["name"] for f in factors if f["kind"] == "parameter"]
    if not (isinstance(names, list) and len(names) >= 2 and len(set(names)) == len(names)
            and all(n in known for n in names)):
        raise _err(where, "correlation.parameters", names, f"at least two distinct parameter names from {known}")
    m = table.get("matrix")
    try:
        c = np.array(m, dtype=float)
    except (TypeError, ValueError):
        c = None
    if c is None or c.shape != (len(names), len(names)) or not np.all(np.isfinite(c)):
        raise _err(where, "correlation.matrix", m, f"a {len(names)} x {len(names)} list of rows of numbers")
    if not (np.allclose(c, c.T) and np.allclose(np.diag(c), 1.0) and np.all(np.abs(c) <= 1.0)):
        raise _err(where, "correlation.matrix", m, "must be symmetric with ones on the diagonal and entries in [-1, 1]")
    try:
        np.linalg.cholesky(c)
    except np.linalg.LinAlgError:
        raise _err(where, "correlation.matrix", m, "must be positive definite (a correlation matrix)") from None
    return {"parameters": names, "matrix": c.tolist()}


def uq_study_from_mapping(table: dict, where: str = "uq", base_dir=None) -> dict:
    """The checked study of a ``[uq]`` table (see :func:`load_uq_study`; ``base_dir`` the file's folder)."""
    from pathlib import Path

    from ..optimize.study import _options, _plant_tables

    if not isinstance(table, dict):
        raise ParameterError(f"{where}: [uq] must be a table")
    unknown = [k for k in table if k not in _KEYS]
    if unknown:
        raise _err(where, unknown[0], table[unknown[0]], f"unknown key in [uq]; allowed {', '.join(_KEYS)}")
    kind, tables = _plant_tables(table, where, base_dir)
    keys = _plant_keys(tables)
    params = [_parameter(i, e, tables, keys) for i, e in enumerate(table.get("parameter", []), start=1)]
    terrain = [_terrain(i, e, base_dir, kind) for i, e in enumerate(table.get("terrain", []), start=1)]
    if kind == "vehicle":  # every wheel on the lead-in at the start (plant._terrains)
        xs = [e["x_m"] for e in tables["vehicle"]["station"]]
        short = next((f for f in terrain if f["kind"] == "iso8608" and f["lead_in_m"] < max(xs) - min(xs)), None)
        if short is not None:
            raise _err(where, "lead_in_m", short["lead_in_m"], f"the vehicle's wheels span {max(xs) - min(xs):g} m: "
                       "the lead-in must hold them all, so the run starts at rest on level ground")
    offsets = [(i, f) for i, f in enumerate(terrain, start=1) if f["kind"] == "offset"]
    if offsets:  # each sample rides the course's traverse less the offset range (plant._terrains): some must be left
        from ...analysis.ride_limit import _traverse
        from ...terrain.profile import load_terrain
        from ..optimize.study import build_plant

        plant = build_plant(tables)
        for i, f in offsets:
            dist = _traverse(plant, load_terrain(f["course"]), None, None)[1]
            if not f["max_offset_m"] < dist:
                raise _err(f"[[uq.terrain]] {i}", "max_offset_m", f["max_offset_m"], f"must be below the {dist:.6g} m "
                           f"traverse of {f['course']}: each sample rides the traverse less the offset range")
    factors = params + terrain
    if not factors:
        raise ParameterError(f"{where}: no [[uq.parameter]] or [[uq.terrain]]; give at least one uncertain factor")
    names = [f["name"] for f in factors]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise _err(where, "factor name", dup, "used twice; give each parameter (and terrain entry) its own")
    generated = {f["course"] for f in terrain if f["kind"] == "iso8608"}
    outputs = [_output(i, e, base_dir, generated) for i, e in enumerate(table.get("output", []), start=1)]
    if not outputs:
        raise ParameterError(f"{where}: no [[uq.output]]; give at least one (kind, course)")
    if len({o["name"] for o in outputs}) != len(outputs):
        raise ParameterError(f"{where}: two outputs share a name; give them distinct name keys")
    method = table.get("method", "monte-carlo")
    if method not in METHODS:
        raise _err(where, "method", method, f"allowed {', '.join(METHODS)}")
    samples = table.get("samples", 256)
    if isinstance(samples, bool) or not isinstance(samples, int) or not 2 <= samples <= MAX_SAMPLES:
        raise _err(where, "samples", samples, f"a whole number from 2 to {MAX_SAMPLES}")
    if method == "sobol" and samples & (samples - 1):
        raise _err(where, "samples", samples, "Saltelli sampling needs a power of two (its Sobol' sequence balances "
                   f"only there); use {1 << samples.bit_length()} or {1 << (samples.bit_length() - 1)}")
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        raise _err(where, "seed", seed, "a whole number from 0 to 2**32 - 1")
    sampler = table.get("sampler", "lhs" if method != "pce" else "sobol")
    if sampler not in ("lhs", "sobol", "random"):
        raise _err(where, "sampler", sampler, "allowed 'lhs' (Latin hypercube), 'sobol' (scrambled Sobol' sequence), "
                   "'random'")
    order = table.get("order", 3)
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 12:
        raise _err(where, "order", order, "the PCE's total polynomial degree, a whole number from 1 to 12")
    holdout = table.get("holdout", 0.2)
    if not (is_finite_number(holdout) and 0.05 <= holdout <= 0.5):
        raise _err(where, "holdout", holdout, "the share of runs held out to test the surrogate, 0.05 to 0.5")
    bootstrap = table.get("bootstrap", 500)
    if isinstance(bootstrap, bool) or not isinstance(bootstrap, int) or not 50 <= bootstrap <= 100_000:
        raise _err(where, "bootstrap", bootstrap, "bootstrap resamples, a whole number from 50 to 100000")
    confidence = table.get("confidence", 0.95)
    if not (is_finite_number(confidence) and 0.5 <= confidence < 1.0):
        raise _err(where, "confidence", confidence, "the intervals' confidence level, 0.5 to < 1")
    levels = table.get("levels", 4)
    if isinstance(levels, bool) or not isinstance(levels, int) or not 2 <= levels <= 20 or levels % 2:
        raise _err(where, "levels", levels, "Morris grid levels, an even whole number from 2 to 20")
    correlation = None
    if "correlation" in table:
        if method != "monte-carlo":
            raise _err(where, "correlation", "...", f"only for method 'monte-carlo': the {method} indices assume "
                       "independent factors")
        correlation = _correlation(table["correlation"], factors, where)
    if method == "pce" and terrain:
        bad = terrain[0]
        raise _err(where, "terrain", bad["kind"], "a polynomial chaos surrogate needs smooth factors; a terrain "
                   "realisation is not one: use monte-carlo or sobol with terrain factors")
    if method == "pce":
        from math import comb

        terms = comb(len(factors) + order, order)
        n_train = samples - int(round(holdout * samples))
        if n_train < 2 * terms:
            raise _err(where, "samples", samples, f"a PCE of order {order} in {len(factors)} factors has {terms} "
                       f"terms; fitting it needs at least {2 * terms} training runs, so samples >= "
                       f"{math.ceil(2 * terms / (1 - holdout))} with holdout = {holdout:g}")
    workers = table.get("workers", 2)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise _err(where, "workers", workers, "a whole number from 1 to 256 (local worker processes)")
    options = _options(table.get("options", {}), where)
    if kind == "station" and options.get("geometry") == "as-built":
        raise _err(where, "options.geometry", "as-built", "a vehicle's option: a single station has no hull rotation "
                   "to build; allowed 'notes' (what a station runs) or leave it out")
    name = table.get("name", Path(where).stem)
    return {"name": name, "plant_kind": kind, "plant": tables, "factors": factors, "outputs": outputs,
            "method": method, "samples": samples, "seed": seed, "sampler": sampler, "order": order,
            "holdout": float(holdout), "bootstrap": bootstrap, "confidence": float(confidence), "levels": levels,
            "correlation": correlation, "workers": workers, "options": options}
