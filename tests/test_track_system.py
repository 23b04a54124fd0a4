"""The track as a system (docs/track.md): the belt's tension, the belt's mass and the lossy contact.

The belt's geometry is also held against an implementation written separately (tests/belt_reference.py,
tests/test_belt_against_reference.py); here, the model: what it adds is nothing where it should be nothing (no
table; zero tension and mass), energy is conserved where nothing dissipates, the statics balance the belt, and
the compiled and SciPy engines agree.
"""

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

import trackride as tr
from trackride.errors import ParameterError
from trackride.params.vehicle import vehicle_from_mapping
from trackride.physics import assembly as asm

DATA = Path(__file__).parent / "data"
BELT = DATA / "belt-5x2.toml"


def _mapping():
    return tomllib.loads(BELT.read_text())["vehicle"]


def _vehicle(**changes):
    """The test vehicle with its [vehicle.track] changed: ``tensioner``, ``contact`` (None removes), belt keys."""
    table = copy.deepcopy(_mapping())
    track = table["track"]
    for key, value in changes.items():
        if value is None:
            track.pop(key, None)
        else:
            track[key] = value
    return vehicle_from_mapping(table, "belt-5x2", DATA)


RUN = dict(model="exact", contact="unilateral", gravity=True, lever="mechanism")


def test_a_vehicle_without_the_table_rides_as_before_it_to_the_last_digit():
    """The preset MBT's driver RMS as main printed it before the track system (commit 362723b)."""
    v = tr.load_vehicle("representative-mbt-vehicle")
    r = tr.simulate(v, "rms-course-2in", speed_kmh=20, duration_s=3, start_m=100, model="exact")
    assert r.summary["driver_rms_acceleration_mps2"] == pytest.approx(0.47912937017479373, rel=1e-13, abs=0)


def test_no_tension_and_no_belt_mass_is_the_model_without_the_belt():
    """A belt of zero tension and mass, and a contact without damping, ride exactly as the stations' track springs."""
    table = copy.deepcopy(_mapping())
    k = table["track"]["contact"]["stiffness_n_per_m"]
    bare = copy.deepcopy(table)
    del bare["track"]
    for entry in bare["station"]:
        entry["track_stiffness_n_per_m"] = k
    bare["hull_mass_kg"] = table["hull_mass_kg"]
    with_belt = _vehicle(tensioner={"kind": "constant", "force_n": 0.0, "direction": [-1.0, 0.0]}, shoe_mass_kg=0.0)
    without = vehicle_from_mapping(bare, "bare", DATA)
    assert with_belt.riding_mass_kg == without.hull_mass_kg
    a = tr.simulate(with_belt, "rms-course-1in", speed_kmh=30, duration_s=2, start_m=96, **RUN)
    b = tr.simulate(without, "rms-course-1in", speed_kmh=30, duration_s=2, start_m=96, **RUN)
    for key in ("driver_acceleration_mps2", "pitch_rad", "s1_track_force_n", "s10_arm_angle_rad"):
        np.testing.assert_array_equal(a[key], b[key])
    assert np.all(a["left_belt_tension_n"] == 0.0)


def test_the_belts_share_of_the_hull_is_the_m113_presets_reading():
    """The belt's mass moving with the hull, from shoe mass and pitch round its loop, against the m113-apc preset's
    hull (which carries the same reading, validation/chrono/budget.py track_reading) less its belts."""
    v = _vehicle(rollers_m=None, roller_radius_m=None)
    assert v.riding_mass_kg == pytest.approx(9772.0, rel=2e-3)
    assert v.riding_pitch_inertia_kgm2 == pytest.approx(3.26e4, rel=5e-3)
    assert v.riding_roll_inertia_kgm2 == pytest.approx(1.61e4, rel=2e-3)
    left, right = v.belt_loops
    assert left[4][4] == pytest.approx(63 * 0.154, abs=0.02) and right[4][4] == pytest.approx(64 * 0.154, abs=0.02)


