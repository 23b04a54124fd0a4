"""trackride's ``m113-apc`` held against Chrono::Vehicle's M113 (issue 17).

    python validation/chrono/compare.py --out DIR [--runs NAME ...] [--track-models point wheel ...]

Reads the committed Chrono runs (``runs/NAME.csv.gz`` and ``runs/NAME.json``, written by
``run_all.py``), runs trackride's ``m113-apc`` preset on the same terrain, speed and window with
every track model, and writes

- ``DIR/comparison.json``: one row per run and track model (course, speed_kmh, track_model, the
  Chrono and trackride values of the driver's RMS and peak acceleration, absorbed power and pitch
  RMS, their relative differences, the wall-time ratio), and ``six_watt``: per RMS course and track model, the
  speed where the driver's absorbed power reaches 6 W, Chrono's interpolated from its runs' speeds and
  trackride's from ``ride_limit`` on the same window (``six_watt_course``);
- ``DIR/report.md`` with the table, the gap budget (``budget.py``) and the figures: driver PSD
  overlays (``psd_*.png``) and time-series overlays over the half-round (``time_*.png``).

Definitions (the same code for both sides, ``window_metrics``):

- the window is the run's own: COM course distance ``start_m`` to ``start_m + length_m`` at
  constant speed; the filters run over the whole record before it (Chrono: from t = 0, settle and
  ramp included; trackride: from its start at rest at static, ``LEAD_S`` before the window);
- ``driver_rms_mps2``: RMS of the driver point's vertical acceleration, all of it (to 500 Hz);
  ``driver_rms_30hz_mps2``: after the 30 Hz 4-pole Butterworth low-pass of the shock criterion
  (the ride band; Chrono's track has shoe-passing and contact content above it that a ride
  model has not, README "Known limitations");
- ``driver_rms_below_shoe_mps2``: after a low-pass below the shoe-passing frequency (0.7 v / p, at
  most 30 Hz; ``hull_band_hz``): at 15 km/h and below, the ride band holds Chrono's shoe-passing line;
- ``driver_peak_mps2``: the shock criterion's peak, |a| after that 30 Hz low-pass (NRMM);
- ``absorbed_power_w``: at the driver (Pradko-Lee, trackride.analysis.ride.absorbed_power);
- ``pitch_rms_deg``: RMS of the hull's pitch about its window mean.

Alignment: Chrono's log is at the chassis COM; trackride's vehicle CG (the hull with its share of
arms, sprockets, idlers and tracks, ``m113-apc.toml``) is ``CG_AHEAD_OF_CHRONO_COM_M`` ahead of
it, so trackride's CG starts that much further along the course.
"""
from __future__ import annotations

import argparse
import dataclasses
import gzip
import io
import json
import math
import os
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent.parent
RUNS = HERE / "runs"

PRESET = "m113-apc"
#: The rows' track models. The first four are the ground's filters ([track] model: point follower, rigid-wheel
#: envelope, shoe bridging, fixed footprint) under the paper's track spring: the preset without its track system
#: (Vehicle.without_track_system: the stations' track springs, the belts' riding mass folded into the hull).
#: "track-system" is the preset as shipped, its track as a system (docs/track.md: the belt, its tensioner and mass,
#: the lossy contact), on the SYSTEM_FILTER's ground; "track-system, as built" the same in the lumped vehicle's
#: as-built geometry (docs/vehicle.md: the mechanism's geometry at the preset's cg_height_m, which the multibody
#: vehicle as built confirms on this preset; ROW_OPTIONS).
TRACK_MODELS = ("point", "wheel", "shoes", "fixed-footprint", "track-system", "track-system, as built")
SYSTEM_FILTER = "shoes"
#: A row's own trackride options, beside TRACKRIDE_OPTIONS
ROW_OPTIONS = {"track-system, as built": {"geometry": "as-built"}}


def plant_for(track_model: str, plant=PRESET):
    """(the vehicle, the ground's filter) of a row's track model (``TRACK_MODELS``); ``plant`` a preset name, a file
    or a Vehicle (a vehicle without a track system rides as it is)."""
    import trackride as tr

    v = tr.load_vehicle(plant)
    if track_model.startswith("track-system"):
        if v.track_system is None:
            raise ValueError(f"track model 'track-system': vehicle {v.name!r} has no [vehicle.track]")
        return v, SYSTEM_FILTER
    return v.without_track_system(), track_model

#: trackride's m113-apc CG is 1.9918 m behind the chassis frame's origin, Chrono's chassis COM
#: 2.006 m (M113_Chassis.cpp): the CG is 0.0142 m ahead of the COM that Chrono's log follows.
CG_AHEAD_OF_CHRONO_COM_M = 2.006 - 1.9918
#: trackride starts at rest at static this long before the window [s]: on the RMS courses and the
#: half-round on flat ground; on the ISO pair, rough from its start at 0 m, 6 s (the rear wheel then
#: starts 5 m into the profile, and the start transient of the 1.6 Hz, 8 %-damped pitch mode has
#: decayed by five time constants).
LEAD_S = {"default": 4.0, "iso": 6.0}
#: trackride's physics for the comparison: its exact model with the most of the physics Chrono has,
#: the track contact unilateral (wheels lift off) and gravity on every body (with the wheels off the
#: ground half the time on the rough courses, the paper's dropped gravity terms matter: budget.py)
TRACKRIDE_OPTIONS = {"contact": "unilateral", "gravity": True}
#: the ride-band low-pass of the shock criterion [Hz]
RIDE_BAND_HZ = 30.0
#: A Chrono event: the CG's acceleration above this [m/s^2] (the harshest runs peak at 32 m/s^2), the
#: mark of a thrown track or a contact failure, not of ride (rms2in_10kmh: 768 m/s^2, a road arm at
#: -54 deg, 6.7 deg of yaw and a 12 MN push at COM 143.6 m). The window then ends EVENT_MARGIN_S before
#: it, on both sides, and the row says so.
EVENT_MPS2 = 60.0
EVENT_MARGIN_S = 0.5
#: the M113's shoe pitch [m] (M113_TrackShoeSinglePin.cpp)
SHOE_PITCH_M = 0.154
#: the track model of the summary, the budget and the speed measures: the shoes bridging under a rigid
#: wheel, the most complete of trackride's track filters (the best on the half-rounds, within a few
#: per cent of the best on the RMS courses, where the four differ little: report.md)
SUMMARY_TRACK_MODEL = "track-system"
#: the goal of issue 17, and issue 25's for the 6 W speed on the RMS courses (trackride's from ride_limit within
#: 5 % of Chrono's interpolated one)
GOAL = {"rms_rel": 0.15, "absorbed_power_rel": 0.15, "halfround_peak_rel": 0.25, "speed_ratio": 1000.0,
        "six_watt_speed_rel": 0.05}
