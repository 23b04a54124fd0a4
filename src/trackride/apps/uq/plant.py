"""The outputs of a chunk of samples on the real plant, in batches of :func:`trackride.simulate_many` (on a worker).

Per chunk: every sample's plant is built from the study's tables with its parameter values
(the optimiser's :func:`~trackride.apps.optimize.study.design_mapping`), its statics are
solved (a sample whose plant has no rest inside the stroke is a ``"failed"`` row with the
reason), and its terrain made (an ISO 8608 realisation of its seed; a measured course from
its start offset). Then all runs of all samples go through ``simulate_many`` together, so
the compiled engine integrates them in parallel batches.

Ride-limit speeds share one speed grid across the samples: the grid runs of every sample
are one batch; each sample's lowest grid interval where the metric reaches the limit
brackets its speed, and the brackets of all samples are refined together, one batched
run per sample and round (regula falsi on the logarithm of the metric, which grows
roughly as a power of speed, with a bisection step when one end of the bracket has not
moved for two rounds), until each bracket is narrower than the output's ``tol_kmh``.
Unlike :func:`trackride.ride_limit`, the grid intervals below the lowest crossing are not
searched for narrow bands above the limit. A limit reached at the lowest grid speed is
censored: the output is NaN, ``<output>.bound`` that speed and ``<output>.status``
``"at or below"``; one not reached on the grid likewise, with the top speed and ``"not
reached"`` (the summary counts them and bounds the statistics, never takes the bound for a value).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

__all__ = ["evaluate_samples", "sample_plant", "MAX_ROUNDS"]

#: Most refinement rounds of a ride-limit bracket (each at least a bisection step every third round).
MAX_ROUNDS = 24
#: Most Results held at once: runs go to ``simulate_many`` in slices of this many (still a parallel batch).
RESULTS_HELD = 64


def sample_plant(study, values: dict):
    """The plant (Station or Vehicle) of one sample: the study's plant with ``values`` ({factor name: value})."""
    from ..optimize.study import build_plant, design_mapping

    params = [f for f in study["factors"] if f["kind"] == "parameter"]
    station_params = [f for f in params if f["level"] == "station"]
    tables = design_mapping({"plant": study["plant"], "parameters": station_params},
                            {f["name"]: values[f["name"]] for f in station_params})
    if "vehicle" in tables:
        vehicle = tables["vehicle"]
        vehicle["name"] = study["plant"]["vehicle"].get("name", "vehicle") + "-uq"
        for f in params:
            if f["level"] != "vehicle":
                continue
            v = float(values[f["name"]])
            if f["key"] == "cg_shift_m":  # the CG forward by v: every station and the driver v further aft of it
                for entry in vehicle["station"]:
                    entry["x_m"] = entry["x_m"] - v
                vehicle["driver_x_m"] = vehicle["driver_x_m"] - v
            else:
                vehicle[f["key"]] = v
    else:
        tables["station"]["name"] = study["plant"]["station"].get("name", "station") + "-uq"
    return build_plant(tables)


def _identical(n_cycles_per_m, track_width_m):
    """Coherence 1 at every frequency: the right track is the left one (to round-off of the FFT)."""
    return np.ones_like(n_cycles_per_m)


def _independent(n_cycles_per_m, track_width_m):
    """Coherence 0 at every frequency: the right track has the left one's spectrum and independent phases."""
    return np.zeros_like(n_cycles_per_m)


#: A study's ``coherence`` -> the two-track generator's (:func:`trackride.terrain.two_track.track_coherence`).
COHERENCE = {"isotropic": "isotropic", "identical": _identical, "independent": _independent}


