"""Whole-vehicle statics on vehicles as users build them: uneven stations, the CG off the centroid, per-side
values, one-sided entries. Each generated vehicle is held against the independent energy-minimum solve of
tests/reference_statics.py; where trackride finds no rest, the reference must find none inside the strokes
either, and the error is one line that names the station or the support."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import trackride as tr
from trackride.errors import EquilibriumError
from trackride.params.vehicle import vehicle_from_mapping

try:
    from hypothesis import assume, given, settings
    from hypothesis import strategies as st
except ImportError:  # a test dependency: without it the two generated tests are skipped, the other six still run
    st = None

sys.path.insert(0, str(Path(__file__).parent))
import reference_statics as rs  # noqa: E402

#: Agreement asked of the statics (issue 15): attitude and arm angles [deg], loads (relative).
ATTITUDE_DEG, LOADS_REL = 1e-4, 1e-6
#: The largest relative residual of the reference's stationarity at which its point is a rest.
REST_RELATIVE_RESIDUAL = 1e-9


def _generated(strategies, **options):
    """Hypothesis's ``settings(**options)`` and ``given(*strategies())`` on a test; a skip where hypothesis is
    missing (``strategies`` is called only where it is installed)."""
    if st is None:
        return pytest.mark.skip(reason="hypothesis is not installed (the test extra)")
    return lambda test: settings(**options)(given(*strategies())(test))


def _table(axles, spacing, cg_share, alpha_deg, hull_per_station, width=3.0):
    """A [vehicle] table: ``axles`` is a list of entries (dicts of overrides, each with its 'sides')."""
    n_axle = len(axles)
    base = 0.5 * (n_axle - 1) * spacing
    wheelbase = 2 * base
    shift = cg_share * wheelbase  # the stations' centroid lies this far behind the CG (CG ahead: > 0)
    entries = []
    n_stations = 0
    for k, sides in enumerate(axles):
        x = base - k * spacing - shift
        for side_entry in sides:
            entry = {"x_m": x, "arm_angle_rebound_deg": alpha_deg, **side_entry}
            n_stations += len(entry["sides"])
            entries.append(entry)
    return {"name": "generated", "hull_mass_kg": hull_per_station * n_stations, "pitch_inertia_kgm2": 2.0e5,
            "roll_inertia_kgm2": 7.0e4, "track_width_m": width, "driver_x_m": 2.0, "driver_y_m": 0.5,
            "station_file": "representative-mbt", "station": entries}


def _issue_table():
    """Issue 15's vehicle: 6 stations a side 0.85 m apart, the CG 0.1 m ahead of their centroid, the first pair at
    14.5 MPa and the others at 13 MPa, lighter dampers on pairs 3-5, steep arms (40 deg at full rebound)."""
    axles = []
    for k in range(6):
        values = {"charging_pressure_pa": 14.5e6 if k == 0 else 13.0e6}
        if 2 <= k <= 4:
            values["damping_ns_per_m"] = 1.5e5
        axles.append([{"sides": ["left", "right"], **values}])
    return _table(axles, spacing=0.85, cg_share=0.1 / (5 * 0.85), alpha_deg=40.0, hull_per_station=3400.0)


def _station_values(draw):
    return {"charging_pressure_pa": draw(st.floats(9.5e6, 15.5e6)),
            "track_stiffness_n_per_m": draw(st.floats(1.3e6, 2.6e6)),
            "damping_ns_per_m": draw(st.floats(0.8e5, 3.5e5)),
            "unsprung_mass_kg": draw(st.floats(200.0, 450.0))}


def _vehicles(draw):
    n_axle = draw(st.integers(4, 8))
    axles = []
    for _ in range(n_axle):
        kind = draw(st.sampled_from(["pair", "per-side", "per-side", "one-side"]))
        if kind == "pair":
            axles.append([{"sides": ["left", "right"], **_station_values(draw)}])
        elif kind == "per-side":
            axles.append([{"sides": ["left"], **_station_values(draw)}, {"sides": ["right"], **_station_values(draw)}])
        else:  # a station on one side only (an uneven count a side)
            axles.append([{"sides": [draw(st.sampled_from(["left", "right"]))], **_station_values(draw)}])
    # keep both sides at both ends, so the support is a real outline in plan
    axles[0] = [{"sides": ["left", "right"], **_station_values(draw)}]
    axles[-1] = [{"sides": ["left", "right"], **_station_values(draw)}]
    return _table(axles, spacing=draw(st.floats(0.7, 1.0)), cg_share=draw(st.floats(-0.10, 0.10)),
                  alpha_deg=draw(st.floats(35.0, 60.0)), hull_per_station=draw(st.floats(3000.0, 4300.0)))


def vehicles():
    """Vehicles as users build them: 4 to 8 axle positions of pairs, per-side values and one-sided stations."""
    return st.composite(_vehicles)()


def _check_against_reference(table, lever):
    try:
        vehicle = vehicle_from_mapping(table, "generated vehicle")
        eq = vehicle.equilibrium_for(lever)
    except EquilibriumError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg
        # the same physics posed as an energy minimum must find no rest inside the strokes either: no stationary
        # point (a minimiser that stops short of one, 0.8 % off balance on one generated vehicle whose arms
        # fold near their rebound stops, has found none; trackride's Newton descends from there to the rest on
        # the stop)
        stations = _placed_without_statics(table)
        ref = rs.reference_resting_pose(stations, lever)
        assert ref is None or ref["max_relative_residual"] > REST_RELATIVE_RESIDUAL, \
            f"trackride found no rest, the reference did: {msg}"
        return None
    ref = rs.reference_resting_pose(vehicle, lever)
    assert ref is not None, "the reference finds no interior rest where trackride found one"
    assert ref["max_relative_residual"] < REST_RELATIVE_RESIDUAL
    assert math.degrees(abs(eq.pitch_rad - ref["pitch_rad"])) < ATTITUDE_DEG
    assert math.degrees(abs(eq.roll_rad - ref["roll_rad"])) < ATTITUDE_DEG
    phi = np.array([e.phi_st_rad for e in eq.stations])
    assert np.max(np.degrees(np.abs(phi - ref["phi_rad"]))) < ATTITUDE_DEG
    loads = np.array([e.track_load_n for e in eq.stations])
    np.testing.assert_allclose(loads, ref["track_load_n"], rtol=LOADS_REL)
    assert eq.residual <= 1e-9
    return eq


class _Unsolved:
    """The generated vehicle's parts without trackride's statics (which raised), for the reference."""

    def __init__(self, vehicle_like):
        self.__dict__.update(vehicle_like)


def _placed_without_statics(table):
    """Build the stations and placements as vehicle_from_mapping does, skipping the Vehicle's own statics."""
    from trackride.params import vehicle as vmod

    captured = {}
    original = vmod.Vehicle.__post_init__

    def keep(self):
        captured["v"] = self

    vmod.Vehicle.__post_init__ = keep
    try:
        vehicle_from_mapping(table, "generated vehicle")
    finally:
        vmod.Vehicle.__post_init__ = original
    v = captured["v"]
    return _Unsolved({"hull_mass_kg": v.hull_mass_kg, "pitch_inertia_kgm2": v.pitch_inertia_kgm2,
                      "roll_inertia_kgm2": v.roll_inertia_kgm2, "gravity_mps2": v.stations[0].station.gravity_mps2,
                      "driver_x_m": v.driver_x_m, "driver_y_m": v.driver_y_m, "stations": v.stations})


