"""Event location at the kinks of the force laws, convergence with wheels lifting off, and the mirror image.

What is held here (issue 24):

* every located event is where its switching function, recomputed here from the sampled state by code of
  this file (the station's parameters and the arm's geometry, not the integrator's row), crosses zero: the
  crossing found from samples at the event time +- 10 us agrees with the logged time within 1e-9 s, in the
  compiled engine and in the SciPy engine;
* where nothing crosses a kink, event location changes nothing (within 1e-6);
* a symmetric vehicle over two different tracks, and over the same tracks swapped, is its own mirror image:
  bounce and pitch within 0.2 % RMS and 1 % peak, the roll mirrored (hypothesis: both suspension families,
  stops on and off, light damping that lets wheels lift off);
* the default run, wheels lifting off, is within 1 % RMS and 2 % peak of the SciPy engine at rtol 1e-11.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import trackride as tr
from trackride._jit import HAVE_NUMBA
from trackride.physics import switches as sw
from trackride.solvers.fast import integrate_model
from trackride.solvers.inputs import ground_inputs
from trackride.solvers.scipy_engine import integrate_scipy
from trackride.solvers.simulate import prepare, run_setup

sys.path.insert(0, str(Path(__file__).parent))
import symmetric_vehicles as sv  # noqa: E402

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed")
DATA = Path(__file__).parent / "data"
PHYSICAL = dict(model="exact", contact="unilateral", gravity=True, lever="mechanism")
DEV = os.environ.get("HYPOTHESIS_PROFILE") == "dev"


def _hard_vehicle():
    """The symmetric 5 x 2 torsion-bar vehicle with two undamped axles (tests/data): its wheels hop."""
    return tr.load_vehicle(DATA / "symmetric-torsion-5x2.toml")


def _courses():
    return sv.course("rms-course-2in", 1.5, "rms-3in"), sv.course("rms-course-1in", 1.5, "rms-1.5in")


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


# ---- the switching functions, written here from the stations' parameters ------------------------------------


def _independent_switch(vehicle_or_station, mdl, k, z, w):
    """Switching function ``k`` at state ``z`` and ground inputs ``w``, from the station's parameters and the
    static equilibrium (not the compiled row): track compression [m] and the stops' clearances [rad]."""
    i, kind = divmod(k, sw.N_SWITCH)
    n, nh = mdl.n_stations, mdl.nh
    nq = n + nh
    eq = mdl.equilibria[i]
    st = mdl.stations[i]
    phi_l = z[nq + i]
    if kind == sw.SW_TRACK:
        if nh == 3:
            p = vehicle_or_station.stations[i]
            hull = z[nq + n] - p.x_m * z[nq + n + 1] + p.y_m * z[nq + n + 2]
        else:
            hull = z[nq + n]
        L, rho = st.arm_length_m, eq.rho_l_rad
        rise = L * (math.cos(rho) - math.cos(rho + phi_l))  # Sect. 5.2 of the paper
        return eq.track_load_n / st.track_stiffness_n_per_m - (hull + rise - w[i])
    if kind == sw.SW_REBOUND:
        return phi_l + eq.phi_st_rad  # the rebound stop at full rebound, phi = 0
    if kind == sw.SW_BUMP:
        return st.bump_stop_angle_rad - eq.phi_st_rad - phi_l
    raise AssertionError(f"no independent form for switching function kind {kind}")


def _logged_run(plant, left, right, speed, duration, start, engine, **options):
    job = _quiet(prepare, plant, left, terrain_right=right, speed_kmh=speed, duration_s=duration, start_m=start,
                 engine=engine, **options)
    mdl, T, W, z0 = job[0], job[1], job[2], job[3]
    U, t, _ = run_setup(mdl, T, z0, 1000.0, engine, "DOP853", job[7], job[10], False)
    integrate = integrate_model if engine == "fast" else integrate_scipy
    Z, D, filled, err, counts = integrate(mdl, T, W, U, z0, t, rtol=job[7], event_log=100_000)
    assert err is None and filled == t.size
    return mdl, T, W, U, z0, job[7], counts, integrate