#: NRMM's absorbed-power ride limit at the driver [W] (``limit_w`` of trackride.analysis.ride_limit.ride_limit)
LIMIT_W = 6.0
#: How absorbed power P is interpolated between the runs' speeds v to find where it reaches LIMIT_W
#: (``limit_speed``), the central one first: "linear", P linear in v between the two bracketing speeds;
#: "pchip-log", a monotone cubic (PCHIP) through ln P against v over all the course's speeds (it uses the third
#: speed's curvature; PCHIP does not overshoot the points, as a cubic spline through three points can);
#: "log-linear", ln P linear in v between the bracketing speeds (P exponential in v). Their spread is the interval
#: reported: how much the choice moves the speed. It is not a bound (nothing in three points bounds the curve
#: between them). The central one is chosen on trackride's own curve, not Chrono's: its powers at Chrono's speeds
#: on the same window, interpolated, against its ride_limit speed (the curve resolved to 0.05 km/h). Over the two
#: courses and four track models of issue 25 the linear chord missed by -0.68 to +0.39 km/h, the PCHIP in ln P by
#: -0.68 to +1.17 and the log-linear chord by -0.58 to +2.30: the power rises steeply above the lower speed and
#: levels off towards the upper one (trackride 2.2, 31.7 and 36.1 W at 10, 20 and 30 km/h on the 2-in course,
#: Chrono 2.6, 20.3 and 22.7 W), where a chord in P stays nearest the curve and the ln P forms lag it (as
#: measured when chosen; report.md gives each interpolation's error as it now stands).
INTERPOLATIONS = ("linear", "pchip-log", "log-linear")
#: the speed tolerance of trackride's ride_limit search for the 6 W speed [km/h]
SIX_WATT_TOL_KMH = 0.05


@dataclasses.dataclass
class Trace:
    """One side's record: the vertical accelerations and pitch from the start, and the window."""

    t_s: np.ndarray
    az_drv_mps2: np.ndarray
    az_cg_mps2: np.ndarray
    pitch_rad: np.ndarray
    x_m: np.ndarray  # COM (Chrono) / CG (trackride) course distance
    i0: int  # first sample of the window
    i1: int  # one past its last
    sample_hz: float
    wall_s: float
    simulated_s: float
    columns: dict = dataclasses.field(default_factory=dict, repr=False)  # Chrono: every logged column


def course_of(meta: dict) -> str:
    left = pathlib.Path(meta["options"]["left"]).stem
    right = pathlib.Path(meta["options"]["right"]).stem
    return left if left == right else f"{left} | {right}"


def load_chrono(name: str, runs_dir: pathlib.Path = RUNS) -> tuple[Trace, dict]:
    """A committed Chrono run: its record up to the window's end, and its JSON."""
    meta = json.loads((runs_dir / f"{name}.json").read_text())
    with gzip.open(runs_dir / f"{name}.csv.gz", "rt") as f:
        names = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",")
    col = {n: data[:, i] for i, n in enumerate(names)}
    fs = float(meta["options"]["log_hz"])
    x0 = float(meta["options"]["start_m"])
    x1 = x0 + float(meta["options"]["length_m"])
    in_window = (col["phase"] == 2) & (col["x_m"] >= x0) & (col["x_m"] < x1)
    idx = np.nonzero(in_window)[0]
    if idx.size < fs:
        raise ValueError(f"{name}: the window {x0:g}-{x1:g} m holds {idx.size} samples at constant speed (< 1 s)")
    i0, i1 = int(idx[0]), int(idx[-1]) + 1
    if i1 - i0 != idx.size:
        raise ValueError(f"{name}: the window {x0:g}-{x1:g} m is not contiguous in the log")
    event = np.nonzero(np.abs(col["az_cg_mps2"][i0:i1]) > EVENT_MPS2)[0]
    if event.size:
        k = i0 + int(event[0])
        meta["chrono_event"] = {"t_s": float(col["t_s"][k]), "x_m": float(col["x_m"][k]),
                                "az_cg_mps2": float(col["az_cg_mps2"][k]), "window_as_run_m": [x0, x1]}
        i1 = k - int(EVENT_MARGIN_S * fs)
        x1 = float(col["x_m"][i1])
        meta["options"]["length_m"] = x1 - x0  # trackride runs the same, shortened window
        if i1 - i0 < 5 * fs:
            raise ValueError(f"{name}: a Chrono event at x = {col['x_m'][k]:.2f} m leaves under 5 s of window")
    timing = meta["timing"]
    tr = Trace(col["t_s"][:i1], col["az_drv_mps2"][:i1], col["az_cg_mps2"][:i1], col["pitch_rad"][:i1],
               col["x_m"][:i1], i0, i1, fs, float(timing["wall_total_s"]), float(timing["simulated_s"]),
               {k: v[:i1] for k, v in col.items()})
    return tr, meta


@dataclasses.dataclass(frozen=True)
class RunSpan:
    """trackride's run for a Chrono run: its speed [m/s], lead-in [s], the window's start and length for
    trackride's CG [m], the CG's start [m] and the run's duration [s]."""

    speed_mps: float
    lead_s: float
    window_start_m: float
    length_m: float
    start_m: float
    duration_s: float


def run_span(meta: dict) -> RunSpan:
    """The span of trackride's run on a Chrono run's window: from rest at static ``LEAD_S`` before it."""
    o = meta["options"]
    speed = float(o["speed_kmh"]) / 3.6
    lead = LEAD_S["iso" if "iso8608" in o["left"] else "default"]
    x_window = float(o["start_m"]) + CG_AHEAD_OF_CHRONO_COM_M
    length = float(o["length_m"])
    return RunSpan(speed, lead, x_window, length, x_window - speed * lead, lead + length / speed)


def trackride_result(meta: dict, track_model: str, *, model: str = "exact", plant=PRESET, **options):
    """(trackride's Result, its RunSpan, its wall time [s]) on a Chrono run's terrain, speed and window, the vehicle
    and ground of ``track_model`` (:func:`plant_for`)."""
    import trackride as tr

    opts = {**TRACKRIDE_OPTIONS, **ROW_OPTIONS.get(track_model, {}), **options}
    plant, track_model = plant_for(track_model, plant)
    o = meta["options"]
    span = run_span(meta)
    if model == "multibody":
        opts.pop("gravity")  # the multibody model has gravity on every body, always
    t0 = time.perf_counter()
    r = tr.simulate(plant, str(REPO / o["left"]), terrain_right=str(REPO / o["right"]), speed_kmh=float(o["speed_kmh"]),
                    duration_s=span.duration_s, start_m=span.start_m, model=model, track_model=track_model,
                    sample_hz=float(o["log_hz"]), **opts)
    wall = time.perf_counter() - t0
    if not r.success:
        raise RuntimeError(f"trackride on {o['left']} at {o['speed_kmh']} km/h, {track_model}: {r.message}")
    return r, span, wall


