"""The Exudyn multibody vehicle: statics against an independent balance, the in-phase invariant
against the single-station multibody model, left/right symmetry, typed failures."""

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import trackride as tr
from trackride.physics.gas_spring import gas_force_of as gas_force
from trackride.physics.kinematics import strut_compression_of as strut_compression
from trackride.physics.kinematics import strut_lever_of as strut_lever

pytest.importorskip("exudyn")

from trackride.models.multibody import MultibodyModel, plane_to_hull, station_geometry  # noqa: E402
from trackride.models.multibody_vehicle import MultibodyVehicle  # noqa: E402

WIDTH_M = 2.8
SPEED_MPS = 20.0 / 3.6


def vehicle(station, xs, hull_mass_kg=None):
    stations = [SimpleNamespace(station=station, x_m=x, y_m=y) for x in xs for y in (WIDTH_M / 2, -WIDTH_M / 2)]
    return SimpleNamespace(hull_mass_kg=hull_mass_kg or len(stations) * station.sprung_mass_kg, pitch_inertia_kgm2=2.0e5,
                           roll_inertia_kgm2=6.0e4, gravity_mps2=station.gravity_mps2, stations=stations)


def bump(t, delay_s=0.0, height_m=0.005):
    """A 1 m half-sine (sin^2) bump reached at 5 m, at 20 km/h [m]."""
    s = SPEED_MPS * (t - delay_s) - 5.0
    return height_m * math.sin(math.pi * s) ** 2 if 0.0 <= s <= 1.0 else 0.0


def rotation(pitch, roll):
    """Hull rotation, yaw held: pitch about y (nose down +), then roll about the pitched x (left up +)."""
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    return np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]]) @ np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])


def test_static_equilibrium_against_independent_balance(station):
    # 2 x 2, CG 0.3 m behind the wheels' centroid: unequal loads, a static nose-up attitude. The mechanism as built
    # (physical geometry), held against the balance of its own bodies computed here
    m = MultibodyVehicle(vehicle(station, (1.6, -1.0)), geometry="physical")
    st = m.static
    s, g = station, station.gravity_mps2
    np.testing.assert_allclose(st.wheel_x_m, m.x_m, atol=1e-9)  # the placement puts each wheel at its x_i
    R = rotation(st.pitch_rad, st.roll_rad)
    r_h = np.array([0.0, 0.0, st.cg_height_m + m.placements[0].track_free_z_m])
    moment_hull = np.zeros(3)
    for i, p in enumerate(m.placements):
        phi, rho = st.phi_st_rad[i], s.arm_angle_rebound_rad + st.phi_st_rad[i]
        r_p = r_h + R @ np.asarray(p.pivot_m)
        r_w = r_p + R @ np.array([-s.arm_length_m * math.sin(rho), 0.0, -s.arm_length_m * math.cos(rho)])
        load = s.track_stiffness_n_per_m * (p.track_free_z_m - r_w[2])  # the track spring, computed here
        assert load == pytest.approx(st.track_load_n[i], rel=1e-9)
        # each arm balances: the wheel's net vertical force about the pivot axis = the gas moment F f1
        net = np.array([0.0, 0.0, load - s.unsprung_mass_kg * g])
        arm_moment = np.cross(r_w - r_p, net) @ (R @ np.array([0.0, 1.0, 0.0]))
        gas_moment = float(gas_force(strut_compression(phi, s), s) * strut_lever(phi, s))
        assert arm_moment == pytest.approx(gas_moment, rel=1e-7)
        r_piston = r_p + R @ plane_to_hull(station_geometry(s, phi)["P"])
        moment_hull += np.cross(r_w - r_h, net) + np.cross(r_piston - r_h, [0.0, 0.0, -m.link_mass * g])
    weight = (m.hull_mass_kg + m.n * (s.unsprung_mass_kg + m.link_mass)) * g
    assert st.track_load_n.sum() == pytest.approx(weight, rel=1e-9)
    # pitch and roll moments about the CG vanish
    scale = np.sum(st.track_load_n * np.abs(m.x_m))
    assert abs(moment_hull[1]) < 1e-10 * scale and abs(moment_hull[0]) < 1e-10 * scale
    assert st.track_load_n[2] > st.track_load_n[0] * 1.3 and st.pitch_rad < -0.01 and abs(st.roll_rad) < 1e-12