@pytest.mark.parametrize("engine", ["fast", "scipy"])
def test_located_events_are_zeros_of_their_switching_functions(engine):
    if engine == "fast" and not HAVE_NUMBA:
        pytest.skip("numba not installed")
    veh = _hard_vehicle()
    left, right = _courses()
    mdl, T, W, U, z0, rtol, counts, integrate = _logged_run(veh, left, right, 15.0, 2.5, 120.0, engine,
                                                            **{**PHYSICAL, "gravity": False})
    ev = counts.events
    assert counts.events_located == ev.shape[0] > 20  # wheels lift off and touch down, arms meet their stops
    kinds = {int(k) % sw.N_SWITCH for k in ev[:, 1]}
    assert sw.SW_TRACK in kinds
    checkable = [(t, int(k)) for t, k in ev if int(k) % sw.N_SWITCH in (sw.SW_TRACK, sw.SW_REBOUND, sw.SW_BUMP)]
    # the solution sampled at and either side of each event: the steps do not depend on the sample times
    delta = 1e-7
    times = np.unique(np.concatenate([[t - delta, t, t + delta] for t, _ in checkable]))
    times = np.concatenate([[T[0]], times[(times > T[0]) & (times < T[-1])]])  # the runs sample from the start
    Z, D, filled, err, again = integrate(mdl, T, W, U, z0, times, rtol=rtol, event_log=100_000)
    assert err is None and filled == times.size
    np.testing.assert_array_equal(again.events, ev)  # the same run, step for step
    w_at = np.column_stack([np.interp(times, T, W[:, c]) for c in range(W.shape[1])])
    worst, n_checked = 0.0, 0
    for t_e, k in checkable:
        j = np.searchsorted(times, t_e)
        if j < 1 or j + 1 >= times.size or times[j] != t_e or times[j - 1] != t_e - delta:
            continue
        g = [_independent_switch(veh, mdl, k, Z[i], w_at[i]) for i in (j - 1, j, j + 1)]
        assert g[0] * g[2] < 0.0, f"switching function {mdl.switch_label(k)} does not change sign at t = {t_e}"
        # the root of the parabola through the three samples (the curvature's part over 0.1 us is below 1e-12 s)
        a, b, c = (g[2] - 2 * g[1] + g[0]) / (2 * delta**2), (g[2] - g[0]) / (2 * delta), g[1]
        dt = -c / b if abs(a * c) < 1e-6 * b * b else (-b + np.sign(b) * np.sqrt(b * b - 4 * a * c)) / (2 * a)
        worst = max(worst, abs(dt))
        n_checked += 1
    assert n_checked > 0.9 * len(checkable)
    assert worst < 1e-9, f"a located event is {worst:.3g} s from its switching function's zero"


def _table_station():
    """A torsion-bar station with a tabulated bar (a knot every 4 deg) and a tabulated telescopic damper."""
    from trackride.params.station import load_station
    from trackride.params.torsion_bar import torsion_station_from_mapping

    base = load_station("torsion-bar-mbt-station")
    angles = np.arange(0.0, 53.0, 4.0)
    moments = 2.6e3 + 3.79e4 * np.radians(angles) * (1.0 + 0.3 * np.radians(angles))
    table = {k: v for k, v in base.to_file_mapping().items() if k not in ("torsion_stiffness_nm_per_rad",
                                                                          "torsion_preload_nm")}
    table.update(torsion_moment_table=[[a, m] for a, m in zip(angles, moments)], rotary_damping_nms_per_rad=0.0,
                 damper={"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3],
                         "force_velocity_table": [[-1.0, -1.2e4], [-0.3, -6.0e3], [-0.05, -1.5e3], [0.0, 0.0],
                                                  [0.05, 8.0e2], [0.3, 3.0e3], [1.0, 6.0e3]]})
    return torsion_station_from_mapping(table, "table station")