def run_trackride(meta: dict, track_model: str, **kwargs) -> Trace:
    """trackride on a Chrono run's terrain, speed and window, from rest at static ``LEAD_S`` before it
    (keywords of :func:`trackride_result`)."""
    r, span, wall = trackride_result(meta, track_model, **kwargs)
    s = r.signals
    t = np.asarray(s["time_s"])
    x = span.start_m + span.speed_mps * t
    i0 = int(np.searchsorted(x, span.window_start_m - 1e-9))
    i1 = int(np.searchsorted(x, span.window_start_m + span.length_m - 1e-9))
    return Trace(t[:i1], np.asarray(s["driver_acceleration_mps2"])[:i1], np.asarray(s["bounce_acceleration_mps2"])[:i1],
                 np.asarray(s["pitch_rad"])[:i1], x[:i1] - CG_AHEAD_OF_CHRONO_COM_M, i0, i1,
                 float(meta["options"]["log_hz"]), wall, span.duration_s)


def window_metrics(tr: Trace) -> dict:
    """The compared quantities of one side (module docstring), over its window."""
    from trackride.analysis.ride import G0, ride_metrics

    settle = tr.i0 / tr.sample_hz
    drv = ride_metrics(tr.az_drv_mps2, tr.sample_hz, settle_s=settle)
    cg = ride_metrics(tr.az_cg_mps2, tr.sample_hz, settle_s=settle)
    band = _ride_band(tr.az_drv_mps2, tr.sample_hz)[tr.i0:]
    band_cg = _ride_band(tr.az_cg_mps2, tr.sample_hz)[tr.i0:]
    pitch = tr.pitch_rad[tr.i0:]
    hull_band = _ride_band(tr.az_drv_mps2, tr.sample_hz, hull_band_hz(tr))[tr.i0:]
    return {
        "driver_rms_mps2": drv["rms_acceleration_mps2"],
        "driver_rms_below_shoe_mps2": float(np.sqrt(np.mean(hull_band ** 2))),
        "driver_rms_30hz_mps2": float(np.sqrt(np.mean(band ** 2))),
        "driver_peak_mps2": drv["shock_peak_g"] * G0,  # the 30 Hz 4-pole shock criterion (RIDE_BAND_HZ)
        "absorbed_power_w": drv["absorbed_power_w"],
        "pitch_rms_deg": math.degrees(float(np.std(pitch))),
        "cg_rms_30hz_mps2": float(np.sqrt(np.mean(band_cg ** 2))),
        "cg_absorbed_power_w": cg["absorbed_power_w"],
        "driver_weighted_rms_wk_mps2": drv["weighted_rms_wk_mps2"],
    }


def _ride_band(x, fs, cutoff_hz=RIDE_BAND_HZ):
    from trackride.analysis.ride import shock_filtered

    return shock_filtered(np.asarray(x, dtype=float), fs, cutoff_hz=cutoff_hz)


def hull_band_hz(tr: Trace) -> float:
    """The band below the shoe-passing frequency [Hz]: 0.7 v / p (p = 0.154 m, the M113's shoe pitch),
    at most the ride band's 30 Hz. Chrono's track excites the hull at v / p (the wheels rolling over
    the shoes' joints, 18 Hz at 10 km/h), which a lumped model has not."""
    w = slice(tr.i0, tr.i1)
    v = float(np.median(np.diff(tr.x_m[w]))) * tr.sample_hz
    return min(RIDE_BAND_HZ, 0.7 * v / SHOE_PITCH_M)


COMPARED = ("driver_rms_mps2", "driver_rms_30hz_mps2", "driver_rms_below_shoe_mps2", "driver_peak_mps2", "absorbed_power_w", "pitch_rms_deg",
            "cg_rms_30hz_mps2", "cg_absorbed_power_w", "driver_weighted_rms_wk_mps2")


def compare_run(name: str, track_models=TRACK_MODELS, runs_dir: pathlib.Path = RUNS, **options):
    """Rows of comparison.json for one Chrono run, and the traces (for the figures)."""
    ch, meta = load_chrono(name, runs_dir)
    mc = window_metrics(ch)
    rows, traces = [], {"chrono": ch}
    for tm in track_models:
        trr = run_trackride(meta, tm, **options)
        traces[tm] = trr
        mt = window_metrics(trr)
        row = {"run": name, "course": course_of(meta), "speed_kmh": float(meta["options"]["speed_kmh"]),
               "window_m": [float(meta["options"]["start_m"]),
                            float(meta["options"]["start_m"]) + float(meta["options"]["length_m"])],
               "track_model": tm, **({"chrono_event": meta["chrono_event"]} if "chrono_event" in meta else {})}
        for k in COMPARED:
            row[f"chrono_{k}"] = mc[k]
            row[f"trackride_{k}"] = mt[k]
            row[f"rel_{k}"] = mt[k] / mc[k] - 1.0 if mc[k] != 0 else math.nan
        row["chrono_wall_s"] = ch.wall_s
        row["chrono_simulated_s"] = ch.simulated_s
        row["trackride_wall_s"] = trr.wall_s
        row["trackride_simulated_s"] = trr.simulated_s
        row["speed_ratio_per_simulated_s"] = (ch.wall_s / ch.simulated_s) / (trr.wall_s / trr.simulated_s)
        row["speed_ratio_run"] = ch.wall_s / trr.wall_s
        rows.append(row)
    return rows, traces


def available_runs(runs_dir: pathlib.Path = RUNS) -> list[str]:
    return sorted(p.name[: -len(".json")] for p in runs_dir.glob("*.json")
                  if (runs_dir / (p.name[: -len(".json")] + ".csv.gz")).exists())


# ------------------------------------------------------------------------------------------ the 6 W speed