@pytest.mark.parametrize("tensioner", [
    {"kind": "constant", "force_n": 2.0e4, "direction": [-1.0, 0.0]},
    {"kind": "spring", "force_n": 3.0e4, "stiffness_n_per_m": 1.0e5, "direction": [-0.9, -0.3]},
    {"kind": "locked", "axial_stiffness_n": 3.0e7, "static_tension_n": 1.0e4, "direction": [-1.0, 0.0]},
])
@pytest.mark.parametrize("geometry", ["notes", "as-built"])
def test_energy_is_conserved_with_nothing_to_dissipate_it(tensioner, geometry):
    """Undamped suspension, lossless contact, an undamped tensioner: hull, wheels, belt (its riding mass), the
    springs', the contacts' and the tensioner's or the belt's strain energy sum to a constant, wheels lifting off
    included (a large initial motion)."""
    v = _vehicle(tensioner=tensioner, shoes=None if tensioner["kind"] == "locked" else [63, 64])
    m = tr.ExactModel(v, geometry=geometry, contact="unilateral", gravity=True, lever="mechanism")
    n = m.n_stations
    assert m.input_rates is False
    z0 = m.initial_state()
    z0[:n] = 1.5 * np.linspace(-1.0, 1.0, n)
    z0[n:n + 3] = [0.4, 0.15, -0.1]
    r = tr.simulate_ground(m, [0.0, 2.0], np.zeros((2, n)), rtol=1e-11, initial_state=z0, sample_hz=400.0)
    e = m.energy(r.states, np.zeros((r.time_s.size, n)))
    kinetic0 = m.energy(z0 * np.r_[np.ones(n + 3), np.zeros(n + 3)], np.zeros((1, n)))[0]
    assert r.summary["min_track_force_n"] == 0.0  # some wheel left the ground
    tension = np.concatenate([r["left_belt_tension_n"], r["right_belt_tension_n"]])
    assert np.ptp(tension) > 100.0  # the belt worked
    assert np.max(np.abs(e - e[0])) < 2e-7 * kinetic0


def test_damping_in_the_contact_and_the_tensioner_dissipates():
    """With the contact's damper and a damped spring tensioner the energy only falls."""
    v = _vehicle(contact={"stiffness_n_per_m": 1.0e6, "damping_ns_per_m": 3.0e3},
                 tensioner={"kind": "spring", "force_n": 3.0e4, "stiffness_n_per_m": 1.0e5, "damping_ns_per_m": 1.4e4,
                            "direction": [-1.0, 0.0]})
    m = tr.ExactModel(v, contact="unilateral", gravity=True, lever="mechanism")
    n = m.n_stations
    z0 = m.initial_state()
    z0[:n] = 1.0 * np.linspace(-1.0, 1.0, n)
    z0[n:n + 3] = [0.3, 0.1, -0.05]
    r = tr.simulate_ground(m, [0.0, 1.5], np.zeros((2, n)), rtol=1e-10, initial_state=z0, sample_hz=400.0)
    e = m.energy(r.states, np.zeros((r.time_s.size, n)))
    assert np.all(np.diff(e) <= 1e-6 * e[0])
    assert e[-1] < 0.95 * e[0]


def test_the_statics_balance_the_belt():
    """At rest the right-hand side is zero with the belt pulling the end wheels up; each end arm's static belt moment
    is the belt's vertical force on its wheel times the arm's lever (the notes' geometry), which the wheel forces
    of the belt's statics give by T (t_out - t_in)."""
    v = _vehicle()
    for geometry in ("notes", "as-built"):
        m = tr.ExactModel(v, geometry=geometry, contact="unilateral", gravity=True, lever="mechanism")
        d, status = m.evaluate(m.initial_state(), np.zeros(m.n_stations), m.zero_commands())
        assert status == asm.OK
        assert np.max(np.abs(d)) < 1e-9
    m = tr.ExactModel(v, contact="unilateral", gravity=True, lever="mechanism")
    for side, y, idx, loop, mass, statics in v.belt_loops:
        for slot, i in enumerate(idx):
            fz = statics.wheel_forces_n[slot, 1]
            lever = m.S[i, asm.R_L] * np.sin(m.S[i, asm.R_RHO])
            assert m.S[i, asm.R_BM0] == pytest.approx(fz * lever, rel=1e-12, abs=1e-9)
        # the front and rear wheels carry the pull; the middle ones, on a straight lower run, none
        fz = statics.wheel_forces_n[:, 1]
        assert fz[0] > 1e3 and fz[-1] > 1e3 and np.all(np.abs(fz[1:-1]) < 1e-6 * statics.tension_n)
    # the pull loads the end springs beyond the middle ones: their static bar moments
    eq = m.static.stations
    assert eq[0].moment_nm > eq[4].moment_nm and eq[0].track_load_n < eq[4].track_load_n