def _terrains(study, plant, values):
    """{course: (left profile, right profile or None, start [m], distance [m])} of one sample's traverses.

    A measured course: the ride limits' traverse (:func:`trackride.ride_limit`'s), moved by the
    sample's start offset and shortened by the offset's range, so every sample covers as much. A
    generated ISO 8608 road: after its level lead-in, from the start where the front wheel meets the
    roughness (every wheel on level ground, the plant at rest at its statics: no starting transient
    for the metric to count) over the whole rough length.
    """
    from ...analysis.ride_limit import _traverse
    from ...terrain.profile import iso8608, load_terrain
    from ...terrain.two_track import iso8608_two_track

    out = {}
    for f in study["factors"]:
        if f["kind"] == "iso8608":
            seed = int(values[f["name"]])
            if hasattr(plant, "stations"):
                left, right = iso8608_two_track(f["class"], f["length_m"], plant.track_width_m, seed=seed,
                                                coherence=COHERENCE[f["coherence"]], lead_in_m=f["lead_in_m"])
                front = max(p.x_m for p in plant.stations)
            else:
                left, right, front = iso8608(f["class"], f["length_m"], lead_in_m=f["lead_in_m"], seed=seed), None, 0.0
            lo, hi = left.rough_section_m
            out[f["course"]] = (left, right, lo - front, hi - lo)
        elif f["kind"] == "offset":
            prof = load_terrain(f["course"])
            start, dist = _traverse(plant, prof, None, None)
            out[f["course"]] = (prof, None, start + float(values[f["name"]]), dist - f["max_offset_m"])
    for o in study["outputs"]:
        if o["course"] not in out:
            prof = load_terrain(o["course"])
            out[o["course"]] = (prof, None, *_traverse(plant, prof, None, None))
    return out


def _case(plant, terrain, speed_kmh, options):
    """The traverse ``terrain`` (of :func:`_terrains`) at one speed as ``simulate_many`` keywords."""
    from ...analysis.ride_limit import physical_options

    left, right, start, dist = terrain
    case = dict(plant=plant, terrain=left, speed_kmh=speed_kmh, duration_s=dist / (speed_kmh / 3.6), start_m=start,
                **physical_options(plant, options))  # a vehicle with cg_height_m as built, as ride limits are
    if right is not None:
        case["terrain_right"] = right
    return case


_FIELD = {"ride-speed-6w": "absorbed_power_w", "shock-speed": "shock_peak_g", "absorbed-power": "absorbed_power_w",
          "driver-rms": "driver_rms_mps2", "bump-stop-time": "bump_stop_s"}


def _metrics(result, plant, sample_hz, fields):
    """The figures ``fields`` (of :data:`_FIELD`) of one run: only those the study's outputs read, each by
    the function that defines it (a sample's cost should be its run's)."""
    from ...analysis import ride
    from ...analysis.ride_limit import _ride_signal
    from ..optimize.study import _run_metrics

    acc = _ride_signal(result)
    m = {}
    if "absorbed_power_w" in fields:
        m["absorbed_power_w"] = float(ride.absorbed_power(acc, sample_hz))
    if "shock_peak_g" in fields:
        m["shock_peak_g"] = float(ride.shock_peak_g(acc, sample_hz))
    if "driver_rms_mps2" in fields:
        m["driver_rms_mps2"] = float(ride.weighted_rms(acc, sample_hz, "Wk"))
    if "bump_stop_s" in fields:  # the worst station's, as the optimiser's constraint reads it
        m["bump_stop_s"] = _run_metrics(result, plant, sample_hz)["bump_stop_s"]
    return m


def _run_all(jobs, options, fields):
    """Metrics ``fields`` of runs ``jobs`` [(plant, terrain, speed)] in one ``simulate_many`` batch: a dict or an
    exception each."""
    from ...solvers.batch import simulate_many
    from ...solvers.simulate import SeriesRangeWarning

    cases, out = [], [None] * len(jobs)
    for i, (plant, terrain, v) in enumerate(jobs):
        try:
            cases.append((i, _case(plant, terrain, v, options)))
        except Exception as exc:  # noqa: BLE001 - this run's error, kept with its sample
            out[i] = exc
    # in slices of RESULTS_HELD runs, each reduced to its metrics and dropped: a chunk's whole batch of Results
    # (100 samples x 5 grid speeds of the 14-station vehicle) held 9-11 GB per worker, and Dask restarted it
    for k in range(0, len(cases), RESULTS_HELD):
        part = cases[k:k + RESULTS_HELD]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SeriesRangeWarning)
            results = simulate_many([c for _, c in part])
        for (i, _), r in zip(part, results):
            try:
                out[i] = r if isinstance(r, Exception) else _metrics(r, jobs[i][0], options["sample_hz"], fields)
            except Exception as exc:  # noqa: BLE001
                out[i] = exc
        del results
    return out


def _one_line(exc):
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0] if lines else ''}"


def _interp_log(a, fa, b, fb, limit):
    """The speed where log f reaches log limit on the line through (a, log fa), (b, log fb) (linear if f <= 0)."""
    if fa > 0 and fb > 0 and limit > 0:
        fa, fb, limit = math.log(fa), math.log(fb), math.log(limit)
    if fb == fa:
        return 0.5 * (a + b)
    return a + (limit - fa) * (b - a) / (fb - fa)