@_generated(lambda: (vehicles(), st.sampled_from(["constant", "mechanism"])),
            max_examples=300 if os.environ.get("HYPOTHESIS_PROFILE") == "dev" else 30, deadline=None)
def test_generated_uneven_vehicles_rest_where_the_energy_minimum_is(table, lever):
    _check_against_reference(table, lever)


def test_the_issue_vehicle_rests_nose_down_with_every_arm_inside_its_stroke():
    """Issue 15: 6 stations a side 0.85 m apart, the CG 0.1 m ahead of their centroid, the first pair at 14.5 MPa
    and the others at 13 MPa, lighter dampers on 3-5: the old Newton walked to a root past full rebound."""
    table = _issue_table()
    for lever in ("constant", "mechanism"):
        eq = _check_against_reference(table, lever)
        assert eq is not None and eq.pitch_rad > 0.0  # nose down
        phi = np.degrees([e.phi_st_rad for e in eq.stations])
        assert np.all(phi > 5.0) and np.all(phi < 40.0)
        loads = [e.track_load_n for e in eq.stations]
        assert loads[0] > loads[-1]


def test_a_cg_outside_the_support_is_a_clear_error():
    axles = [[{"sides": ["left", "right"]}] for _ in range(4)]
    table = _table(axles, spacing=0.8, cg_share=0.0, alpha_deg=55.0, hull_per_station=3700.0)
    for entry in table["station"]:
        entry["x_m"] -= 1.5  # every wheel behind x = +0.3 ... the front one 1.2 m behind its place: CG ahead of it
    table["station"][0]["x_m"] = -0.2
    with pytest.raises(EquilibriumError, match="outside the stations' support") as info:
        vehicle_from_mapping(table, "tipping vehicle")
    assert "\n" not in str(info.value)


