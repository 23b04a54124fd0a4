"""The lumped vehicle as built (issue 26; docs/vehicle.md, "The vehicle as built"): its data, its energy, its
statics against the physical multibody vehicle, and its ride against it."""

import dataclasses
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import trackride as tr
from trackride.errors import ParameterError, TrackrideError
from trackride.params.vehicle import PlacedStation, Vehicle

sys.path.insert(0, str(Path(__file__).parent))
from test_vehicle import make_vehicle  # noqa: E402

DATA = Path(__file__).parent / "data"


def _rotation(theta, psi):
    """R = R_y(theta) R_x(psi), written out here (not the model's functions)."""
    c, s, C, S = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ np.array([[1, 0, 0], [0, C, -S], [0, S, C]])


def _wheel_in_space(m, z, i):
    """Station i's wheel centre in space from the CG's static place [m], from the pivot and the arm (not the
    model's swung place): pivot p = b_0 - d(rho), wheel p + d(rho + phi), d(r) = (-L sin r, 0, -L cos r)."""
    from trackride.physics import assembly as asm

    row, n = m.S[i], m.n_stations
    L, rho = row[asm.R_L], row[asm.R_RHO]
    d = lambda r: np.array([-L * math.sin(r), 0.0, -L * math.cos(r)])  # noqa: E731
    pivot = np.array([row[asm.R_X], row[asm.R_Y], -m.vehicle.cg_height_m]) - d(rho)
    q = z[2 * n + 3:]
    R = _rotation(m.H[asm.H_TH0] + q[1], m.H[asm.H_PSI0] + q[2])
    return np.array([0.0, 0.0, q[0]]) + R @ (pivot + d(rho + z[n + 3 + i]))


def _uneven(station, h=0.6):
    st = station.replace(damping_ns_per_m=0.0)
    soft = st.replace(track_stiffness_n_per_m=1.2e6)
    v = make_vehicle(st, [1.5, -0.1, -1.6], hull_mass=6 * 3500.0, driver=(1.0, 0.4), stations=[soft, st, st])
    return dataclasses.replace(v, cg_height_m=h)


def test_as_built_needs_cg_height_gravity_and_a_vehicle(station):
    v = make_vehicle(station, [1.4, -0.2, -1.7])
    with pytest.raises(ParameterError, match="cg_height_m") as err:
        tr.ExactModel(v, geometry="as-built", gravity=True)
    assert "\n" not in str(err.value)
    tr.ExactModel(v)  # the notes' geometry needs no CG height
    with pytest.raises(ParameterError, match="gravity"):
        tr.ExactModel(dataclasses.replace(v, cg_height_m=0.5), geometry="as-built")
    with pytest.raises(ParameterError, match="single station"):
        tr.ExactModel(station, geometry="as-built", gravity=True)
    with pytest.raises(ParameterError, match="geometry"):
        tr.ExactModel(v, geometry="physical")
    with pytest.raises(ParameterError, match="cg_height_m"):
        tr.load_vehicle({"vehicle": {**tr.load_vehicle("representative-mbt-vehicle").to_file_mapping(),
                                     "cg_height_m": float("nan")}})


def test_simulate_and_the_cli_take_the_lumped_geometry(tmp_path):
    """geometry = 'as-built' reaches the lumped models through simulate() and --geometry, as a built model does;
    'physical' stays the multibody vehicle's, with a one-line error."""
    from click.testing import CliRunner

    from trackride.apps.cli import main

    run = dict(speed_kmh=20.0, duration_s=1.0, start_m=100.0, contact="unilateral", gravity=True, lever="mechanism")
    v = tr.load_vehicle("m113-apc")
    a = tr.simulate(v, "rms-course-2in", model="exact", geometry="as-built", **run)
    b = tr.simulate(v, "rms-course-2in", speed_kmh=20.0, duration_s=1.0, start_m=100.0,
                    model=tr.ExactModel(v, geometry="as-built", contact="unilateral", gravity=True, lever="mechanism"))
    np.testing.assert_array_equal(a["driver_acceleration_mps2"], b["driver_acceleration_mps2"])
    assert a.inputs["geometry"] == "as-built"
    notes = tr.simulate(v, "rms-course-2in", model="exact", **run)
    assert "geometry" not in notes.inputs and not np.array_equal(notes["pitch_rad"], a["pitch_rad"])
    with pytest.raises(ParameterError) as err:
        tr.simulate(v, "rms-course-2in", model="exact", geometry="physical", **run)
    assert "geometry" in str(err.value) and "\n" not in str(err.value)
    res = CliRunner().invoke(main, ["simulate", "--vehicle", "m113-apc", "--terrain", "rms-course-2in", "--speed-kmh",
                                    "20", "--duration-s", "1", "--start-m", "100", "--model", "exact", "--contact",
                                    "unilateral", "--gravity", "--lever", "mechanism", "--geometry", "as-built",
                                    "--out", str(tmp_path / "run")])
    assert res.exit_code == 0, res.output
    assert tr.rerun(tmp_path / "run").inputs["geometry"] == "as-built"