def test_the_compiled_and_scipy_engines_agree_with_a_lossy_contact_and_the_belt():
    v = _vehicle(contact={"stiffness_n_per_m": 1.0e6, "damping_ns_per_m": 5.0e3},
                 tensioner={"kind": "spring", "force_n": 3.0e4, "stiffness_n_per_m": 1.0e5, "damping_ns_per_m": 1.4e4,
                            "direction": [-1.0, 0.0]})
    kw = dict(speed_kmh=35, duration_s=2.0, start_m=96, **RUN)
    fast = tr.simulate(v, "rms-course-2in", engine="fast", rtol=1e-10, **kw)
    ref = tr.simulate(v, "rms-course-2in", engine="scipy", rtol=1e-10, **kw)
    assert fast.summary["min_track_force_n"] == 0.0  # lift-off
    for key in ("driver_acceleration_mps2", "left_belt_tension_n", "s1_track_force_n"):
        scale = np.max(np.abs(ref[key] - np.mean(ref[key])))
        np.testing.assert_allclose(fast[key], ref[key], atol=2e-5 * scale, rtol=0)


def test_the_contact_never_pulls():
    from trackride.physics.laws import LossyContact

    law = LossyContact(1.0e6, 5.0e3)
    assert law(-0.01, -3.0) == 0.0 and law(-0.01, 3.0) == 0.0  # off the ground
    assert law(0.002, -1.0) == 0.0  # a fast rebound: the damper would pull
    assert law(0.002, 0.1) == pytest.approx(2.0e3 + 500.0)


@pytest.mark.parametrize("change, key", [
    ({"tensioner": {"kind": "elastic", "force_n": 1.0, "direction": [-1.0, 0.0]}}, "kind"),
    ({"tensioner": {"kind": "constant", "force_n": 1.0e4}}, "direction"),
    ({"tensioner": {"kind": "constant", "force_n": 1.0e4, "direction": [1.0, 0.0]}, "shoes": None}, "direction"),
    ({"tensioner": {"kind": "locked", "direction": [-1.0, 0.0]}}, "axial_stiffness_n"),
    ({"contact": {"damping_ns_per_m": 1.0}}, "stiffness_n_per_m"),
    ({"shoes": [63, 900]}, "shoes"),
    ({"rollers_m": [[0.0, 0.0]], "roller_radius_m": 0.1}, "rollers_m"),
    ({"sprocket_m": [0.5, 0.29]}, "sprocket_m"),
    ({"spare": 1.0}, "spare"),
])
def test_bad_track_tables_get_one_line_errors(change, key):
    with pytest.raises(ParameterError) as err:
        _vehicle(**change)
    assert err.value.key == key and "\n" not in str(err.value)


def test_the_paper_track_is_refused_on_a_lossy_contact():
    with pytest.raises(ParameterError) as err:
        tr.ExactModel(_vehicle(), contact="bilateral")
    assert err.value.key == "contact"


def test_the_track_table_survives_a_rerun(tmp_path):
    v = _vehicle(contact={"stiffness_n_per_m": 1.0e6, "damping_ns_per_m": 5.0e3})
    r = tr.simulate(v, "rms-course-1in", speed_kmh=25, duration_s=1.0, start_m=96, **RUN)
    r.write(tmp_path / "run")
    again = tr.rerun(tmp_path / "run")
    np.testing.assert_array_equal(again["driver_acceleration_mps2"], r["driver_acceleration_mps2"])


@pytest.mark.parametrize("preset", ["representative-mbt-vehicle", "representative-ifv-vehicle", "torsion-bar-mbt"])
def test_the_other_presets_documented_track_data_ride(preset):
    """Each vehicle preset's documented track table (its shoes' mass left out: its hull does not say how much of
    the tracks it holds) builds a belt that closes, rests, and rides a short run."""
    from importlib import resources

    from trackride.params.vehicle import documented_track_table

    table = documented_track_table(preset)
    assert table is not None
    table.pop("shoe_mass_kg")
    doc = tomllib.loads((resources.files("trackride") / "data" / "vehicles" / f"{preset}.toml").read_text())
    doc["vehicle"]["track"] = table
    v = tr.load_vehicle(doc)
    m = tr.ExactModel(v, contact="unilateral", gravity=True, lever="mechanism")
    d, status = m.evaluate(m.initial_state(), np.zeros(m.n_stations), m.zero_commands())
    assert status == asm.OK and np.max(np.abs(d)) < 1e-8
    for side, y, idx, loop, mass, statics in v.belt_loops:
        assert 0.02 < statics.tension_n / (9.81 * v.mass_kg) < 0.3  # the M113 as run: 9.2 % of its weight
    r = tr.simulate(v, "rms-course-2in", speed_kmh=20, duration_s=1.0, start_m=100, **RUN)
    assert r.success


