"""Ride-limit speeds: the speed at which absorbed power reaches 6 W, and the shock peak 2.5 g.

The station (or the vehicle's CG) traverses a fixed stretch of a course (by default the
rough section of a shipped RMS course, 100 m to 404.8 m: the standard 1000 ft; the whole
profile otherwise, with every wheel of a vehicle on it) at constant speed; the run lasts
distance / speed. Two criteria, of the sprung-mass acceleration at the station, or at the
driver's seat of a vehicle (as NRMM assesses a whole vehicle):

* absorbed power, the time mean over the traverse (:func:`trackride.ride.absorbed_power`),
  the criterion of the random (RMS) courses;
* the shock peak after the 30 Hz low-pass (:func:`trackride.ride.shock_peak_g`), the
  criterion of discrete obstacles (the half-round courses).

``criterion="auto"`` (the default) takes absorbed power on a rough course and the shock on
an obstacle course (a profile named ``halfround*``, ``bump*``, ``step*`` or ``ramp*``: the
shipped half-rounds and the generators); ``"both"`` assesses both on every course.

Ride limits are physical questions, so the defaults are the physical options, not the
paper's simplified form: the exact model, the mechanism's lever f1(phi)
(``lever="mechanism"``), the gravity terms restored (``gravity=True``), a unilateral
track (``contact="unilateral"``: wheels lift off) and the stops; a vehicle whose file gives
``cg_height_m`` rides as built (``geometry="as-built"``: its mechanism's geometry, which the
multibody vehicle as built confirms within 0.02 % on the MBT, IFV and M113 presets, where
the notes' conventions are off by up to 10-32 % in pitch peak: docs/vehicle.md), any other
in the notes' geometry (:func:`physical_geometry`).

Search. The metric f(v) is evaluated on the speed grid ``speeds_kmh``. A crossing of the
limit between two grid speeds is bracketed (f(a) < limit <= f(b)) and solved by
:func:`scipy.optimize.brentq` to ``tol_kmh``. The lowest crossing is the ride limit (a
metric that dips back below the limit at higher speed does not lift it). A grid interval
[a, b] whose two ends are below the limit may still hide a band above it. If
|df/dv| <= S on [a, b], any speed v in it has f(v) <= f(a) + S (v - a) and
f(v) <= f(b) + S (b - v), so f(v) <= (f(a) + f(b) + S (b - a)) / 2: when this bound is
below the limit, no band hides there and the interval is cleared; otherwise it is halved
and both halves are examined again, down to ``tol_kmh``. S is ``slope_factor`` (default 2)
times the steepest slope between neighbouring evaluated speeds, updated as points are
added. So a band above the limit narrower than the grid step is found whenever the
metric's slope inside the band stays within ``slope_factor`` times the steepest slope seen
on the grid; a band narrower than ``tol_kmh`` is below the search's resolution. Every loop
is bounded: at most ``max_evaluations`` traverses per criterion and course (a
:class:`RideLimitWarning` says when the refinement stopped there), and brentq at 100
iterations.

If the limit is already reached at the lowest speed tried, the limit is *at or below*
that speed: the result holds the lowest speed with the status ``"at or below"`` and prints
as ``<= v``. If the limit is not reached up to the top of the grid, the speed is None
(status ``"not reached"``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import ride
from ..errors import ParameterError, SimulationError
from .._checks import checked_number
from .._checks import is_finite_number as _finite
from .._checks import is_number as _is_number
from ..solvers.simulate import SeriesRangeWarning
from ..terrain.profile import load_terrain

__all__ = ["RideLimit", "RideLimitWarning", "ride_limit", "course_metrics", "course_metrics_many", "course_criteria", "ride_limit_curve",
           "ride_limits_table", "obstacle_curve", "obstacle_curve_table", "HALFROUND_HEIGHTS_IN", "DEFAULT_SPEEDS_KMH",
           "DEFAULT_CURVE_TERRAINS", "CRITERIA", "PHYSICAL_OPTIONS", "physical_geometry", "physical_options",
           "MIN_TOL_KMH"]

#: The shipped RMS courses and ISO 8608 classes C-F (304.8 m after 100 m of level lead-in, seed 1).
DEFAULT_CURVE_TERRAINS = ("rms-course-1in", "rms-course-2in", "rms-course-4in", "iso8608:C", "iso8608:D", "iso8608:E",
                          "iso8608:F")

DEFAULT_SPEEDS_KMH = tuple(float(v) for v in np.arange(2.0, 82.0, 4.0))

#: The model options of a ride-limit traverse unless given (module docstring).
PHYSICAL_OPTIONS = {"model": "exact", "lever": "mechanism", "gravity": True, "contact": "unilateral", "stops": True}


def physical_geometry(plant):
    """The geometry of the physical options for ``plant`` (a Station or a Vehicle): ``"as-built"`` for a vehicle
    whose file gives ``cg_height_m`` (docs/vehicle.md, "The vehicle as built"), ``"notes"`` for any other vehicle,
    None for a station (which has no hull rotation: it runs the notes' geometry)."""
    if not hasattr(plant, "stations"):
        return None
    return "as-built" if getattr(plant, "cg_height_m", None) is not None else "notes"


def physical_options(plant, options=None) -> dict:
    """``options`` (default :data:`PHYSICAL_OPTIONS`) with the plant's geometry (:func:`physical_geometry`) where
    they give none and the plant has one."""
    out = dict(PHYSICAL_OPTIONS if options is None else options)
    geometry = physical_geometry(plant)
    if out.get("geometry") is None and geometry is not None:
        out["geometry"] = geometry
    return out


#: Which metrics a course is assessed on.
CRITERIA = ("auto", "absorbed-power", "shock", "both")
#: Profile names that mark a discrete-obstacle course (shock criterion under ``criterion="auto"``).
OBSTACLE_PREFIXES = ("halfround", "bump", "step", "ramp")

#: Finest speed tolerance of the search [km/h] (below it, runs differ by less than the integrator's tolerance).
MIN_TOL_KMH = 1e-3
#: Coarsest speed tolerance [km/h].
MAX_TOL_KMH = 10.0

#: Status of one criterion's limit speed.
CROSSED, AT_OR_BELOW, NOT_REACHED, NOT_ASSESSED = "crossed", "at or below", "not reached", "not assessed"


class RideLimitWarning(UserWarning):
    """The ride-limit search stopped refining at its evaluation budget."""


@dataclass
class RideLimit:
    """Ride-limit speeds [km/h] of one station on one course.

    ``absorbed_power_speed_kmh`` / ``shock_speed_kmh``: the speed where the metric reaches
    its limit; with status ``"at or below"`` the lowest speed tried (the limit is at or
    below it); None when ``"not reached"`` on the grid or ``"not assessed"`` on this course.
    """

    terrain: str
    roughness_rms_m: float
    absorbed_power_speed_kmh: float | None
    shock_speed_kmh: float | None
    limit_w: float
    shock_limit_g: float
    grid: list
    absorbed_power_status: str = NOT_ASSESSED
    shock_status: str = NOT_ASSESSED
    options: dict = field(default_factory=dict)
    #: With ``check_convergence``: per crossed criterion, the relative change of its metric at the limit speed
    #: when rerun at a 100 times tighter tolerance (``<criterion>_metric_change``) and the limit speed's shift
    #: it makes, the speed found less the tighter run's [km/h] (``<criterion>_speed_change_kmh``).
    numerical: dict = field(default_factory=dict)

    @property
    def ride_limit_speed_kmh(self):
        """The governing limit: the lower of the two speeds (None if neither is reached)."""
        speeds = [v for v in (self.absorbed_power_speed_kmh, self.shock_speed_kmh) if v is not None]
        return min(speeds) if speeds else None

    def describe(self, criterion: str) -> str:
        """One criterion's limit as text: ``"12.3"``, ``"<= 2"``, ``"not reached"`` or ``"-"`` (not assessed)."""
        speed, status = ((self.absorbed_power_speed_kmh, self.absorbed_power_status) if criterion == "absorbed-power"
                         else (self.shock_speed_kmh, self.shock_status))
        if status == CROSSED:
            return f"{speed:.1f}"
        if status == AT_OR_BELOW:
            return f"<= {speed:g}"
        return "-" if status == NOT_ASSESSED else status


def _positive(name, value, unit, upper=math.inf):
    return checked_number(name, value, unit, upper=upper)


def _traverse(plant, prof, start_m, distance_m):
    """(start [m], distance [m]) of the reference point's traverse (module docstring).

    By default the course's rough section, else the whole profile; for a vehicle the CG's
    traverse is kept so that every wheel stays on the profile (its wheels sit x_i from the CG).
    """
    lo, hi = prof.rough_section_m or (prof.distance_m[0], prof.distance_m[-1])
    xs = [p.x_m for p in plant.stations] if hasattr(plant, "stations") else [0.0]
    if start_m is None:
        start = max(lo, prof.distance_m[0] - min(xs))
    else:
        start = start_m
    if not _finite(start):
        raise ParameterError(f"start_m = {start!r}: must be a finite number [m]", key="start_m", value=start)
    if distance_m is None:
        dist = min(hi, prof.distance_m[-1] - max(xs)) - start
    else:
        dist = distance_m
    if not (_finite(dist) and dist > 0):
        raise ParameterError(f"distance_m = {dist!r}: must be a finite number > 0 [m] (the traverse ends where it starts "
                             "or before)", key="distance_m", value=dist)
    return float(start), float(dist)


def _ride_signal(result):
    """The acceleration ride is judged on [m/s^2]: the driver's seat of a vehicle, the hull at one station."""
    return result["driver_acceleration_mps2"] if "driver_acceleration_mps2" in result.signals \
        else result["bounce_acceleration_mps2"]


def course_metrics_many(plant, terrain, speeds_kmh, *, start_m=None, distance_m=None, model="exact",
                        contact="unilateral", stops=True, lever="mechanism", gravity=True, sample_hz=1000.0,
                        shock_sign="absolute", settle_s=0.0, track_model=None, rtol=None, step_s=None, geometry=None):
    """[(absorbed power [W], shock peak [g])] of one traverse per speed [km/h], run as one batch
    (:func:`trackride.simulate_many`): at the driver's seat of a vehicle, at the hull of a station.

    The traverse covers ``distance_m`` [m] from ``start_m`` [m] (default: the course's
    rough section, else the whole profile, every wheel on it); the physical options by
    default (module docstring). ``shock_sign`` and ``settle_s`` [s] go to the ride metrics
    (:func:`trackride.ride.shock_peak_g`); ``track_model`` chooses how the wheels and track filter
    the ground (:mod:`trackride.envelope`; default the stations' own ``[track]`` model); ``rtol`` (lumped
    models) and ``step_s`` [s] (multibody) the integrator's, default :func:`trackride.simulate`'s; ``geometry`` a
    vehicle's (``"notes"`` or ``"as-built"``), default :func:`physical_geometry`'s.
    """
    from ..solvers.batch import simulate_many
    from ..solvers.simulate import load_plant

    plant = load_plant(plant)
    prof = load_terrain(terrain)
    speeds = [_positive("speed_kmh", v, "km/h") for v in speeds_kmh]
    start, dist = _traverse(plant, prof, start_m, distance_m)
    geometry = physical_geometry(plant) if geometry is None else geometry
    tol = {k: v for k, v in (("rtol", rtol), ("step_s", step_s), ("geometry", geometry)) if v is not None}
    cases = [dict(plant=plant, terrain=prof, speed_kmh=v, duration_s=dist / (v / 3.6), start_m=start, model=model,
                  contact=contact, stops=stops, lever=lever, gravity=gravity, sample_hz=sample_hz,
                  track_model=track_model, **tol) for v in speeds]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SeriesRangeWarning)
        results = simulate_many(cases)
    out = []
    for v, r in zip(speeds, results):
        if isinstance(r, SimulationError):
            raise type(r)(f"speed {v:g} km/h on {prof.name}: {r}", r.time_s, r.partial_result) from r
        if isinstance(r, Exception):
            raise r
        acc = _ride_signal(r)
        out.append((ride.absorbed_power(acc, sample_hz, settle_s=settle_s),
                    ride.shock_peak_g(acc, sample_hz, sign=shock_sign, settle_s=settle_s)))
    return out