def _numerical_check(study, live, metrics, brackets, options, fields):
    """``check_convergence``: each output of each sample rerun at a 100 times tighter tolerance
    (:func:`trackride.solvers.simulate.tighter_settings`), one batch; returns {sample: runs added}.

    A fixed-speed output gets ``<output>.numerical_change``, (value - tight) / |tight| of its
    metric; a crossed speed search the same of its metric at the upper end b of its final bracket
    (within ``tol_kmh`` of the speed) and ``<output>.numerical_speed_change_kmh``, the speed less
    the tighter run's, (tight - value) / slope with the bracket's slope of the metric. Censored and
    failed outputs are not checked. The summary states the largest and warns (results.analyse).
    """
    from ...solvers.simulate import tighter_settings

    tight = {**options, **tighter_settings(options.get("model"), options.get("rtol"), options.get("step_s"))}
    jobs, keys = [], []
    for k, (row, plant, terrains) in enumerate(live):
        for o in study["outputs"]:
            field = _FIELD[o["kind"]]
            if "speed_kmh" in o:
                base = metrics[(k, o["course"], o["speed_kmh"])]
                if isinstance(base, Exception) or not math.isfinite(row.get(o["name"], math.nan)):
                    continue
                jobs.append((plant, terrains[o["course"]], o["speed_kmh"]))
                keys.append((k, o, base[field], None))
            elif (k, o["name"]) in brackets and math.isfinite(row.get(o["name"], math.nan)):
                a, fa, b, fb = brackets[(k, o["name"])][:4]
                jobs.append((plant, terrains[o["course"]], b))
                keys.append((k, o, fb, (fb - fa) / (b - a)))
    added = {}
    for (k, o, base, slope), m in zip(keys, _run_all(jobs, tight, fields)):
        row = live[k][0]
        added[k] = added.get(k, 0) + 1
        if isinstance(m, Exception):
            row[f"{o['name']}.numerical_change"] = math.nan
            row["message"] = (row["message"] + "; " if row["message"] else "") + \
                f"{o['name']} numerical check: {_one_line(m)}"
            continue
        value = m[_FIELD[o["kind"]]]
        row[f"{o['name']}.numerical_change"] = (base - value) / abs(value) if value else 0.0
        if slope is not None:
            row[f"{o['name']}.numerical_speed_change_kmh"] = (value - base) / slope if slope else math.nan
    for row, _, _ in live:
        row["numerical_check"] = ", ".join(f"{k} = {v:g}" for k, v in tight.items() if k in ("rtol", "step_s"))
    return added