def limit_speed(speeds_kmh, powers_w, how=INTERPOLATIONS[0], limit_w=LIMIT_W):
    """(speed [km/h] or None, status) where absorbed power interpolated against speed (``how``, one of
    :data:`INTERPOLATIONS`) first reaches ``limit_w`` [W], from powers [W] at speeds [km/h].

    The lowest bracketing pair of neighbouring speeds (P(a) < limit <= P(b)) holds the crossing, as in
    :func:`trackride.analysis.ride_limit.ride_limit`. Nothing is extrapolated: if the limit is reached at the
    lowest speed the status is ``"at or below"``, if not at the highest ``"not reached"``, and the speed is None.
    """
    from scipy.interpolate import PchipInterpolator
    from scipy.optimize import brentq
    from trackride.analysis.ride_limit import AT_OR_BELOW, CROSSED, NOT_REACHED

    if how not in INTERPOLATIONS:
        raise ValueError(f"how = {how!r}: allowed {', '.join(INTERPOLATIONS)}")
    v = np.asarray(speeds_kmh, dtype=float)
    p = np.asarray(powers_w, dtype=float)
    if v.ndim != 1 or v.size < 2 or v.shape != p.shape or np.any(np.diff(v) <= 0):
        raise ValueError(f"speeds_kmh = {speeds_kmh!r}: need two or more increasing speeds [km/h], one power each")
    if not np.all(np.isfinite(p) & (p > 0)):
        raise ValueError(f"powers_w = {powers_w!r}: absorbed powers must be finite and > 0 [W]")
    if p[0] >= limit_w:
        return None, AT_OR_BELOW
    k = next((i for i in range(1, v.size) if p[i] >= limit_w), None)
    if k is None:
        return None, NOT_REACHED
    a, b, pa, pb = v[k - 1], v[k], p[k - 1], p[k]
    if how == "linear":
        return float(a + (limit_w - pa) / (pb - pa) * (b - a)), CROSSED
    if how == "log-linear":
        return float(a + math.log(limit_w / pa) / math.log(pb / pa) * (b - a)), CROSSED
    curve = PchipInterpolator(v, np.log(p))  # monotone on each interval: one root in [a, b]
    if pb == limit_w:
        return float(b), CROSSED
    return float(brentq(lambda x: float(curve(x)) - math.log(limit_w), a, b, xtol=1e-9)), CROSSED


def limit_speeds(speeds_kmh, powers_w, limit_w=LIMIT_W) -> dict:
    """The 6 W speed [km/h] by every interpolation: ``speed_kmh`` (the central one, ``INTERPOLATIONS[0]``), its
    ``status``, ``interval_kmh`` [lowest, highest] over the interpolations (None unless all cross) and
    ``by_interpolation`` {name: speed or None}."""
    found = {how: limit_speed(speeds_kmh, powers_w, how, limit_w) for how in INTERPOLATIONS}
    speed, status = found[INTERPOLATIONS[0]]
    crossed = [s for s, _ in found.values() if s is not None]
    return {"speed_kmh": speed, "status": status,
            "interval_kmh": [min(crossed), max(crossed)] if len(crossed) == len(found) else None,
            "by_interpolation": {how: s for how, (s, _) in found.items()}}


def clip_window(tr: Trace, end_m: float) -> Trace:
    """The trace with its window ended at course distance ``end_m`` [m] (the samples before it, as
    ``load_chrono`` takes a window; the same course coordinate, Chrono's COM, on both sides)."""
    stop = tr.i0 + int(np.searchsorted(tr.x_m[tr.i0:tr.i1], end_m))
    if stop - tr.i0 < tr.sample_hz:
        raise ValueError(f"clip_window: end_m = {end_m!r} leaves under 1 s of the window from {tr.x_m[tr.i0]:.3f} m")
    return dataclasses.replace(tr, t_s=tr.t_s[:stop], az_drv_mps2=tr.az_drv_mps2[:stop], az_cg_mps2=tr.az_cg_mps2[:stop],
                               pitch_rad=tr.pitch_rad[:stop], x_m=tr.x_m[:stop], i1=stop,
                               columns={k: v[:stop] for k, v in tr.columns.items()})


def ride_limit_options(meta: dict, track_model: str, window_start_m: float, length_m: float) -> dict:
    """The keywords of :func:`trackride.analysis.ride_limit.ride_limit` that traverse a Chrono run's course as the
    comparison's runs do: the same vehicle options (``TRACKRIDE_OPTIONS`` and :func:`trackride.simulate`'s defaults for the
    rest, not ride_limit's physical defaults, which differ in the lever), sample rate and track model, over the
    window for trackride's CG (from ``window_start_m`` [m], ``length_m`` [m]). It starts at the window, not
    ``LEAD_S`` before it: the window starts with every wheel on the level lead-in, at static, where the
    comparison's lead is still (``six_watt_course`` checks that the two give the same power)."""
    from trackride.options import MODEL_OPTIONS

    opts = {k: MODEL_OPTIONS[k].default for k in ("lever", "stops", "contact", "gravity", "geometry")}
    return {**opts, **TRACKRIDE_OPTIONS, **ROW_OPTIONS.get(track_model, {}), "model": "exact",
            "track_model": plant_for(track_model)[1],
            "sample_hz": float(meta["options"]["log_hz"]), "start_m": window_start_m, "distance_m": length_m,
            "settle_s": 0.0}


def chrono_six_watt(names, runs_dir: pathlib.Path = RUNS):
    """Chrono's side of one RMS course's 6 W speed (``six_watt_course``): (the rows' common part, the runs'
    JSONs by speed with their window cut to the common one)."""
    loaded = sorted(((n, *load_chrono(n, runs_dir)) for n in names), key=lambda r: float(r[2]["options"]["speed_kmh"]))
    metas = [m for _, _, m in loaded]
    courses = {course_of(m) for m in metas}
    starts = {float(m["options"]["start_m"]) for m in metas}
    if len(courses) != 1 or len(starts) != 1 or len(metas) < 2:
        raise ValueError(f"six_watt_course: {names} must be two or more runs of one course from one start "
                         f"(courses {sorted(courses)}, starts {sorted(starts)} m)")
    o = metas[0]["options"]
    if o["left"] != o["right"]:
        raise ValueError(f"six_watt_course: {names} run two profiles ({o['left']}, {o['right']}); ride_limit takes one")
    start = starts.pop()
    length = min(float(m["options"]["length_m"]) for m in metas)  # a Chrono event shortens a run's (load_chrono)
    speeds = [float(m["options"]["speed_kmh"]) for m in metas]
    chrono_p = [window_metrics(clip_window(ch, start + length))["absorbed_power_w"] for _, ch, _ in loaded]
    own_p = [window_metrics(ch)["absorbed_power_w"] for _, ch, _ in loaded]
    head = {"course": courses.pop(), "runs": [n for n, _, _ in loaded], "speeds_kmh": speeds,
            "window_m": [start, start + length], "limit_w": LIMIT_W, "chrono_power_w": chrono_p,
            "chrono": limit_speeds(speeds, chrono_p),
            # the runs' own windows (the comparison's rows): how much the choice of window moves Chrono's speed
            "chrono_own_windows_m": [[start, start + float(m["options"]["length_m"])] for m in metas],
            "chrono_own_windows_power_w": own_p, "chrono_own_windows": limit_speeds(speeds, own_p)}
    return head, [{**m, "options": {**m["options"], "length_m": length}} for m in metas]


def trackride_window(metas: list, track_model: str) -> tuple[str, dict]:
    """(the course's profile, :func:`ride_limit_options`) of trackride's traverses of a course's common window
    (``metas``: ``chrono_six_watt``'s)."""
    span = run_span(metas[0])
    return (str(REPO / metas[0]["options"]["left"]),
            ride_limit_options(metas[0], track_model, span.window_start_m, float(metas[0]["options"]["length_m"])))