def course_metrics(plant, terrain, speed_kmh, **options):
    """(absorbed power [W], shock peak [g]) of one traverse at ``speed_kmh`` [km/h] (:func:`course_metrics_many`)."""
    return course_metrics_many(plant, terrain, [speed_kmh], **options)[0]


def course_criteria(profile, criterion="auto") -> tuple:
    """The criteria a course is assessed on: ("absorbed-power",), ("shock",) or both (module docstring)."""
    if criterion not in CRITERIA:
        raise ParameterError(f"criterion = {criterion!r}: allowed values are {', '.join(CRITERIA)}", key="criterion",
                             value=criterion)
    if criterion == "both":
        return ("absorbed-power", "shock")
    if criterion == "auto":
        return ("shock",) if profile.name.lower().startswith(OBSTACLE_PREFIXES) else ("absorbed-power",)
    return (criterion,)


def _limit_speed(evaluate, speeds, limit, tol_kmh, max_evaluations, slope_factor, what):
    """(speed [km/h] or None, status) of the lowest speed where ``evaluate`` reaches ``limit`` (module docstring)."""
    from scipy.optimize import brentq

    pts = {v: evaluate(v) for v in speeds}
    if pts[speeds[0]] >= limit:
        return speeds[0], AT_OR_BELOW

    def slope_bound():
        vs = sorted(pts)
        slopes = [abs(pts[b] - pts[a]) / (b - a) for a, b in zip(vs, vs[1:])]
        return slope_factor * max(slopes, default=0.0)

    stack = list(zip(speeds[-2::-1], speeds[:0:-1]))  # intervals, the lowest on top
    while stack:
        a, b = stack.pop()
        if pts[b] >= limit:
            if pts[b] == limit:
                return b, CROSSED
            root = brentq(lambda v: evaluate(v) - limit, a, b, xtol=tol_kmh, maxiter=100)
            return float(root), CROSSED
        if b - a <= tol_kmh or 0.5 * (pts[a] + pts[b] + slope_bound() * (b - a)) < limit:
            continue  # cleared: no band above the limit can hide in [a, b]
        if len(pts) >= max_evaluations:
            warnings.warn(f"ride-limit search for {what}: stopped refining at max_evaluations = {max_evaluations}; "
                          f"a band above the limit between {a:g} and {b:g} km/h is not ruled out", RideLimitWarning,
                          stacklevel=4)
            continue
        m = 0.5 * (a + b)
        pts[m] = evaluate(m)
        stack += [(m, b), (a, m)]
    return None, NOT_REACHED