def _damper_rate(station, phi, rate):
    """The telescopic damper's compression rate [m/s], from its two points (x forward, z up from the pivot; the arm
    point turns with the arm, docs/formats.md)."""
    (hx, hz), (ax, az) = station.damper.hull_point_m, station.damper.arm_point_m
    c, s_ = math.cos(phi), math.sin(phi)
    px, pz = c * ax + s_ * az, -s_ * ax + c * az
    dpx, dpz = (-s_ * ax + c * az) * rate, (-c * ax - s_ * az) * rate
    return -((px - hx) * dpx + (pz - hz) * dpz) / math.hypot(px - hx, pz - hz)


@needs_numba
def test_table_knots_are_located_where_the_tables_change_piece():
    st_ = _table_station()
    knots_phi = [a for a, _ in st_.torsion_moment_table]
    knots_v = list(st_.damper.law.velocities_mps)
    mdl, T, W, U, z0, rtol, counts, integrate = _logged_run(st_, "rms-course-4in", None, 25.0, 3.0, 110.0, "fast",
                                                            model="exact", contact="unilateral")
    # (at rest the damper's rate sits on its table's knot at 0: leaving it at the start is an event too, not
    # checked here: no sample before it)
    ev = [(t, int(k)) for t, k in counts.events if int(k) % sw.N_SWITCH in (sw.SW_SPRING_KNOT, sw.SW_DAMPER_KNOT)
          and t > 1e-6]
    kinds = {k % sw.N_SWITCH for _, k in ev}
    assert kinds == {sw.SW_SPRING_KNOT, sw.SW_DAMPER_KNOT}, counts.events_located
    delta = 1e-7
    times = np.unique(np.concatenate([[T[0]]] + [[t - delta, t, t + delta] for t, _ in ev]))
    Z, D, filled, err, _ = integrate(mdl, T, W, U, z0, times, rtol=rtol)
    assert err is None
    phi_st = mdl.equilibria[0].phi_st_rad
    worst = 0.0
    for t_e, k in ev:
        j = int(np.searchsorted(times, t_e))
        phis = phi_st + Z[j - 1:j + 2, 2]
        if k % sw.N_SWITCH == sw.SW_SPRING_KNOT:
            x = phis
            knots = knots_phi
        else:
            x = np.array([_damper_rate(st_, p, r) for p, r in zip(phis, Z[j - 1:j + 2, 0])])
            knots = knots_v
        knot = min(knots, key=lambda q: abs(q - x[1]))
        g = x - knot
        assert g[0] * g[2] < 0.0, f"no knot crossed at t = {t_e} ({mdl.switch_label(k)})"
        worst = max(worst, abs(g[1] / ((g[2] - g[0]) / (2 * delta))))
    assert worst < 1e-9


@needs_numba
def test_events_change_nothing_where_no_kink_is_crossed():
    st = tr.load_station("representative-mbt")
    args = dict(speed_kmh=20.0, duration_s=5.0, start_m=100.0, model="exact", contact="unilateral")
    job = prepare(st, "rms-course-1in", **args)
    mdl, T, W, z0 = job[0], job[1], job[2], job[3]
    U, t, _ = run_setup(mdl, T, z0, 1000.0, "fast", "DOP853", job[7], job[10], False)
    on = integrate_model(mdl, T, W, U, z0, t, job[7], events=True)
    off = integrate_model(mdl, T, W, U, z0, t, job[7], events=False)
    assert on[4].events_located == 0 and on[4].event_cuts == 0
    scale = np.max(np.abs(off[1]), axis=0) + 1e-12
    assert np.max(np.abs(on[1] - off[1]) / scale) <= 1e-6
    r = tr.simulate(st, "rms-course-1in", **args)
    assert r.summary["events_located"] == 0 and r.summary["liftoff_s"] == 0.0 and r.summary["stop_contact_s"] == 0.0