def six_watt_course(names, track_models=TRACK_MODELS, runs_dir: pathlib.Path = RUNS, *, rows=None):
    """Rows of comparison.json's ``six_watt`` for one RMS course's runs (``names``, one speed each), one per
    track model: the speed where the driver's absorbed power reaches LIMIT_W, Chrono's and trackride's.

    The window is one for every speed: the runs' common course, from their start over the shortest run's
    length (the runs' own windows differ, 50 to 100 m, and the power of a different stretch of course is a
    different curve). On it, Chrono's powers at its runs' speeds (``window_metrics``) are interpolated
    (``limit_speeds``); trackride's own 6 W speed is found by :func:`trackride.analysis.ride_limit.ride_limit`
    over the same window with the same options (``ride_limit_options``; check_convergence on, the runs' speeds
    as its grid), and its powers at the runs' speeds (ride_limit's grid) are interpolated as Chrono's are: the
    difference of the two is the interpolation's error on trackride's curve. That ride_limit's traverse gives
    the comparison's power is checked on each row (``ride_limit_vs_runs_power_rel``: against trackride's runs
    as ``run_trackride`` makes them, from rest ``LEAD_S`` before the window). With the comparison's ``rows``,
    each row also gets trackride's speed interpolated from its powers on the runs' own windows, beside
    Chrono's (``*_own_windows``).
    """
    from trackride.analysis.ride_limit import CROSSED, ride_limit

    head, metas = chrono_six_watt(names, runs_dir)
    speeds = head["speeds_kmh"]
    out = []
    for tm in track_models:
        terrain, opts = trackride_window(metas, tm)
        lim = ride_limit(plant_for(tm)[0], terrain, limit_w=LIMIT_W, speeds_kmh=speeds, tol_kmh=SIX_WATT_TOL_KMH,
                         criterion="absorbed-power", check_convergence=True, **opts)
        grid = {g["speed_kmh"]: g["absorbed_power_w"] for g in lim.grid}
        tr_p = [grid[v] for v in speeds]
        runs_p = [window_metrics(run_trackride(m, tm))["absorbed_power_w"] for m in metas]
        ref = lim.absorbed_power_speed_kmh if lim.absorbed_power_status == CROSSED else None
        row = {**head, "track_model": tm, "trackride_power_w": tr_p, "trackride_interpolated": limit_speeds(speeds, tr_p),
               "trackride": {"speed_kmh": lim.absorbed_power_speed_kmh, "status": lim.absorbed_power_status,
                             "numerical": lim.numerical, "evaluated": lim.grid},
               "ride_limit_vs_runs_power_rel": [p / q - 1.0 for p, q in zip(tr_p, runs_p)]}
        central = row["trackride_interpolated"]["speed_kmh"]
        row["interpolation_error_kmh"] = central - ref if ref is not None and central is not None else None
        ch, iv = head["chrono"]["speed_kmh"], head["chrono"]["interval_kmh"]
        row["rel_six_watt_speed"] = ref / ch - 1.0 if ref is not None and ch is not None else None
        # the same against the ends of Chrono's interval: whether the verdict survives the interpolation's choice
        row["rel_six_watt_speed_interval"] = [ref / iv[1] - 1.0, ref / iv[0] - 1.0] if ref is not None and iv else None
        row["within_goal"] = (None if row["rel_six_watt_speed"] is None  # not decidable: a speed not crossed
                              else abs(row["rel_six_watt_speed"]) <= GOAL["six_watt_speed_rel"])
        if rows is not None:
            own = {r["run"]: r["trackride_absorbed_power_w"] for r in rows if r["track_model"] == tm}
            row["trackride_own_windows_power_w"] = [own[n] for n in head["runs"]]
            row["trackride_own_windows"] = limit_speeds(speeds, row["trackride_own_windows_power_w"])
        out.append(row)
    return out


def rms_courses(names, runs_dir: pathlib.Path = RUNS) -> dict:
    """{course: [run names]} of the RMS-course runs among ``names`` (by their JSON, not their names)."""
    out = {}
    for n in names:
        meta = json.loads((runs_dir / f"{n}.json").read_text())
        if course_of(meta).startswith("rms_course"):
            out.setdefault(course_of(meta), []).append(n)
    return out


# ----------------------------------------------------------------------------------------------- report


def _fig_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def psd_figure(name, traces):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from trackride.analysis.metrics import welch_psd

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, tr in traces.items():
        x = tr.az_drv_mps2[tr.i0:tr.i1]
        f, p = welch_psd(x, tr.sample_hz, segment_s=min(4.0, x.size / tr.sample_hz / 2))
        ax.loglog(f[1:], p[1:], lw=1.6 if label == "chrono" else 1.0, color="k" if label == "chrono" else None,
                  label="Chrono M113" if label == "chrono" else f"trackride, {label}")
    ax.set_xlim(0.3, 100)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("driver vertical acceleration PSD [(m/s²)²/Hz]")
    ax.set_title(name)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    data = _fig_bytes(fig)
    plt.close(fig)
    return data


def time_figure(name, traces):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for label, tr in traces.items():
        sl = slice(tr.i0, tr.i1)
        kw = dict(lw=1.5, color="k", label="Chrono M113") if label == "chrono" else dict(lw=0.9, label=f"trackride, {label}")
        axs[0].plot(tr.x_m[sl], _ride_band(tr.az_drv_mps2, tr.sample_hz)[sl], **kw)
        axs[1].plot(tr.x_m[sl], np.degrees(tr.pitch_rad[sl] - np.mean(tr.pitch_rad[sl])), **kw)
    axs[0].set_ylabel("driver a_z, 30 Hz low-pass [m/s²]")
    axs[1].set_ylabel("pitch about mean [deg]")
    axs[1].set_xlabel("COM course distance [m] (obstacle at 50 m)")
    axs[0].set_title(name)
    for a in axs:
        a.grid(True, alpha=0.3)
    axs[0].legend(fontsize=8)
    data = _fig_bytes(fig)
    plt.close(fig)
    return data