def ride_limit(station, terrain, *, limit_w=6.0, shock_limit_g=2.5, speeds_kmh=DEFAULT_SPEEDS_KMH, tol_kmh=0.1,
               criterion="auto", max_evaluations=200, slope_factor=2.0, check_convergence=False, **options):
    """Ride-limit speeds [km/h] of a station or a vehicle (at the driver's seat) on a course (the search: module docstring).

    ``limit_w`` [W] and ``shock_limit_g`` [g] are the limits; ``speeds_kmh`` the scan grid
    [km/h]; ``tol_kmh`` the speed tolerance (0.001 to 10 km/h); ``criterion`` one of
    :data:`CRITERIA`. ``options`` go to :func:`course_metrics` (start_m, distance_m,
    model, contact, stops, lever, gravity, geometry, sample_hz, shock_sign, settle_s); the
    defaults are the physical options :func:`physical_options` (exact model, mechanism lever,
    gravity, unilateral contact, stops; a vehicle with ``cg_height_m`` as built). ``check_convergence`` reruns the traverse at each limit
    speed found at a 100 times tighter tolerance and fills :attr:`RideLimit.numerical`.
    """
    from ..solvers.simulate import load_plant

    st = load_plant(station)
    prof = load_terrain(terrain)
    limit_w = _positive("limit_w", limit_w, "W")
    shock_limit_g = _positive("shock_limit_g", shock_limit_g, "g")
    if not (_is_number(tol_kmh) and MIN_TOL_KMH <= tol_kmh <= MAX_TOL_KMH):
        raise ParameterError(f"tol_kmh = {tol_kmh!r}: allowed {MIN_TOL_KMH:g} to {MAX_TOL_KMH:g} [km/h]", key="tol_kmh",
                             value=tol_kmh)
    tol_kmh = float(tol_kmh)
    if not (_is_number(slope_factor) and 1.0 <= slope_factor <= 100.0):
        raise ParameterError(f"slope_factor = {slope_factor!r}: allowed 1 to 100", key="slope_factor", value=slope_factor)
    try:
        speeds = sorted({float(_positive("speeds_kmh", v, "km/h")) for v in speeds_kmh})
    except TypeError:
        raise ParameterError(f"speeds_kmh = {speeds_kmh!r}: must be a sequence of speeds [km/h]", key="speeds_kmh",
                             value=speeds_kmh) from None
    except ParameterError as exc:
        raise ParameterError(f"speeds_kmh = {speeds_kmh!r}: every speed must be a finite number > 0 [km/h] ({exc.value!r} "
                             "is not)", key="speeds_kmh", value=exc.value) from None
    if not speeds:
        raise ParameterError(f"speeds_kmh = {speeds_kmh!r}: need at least one speed [km/h]", key="speeds_kmh",
                             value=speeds_kmh)
    if not (_is_number(max_evaluations) and int(max_evaluations) == max_evaluations
            and len(speeds) <= max_evaluations <= 10000):
        raise ParameterError(f"max_evaluations = {max_evaluations!r}: allowed an integer from the number of speeds "
                             f"({len(speeds)}) to 10000", key="max_evaluations", value=max_evaluations)
    criteria = course_criteria(prof, criterion)
    opts = physical_options(st, {**PHYSICAL_OPTIONS, **options})
    cache = dict(zip(speeds, course_metrics_many(st, prof, speeds, **opts)))  # the grid, in one parallel batch

    def metrics_at(v):
        if v not in cache:
            cache[v] = course_metrics(st, prof, v, **opts)
        return cache[v]

    found = {}
    for name, limit, index in (("absorbed-power", limit_w, 0), ("shock", shock_limit_g, 1)):
        found[name] = (_limit_speed(lambda v, i=index: metrics_at(v)[i], speeds, limit, tol_kmh, int(max_evaluations),
                                    float(slope_factor), f"{name} on {prof.name}")
                       if name in criteria else (None, NOT_ASSESSED))
    numerical = _numerical_check(st, prof, opts, found, cache, metrics_at) if check_convergence else {}
    evaluated = [{"speed_kmh": v, "absorbed_power_w": a, "shock_peak_g": s} for v, (a, s) in sorted(cache.items())]
    (ap_speed, ap_status), (shock_speed, shock_status) = found["absorbed-power"], found["shock"]
    return RideLimit(prof.name, prof.detrended_rms(), ap_speed, shock_speed, limit_w, shock_limit_g, evaluated,
                     absorbed_power_status=ap_status, shock_status=shock_status, options=opts, numerical=numerical)