def test_the_ride_limit_physics_ride_a_vehicle_as_built():
    """Issue 26: the ride limits' physical options take a vehicle with cg_height_m as built (its traverse is the
    as-built run, to the last digit), the notes' geometry when asked, and leave a station's options as they were."""
    from trackride.analysis import ride
    from trackride.analysis.ride_limit import PHYSICAL_OPTIONS, course_metrics_many, physical_options, ride_limit

    v = tr.load_vehicle("m113-apc").without_track_system()
    assert physical_options(v)["geometry"] == "as-built"
    assert physical_options(v, {**PHYSICAL_OPTIONS, "geometry": "notes"})["geometry"] == "notes"
    assert physical_options(dataclasses.replace(v, cg_height_m=None))["geometry"] == "notes"
    assert physical_options(tr.load_station("representative-mbt")) == PHYSICAL_OPTIONS
    kw = dict(start_m=100.0, distance_m=10.0)
    (p_built, _), = course_metrics_many(v, "rms-course-2in", [20.0], **kw)
    (p_notes, _), = course_metrics_many(v, "rms-course-2in", [20.0], geometry="notes", **kw)
    run = tr.simulate(v, "rms-course-2in", speed_kmh=20.0, duration_s=10.0 / (20.0 / 3.6), start_m=100.0,
                      geometry="as-built", **PHYSICAL_OPTIONS)
    assert p_built == ride.absorbed_power(run["driver_acceleration_mps2"], run.inputs["sample_hz"])
    assert p_built != p_notes
    lim = ride_limit(v, "rms-course-2in", speeds_kmh=[20.0], **kw)
    assert lim.options["geometry"] == "as-built" and lim.grid[0]["absorbed_power_w"] == p_built


def test_every_vehicle_preset_gives_its_cg_height():
    from trackride.params.vehicle import vehicle_preset_names

    for name in vehicle_preset_names():
        v = tr.load_vehicle(name)
        assert v.cg_height_m is not None and 0.0 < v.cg_height_m < 2.0, name
        assert tr.load_vehicle({"vehicle": v.to_file_mapping()}).cg_height_m == v.cg_height_m