class RotationsHeld(MultibodyVehicle):
    hull_held_axes = (1, 1, 0, 1, 1, 1)  # the hull on a vertical slider, as the single station's


def test_in_phase_identical_stations_reproduce_the_single_station(station):
    """The vehicle conventions' exact check, for the multibody vehicle.

    Identical stations, M_h = N M, CG at the centroid, one input for all: the hull's bounce is
    the single-station X(t). With the hull's rotations held, the vehicle is the single-station
    mechanism N times over: measured max |Z - X| = 6e-10 max |X|. With them free and the
    notes' geometry (the default) the check holds as closely (max |Z - X| = 6e-10 max |X|):
    the hull pitches only at second order (finite rotations: x_max |theta| = 3.3e-6 max |X|). With the physical geometry what the multibody
    vehicle adds is physical and small: every trailing arm swings its wheel (the contact
    point) rearward by about L cos(rho) phi_l, a nose-down moment the lumped models leave out
    (and the wheels' horizontal inertia acts below the CG); it pitches the hull by
    x_max |theta| = 1.1e-3 max |X| here, which feeds back into bounce at
    max |Z - X| = 1.0e-5 max |X| (acceleration RMS difference 1.2e-6 of its RMS). The bounds
    are ten times what was measured.
    """
    xs = (1.3, -1.3)
    single = MultibodyModel(station)
    t1, Z1, extras, failure1 = single.run(bump, 1.5, 1000.0)
    X, acc = Z1[:, 3], extras["bounce_acceleration_mps2"]
    assert failure1 is None and np.abs(X).max() > 1e-3
    pitch = {}
    for cls, geometry, bound_x, bound_acc in ((RotationsHeld, "notes", 1e-8, 1e-7), (MultibodyVehicle, "notes", 1e-8, 1e-7),
                                              (MultibodyVehicle, "physical", 1e-4, 1e-5)):
        m = cls(vehicle(station, xs), geometry=geometry)
        t, out, failure = m.run(lambda tt: np.full(4, bump(tt)), 1.5, 1000.0)
        assert failure is None and t.size == t1.size
        assert np.abs(out["bounce_m"] - X).max() < bound_x * np.abs(X).max()
        assert np.sqrt(np.mean((out["bounce_acceleration_mps2"] - acc) ** 2)) < bound_acc * np.sqrt(np.mean(acc**2))
        np.testing.assert_allclose(m.static.phi_st_rad, single.static_phi_rad, rtol=1e-7)
        assert np.abs(out["roll_rad"]).max() < 1e-12
        pitch[cls, geometry] = max(xs) * np.abs(out["pitch_rad"]).max()
    assert pitch[MultibodyVehicle, "notes"] < 3.3e-5 * np.abs(X).max()
    assert 1e-4 * np.abs(X).max() < pitch[MultibodyVehicle, "physical"] < 1e-2 * np.abs(X).max()


def test_left_right_symmetric_input_gives_zero_roll(station):
    # front and rear wheels see the bump at their own times; left and right see the same
    xs = (1.3, -1.3)
    delays = [(xs[0] - x) / SPEED_MPS for x in xs for _ in (0, 1)]
    m = MultibodyVehicle(vehicle(station, xs))
    t, out, failure = m.run(lambda tt: np.array([bump(tt, d) for d in delays]), 1.5, 500.0)
    assert failure is None
    assert np.abs(out["pitch_rad"]).max() > 1e-4  # the wheelbase delay pitches the hull
    assert np.abs(out["roll_rad"]).max() < 1e-12 and np.abs(out["roll_acceleration_radps2"]).max() < 1e-8
    np.testing.assert_allclose(out["track_force_n"][:, 0], out["track_force_n"][:, 1], rtol=1e-9)
    assert out["terrain_m"].shape == (t.size, 4) and out["stop_moment_nm"].shape == (t.size, 4)