def test_a_symmetric_vehicle_with_belts_is_its_own_mirror_image_over_swapped_tracks():
    """Both belts alike, the stations at one x a side, lossy contacts with lift-off and damped tensioners: over two
    different courses and the same courses swapped, bounce and pitch are the same and roll changes sign."""
    table = copy.deepcopy(_mapping())
    table["station"] = [{"x_m": e["x_m"], "rotary_damping_nms_per_rad": 500.0} for e in table["station"][::2]]
    track = table["track"]
    track["shoes"] = 63
    track["contact"] = {"stiffness_n_per_m": 8.4e5, "damping_ns_per_m": 3.3e3}
    track["tensioner"] = {"kind": "constant", "force_n": 2.0e4, "damping_ns_per_m": 1.4e4, "direction": [-1.0, 0.0]}
    v = vehicle_from_mapping(table, "symmetric belts", DATA)
    kw = dict(speed_kmh=25, duration_s=4.0, start_m=96, **RUN)
    a = tr.simulate(v, "rms-course-1in", terrain_right="rms-course-2in", **kw)
    b = tr.simulate(v, "rms-course-2in", terrain_right="rms-course-1in", **kw)
    assert a.summary["min_track_force_n"] == 0.0  # wheels lift off
    for key in ("bounce_acceleration_mps2", "pitch_acceleration_radps2"):
        scale = np.sqrt(np.mean(a[key] ** 2))
        np.testing.assert_allclose(a[key], b[key], atol=2e-3 * scale, rtol=0)
    scale = np.sqrt(np.mean(a["roll_acceleration_radps2"] ** 2))
    np.testing.assert_allclose(a["roll_acceleration_radps2"], -b["roll_acceleration_radps2"], atol=2e-3 * scale, rtol=0)
    np.testing.assert_allclose(a["left_belt_tension_n"], b["right_belt_tension_n"], rtol=1e-5)


def test_a_belt_going_slack_is_an_event():
    """A soft, heavily damped spring tensioner on a harsh course: the belt goes slack and taut again, each a located
    event (its switching function, the tensioner's force, crosses zero on a step's end), and the run converges as
    one without the kink would: its check at a 100 times tighter tolerance moves the driver's RMS by under 0.5 %."""
    v = _vehicle(tensioner={"kind": "spring", "force_n": 3.0e3, "stiffness_n_per_m": 1.0e4, "damping_ns_per_m": 4.0e4,
                            "direction": [-1.0, 0.0]}, shoes=None)
    m = tr.ExactModel(v, **{k: RUN[k] for k in ("contact", "gravity", "lever")})
    n = m.n_stations
    from trackride.physics import switches as sw

    assert sw.switch_count(m.H, m.S) == n * sw.N_SWITCH + 2
    assert m.switch_label(n * sw.N_SWITCH + 1) == "right belt: slack or taut"
    r = tr.simulate(v, "rms-course-2in", speed_kmh=25, duration_s=3.0, start_m=96, check_convergence=True, **RUN)
    tension = np.concatenate([r["left_belt_tension_n"], r["right_belt_tension_n"]])
    assert np.min(tension) == 0.0 and np.max(tension) > 1e3  # slack and taut
    assert r.summary["numerical_change"]["driver_rms_acceleration_mps2"] < 5e-3


def test_a_damped_contacts_switching_function_changes_sign_where_its_force_law_does():
    """laws.contact_switch is positive exactly where the spring and damper push (s > 0 and k s + c s' > 0), negative
    where the force is zero, continuous, and zero at touch-down and the damper's pull-off, not where the wheel leaves
    the ground (its force is zero on both sides there: the damper has already held it at zero)."""
    from trackride.physics import laws

    k, c = 8.4e5, 3.3e3
    none = np.empty(0)

    def g(s, v):
        return laws.contact_switch(laws.TRACK_LOSSY, s, v, k, c, none, none, none, 0)

    rng = np.random.default_rng(25)
    for s, v in zip(rng.uniform(-2e-3, 2e-3, 2000), rng.uniform(-1.0, 1.0, 2000)):
        pushes = s > 0.0 and k * s + c * v > 0.0
        assert (g(s, v) > 0.0) == pushes
        assert laws.contact_force(laws.TRACK_LOSSY, s, v, k, c, none, none, none, 0) == (k * s + c * v if pushes else 0.0)
    for v in (-0.5, -1e-3, 1e-3, 0.5):  # continuous across the ground
        assert abs(g(1e-12, v) - g(-1e-12, v)) < 1e-5
    assert g(0.0, -0.2) < 0.0 and g(1e-6, -0.2) < 0.0 and g(-1e-6, -0.2) < 0.0  # leaving the ground: no zero
    assert g(-1e-6, 0.2) < 0.0 < g(1e-6, 0.2)  # touch-down
    s0 = 0.2 * c / k
    assert g(s0 * 1.001, -0.2) > 0.0 > g(s0 * 0.999, -0.2)  # the damper's pull-off, on the ground