@needs_numba
def test_both_engines_locate_the_same_events():
    """The compiled Dormand-Prince engine and the SciPy engine (DOP853, Brent's method) find the same kinks at
    the same times, once both are converged (rtol 1e-10): event for event, within 1e-6 s."""
    veh = _hard_vehicle()
    left, right = _courses()
    logs = []
    for engine in ("fast", "scipy"):
        *_, counts, _ = _logged_run(veh, left, right, 15.0, 2.5, 120.0, engine, rtol=1e-10,
                                    **{**PHYSICAL, "gravity": False})
        logs.append(counts.events)
    fast, ref = logs
    assert fast.shape[0] > 100 and abs(fast.shape[0] - ref.shape[0]) <= 0.01 * ref.shape[0]

    def matched(a, b):
        """The events of ``a`` with an event of ``b`` of the same function within 1e-6 s."""
        return sum(np.any((b[:, 1] == k) & (np.abs(b[:, 0] - t) < 1e-6)) for t, k in a)

    # a contact that touches and leaves inside one step can escape either engine's interior look (it looks at
    # three points): at most 1 % of the events may be the one's alone
    assert matched(fast, ref) >= 0.99 * fast.shape[0] and matched(ref, fast) >= 0.99 * ref.shape[0]
    kinds = {int(k) % sw.N_SWITCH for k in fast[:, 1]}
    assert {sw.SW_TRACK, sw.SW_DAMPER_RATE, sw.SW_BLOWOFF} <= kinds  # lift-off, and the bilinear damper's kinks
    r = _quiet(tr.simulate, veh, left, terrain_right=right, speed_kmh=15.0, duration_s=2.5, start_m=120.0,
               **{**PHYSICAL, "gravity": False})
    assert r.summary["events_located"] > 100


# ---- mirror image and convergence on generated symmetric vehicles --------------------------------------------

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@st.composite
def symmetric_cases(draw):
    family = draw(st.sampled_from(sv.FAMILIES))
    n_axles = draw(st.integers(4, 7))
    axles = []
    for k in range(n_axles):
        light = draw(st.booleans()) if k not in (0, n_axles - 1) else False
        axles.append({"damping": draw(st.floats(0.0, 0.1)) if light else draw(st.floats(0.4, 1.2)),
                      "mass": draw(st.floats(0.8, 1.3)), "spring": draw(st.floats(0.9, 1.1))})
    if not any(a["damping"] <= 0.1 for a in axles):  # at least one lightly damped axle: its wheels hop
        axles[1]["damping"] = draw(st.floats(0.0, 0.1))
    table = sv.vehicle_table(family, axles, draw(st.floats(0.7, 0.95)), draw(st.floats(-0.06, 0.06)),
                             draw(st.floats(3000.0, 4200.0)))
    names = ["rms-course-1in", "rms-course-2in", "rms-course-4in"]
    i = draw(st.integers(0, 2))
    j = draw(st.sampled_from([x for x in range(3) if x != i]))
    left = sv.course(names[i], draw(st.floats(0.8, 1.5)))
    right = sv.course(names[j], draw(st.floats(0.8, 1.5)))
    return dict(table=table, left=left, right=right, speed_kmh=draw(st.floats(8.0, 22.0)),
                stops=draw(st.booleans()), start_m=draw(st.floats(105.0, 300.0)))


def _vehicle(case):
    from trackride.params.vehicle import vehicle_from_mapping

    try:
        return vehicle_from_mapping(case["table"], "generated symmetric vehicle")
    except tr.EquilibriumError:
        hypothesis.reject()


def _run_case(case, vehicle, swap=False, duration=3.0, **kw):
    l, r = (case["right"], case["left"]) if swap else (case["left"], case["right"])
    try:
        return _quiet(tr.simulate, vehicle, l, terrain_right=r, speed_kmh=case["speed_kmh"], duration_s=duration,
                      start_m=case["start_m"], stops=case["stops"], **PHYSICAL, **kw)
    except (tr.KinematicsError, tr.GasVolumeExhaustedError):  # without stops a strut may pass its dead point
        hypothesis.reject()