def _numerical_check(plant, prof, opts, found, cache, metrics_at):
    """:attr:`RideLimit.numerical`: each crossed limit's metric rerun at a 100 times tighter tolerance."""
    from ..solvers.simulate import tighter_settings

    tight = tighter_settings(opts.get("model"), opts.get("rtol"), opts.get("step_s"))
    out = {}
    for name, index in (("absorbed-power", 0), ("shock", 1)):
        speed, status = found[name]
        if status != CROSSED:
            continue
        base = metrics_at(speed)[index]
        value = course_metrics(plant, prof, speed, **{**opts, **tight})[index]
        key = name.replace("-", "_")
        out[f"{key}_metric_change"] = (base - value) / abs(value) if value else 0.0
        # the tighter run's crossing: its metric differs by (value - base) at the speed found; the local slope
        # of the metric (its two nearest evaluations either side) turns that into a speed
        vs = sorted(cache)
        lo = max((v for v in vs if v < speed), default=None)
        hi = min((v for v in vs if v > speed), default=None)
        slope = ((cache[hi][index] - cache[lo][index]) / (hi - lo)) if lo is not None and hi is not None else 0.0
        out[f"{key}_speed_change_kmh"] = (value - base) / slope if slope else float("nan")
    out.update({f"check_{k}": v for k, v in tight.items()})
    return out