def test_the_as_built_wheel_is_where_its_arm_puts_it_and_its_energy_is_conserved(station):
    """The model's wheel rise against the mechanism built here from pivot and arm, and its kinetic energy
    against the wheels' velocities by central differences of those positions; with damping off the energy of
    the as-built equations is constant (rtol 1e-11)."""
    v = _uneven(station)
    m = tr.ExactModel(v, lever="mechanism", gravity=True, geometry="as-built", contact="unilateral")
    assert abs(m.static.pitch_rad) > 1e-3  # an attitude at rest: item 4 acts
    n = m.n_stations
    rng = np.random.default_rng(7)
    z = np.concatenate([0.3 * rng.normal(size=n), [0.05, 0.03, -0.04], 0.05 * rng.normal(size=n),
                        [0.01, 0.02, -0.015]])
    sig = m.station_signals(z[None, :], np.zeros((1, n)), np.zeros((1, 2 * n)))[0]
    zero = np.zeros_like(z)
    from trackride.physics import assembly as asm

    w = 0.01 * rng.normal(size=n)
    sig_w = m.station_signals(z[None, :], w[None, :], np.zeros((1, 2 * n)))[0]
    for i in range(n):
        rise = _wheel_in_space(m, z, i)[2] - _wheel_in_space(m, zero, i)[2]
        assert sig[i, 1] == pytest.approx(rise, abs=1e-12)
        # the contact's switching function reads the compression the track law is given
        s, _ = asm.track_compression_at(z, w, m.H, m.S, i)
        assert s == pytest.approx(m.S[i, asm.R_S0] - (rise - w[i]), abs=1e-12)
        assert sig_w[i, asm.OUT_NAMES.index("track_force_n")] == pytest.approx(max(m.S[i, asm.R_KT] * s, 0.0), rel=1e-12)
    # kinetic energy: hull and wheels, velocities by central differences along dz/dt of the coordinates
    rates = np.concatenate([np.zeros(n + 3), z[:n + 3]])
    eps = 1e-6
    ke = 0.5 * (v.hull_mass_kg * z[n] ** 2 + v.pitch_inertia_kgm2 * z[n + 1] ** 2 + v.roll_inertia_kgm2 * z[n + 2] ** 2)
    for i, p in enumerate(v.stations):
        vel = (_wheel_in_space(m, z + eps * rates, i) - _wheel_in_space(m, z - eps * rates, i)) / (2 * eps)
        ke += 0.5 * p.station.unsprung_mass_kg * vel @ vel
    still = z.copy()
    still[:n + 3] = 0.0
    model_ke = m.energy(z[None, :], np.zeros((1, n)))[0] - m.energy(still[None, :], np.zeros((1, n)))[0]
    assert model_ke == pytest.approx(ke, rel=1e-8)
    z0 = m.initial_state()
    z0[:n] = 0.3 * np.linspace(-1, 1, n)
    z0[n:n + 3] = [0.05, 0.02, -0.03]
    r = tr.simulate_ground(m, [0.0, 3.0], np.zeros((2, n)), rtol=1e-11, initial_state=z0, sample_hz=400.0)
    e = m.energy(r.states, np.zeros((r.time_s.size, n)))
    kinetic0 = m.energy(z0 * np.r_[np.ones(n + 3), np.zeros(n + 3)], np.zeros((1, n)))[0]
    assert kinetic0 > 1.0
    assert np.ptp(e) < 1e-6 * kinetic0


hypothesis = pytest.importorskip("hypothesis")
from hypothesis import assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from test_vehicle_statics import _table  # noqa: E402  (issue 15's vehicle tables)

DEV = os.environ.get("HYPOTHESIS_PROFILE") == "dev"


@st.composite
def steep_vehicles(draw):
    """Issue 15's kind of uneven vehicle (4-7 axles 0.7-1.0 m apart, the CG up to 5 % of the wheelbase off the
    centroid, per-side unsprung masses, track stiffnesses within 10 % and pressures within 3 % of one another (as built
    the wheels' places fix the loads, which follow the track stiffnesses)) with steep arms,
    37-41 deg from full rebound at 13-15 MPa, kept where they rest 35-70 deg from the downward vertical, and a CG 0.1-0.5 m above the
    wheel centres."""
    n_axle = draw(st.integers(4, 7))
    alpha = draw(st.floats(37.0, 41.0))
    pressure = draw(st.floats(13.0e6, 15.0e6))
    track = draw(st.floats(1.3e6, 2.6e6))
    axles = []
    for _ in range(n_axle):
        axles.append([{"sides": [side], "charging_pressure_pa": pressure * draw(st.floats(0.97, 1.03)),
                       "track_stiffness_n_per_m": track * draw(st.floats(0.9, 1.1)),
                       "unsprung_mass_kg": draw(st.floats(200.0, 450.0))} for side in ("left", "right")])
    table = _table(axles, spacing=draw(st.floats(0.7, 1.0)), cg_share=draw(st.floats(-0.05, 0.05)), alpha_deg=alpha,
                   hull_per_station=draw(st.floats(3200.0, 3800.0)))
    table["cg_height_m"] = draw(st.floats(0.1, 0.5))
    return table


def _as_built(table):
    from trackride.errors import EquilibriumError
    from trackride.params.vehicle import vehicle_from_mapping

    try:
        v = vehicle_from_mapping(table, "generated vehicle")
        eq = v.equilibrium_for("mechanism", "as-built")
    except EquilibriumError:
        assume(False)
    rho = np.degrees([e.rho_l_rad for e in eq.stations])
    assume(rho.min() >= 35.0 and rho.max() <= 70.0)
    return v, eq


@settings(max_examples=40 if DEV else 3, deadline=None, derandomize=not DEV,
          suppress_health_check=[hypothesis.HealthCheck.filter_too_much, hypothesis.HealthCheck.too_slow])