def test_a_station_that_cannot_balance_inside_its_stroke_is_named():
    axles = [[{"sides": ["left", "right"]}] for _ in range(4)]
    table = _table(axles, spacing=0.8, cg_share=0.0, alpha_deg=55.0, hull_per_station=3700.0)
    table["station"][3]["charging_pressure_pa"] = 40e6  # the rear pair's gas carries far more than its share
    with pytest.raises(EquilibriumError, match=r"station s7 has no balance inside its stroke.*rebound stop") as info:
        vehicle_from_mapping(table, "over-charged vehicle")
    assert "\n" not in str(info.value)
    table["station"][3]["charging_pressure_pa"] = 0.4e6  # and far less
    with pytest.raises(EquilibriumError, match=r"station s7 has no balance inside its stroke.*bump stop"):
        vehicle_from_mapping(table, "under-charged vehicle")


def test_the_cli_reports_a_tipping_vehicle_in_one_line(tmp_path):
    from click.testing import CliRunner

    from trackride.apps.cli import main

    path = tmp_path / "tipping.toml"
    path.write_text('[vehicle]\nname = "tipping"\nhull_mass_kg = 30000.0\npitch_inertia_kgm2 = 2e5\n'
                    'roll_inertia_kgm2 = 7e4\ntrack_width_m = 3.0\ndriver_x_m = 1.0\ndriver_y_m = 0.0\n'
                    'station_file = "representative-mbt"\n'
                    + "".join(f"[[vehicle.station]]\nx_m = {x}\n" for x in (-0.3, -1.1, -1.9, -2.7)), encoding="utf-8")
    res = CliRunner().invoke(main, ["vehicle", "--vehicle", str(path)])
    assert res.exit_code == 1, res.output
    # the whole of what the user sees (stdout and stderr): one line, click's "Error: " and the statics' message
    lines = res.output.splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: ") and "outside the stations' support" in lines[0], lines


def test_the_issue_vehicle_rides_as_the_independent_reference():
    """With the statics at the right pose, the lumped exact model (mechanism lever, gravity, unilateral track) on
    the issue's uneven vehicle against the independent implementation of the notes' equations
    (tests/reference_vehicle.py): within 1 % RMS and 2 % peak (issue 15's goal) for the CG, driver and pitch."""
    import reference_vehicle as rv

    from trackride.analysis.metrics import rms

    v = vehicle_from_mapping(_issue_table(), "issue vehicle")
    kw = dict(speed_kmh=20.0, start_m=110.0, duration_s=3.0)
    ours = tr.simulate(v, "rms-course-2in", model="exact", lever="mechanism", gravity=True, contact="unilateral",
                       rtol=1e-8, **kw)
    ref = rv.reference_simulate(v, rv.terrain_inputs(v, tr.load_terrain("rms-course-2in"), None, **kw),
                                kw["duration_s"], 1000.0, contact="unilateral", rtol=1e-9, max_step=np.inf)
    for key in ("bounce_acceleration_mps2", "driver_acceleration_mps2", "pitch_acceleration_radps2"):
        a, b = ours[key], ref[key]
        assert abs(rms(a) - rms(b)) / rms(b) < 0.01, key
        assert abs(np.max(np.abs(a)) - np.max(np.abs(b))) / np.max(np.abs(b)) < 0.02, key
        assert rms(a - b) / rms(b) < 1e-3, key


def test_the_multibody_vehicle_rides_and_rests_as_the_independent_reference():
    """The multibody vehicle (Exudyn; the notes' geometry, its default) on the issue's uneven vehicle against the
    independent implementation of the notes' equations (tests/reference_vehicle.py), unilateral track, stops on.
    Issue 15's goal is 2 % RMS and 3 % peak for the CG, driver and pitch, and the statics within 0.005 deg in
    attitude and 0.05 % in the loads; the test holds the code at a few times what it achieves, so that a change
    that costs agreement fails long before the goal does. Measured: RMS +0.15 / +0.02 / -0.03 % (CG, driver,
    pitch), peaks +0.24 / +0.13 / +0.12 %, the static pitch 2.8e-8 deg off and the loads 3.1e-8 (relative); held
    at 0.5 % RMS, 0.75 % peak, 1e-7 deg and 1e-7. (The physical geometry: up to -3.6 % RMS and -10.7 % peak, in
    pitch.)"""
    pytest.importorskip("exudyn")
    import reference_vehicle as rv

    from trackride.analysis.metrics import rms

    v = vehicle_from_mapping(_issue_table(), "issue vehicle")
    kw = dict(speed_kmh=20.0, start_m=110.0, duration_s=3.0)
    ours = tr.simulate(v, "rms-course-2in", model="multibody", contact="unilateral", **kw)
    ref = rv.reference_simulate(v, rv.terrain_inputs(v, tr.load_terrain("rms-course-2in"), None, **kw),
                                kw["duration_s"], 1000.0, contact="unilateral", rtol=1e-9, max_step=np.inf)
    s = ours.summary
    assert s["static_pitch_deg"] == pytest.approx(math.degrees(ref["statics"]["pitch_rad"]), abs=1e-7)
    np.testing.assert_allclose(list(s["static_track_load_n"].values()), ref["statics"]["track_load_n"], rtol=1e-7)
    for key in ("bounce_acceleration_mps2", "driver_acceleration_mps2", "pitch_acceleration_radps2"):
        a, b = ours[key], ref[key]
        assert abs(rms(a) - rms(b)) / rms(b) < 0.005, key
        assert abs(np.max(np.abs(a)) - np.max(np.abs(b))) / np.max(np.abs(b)) < 0.0075, key