def _curve_terrain(name):
    if isinstance(name, str) and name.startswith("iso8608:"):
        from ..terrain.profile import iso8608

        return iso8608(name.split(":", 1)[1], 304.8, lead_in_m=100.0, seed=1)
    return load_terrain(name)


def ride_limit_curve(station, terrains=DEFAULT_CURVE_TERRAINS, **kwargs):
    """Ride-limit speeds across courses of rising roughness: one :class:`RideLimit` per terrain.

    ``terrains`` are shipped names, CSV paths, Profiles, or ``"iso8608:X"`` for a generated
    ISO 8608 class-X course. ``kwargs`` go to :func:`ride_limit`.
    """
    return [ride_limit(station, _curve_terrain(t), **kwargs) for t in terrains]


#: The shipped half-round obstacles [in] (Project Chrono's; no 4 or 12 in profile is published with them).
HALFROUND_HEIGHTS_IN = (2, 6, 8, 10, 14, 16)


def obstacle_curve(plant, heights_in=HALFROUND_HEIGHTS_IN, **kwargs):
    """The shock ride limit (2.5 g by default) against half-round obstacle height: [(height [in], RideLimit)].

    Each obstacle is the shipped ``halfround-<h>in`` profile; ``kwargs`` go to :func:`ride_limit`
    (with ``criterion="shock"``), ``track_model`` among them (how the wheels and track filter
    the obstacle: :mod:`trackride.envelope`).
    """
    return [(float(h), ride_limit(plant, load_terrain(f"halfround-{h:g}in"), criterion="shock", **kwargs))
            for h in heights_in]


def obstacle_curve_table(curves):
    """The obstacle curves ({label: obstacle_curve(...)}) as a pandas DataFrame."""
    import pandas as pd

    return pd.DataFrame([{"track": label, "height_in": h, "shock_speed_kmh": lim.shock_speed_kmh,
                          "shock_status": lim.shock_status, "shock_limit_g": lim.shock_limit_g}
                         for label, curve in curves.items() for h, lim in curve])


def ride_limits_table(limits):
    """The ride limits as a pandas DataFrame, one row per course (speeds [km/h], limits [W], [g])."""
    import pandas as pd

    return pd.DataFrame([{
        "terrain": lim.terrain, "roughness_rms_m": lim.roughness_rms_m,
        "absorbed_power_speed_kmh": lim.absorbed_power_speed_kmh, "shock_speed_kmh": lim.shock_speed_kmh,
        "limit_w": lim.limit_w, "shock_limit_g": lim.shock_limit_g,
        "absorbed_power_status": lim.absorbed_power_status, "shock_status": lim.shock_status,
        "ride_limit_speed_kmh": lim.ride_limit_speed_kmh,
        **{f"numerical_{k}": v for k, v in lim.numerical.items() if not k.startswith("check_")},
    } for lim in limits])