@given(steep_vehicles())
def test_the_as_built_statics_rest_as_the_physical_multibody_vehicle(table):
    """Issue 26: the as-built statics rest where the physical multibody vehicle does, attitude within 1e-6 deg and
    loads within 1e-6, on generated steep-armed uneven vehicles (arms 35-70 deg at rest)."""
    pytest.importorskip("exudyn")
    from trackride.models.multibody_vehicle import MultibodyVehicle

    v, eq = _as_built(table)
    try:
        s = MultibodyVehicle(v, geometry="as-built", step_s=1e-3).static
    except TrackrideError as exc:
        # the multibody vehicle's placement did not settle (measured: 1 of 6 generated vehicles, which it rests
        # elsewhere; docs/vehicle.md): a limit of the
        # multibody reference, not of these statics; the error must still be one line
        assert "\n" not in str(exc)
        assume(False)
    assert math.degrees(abs(s.pitch_rad - eq.pitch_rad)) < 1e-6
    assert math.degrees(abs(s.roll_rad - eq.roll_rad)) < 1e-6
    np.testing.assert_allclose(s.track_load_n, [e.track_load_n for e in eq.stations], rtol=1e-6)
    np.testing.assert_allclose(s.wheel_z_m, -v.cg_height_m, atol=1e-8)


def _holds_the_goal(v, kw):
    """The lumped exact vehicle as built within 1 % RMS and 2 % peak of the multibody vehicle as built (CG, driver,
    pitch acceleration) on rms-course-2in, unilateral track, stops on (``kw``: speed, duration, start)."""
    from trackride.analysis.metrics import rms

    try:
        mb = tr.simulate(v, "rms-course-2in", model="multibody", contact="unilateral", geometry="as-built", **kw)
    except TrackrideError as exc:  # Exudyn's placement did not settle (the statics test above)
        assert "\n" not in str(exc)
        assume(False)
    built = tr.ExactModel(v, lever="mechanism", gravity=True, geometry="as-built", contact="unilateral")
    ours = tr.simulate(v, "rms-course-2in", model=built, **kw)
    for key in ("bounce_acceleration_mps2", "driver_acceleration_mps2", "pitch_acceleration_radps2"):
        a, b = np.asarray(ours[key]), np.asarray(mb[key])
        n = min(a.size, b.size)
        assert abs(rms(a[:n]) / rms(b[:n]) - 1) < 0.01, key
        assert abs(np.abs(a[:n]).max() / np.abs(b[:n]).max() - 1) < 0.02, key


def test_the_lumped_vehicle_as_built_rides_as_the_physical_multibody_vehicle():
    """Issue 26's goal on its uneven vehicle (arms resting 65-69 deg, the wheels 0.2 m below the CG): as built
    within 1 % RMS and 2 % peak of the physical multibody vehicle (CG, driver, pitch acceleration), unilateral track
    and stops; the notes' geometry is not (over 5 s: -1.45 / -4.52, +3.04 / +6.95, +4.92 / +17.77 %, as built
    within 0.02 %; docs/vehicle.md). CI runs 1 s."""
    pytest.importorskip("exudyn")
    v = dataclasses.replace(tr.load_vehicle(DATA / "uneven-6x2-centred.toml"), cg_height_m=0.2)
    kw = dict(speed_kmh=20.0, duration_s=1.0, start_m=100.0)
    _holds_the_goal(v, kw)


@settings(max_examples=20 if DEV else 1, deadline=None, derandomize=not DEV,
          suppress_health_check=[hypothesis.HealthCheck.filter_too_much, hypothesis.HealthCheck.too_slow])
@given(steep_vehicles())
def test_generated_steep_vehicles_as_built_ride_as_the_physical_multibody_vehicle(table):
    """Issue 26's goal on generated steep-armed uneven vehicles (arms 35-70 deg at rest): the lumped exact model as
    built within 1 % RMS and 2 % peak of the multibody vehicle as built (CG, driver, pitch), unilateral track, stops.
    CI draws 1 vehicle, 0.5 s, the same every run; ``HYPOTHESIS_PROFILE=dev`` draws 20 at random over 2 s."""
    pytest.importorskip("exudyn")
    v, _ = _as_built(table)
    kw = dict(speed_kmh=20.0, duration_s=2.0 if DEV else 0.5, start_m=100.0)
    _holds_the_goal(v, kw)