def evaluate_samples(study, samples):
    """Rows of ``samples`` (dicts with ``case_id``, ``index``, ``values``): each sample's outputs, status and reason.

    A row's ``status`` is ``"complete"`` (every output computed), ``"failed"`` (statics or a
    run failed; ``message`` says which and why, the outputs that were computed are kept).
    Never raises for one sample's failure.
    """
    from ...analysis.ride_limit import physical_options

    options = dict(study["options"])
    check = bool(options.pop("check_convergence", False))  # the study's own check (_numerical_check), not every run's
    lever = options.get("lever", "mechanism")
    fields = {_FIELD[o["kind"]] for o in study["outputs"]}
    rows, live = [], []
    for s in samples:
        row = {"case_id": s["case_id"], "index": s["index"], **{f"x.{k}": v for k, v in s["values"].items()},
               "status": "complete", "message": ""}
        rows.append(row)
        try:
            plant = sample_plant(study, s["values"])
            # statics: no rest inside the stroke raises here, with its reason; a vehicle in the geometry its runs ride
            # (physical_options always gives a vehicle one), a station in the notes' (it has no other)
            if hasattr(plant, "stations"):
                plant.equilibrium_for(lever, physical_options(plant, options)["geometry"])
            else:
                plant.equilibrium_for(lever)
            terrains = _terrains(study, plant, s["values"])
        except Exception as exc:  # noqa: BLE001 - the sample's failure, recorded
            row.update(status="failed", message=f"statics/build: {_one_line(exc)}")
            for o in study["outputs"]:
                row[o["name"]] = math.nan
            continue
        live.append((row, plant, terrains))

    def fail(row, name, exc):
        row[name] = math.nan
        if row["status"] == "complete":
            row.update(status="failed", message=f"{name}: {_one_line(exc)}")

    # fixed-speed outputs and the grids of the searches: one batch, each (sample, course, speed) run once
    runs = {}
    for k, (row, plant, terrains) in enumerate(live):
        for o in study["outputs"]:
            for v in (o["speeds_kmh"] if "speeds_kmh" in o else [o["speed_kmh"]]):
                runs.setdefault((k, o["course"], v), (plant, terrains[o["course"]], v))
    metrics = dict(zip(runs, _run_all(list(runs.values()), options, fields)))
    grid = {}
    for k in range(len(live)):
        for o in study["outputs"]:
            grid[(k, o["name"])] = {v: metrics[(k, o["course"], v)]
                                    for v in (o["speeds_kmh"] if "speeds_kmh" in o else [o["speed_kmh"]])}
    brackets = {}  # (k, name) -> [a, fa, b, fb, stale_a, stale_b, points]
    for k, (row, plant, terrains) in enumerate(live):
        for o in study["outputs"]:
            pts = grid[(k, o["name"])]
            bad = next((m for m in pts.values() if isinstance(m, Exception)), None)
            if bad is not None:
                fail(row, o["name"], bad)
                continue
            field = _FIELD[o["kind"]]
            if "speed_kmh" in o:
                row[o["name"]] = pts[o["speed_kmh"]][field]
                continue
            f = [(v, pts[v][field]) for v in o["speeds_kmh"]]
            row[f"{o['name']}.runs"] = len(f)
            if f[0][1] >= o["limit"]:  # censored: the speed is at or below the lowest grid speed, not a value
                row[o["name"]], row[f"{o['name']}.bound"], row[f"{o['name']}.status"] = math.nan, f[0][0], "at or below"
                continue
            cross = next((i for i, (_, y) in enumerate(f) if y >= o["limit"]), None)
            if cross is None:  # censored: above the top grid speed
                row[o["name"]], row[f"{o['name']}.bound"], row[f"{o['name']}.status"] = math.nan, f[-1][0], "not reached"
                continue
            (a, fa), (b, fb) = f[cross - 1], f[cross]
            brackets[(k, o["name"])] = [a, fa, b, fb, 0, 0, o]
    for _ in range(MAX_ROUNDS):  # bounded: each round narrows every open bracket
        open_ = {key: br for key, br in brackets.items() if br[2] - br[0] > br[6]["tol_kmh"]}
        if not open_:
            break
        jobs, keys = [], []
        for key, (a, fa, b, fb, sa, sb, o) in open_.items():
            w = b - a
            v = 0.5 * (a + b) if max(sa, sb) >= 2 else min(max(_interp_log(a, fa, b, fb, o["limit"]), a + 0.02 * w),
                                                           b - 0.02 * w)
            jobs.append((live[key[0]][1], live[key[0]][2][o["course"]], v))
            keys.append((key, v))
        for (key, v), m in zip(keys, _run_all(jobs, options, fields)):
            br = brackets[key]
            row = live[key[0]][0]
            row[f"{key[1]}.runs"] += 1
            if isinstance(m, Exception):
                fail(row, key[1], m)
                del brackets[key]
                continue
            y = m[_FIELD[br[6]["kind"]]]
            if y >= br[6]["limit"]:
                br[2], br[3], br[4], br[5] = v, y, br[4] + 1, 0
            else:
                br[0], br[1], br[4], br[5] = v, y, 0, br[5] + 1
    for (k, name), (a, fa, b, fb, _, _, o) in brackets.items():
        row = live[k][0]
        row[name] = float(min(max(_interp_log(a, fa, b, fb, o["limit"]), a), b))
        row[f"{name}.status"] = "crossed" if b - a <= o["tol_kmh"] else f"bracket {b - a:.3g} km/h wide"
    checks = _numerical_check(study, live, metrics, brackets, options, fields) if check else {}
    for k, (row, _, _) in enumerate(live):  # the shared first batch, each search's own refinement runs, the checks
        row["runs"] = sum(1 for key in runs if key[0] == k) + sum(
            row.get(f"{o['name']}.runs", len(o.get("speeds_kmh", ()))) - len(o.get("speeds_kmh", ()))
            for o in study["outputs"]) + checks.get(k, 0)
    for row in rows:
        row.setdefault("runs", 0)
        for k, v in list(row.items()):
            if isinstance(v, np.generic):
                row[k] = v.item()
    return rows