def test_rates_are_the_derivatives_of_the_attitudes_and_left_up_is_positive_roll(station):
    m = MultibodyVehicle(vehicle(station, (1.3, -1.3)))
    left, front = np.array([1.0, 0.0, 1.0, 0.0]), np.array([1.0, 1.0, 0.0, 0.0])
    t, out, failure = m.run(lambda tt: left * bump(tt, height_m=0.05) + front * bump(tt, 0.3, 0.03), 2.0, 1000.0)
    first = np.argmax(np.abs(out["roll_rad"]) > 1e-5)
    assert out["roll_rad"][first] > 0.0  # a bump under the left wheels lifts the left side first
    pairs = [("roll_rad", "roll_rate_radps"), ("roll_rate_radps", "roll_acceleration_radps2"), ("pitch_rad", "pitch_rate_radps"),
             ("pitch_rate_radps", "pitch_acceleration_radps2"), ("bounce_m", "bounce_velocity_mps"),
             ("bounce_velocity_mps", "bounce_acceleration_mps2"), ("arm_angle_from_rebound_rad", "arm_rate_radps"),
             ("arm_rate_radps", "arm_acceleration_radps2")]
    for q, rate in pairs:
        # central differences at 1 ms: their own error is ~1e-4 of the peak here
        d = np.gradient(out[q], t, axis=0)[5:-5]
        assert np.abs(d - out[rate][5:-5]).max() < 3e-3 * np.abs(out[rate]).max(), (q, rate)


def test_failure_is_typed_and_samples_stop_there(station):
    m = MultibodyVehicle(vehicle(station, (1.3, -1.3)), stops=False, contact="unilateral", step_s=1e-3)
    t, out, failure = m.run(lambda tt: np.full(4, bump(tt, height_m=0.9)), 1.5, 500.0)
    assert isinstance(failure, tr.KinematicsError) and str(failure).startswith("t = ")
    assert 0.5 < failure.time_s < 1.5 and t[-1] < failure.time_s and out["bounce_m"].size == t.size


def test_an_input_that_fails_is_raised_as_it_is(station):
    def inputs(t):
        if t > 0.2:
            raise tr.TerrainError("terrain 'short': ends at 1.1 m (allowed: a course as long as the run)")
        return np.zeros(4)

    with pytest.raises(tr.TerrainError, match="ends at 1.1 m"):
        MultibodyVehicle(vehicle(station, (1.3, -1.3)), step_s=1e-3).run(inputs, 1.0, 500.0)


def test_bad_vehicle_is_a_parameter_error(station):
    with pytest.raises(tr.ParameterError, match="vehicle.hull_mass_kg = -1"):
        MultibodyVehicle(vehicle(station, (1.3,), hull_mass_kg=-1.0))
    bad = vehicle(station, (1.3,))
    bad.stations[0].x_m = float("nan")
    with pytest.raises(tr.ParameterError, match=r"vehicle.stations\[0\].x_m = nan"):
        MultibodyVehicle(bad)


DATA = Path(__file__).parent / "data"


def test_unilateral_statics_on_an_uneven_vehicle():
    """Item 4 of issue 15: the unilateral vehicle starts from the bilateral static solution.

    On this vehicle (steep arms, unequal loads, static pitch about -1 deg) Exudyn's static
    solve of the unilateral system from the built pose did not find the equilibrium. At rest
    every track is in compression, where the two laws are one: the same pose, and the
    vehicle stays there.
    """
    v = tr.load_vehicle(DATA / "uneven-3x2.toml")
    bi = MultibodyVehicle(v, step_s=1e-3)
    uni = MultibodyVehicle(v, contact="unilateral", step_s=1e-3)
    assert uni.static.pitch_rad == pytest.approx(bi.static.pitch_rad, abs=1e-12)
    assert bi.static.pitch_rad < -0.01  # an uneven vehicle: nose up at rest
    np.testing.assert_allclose(uni.static.track_load_n, bi.static.track_load_n, rtol=1e-9)
    lumped = v.equilibrium_for("mechanism")
    assert uni.static.track_load_n.sum() == pytest.approx(sum(s.track_load_n for s in lumped.stations), rel=1e-6)
    t, out, failure = uni.run(lambda tt: np.zeros(uni.n), 0.3, 500.0)
    assert failure is None
    assert np.abs(out["bounce_m"]).max() < 1e-9 and np.abs(out["pitch_rad"]).max() < 1e-9
    np.testing.assert_allclose(out["track_force_n"][-1], bi.static.track_load_n, rtol=1e-7)