def _assert_mirror(a, b):
    for key in ("bounce_acceleration_mps2", "pitch_acceleration_radps2", "roll_acceleration_radps2"):
        x, y = a[key], b[key]
        sign = -1.0 if key.startswith("roll") else 1.0
        rx, ry = np.sqrt(np.mean(x**2)), np.sqrt(np.mean(y**2))
        assert abs(ry / rx - 1.0) < 2e-3, f"{key}: RMS {rx:.6g} against {ry:.6g} mirrored"
        px, py = np.max(np.abs(x)), np.max(np.abs(y))
        assert abs(py / px - 1.0) < 1e-2, f"{key}: peak {px:.6g} against {py:.6g} mirrored"
        assert np.sqrt(np.mean((x - sign * y) ** 2)) < 1e-2 * rx, f"{key}: the swapped run is not its mirror image"


@needs_numba
@settings(max_examples=40 if DEV else 4, deadline=None)
@given(symmetric_cases())
def test_generated_symmetric_vehicles_mirror_over_swapped_tracks(case):
    vehicle = _vehicle(case)
    a = _run_case(case, vehicle)
    b = _run_case(case, vehicle, swap=True)
    _assert_mirror(a, b)


@needs_numba
def test_hard_vehicle_mirrors_and_converges_at_the_defaults():
    """The issue's vehicle: two undamped axles whose wheels hop, 3-in and 1.5-in courses, 10 km/h without the
    gravity terms (the hardest setting measured: benchmarks/convergence.py)."""
    veh = _hard_vehicle()
    left, right = _courses()
    args = dict(speed_kmh=10.0, duration_s=4.0, start_m=125.0, stops=True, **{**PHYSICAL, "gravity": False})
    a = _quiet(tr.simulate, veh, left, terrain_right=right, **args)
    b = _quiet(tr.simulate, veh, right, terrain_right=left, **args)
    assert a.summary["liftoff_s"] > 0.5 and a.summary["events_located"] > 50
    _assert_mirror(a, b)
    ref = _quiet(tr.simulate, veh, left, terrain_right=right, engine="scipy", rtol=1e-11, **args)
    _assert_converged(a.summary, ref.summary)


def _assert_converged(s, ref):
    for key, tol in (("rms_acceleration_mps2", 0.01), ("driver_rms_acceleration_mps2", 0.01),
                     ("rms_pitch_acceleration_radps2", 0.01), ("peak_acceleration_mps2", 0.02),
                     ("driver_peak_acceleration_mps2", 0.02), ("peak_pitch_rad", 0.02)):
        assert abs(s[key] / ref[key] - 1.0) < tol, f"{key}: {s[key]:.6g} against the converged {ref[key]:.6g}"


@needs_numba
@settings(max_examples=20 if DEV else 2, deadline=None)
@given(symmetric_cases())
def test_generated_lift_off_runs_converge_at_the_defaults(case):
    vehicle = _vehicle(case)
    a = _run_case(case, vehicle)
    ref = _run_case(case, vehicle, engine="scipy", rtol=1e-11)
    _assert_converged(a.summary, ref.summary)


@needs_numba
def test_the_controlled_loop_locates_events_too():
    """The closed loop steps the same kernel period by period: its runs locate and count the kinks as well."""
    veh = tr.load_vehicle("torsion-bar-mbt")  # its middle wheels hop on the 4-in course
    args = dict(speed_kmh=20.0, duration_s=2.0, start_m=110.0, **PHYSICAL)
    r = _quiet(tr.simulate, veh, "rms-course-4in", controller="skyhook", **args)
    assert r.summary["events_located"] > 10 and r.summary["liftoff_s"] > 0.0