def _multibody_against_reference(table, duration_s=1.5, stops=True):
    """The multibody vehicle (notes' geometry) and the independent reference on one generated vehicle: the relative
    RMS and peak differences of the CG, driver and pitch accelerations, and the statics' differences (attitude
    [deg], loads relative). None where the lumped statics find no rest (the statics test covers those)."""
    import reference_vehicle as rv

    from trackride.analysis.metrics import rms

    try:
        v = vehicle_from_mapping(table, "generated vehicle")
    except EquilibriumError:
        return None
    kw = dict(speed_kmh=20.0, start_m=110.0, duration_s=duration_s)
    ours = tr.simulate(v, "rms-course-2in", model="multibody", contact="unilateral", stops=stops, **kw)
    ref = rv.reference_simulate(v, rv.terrain_inputs(v, tr.load_terrain("rms-course-2in"), None, **kw),
                                kw["duration_s"], 1000.0, contact="unilateral", stops=stops, rtol=1e-9, max_step=np.inf)
    s = ours.summary
    out = {"stop_contact_s": s.get("stop_contact_s", 0.0), "liftoff_s": s.get("liftoff_s", 0.0),
           "pitch_deg": abs(s["static_pitch_deg"] - math.degrees(ref["statics"]["pitch_rad"])),
           "roll_deg": abs(s["static_roll_deg"] - math.degrees(ref["statics"]["roll_rad"])),
           "loads": float(np.max(np.abs(np.array(list(s["static_track_load_n"].values()))
                                        / ref["statics"]["track_load_n"] - 1.0)))}
    for key in ("bounce_acceleration_mps2", "driver_acceleration_mps2", "pitch_acceleration_radps2"):
        a, b = ours[key], ref[key]
        out[key] = ((rms(a) - rms(b)) / rms(b), (np.max(np.abs(a)) - np.max(np.abs(b))) / np.max(np.abs(b)))
    return out


@_generated(lambda: (vehicles(),), max_examples=40 if os.environ.get("HYPOTHESIS_PROFILE") == "dev" else 2,
            deadline=None, derandomize=os.environ.get("HYPOTHESIS_PROFILE") != "dev")
def test_the_multibody_vehicle_on_generated_uneven_vehicles_agrees_with_the_reference(table):
    """The multibody vehicle on vehicles as users build them (the generator of the statics test), unilateral
    track, stops on. Issue 15's goal is 2 % RMS and 3 % peak, statics within 0.005 deg and 0.05 %; the test holds
    the code nearer what it achieves. Measured on 22 random draws within 0.66 % (RMS and peak); on four vehicles
    whose soft front arms reach the rebound stop, within 0.2 % (3-9 % in the peaks before the notes' geometry took
    the wheel's height with the lumped kinematics, docs/vehicle.md); on the two CI vehicles RMS within 0.09 %,
    peaks within 0.51 %, the static attitude within 5.0e-7 deg and the loads 4.7e-8. Held at 1 % RMS and 1.5 %
    peak (1.5 and 2.3 times the worst random draw), 2e-6 deg and 2e-7 (4 times the CI draws'). CI compares two
    vehicles, the same ones every run (each costs about 15 s on a quiet machine; draws without a rest are drawn
    again, see below); ``HYPOTHESIS_PROFILE=dev`` compares 40 at random."""
    pytest.importorskip("exudyn")
    d = _multibody_against_reference(table)
    # a draw without a rest compares nothing: rejected, so hypothesis draws on until it has compared max_examples
    # vehicles (it counts only the draws that pass assume), and fails its filtering health check if it cannot
    assume(d is not None)
    assert d["pitch_deg"] < 2e-6 and d["roll_deg"] < 2e-6 and d["loads"] < 2e-7, d
    for key in ("bounce_acceleration_mps2", "driver_acceleration_mps2", "pitch_acceleration_radps2"):
        assert abs(d[key][0]) < 0.01 and abs(d[key][1]) < 0.015, (key, d[key])