def cli_cold_run(meta: dict, track_model: str, out_dir: pathlib.Path) -> float:
    """Wall time [s] of the same trackride run as a user meets it: a fresh process running the CLI
    (interpreter start, imports, Numba's cache load, statics, the run, writing its outputs)."""
    import subprocess

    o = meta["options"]
    span = run_span(meta)
    if track_model != "track-system":
        raise ValueError(f"cli_cold_run: the CLI rides the preset as shipped (track model 'track-system'), not {track_model!r}")
    track_model = SYSTEM_FILTER
    cmd = [sys.executable, "-m", "trackride.apps.cli", "simulate", "--vehicle", PRESET, "--terrain", str(REPO / o["left"]),
           "--terrain-right", str(REPO / o["right"]), "--speed-kmh", str(o["speed_kmh"]),
           "--duration-s", f"{span.duration_s:.6f}", "--start-m", f"{span.start_m:.6f}", "--model", "exact",
           "--contact", "unilateral", "--gravity", "--track-model", track_model, "--out", str(out_dir)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def best_track_model(rows, group="rms") -> str:
    """The track model that does best on a group of runs: on the RMS courses ("rms") the smallest worst
    error of the driver's ride-band RMS and absorbed power; on the half-rounds ("halfround") the
    smallest worst error of the driver's peak."""
    prefix, keys = {"rms": ("rms_course", ("rel_driver_rms_30hz_mps2", "rel_absorbed_power_w")),
                    "halfround": ("halfround", ("rel_driver_peak_mps2",))}[group]
    worst = {}
    for r in rows:
        if r["course"].startswith(prefix):
            worst[r["track_model"]] = max(worst.get(r["track_model"], 0.0), *(abs(r[k]) for k in keys))
    return min(worst, key=worst.get) if worst else TRACK_MODELS[0]


def _pct(v):
    return "—" if v is None or not np.isfinite(v) else f"{100 * v:+.1f} %"


def report_md(rows, figures, budget_md="", cold=None, batch=None, six=()) -> str:
    best = SUMMARY_TRACK_MODEL
    lines = ["# trackride `m113-apc` against Chrono::Vehicle's M113", "",
             "Written by `python validation/chrono/compare.py` from the committed Chrono runs "
             "(`validation/chrono/runs/`); definitions in the script's docstring. Relative differences are "
             "trackride / Chrono − 1.", "",
             f"Best track model on the RMS courses (smallest worst error of driver RMS, ride band, and absorbed "
             f"power): **{best_track_model(rows, 'rms')}**; on the half-rounds (smallest worst peak error): "
             f"**{best_track_model(rows, 'halfround')}**. The summary, the gap budget and the speed measures use "
             f"**{best}** (`SUMMARY_TRACK_MODEL`).", "",
             "| run | track model | driver RMS, all [m/s²] Chrono / trackride | driver RMS ≤30 Hz [m/s²] | "
             "driver peak ≤30 Hz [m/s²] | absorbed power [W] | pitch RMS [deg] | speed ratio |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        def cell(k, fmt="{:.3g}"):
            return (f"{fmt.format(r['chrono_' + k])} / {fmt.format(r['trackride_' + k])} "
                    f"({_pct(r['rel_' + k])})")
        lines.append(f"| {r['run']} | {r['track_model']} | {cell('driver_rms_mps2')} | {cell('driver_rms_30hz_mps2')} | "
                     f"{cell('driver_peak_mps2')} | {cell('absorbed_power_w')} | {cell('pitch_rms_deg')} | "
                     f"{r['speed_ratio_per_simulated_s']:.0f}x |")
    lines += ["", "Speed ratio: Chrono's wall time per simulated second over trackride's (trackride warm, one "
              "process; the run ratios are in comparison.json).", ""]
    if cold:
        lines += [f"As a user meets it, a fresh process running `trackride simulate` on {cold['run']} (interpreter, "
                  f"imports, Numba cache, statics, run, outputs) took {cold['trackride_cli_wall_s']:.2f} s against "
                  f"Chrono's {cold['chrono_wall_s']:.0f} s for that run: {cold['ratio']:.0f}x (the interpreter, the "
                  "imports and writing the 1 kHz time series of every signal take most of it).", ""]
    if batch:
        lines += [f"All {batch['runs']} runs in one process ({batch['track_model']}, the first call's compilation "
                  f"and cache load included): trackride {batch['trackride_wall_s']:.1f} s, Chrono "
                  f"{batch['chrono_wall_s']:.0f} s: {batch['ratio']:.0f}x.", ""]
        if "load_average_1min" in batch:
            lo, hi = batch["load_average_1min"]
            shared = (": other work shared the cores, so the times are longer and the ratios lower than on an idle "
                      "machine" if max(lo, hi) > batch["cpu_count"] else "")
            lines += [f"The wall times above were measured with the machine's 1-minute load average at {lo:.1f} and "
                      f"{hi:.1f} (start and end of compare.py) on {batch['cpu_count']} cores{shared}.", ""]
    events = {r["run"]: r["chrono_event"] for r in rows if "chrono_event" in r}
    for run, e in events.items():
        lines += [f"{run}: Chrono's run has an event at COM {e['x_m']:.2f} m (t = {e['t_s']:.3f} s, CG "
                  f"{e['az_cg_mps2']:.0f} m/s²: a thrown track or a contact failure, not ride); both sides are "
                  f"compared up to {EVENT_MARGIN_S:g} s before it, not over the run's "
                  f"{e['window_as_run_m'][0]:g}-{e['window_as_run_m'][1]:g} m.", ""]
    lines += summary_lines(rows, best) + [""]
    lines += goal_lines(rows, six)
    lines += [""] + six_watt_lines(six)
    if budget_md:
        lines += ["", budget_md]
    lines += ["", "## Figures", ""]
    for fname in figures:
        lines.append(f"![{fname}]({fname})")
    return "\n".join(lines) + "\n"


def summary_lines(rows, best):
    """The table with the best track model only (the README's)."""
    out = [f"### Summary ({best} track model)", "",
           "| run | driver RMS ≤30 Hz [m/s²] Chrono / trackride | all | below shoe passing | absorbed power [W] | "
           "peak ≤30 Hz [m/s²] | pitch RMS [deg] |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["track_model"] != best:
            continue
        c = r
        out.append(f"| {r['run']} | {c['chrono_driver_rms_30hz_mps2']:.2f} / {c['trackride_driver_rms_30hz_mps2']:.2f} "
                   f"({_pct(c['rel_driver_rms_30hz_mps2'])}) | {_pct(c['rel_driver_rms_mps2'])} | "
                   f"{_pct(c['rel_driver_rms_below_shoe_mps2'])} | "
                   f"{c['chrono_absorbed_power_w']:.2f} / {c['trackride_absorbed_power_w']:.2f} "
                   f"({_pct(c['rel_absorbed_power_w'])}) | {c['chrono_driver_peak_mps2']:.1f} / "
                   f"{c['trackride_driver_peak_mps2']:.1f} ({_pct(c['rel_driver_peak_mps2'])}) | "
                   f"{c['chrono_pitch_rms_deg']:.2f} / {c['trackride_pitch_rms_deg']:.2f} ({_pct(c['rel_pitch_rms_deg'])}) |")
    return out


def _speed(found):
    """A 6 W speed as text: ``"12.3"`` where it was crossed, else where it lies (nothing is extrapolated)."""
    from trackride.analysis.ride_limit import AT_OR_BELOW, CROSSED

    if found["status"] == CROSSED:
        return f"{found['speed_kmh']:.1f}"
    return "below the lowest speed" if found["status"] == AT_OR_BELOW else "above the highest speed"


def _interval(found):
    iv = found.get("interval_kmh")
    return f"{iv[0]:.1f}-{iv[1]:.1f}" if iv else "—"


def six_watt_lines(six):
    """The report's section on the 6 W speed (``six``: the rows of ``six_watt_course``)."""
    from trackride.analysis.ride_limit import CROSSED

    if not six:
        return []
    central = INTERPOLATIONS[0]
    out = ["## 6 W speed, Chrono interpolated vs trackride", "",
           f"The speed at which the driver's absorbed power reaches NRMM's {LIMIT_W:g} W, on each RMS course "
           "(`six_watt_course`). "
           "One window for every speed of a course: the runs' common stretch, from their start over the shortest "
           "run's window (the runs' own windows differ, and the 6 W speed depends on the stretch: the last columns). "
           f"Chrono's: its absorbed power at its three speeds, interpolated ({central}; the interval is the spread "
           f"of the three interpolations, {', '.join(INTERPOLATIONS)}, `INTERPOLATIONS`, where the choice of the "
           "central one is argued); nothing is extrapolated (a 6 W not bracketed by the runs' speeds is reported "
           "as such). trackride's: `ride_limit` on the same window, vehicle, options, "
           f"sample rate and track model (its runs' speeds as the grid, brentq to {SIX_WATT_TOL_KMH:g} km/h, "
           "check_convergence on). trackride interpolated: its own powers at Chrono's speeds, interpolated the same "
           "way; its difference from its ride_limit speed is the interpolation's error on trackride's curve. Goal "
           f"(issue 25): trackride within {100 * GOAL['six_watt_speed_rel']:g} % of Chrono's interpolated speed.", "",
           "| course | window [m] | track model | Chrono interpolated [km/h] (interval) | trackride, ride_limit [km/h] | "
           "difference | within 5 % | difference across Chrono's interval | trackride interpolated [km/h] (interval) | "
           "its error [km/h] | own windows: Chrono / trackride interpolated [km/h] |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in six:
        tr_ = r.get("trackride")
        err = r.get("interpolation_error_kmh")
        own = (f"{_speed(r['chrono_own_windows'])} / {_speed(r['trackride_own_windows'])}"
               if "trackride_own_windows" in r else "—")
        across = r.get("rel_six_watt_speed_interval")
        across = f"{_pct(across[0])} to {_pct(across[1])}" if across else "—"
        out.append(f"| {r['course']} | {r['window_m'][0]:g}-{r['window_m'][1]:.1f} | {r['track_model']} | "
                   f"{_speed(r['chrono'])} ({_interval(r['chrono'])}) | "
                   f"{_speed(tr_) if tr_ else '—'} | {_pct(r.get('rel_six_watt_speed'))} | "
                   f"{ {True: 'yes', False: 'no'}.get(r.get('within_goal'), '—')} | {across} | "
                   f"{_speed(r['trackride_interpolated'])} ({_interval(r['trackride_interpolated'])}) | "
                   f"{'—' if err is None else f'{err:+.2f}'} | {own} |")
    models = [r["track_model"] for r in six if r["course"] == six[0]["course"]]
    out += ["", "The powers on the window [W] (Chrono; trackride per track model), at the runs' speeds:", "",
            "| course | speeds [km/h] | Chrono | " + " | ".join(models) + " |", "|---|---|---|" + "---|" * len(models)]
    for course in dict.fromkeys(r["course"] for r in six):
        rs = [r for r in six if r["course"] == course]
        out.append(f"| {course} | {', '.join(f'{v:g}' for v in rs[0]['speeds_kmh'])} | "
                   f"{', '.join(f'{p:.2f}' for p in rs[0]['chrono_power_w'])} | "
                   + " | ".join(", ".join(f"{p:.2f}" for p in r["trackride_power_w"]) for r in rs) + " |")
    checks = [r for r in six if "trackride" in r]
    if checks:
        worst = max(abs(x) for r in checks for x in r["ride_limit_vs_runs_power_rel"])
        conv = max(abs(r["trackride"]["numerical"].get("absorbed_power_speed_change_kmh", 0.0)) for r in checks)
        errs = [r["interpolation_error_kmh"] for r in checks if r["interpolation_error_kmh"] is not None]
        by_how = {how: [r["trackride_interpolated"]["by_interpolation"][how] - r["trackride"]["speed_kmh"] for r in checks
                        if r["trackride"]["status"] == CROSSED and r["trackride_interpolated"]["by_interpolation"][how]
                        is not None] for how in INTERPOLATIONS}
        outside = [r for r in checks if r["trackride"]["status"] == CROSSED and r["trackride_interpolated"]["interval_kmh"]
                   and not (r["trackride_interpolated"]["interval_kmh"][0] <= r["trackride"]["speed_kmh"]
                            <= r["trackride_interpolated"]["interval_kmh"][1])]
        if errs:
            out += ["", f"The interpolation's error on trackride's curve (its interpolated speed less its ride_limit "
                    f"speed): {min(errs):+.2f} to {max(errs):+.2f} km/h ("
                    + "; ".join(f"{how} {min(e):+.2f} to {max(e):+.2f}" for how, e in by_how.items() if e)
                    + f" km/h); ride_limit's speed lies outside the "
                    f"interpolations' interval in {len(outside)} of {len(checks)} rows. The interval shows how much the "
                    "choice of interpolation moves the speed, not how far the curve between the runs can be from it: "
                    "Chrono's interpolated speed carries an error of the same kind."]
        out += ["", f"Like for like: ride_limit's power at the runs' speeds (its traverse from the window's start) "
                f"against the comparison's runs (from rest {LEAD_S['default']:g} s before it): within "
                f"{100 * worst:.2g} %. check_convergence (rtol 100 times tighter): the 6 W speed moves by at most "
                f"{conv:.2g} km/h."]
    return out


def goal_lines(rows, six=()):
    """The goal of issue 17, each group with its best track model, and issue 25's for the 6 W speed (``six``:
    the rows of ``six_watt_course``), every track model."""
    out = ["## Against the goal", ""]
    best = best_track_model(rows, "rms")
    for r in (r for r in rows if r["track_model"] == best and r["course"].startswith("rms_course")):
        ok = abs(r["rel_driver_rms_30hz_mps2"]) <= GOAL["rms_rel"] and abs(r["rel_absorbed_power_w"]) <= GOAL[
            "absorbed_power_rel"]
        out.append(f"- {r['run']} ({best}): driver RMS {_pct(r['rel_driver_rms_30hz_mps2'])} (ride band), "
                   f"{_pct(r['rel_driver_rms_mps2'])} (all), {_pct(r['rel_driver_rms_below_shoe_mps2'])} (below shoe "
                   f"passing), absorbed power {_pct(r['rel_absorbed_power_w'])}: {'within' if ok else 'outside'} 15 %")
    best = best_track_model(rows, "halfround")
    for r in (r for r in rows if r["track_model"] == best and r["course"].startswith("halfround_8in")):
        ok = abs(r["rel_driver_peak_mps2"]) <= GOAL["halfround_peak_rel"]
        out.append(f"- {r['run']} ({best}): driver peak {_pct(r['rel_driver_peak_mps2'])}: "
                   f"{'within' if ok else 'outside'} 25 %")
    ratios = [r["speed_ratio_per_simulated_s"] for r in rows]
    if ratios:
        out.append(f"- speed: trackride {min(ratios):.0f}x to {max(ratios):.0f}x faster than Chrono per simulated "
                   f"second (goal {GOAL['speed_ratio']:.0f}x)")
    for r in (r for r in six if "trackride" in r):
        out.append(f"- 6 W speed, {r['course']} ({r['track_model']}): trackride {_speed(r['trackride'])} km/h, Chrono "
                   f"{_speed(r['chrono'])} km/h (interpolated, {_interval(r['chrono'])}): "
                   f"{_pct(r['rel_six_watt_speed'])}, "
                   f"{ {True: 'within', False: 'outside'}.get(r['within_goal'], 'not decidable against')} "
                   f"{100 * GOAL['six_watt_speed_rel']:g} %"
                   + (f" (across Chrono's interval {_pct(r['rel_six_watt_speed_interval'][0])} to "
                      f"{_pct(r['rel_six_watt_speed_interval'][1])})" if r.get("rel_six_watt_speed_interval") else ""))
    return out


def main(argv=None) -> int:
    from trackride.io import atomic_write_bytes, atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=pathlib.Path, help="output folder")
    ap.add_argument("--runs", nargs="*", help="Chrono runs (default: every committed one)")
    ap.add_argument("--track-models", nargs="*", default=list(TRACK_MODELS), choices=TRACK_MODELS)
    ap.add_argument("--no-budget", action="store_true", help="skip the gap budget (budget.py)")
    a = ap.parse_args(argv)
    names = a.runs or [n for n in available_runs() if not n.startswith("budget_")]
    if not names:
        sys.exit(f"no Chrono runs in {RUNS}")
    a.out.mkdir(parents=True, exist_ok=True)
    # a warm-up per track model, so that the wall times are of runs, not of compilation and cache
    # loads (the first call's is recorded apart)
    # the wall times are of a machine others may share: its load average [processes] is recorded beside them
    load_start = os.getloadavg()[0]
    _, meta0 = load_chrono(names[0])
    t0 = time.perf_counter()
    run_trackride(meta0, a.track_models[0])
    first_call_s = time.perf_counter() - t0
    for tm in a.track_models[1:]:
        run_trackride(meta0, tm)
    rows, figures = [], []
    for name in names:
        r, traces = compare_run(name, a.track_models)
        rows += r
        fname = f"psd_{name}.png"
        atomic_write_bytes(a.out / fname, psd_figure(name, traces))
        figures.append(fname)
        if name.startswith("halfround"):
            fname = f"time_{name}.png"
            atomic_write_bytes(a.out / fname, time_figure(name, traces))
            figures.append(fname)
        print(f"{name}: " + ", ".join(f"{x['track_model']} RMS {_pct(x['rel_driver_rms_30hz_mps2'])} "
                                       f"P {_pct(x['rel_absorbed_power_w'])} peak {_pct(x['rel_driver_peak_mps2'])}"
                                       for x in r), flush=True)
    six = []
    for course, course_names in rms_courses(names).items():
        if len(course_names) >= 2:
            t0 = time.perf_counter()
            six += six_watt_course(course_names, a.track_models, rows=rows)
            print(f"6 W speed on {course} ({time.perf_counter() - t0:.1f} s): " + ", ".join(
                f"{x['track_model']} {_speed(x['trackride'])} km/h" for x in six if x["course"] == course)
                  + f"; Chrono {_speed(six[-1]['chrono'])} km/h ({_interval(six[-1]['chrono'])})", flush=True)
    cold_name = next((n for n in names if n.startswith("rms")), names[0])
    _, cold_meta = load_chrono(cold_name)
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        cold_s = cli_cold_run(cold_meta, SUMMARY_TRACK_MODEL, pathlib.Path(tmp) / "run")
    cold = {"run": cold_name, "trackride_cli_wall_s": cold_s, "chrono_wall_s": cold_meta["timing"]["wall_total_s"],
            "ratio": cold_meta["timing"]["wall_total_s"] / cold_s}
    print(f"cold CLI run of {cold_name}: {cold_s:.2f} s, Chrono {cold['chrono_wall_s']:.0f} s: {cold['ratio']:.0f}x")
    budget_md, budget_rows = "", []
    if not a.no_budget:
        from budget import budget_table  # noqa: E402  (validation/chrono/budget.py)

        budget_rows, budget_md = budget_table(track_model="shoes")  # the springs model's budget; the track system's follows it
    best = SUMMARY_TRACK_MODEL
    batch = {"runs": len(names), "track_model": best,
             "trackride_wall_s": first_call_s + sum(r["trackride_wall_s"] for r in rows if r["track_model"] == best),
             "chrono_wall_s": sum(r["chrono_wall_s"] for r in rows if r["track_model"] == best)}
    batch["ratio"] = batch["chrono_wall_s"] / batch["trackride_wall_s"]
    batch["load_average_1min"] = [load_start, os.getloadavg()[0]]  # at the start and the end of compare.py
    batch["cpu_count"] = os.cpu_count()
    print(f"all {len(names)} runs in one process ({best}, first call included): trackride {batch['trackride_wall_s']:.1f} s, "
          f"Chrono {batch['chrono_wall_s']:.0f} s: {batch['ratio']:.0f}x")
    doc = {"preset": PRESET, "model": "exact", "options": TRACKRIDE_OPTIONS, "definitions": __doc__,
           "best_track_model": {g: best_track_model(rows, g) for g in ("rms", "halfround")},
           "summary_track_model": SUMMARY_TRACK_MODEL, "goal": GOAL,
           "trackride_first_call_s": first_call_s, "cold_cli_run": cold, "batch": batch, "rows": rows,
           "six_watt": {"limit_w": LIMIT_W, "interpolations": INTERPOLATIONS, "tol_kmh": SIX_WATT_TOL_KMH, "rows": six},
           "budget": budget_rows}
    atomic_write_text(a.out / "comparison.json", json.dumps(doc, indent=1, default=float) + "\n")
    atomic_write_text(a.out / "report.md", report_md(rows, figures, budget_md, cold, batch, six))
    print(f"wrote {a.out / 'comparison.json'} and {a.out / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    sys.exit(main())