def test_the_notes_geometry_rests_as_the_lumped_statics_and_the_physical_one_does_not():
    """The notes' geometry (the default) inclines the ground by the hull's static attitude, so that the hull rests
    level in space with its arms at their flat-ground angles, as the lumped equations take it. Its attitude relative
    to the ground, its loads and its arm angles are then the lumped statics'. Measured on this vehicle (hull
    1.02 deg nose up): 3e-7 deg, 3e-8 of the loads, 2.4e-6 deg; the physical geometry rests at 1.250 deg, its loads
    0.5 % and its arms 1.4 deg away (the physics the notes leave out)."""
    v = tr.load_vehicle(DATA / "uneven-3x2.toml")
    eq = v.equilibrium_for("mechanism")
    loads = np.array([e.track_load_n for e in eq.stations])
    phi = np.array([e.phi_st_rad for e in eq.stations])
    notes, physical = MultibodyVehicle(v, step_s=1e-3), MultibodyVehicle(v, step_s=1e-3, geometry="physical")
    st = notes.static
    assert abs(st.hull_pitch_rad) < 1e-9 and abs(st.hull_roll_rad) < 1e-9  # level in space
    assert math.degrees(abs(st.pitch_rad - eq.pitch_rad)) < 3e-6 and math.degrees(abs(st.roll_rad - eq.roll_rad)) < 3e-6
    np.testing.assert_allclose(st.track_load_n, loads, rtol=3e-7)
    assert np.max(np.degrees(np.abs(st.phi_st_rad - phi))) < 2.5e-5
    p = physical.static
    assert p.hull_pitch_rad == p.pitch_rad and math.degrees(abs(p.pitch_rad - eq.pitch_rad)) > 0.1
    assert np.max(np.abs(p.track_load_n / loads - 1.0)) > 1e-3


def test_budget_switches_take_the_multibody_vehicle_to_the_lumped_model(tmp_path):
    """The vehicle budget (issue 15, item 3) on a vehicle uneven in its dampers, on the course.

    Every arm rests at one angle here, so the switches (lumped levers, wheels at the CG's
    height) take away every first-order term the lumped models leave out: the multibody
    vehicle then agrees with the lumped exact model to second order. Measured (1 s, 20 km/h):
    the remainder -0.049 % / +0.049 % / +0.116 % of the CG's / driver's / pitch RMS, against
    -0.60 % / +1.56 % / +1.73 % for the whole of the multibody's extra physics. The bounds
    are three times the remainder. ``trackride validate --vehicle`` writes the rows (its
    report and CSV).
    """
    from trackride.apps.report.validate import MULTIBODY_CHAIN, Case, budget_text, validate_vehicle

    res = validate_vehicle(tmp_path, vehicle=DATA / "uneven-dampers-3x2.toml",
                           cases=[Case("c", "rms-course-2in", 20.0, 1.0, 100.0)])
    rows = res["budget"]
    assert budget_text(rows) in (tmp_path / "vehicle_validation.md").read_text()
    assert (tmp_path / "vehicle_budget.csv").read_text().count("\n") == len(rows) + 1
    lumped_total = rows[-2]
    assert lumped_total["step"].startswith("total: lumped exact")
    remainder = rows[-2 - len(MULTIBODY_CHAIN)]
    assert remainder["step"].startswith("what remains")
    for sig, bound in (("bounce", 0.15), ("driver", 0.15), ("pitch", 0.35)):
        assert abs(remainder[f"{sig}_rms_change_pct"]) < bound, sig
    assert abs(lumped_total["pitch_rms_change_pct"]) > 5 * abs(remainder["pitch_rms_change_pct"])
    assert abs(lumped_total["driver_rms_change_pct"]) > 10 * abs(remainder["driver_rms_change_pct"])
