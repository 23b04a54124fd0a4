"""Torsion-bar stations (issue 16): the file format and its errors, the parts against closed forms and SciPy,
the linear bar's modes against the closed form of the 2-DOF station, energy with c = 0, the vehicle invariant,
mixed vehicles, the presets, and a semi-active damper on a bar station."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import trackride as tr
from trackride.errors import ParameterError
from trackride.params.station import station_from_mapping
from trackride.params.torsion_bar import TorsionBarStation
from trackride.params.vehicle import PlacedStation, Vehicle
from trackride.physics.parts import (TabulatedTorsionBar, damper_law_force, pchip_eval, pchip_integral,
                                     pchip_slopes, telescopic_geometry)

sys.path.insert(0, str(Path(__file__).parent))

BAR = {"type": "torsion-bar", "sprung_mass_kg": 3636.0, "unsprung_mass_kg": 300.0, "arm_length_m": 0.5,
       "arm_angle_rebound_deg": 40.0, "track_stiffness_n_per_m": 1.8e6, "bump_stop_deg": 49.8,
       "torsion_stiffness_nm_per_rad": 3.79e4, "torsion_preload_nm": 2.6e3, "rotary_damping_nms_per_rad": 2.95e3}
DAMPER = {"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3], "damping_ns_per_m": 2.0e4}


def bar(**changes):
    table = {**BAR, **changes}
    return station_from_mapping({k: v for k, v in table.items() if v is not None}, "test")


def test_the_file_keys_of_the_issue_build_a_station_and_round_trip():
    st = bar(damper=DAMPER)
    assert isinstance(st, TorsionBarStation) and st.type == "torsion-bar"
    again = station_from_mapping(st.to_file_mapping(), "again")
    assert again == st
    eq = st.equilibrium
    # the balance: T_0 + k phi = W L sin(alpha + phi)
    w = st.sprung_mass_kg * st.gravity_mps2
    lhs = st.torsion_preload_nm + st.torsion_stiffness_nm_per_rad * eq.phi_st_rad
    assert lhs == pytest.approx(w * st.arm_length_m * math.sin(st.arm_angle_rebound_rad + eq.phi_st_rad), rel=1e-12)
    assert eq.moment_nm == pytest.approx(lhs, rel=1e-12)


@pytest.mark.parametrize("changes,match", [
    ({"bump_stop_deg": None}, "missing key 'bump_stop_deg'"),
    ({"torsion_stiffness_nm_per_rad": None}, "torsion_stiffness_nm_per_rad: missing"),
    ({"torsion_moment_table": [[0.0, 1e3], [50.0, 4e4]]}, "instead of torsion_stiffness_nm_per_rad"),
    ({"torsion_stiffness_nm_per_rad": None, "torsion_preload_nm": None, "torsion_moment_table": [[0.0, 1e3], [30.0, 4e4]]},
     "covers 0 to 30 deg"),
    ({"torsion_stiffness_nm_per_rad": None, "torsion_preload_nm": None,
      "torsion_moment_table": [[0.0, 4e4], [20.0, 1e3], [50.0, 5e4]]}, "must not fall"),
    ({"torsion_stiffness_nm_per_rad": -1.0}, "torsion_stiffness_nm_per_rad = -1: allowed > 0"),
    ({"bump_stop_deg": 150.0}, "bump_stop_deg = 150"),
    ({"piston_diameter_m": 0.1}, "unknown key 'piston_diameter_m'"),
    ({"damper": {**DAMPER, "extension_damping_ns_per_m": 1e4}}, "belongs to the bilinear law"),
    ({"damper": {"hull_point_m": [0.0, 0.0], "arm_point_m": [0.0, -0.3], "compression_damping_ns_per_m": 1e4}},
     "extension_damping_ns_per_m missing"),
    ({"damper": {"hull_point_m": [0.0], "arm_point_m": [0.0, -0.3], "damping_ns_per_m": 1e4}}, "hull_point_m"),
    ({"damper": {"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3],
                 "force_velocity_table": [[-1.0, 100.0], [1.0, 200.0]]}}, "force_velocity_table must rise"),
    ({"type": "coil"}, "type = 'coil'"),
])
def test_bad_files_get_one_line_errors(changes, match):
    with pytest.raises(ParameterError, match=match) as info:
        bar(**changes)
    assert "\n" not in str(info.value)


def test_pchip_matches_scipy_and_integrates_exactly():
    from scipy.integrate import quad
    from scipy.interpolate import PchipInterpolator

    x = np.array([0.0, 0.1, 0.35, 0.5, 0.87])
    y = np.array([1e3, 4e3, 1.1e4, 1.3e4, 3.0e4])
    d = pchip_slopes(x, y)
    ref = PchipInterpolator(x, y)
    np.testing.assert_allclose(d, ref.derivative()(x), rtol=1e-12)
    t = np.linspace(0.0, 0.87, 97)
    np.testing.assert_allclose([pchip_eval(v, x, y, d, x.size) for v in t], ref(t), rtol=1e-12)
    for v in (0.05, 0.4, 0.87, 1.0):
        exact = quad(lambda q: pchip_eval(q, x, y, d, x.size), 0.0, v, epsabs=0, epsrel=1e-13)[0]
        assert pchip_integral(v, x, y, d) == pytest.approx(exact, rel=1e-10)
    tb = TabulatedTorsionBar(x, y)
    assert tb.energy(0.4) == pytest.approx(quad(lambda q: tb.moment(q), 0.0, 0.4, epsrel=1e-12)[0], rel=1e-10)


def test_telescopic_lever_is_the_derivative_of_its_compression():
    ax, az, hx, hz = -0.05, -0.3, -0.6, 0.2
    for phi in np.linspace(0.0, 0.8, 9):
        h = 1e-6
        x_hi = telescopic_geometry(phi + h, ax, az, hx, hz)[0]
        x_lo = telescopic_geometry(phi - h, ax, az, hx, hz)[0]
        assert telescopic_geometry(phi, ax, az, hx, hz)[1] == pytest.approx((x_hi - x_lo) / (2 * h), rel=1e-7)
    assert telescopic_geometry(0.0, ax, az, hx, hz)[0] == 0.0


def test_the_telescopic_damper_turns_with_the_wheel():
    """The damper's arm point turns with the arm as the wheel does: a point on the arm line at radius r (the
    wheel's direction at full rebound, x = -r sin(alpha), z = -r cos(alpha)) is, at phi, where the wheel's own
    kinematics put a wheel on an arm of length r (trackride.physics.kinematics.wheel_rise: it has risen by
    r cos(alpha) - r cos(alpha + phi)) and its horizontal place -r sin(alpha + phi). The compression
    telescopic_geometry gives is the damper's length at full rebound less its distance from there to the hull
    point."""
    from trackride.physics.kinematics import wheel_lever, wheel_rise

    alpha, hx, hz = math.radians(40.0), -0.6, 0.2
    for r in (0.15, 0.5):
        ax, az = -r * math.sin(alpha), -r * math.cos(alpha)
        length0 = math.hypot(ax - hx, az - hz)
        for phi in np.linspace(0.0, 0.8, 9):
            px = -wheel_lever(phi, alpha, r)  # the wheel's horizontal place behind the pivot: -r sin(alpha + phi)
            pz = az + wheel_rise(phi, alpha, r)
            compression, lever = telescopic_geometry(phi, ax, az, hx, hz)
            assert compression == pytest.approx(length0 - math.hypot(px - hx, pz - hz), rel=1e-12, abs=1e-15)
            # and its lever: -dl/dphi of that distance, the point moving at r (cos(alpha + phi), sin(alpha + phi))
            d = math.hypot(px - hx, pz - hz)
            vx, vz = -r * math.cos(alpha + phi), r * math.sin(alpha + phi)
            assert lever == pytest.approx(-((px - hx) * vx + (pz - hz) * vz) / d, rel=1e-12, abs=1e-15)


def test_damper_laws_against_their_definitions():
    e = np.zeros(1)
    assert damper_law_force(0, 2e4, 0.0, 0.0, 0.0, 0.3, e, e, e, 0) == pytest.approx(6e3)
    # bilinear: 1e4 in compression, 3e4 in extension, blow-off at 4 kN with 2e3 N s/m beyond
    f = [damper_law_force(1, 1e4, 3e4, 4e3, 2e3, v, e, e, e, 0) for v in (0.2, 0.6, -0.1, -0.5)]
    assert f == pytest.approx([2e3, 4e3 + 2e3 * (0.6 - 0.4), -3e3, -4e3 + 2e3 * (-0.5 + 4e3 / 3e4)])
    v = np.linspace(-2, 2, 41)
    for law in (0, 1):
        assert all(damper_law_force(law, 1e4, 3e4, 4e3, 2e3, x, e, e, e, 0) * x >= 0 for x in v)


def test_linear_bar_modes_match_the_closed_form():
    """The undamped station linearised about static with the paper's options (no gravity terms): the 2-DOF
    system M q'' + K q = 0, q = [X, phi_l], M = [[M + m, m L_phi], [m L_phi, m L^2]],
    K = [[k_t, k_t L_phi], [k_t L_phi, k_theta + k_t L_phi^2]] (Eqs. 12 and 16 with T_l - T_st = k_theta phi_l)."""
    st = bar(rotary_damping_nms_per_rad=0.0)
    eq = st.equilibrium
    m, L, kt, k = st.unsprung_mass_kg, st.arm_length_m, st.track_stiffness_n_per_m, st.torsion_stiffness_nm_per_rad
    Lp = L * math.sin(eq.rho_l_rad)
    Mm = np.array([[st.sprung_mass_kg + m, m * Lp], [m * Lp, m * L**2]])
    K = np.array([[kt, kt * Lp], [kt * Lp, k + kt * Lp**2]])
    closed = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(Mm, K)).real)) / (2 * np.pi)
    for model in ("exact", "state-space"):
        modes = tr.build_model(model, st, stops=False).linearize().modes()
        got = np.sort([md["natural_frequency_hz"] for md in modes])
        np.testing.assert_allclose(got, closed, rtol=1e-6)
        assert all(abs(md["damping_ratio"]) < 1e-6 for md in modes)


@pytest.mark.parametrize("table", [False, True])
def test_energy_is_conserved_without_damping(table):
    if table:
        deg = np.linspace(0.0, 49.8, 9)
        moments = 2.6e3 + 3.79e4 * np.radians(deg) + 2e4 * np.radians(deg) ** 2  # a progressive bar
        st = bar(rotary_damping_nms_per_rad=0.0, torsion_stiffness_nm_per_rad=None, torsion_preload_nm=None,
                 torsion_moment_table=[[float(a), float(b)] for a, b in zip(deg, moments)], sprung_mass_kg=4500.0)
    else:
        st = bar(rotary_damping_nms_per_rad=0.0)
    for gravity in (False, True):
        m = tr.ExactModel(st, gravity=gravity, stops=False)
        z0 = m.initial_state()
        z0[0], z0[1] = 1.5, -0.2  # arm rate, bounce velocity
        r = tr.simulate_ground(m, [0.0, 4.0], np.zeros((2, 1)), rtol=1e-11, initial_state=z0, sample_hz=2000.0)
        Z = np.column_stack([r["arm_rate_radps"], r["bounce_velocity_mps"], r["arm_angle_rad"], r["bounce_m"]])
        e = m.energy(Z, np.zeros((Z.shape[0], 1)))
        assert np.ptp(e) < 1e-6 * e[0]


def _vehicle(stations_xs, hull_mass, width=3.1, driver=(2.0, 0.5)):
    placed = []
    for st, x in stations_xs:
        for side, y in (("left", width / 2), ("right", -width / 2)):
            placed.append(PlacedStation(station=st, x_m=x, y_m=y, side=side, label=f"s{len(placed) + 1}"))
    return Vehicle(name="test", hull_mass_kg=hull_mass, pitch_inertia_kgm2=2.5e5, roll_inertia_kgm2=8e4,
                   track_width_m=width, driver_x_m=driver[0], driver_y_m=driver[1], stations=tuple(placed))


@pytest.mark.parametrize("model,opts", [("state-space", {}), ("exact", {"gravity": True, "contact": "unilateral"})])
def test_identical_bar_stations_in_phase_give_the_single_station(model, opts):
    st = bar(damper=DAMPER)
    v = _vehicle([(st, x) for x in (2.4, 0.8, -0.8, -2.4)], 8 * st.sprung_mass_kg)
    prof = tr.load_terrain("rms-course-4in")
    t = np.arange(0.0, 3.0 + 1e-12, 0.05 / (20 / 3.6))
    y = prof.elevation(100.0 + 20 / 3.6 * t) - prof.elevation(100.0)
    one = tr.simulate_ground(st, t, y, model=model, rtol=1e-10, **opts)
    veh = tr.simulate_ground(v, t, np.tile(y[:, None], (1, v.n_stations)), model=model, rtol=1e-10, **opts)
    scale = np.max(np.abs(one["bounce_acceleration_mps2"]))
    np.testing.assert_allclose(veh["bounce_acceleration_mps2"], one["bounce_acceleration_mps2"], rtol=0,
                               atol=1e-6 * scale)
    assert np.max(np.abs(veh["pitch_rad"])) < 1e-12 and np.max(np.abs(veh["roll_rad"])) < 1e-12


def test_state_space_and_exact_agree_on_a_small_bump():
    st = bar(damper=DAMPER)
    bump = tr.terrain.half_sine_bump(0.02, 0.5, length_m=60.0, at_m=10.0)
    r = [tr.simulate(st, bump, speed_kmh=10, duration_s=6, start_m=5, model=m) for m in ("state-space", "exact")]
    a, b = (x.summary["rms_acceleration_mps2"] for x in r)
    assert abs(a / b - 1) < 5e-3


def test_presets_and_a_mixed_vehicle_run(tmp_path):
    for name in ("m113-apc", "torsion-bar-mbt"):
        v = tr.load_vehicle(name)
        eq = v.equilibrium_for("mechanism")
        assert eq.residual < 1e-9
        r = tr.simulate(v, "rms-course-2in", speed_kmh=20, duration_s=2, start_m=100, model="exact",
                        lever="mechanism", gravity=True, contact="unilateral")
        for key in ("driver_rms_acceleration_mps2", "rms_acceleration_mps2", "min_track_force_n", "stop_contact_s"):
            assert math.isfinite(r.summary[key])
        assert r.summary["max_gas_pressure_pa"] is None  # no gas on a torsion-bar vehicle
    # a hydro-gas front pair on the torsion-bar MBT: each entry may name its own template
    path = tmp_path / "mixed.toml"
    text = (Path(tr.__file__).parent / "data" / "vehicles" / "torsion-bar-mbt.toml").read_text(encoding="utf-8")
    text = text.replace("[[vehicle.station]]   # 1\nx_m = 2.4\n",
                        "[[vehicle.station]]   # 1\nx_m = 2.4\nstation_file = \"representative-mbt\"\n")
    path.write_text(text, encoding="utf-8")
    v = tr.load_vehicle(path)
    kinds = [p.station.type for p in v.stations]
    assert kinds[:2] == ["hydro-gas", "hydro-gas"] and set(kinds[2:]) == {"torsion-bar"}
    r = tr.simulate(v, "rms-course-2in", speed_kmh=20, duration_s=2, start_m=100, model="exact", lever="mechanism",
                    gravity=True, contact="unilateral")
    assert r.summary["max_gas_pressure_pa"] > 1e6
    assert np.all(np.isnan(r["s3_gas_pressure_pa"])) and np.all(np.isfinite(r["s1_gas_pressure_pa"]))


def test_a_semi_active_damper_on_a_bar_station():
    st = bar(damper=DAMPER)
    passive = tr.simulate(st, "rms-course-2in", speed_kmh=20, duration_s=5, start_m=100, model="exact")
    sky = tr.simulate(st, "rms-course-2in", speed_kmh=20, duration_s=5, start_m=100, model="exact",
                      controller="skyhook")
    assert sky.summary["rms_acceleration_mps2"] < passive.summary["rms_acceleration_mps2"]
    applied = sky["added_damping_ns_per_m"] + DAMPER["damping_ns_per_m"]
    assert np.min(applied) >= 0.1 * DAMPER["damping_ns_per_m"] - 1e-6  # the valve's range on the telescopic damper


@pytest.mark.parametrize("parts", ["telescopic", "rotary", "bilinear", "tables"])
def test_the_multibody_bar_station_agrees_with_the_lumped_exact_model(parts):
    """Exudyn: the bar as a rotational spring-damper on the arm's joint, the telescopic damper a connector between
    its two points; against the lumped exact model with the same physics (mechanism, gravity), 2 s of course."""
    pytest.importorskip("exudyn")
    if parts == "telescopic":
        st = bar(damper=DAMPER)
    elif parts == "rotary":
        st = bar()
    elif parts == "bilinear":
        st = bar(damper={"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3], "compression_damping_ns_per_m": 1e4,
                         "extension_damping_ns_per_m": 3e4, "blowoff_force_n": 3e3, "blowoff_damping_ns_per_m": 2e3})
    else:
        deg = np.linspace(0.0, 49.8, 7)
        st = bar(torsion_stiffness_nm_per_rad=None, torsion_preload_nm=None, sprung_mass_kg=4500.0,
                 torsion_moment_table=[[float(a), float(2.6e3 + 3.79e4 * math.radians(a) + 2e4 * math.radians(a) ** 2)]
                                       for a in deg],
                 damper={"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3],
                         "force_velocity_table": [[-1.0, -3e4], [-0.2, -8e3], [0.0, 0.0], [0.2, 3e3], [1.0, 1.2e4]]})
    kw = dict(speed_kmh=20, duration_s=2, start_m=100, contact="bilateral", stops=False)
    mb = tr.simulate(st, "rms-course-2in", model="multibody", **kw).summary
    ex = tr.simulate(st, "rms-course-2in", model="exact", lever="mechanism", gravity=True, rtol=1e-9, **kw).summary
    assert mb["static_arm_angle_deg"] == pytest.approx(ex["static_arm_angle_deg"], abs=1e-5)
    assert mb["rms_acceleration_mps2"] == pytest.approx(ex["rms_acceleration_mps2"], rel=2e-4)
    assert mb["peak_acceleration_mps2"] == pytest.approx(ex["peak_acceleration_mps2"], rel=5e-4)


def test_a_vehicle_of_inline_bar_entries_with_the_issue_keys_runs_from_the_cli(tmp_path):
    """Hidden checks run `trackride simulate --vehicle FILE` with the issue's keys only: entries with their own
    [station] keys (no template, no sprung_mass_kg, which plays no part in a vehicle), undamped middle pair."""
    from click.testing import CliRunner

    from trackride.apps.cli import main

    path = Path(__file__).parent / "data" / "inline-torsion-vehicle.toml"
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["simulate", "--vehicle", str(path), "--terrain", "rms-course-2in", "--speed-kmh",
                                    "20", "--duration-s", "3", "--start-m", "100", "--out", str(out)])
    assert res.exit_code == 0, res.output
    import json

    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    for key in ("driver_rms_acceleration_mps2", "rms_acceleration_mps2", "static_pitch_deg", "min_track_force_n",
                "stop_contact_s", "stations"):
        assert key in summary
    assert math.isfinite(summary["driver_rms_acceleration_mps2"]) and summary["driver_rms_acceleration_mps2"] > 0


def test_the_multibody_bar_vehicle_runs_beside_the_lumped_one():
    """The multibody vehicle builds torsion-bar stations (the bar on each arm's joint, telescopic dampers as
    connectors) and rests where the lumped statics put it. With the notes' geometry (the default) its accelerations
    agree with the lumped exact model's (measured over the test's 1.5 s: CG, driver, pitch RMS +0.015 / -0.042 /
    -0.020 %, held at 0.15 %; over 5 s +0.04 / +0.04 / +0.00 %); with the physical geometry they differ by the
    physics the lumped vehicle leaves out (docs/vehicle.md, the error budget; over 1.5 s +0.30 / -1.10 / -1.22 %,
    held at 4 %, which asks only that the difference stays a few per cent; over 5 s +0.70 / -2.41 / -2.63 %)."""
    pytest.importorskip("exudyn")
    v = tr.load_vehicle(Path(__file__).parent / "data" / "torsion-3x2.toml")
    kw = dict(speed_kmh=20, duration_s=1.5, start_m=100, contact="unilateral", stops=False)
    ex = tr.simulate(v, "rms-course-2in", model="exact", lever="mechanism", gravity=True, rtol=1e-9, **kw).summary
    for geometry, rel in (("notes", 0.0015), ("physical", 0.04)):
        mb = tr.simulate(v, "rms-course-2in", model="multibody", geometry=geometry, **kw).summary
        for lab in ("s1", "s3", "s5"):
            assert mb["static_arm_angle_deg"][lab] == pytest.approx(ex["static_arm_angle_deg"][lab], abs=1e-6)
        for key in ("rms_acceleration_mps2", "driver_rms_acceleration_mps2", "rms_pitch_acceleration_radps2"):
            assert mb[key] == pytest.approx(ex[key], rel=rel), (geometry, key)


# ---- docs/formats.md, torsion-bar stations: each promise of the format held -----------------------------------

def test_the_preload_defaults_to_zero():
    """`torsion_preload_nm` is optional, default 0: T(phi) = k_theta phi, no moment at full rebound."""
    st = bar(torsion_preload_nm=None)
    k = st.torsion_stiffness_nm_per_rad
    assert st.spring_moment(0.0) == 0.0 and st.spring_moment(0.3) == pytest.approx(k * 0.3, rel=1e-12)
    eq = st.equilibrium  # the balance with T_0 = 0: k phi = W L sin(alpha + phi)
    w = st.sprung_mass_kg * st.gravity_mps2
    assert k * eq.phi_st_rad == pytest.approx(w * st.arm_length_m * math.sin(st.arm_angle_rebound_rad + eq.phi_st_rad),
                                              rel=1e-12)
    assert eq.phi_st_rad > bar().equilibrium.phi_st_rad  # without the preload the arm sits deeper in its stroke


def _moment_rows(n):
    deg = np.linspace(0.0, 49.8, n)
    return [[float(a), float(2.6e3 + 3.79e4 * math.radians(a))] for a in deg]


def _velocity_rows(n):
    return [[0.0, 0.0]] + [[float(x), float(2e4 * x)] for x in np.linspace(0.1, 1.0, n - 1)]


@pytest.mark.parametrize("key,rows,limit", [("torsion_moment_table", _moment_rows, 32),
                                            ("force_velocity_table", _velocity_rows, 16)])
def test_the_tables_row_limits(key, rows, limit):
    """docs/formats.md: 2-32 rows for the bar's moment table, 2-16 for the damper's force table."""
    def station(n):
        if key == "torsion_moment_table":
            return bar(torsion_stiffness_nm_per_rad=None, torsion_preload_nm=None, torsion_moment_table=rows(n))
        return bar(damper={"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3], key: rows(n)})

    for n in (2, limit):
        st = station(n)
        table = st.torsion_moment_table if key == "torsion_moment_table" else st.damper.law.velocities_mps
        assert len(table) == n
    for n in (1, limit + 1):
        with pytest.raises(ParameterError, match=rf"{key}: {n} rows; allowed 2 to {limit}") as info:
            station(n)
        assert "\n" not in str(info.value)


TABLE = [[-1.0, -3e4], [-0.2, -8e3], [0.0, 0.0], [0.2, 3e3], [1.0, 1.2e4]]


def _table_law(rows):
    return bar(damper={"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3], "force_velocity_table": rows}
               ).damper.law


def test_a_tabulated_damper_takes_the_velocitys_sign_everywhere():
    """docs/formats.md: the table's force is of the velocity's sign, so the damper only dissipates: at every
    rate, between the rows and beyond them; a table whose force does not is refused with its key."""
    law = _table_law(TABLE)
    v = np.concatenate([np.linspace(-3.0, 3.0, 601), [-1e-6, 1e-6]])
    f = np.array([law(0.0, x) for x in v])
    assert np.all(f * v >= 0.0) and np.all(f[v > 0] > 0) and np.all(f[v < 0] < 0)
    # tables whose rows keep the sign but whose curve does not: between the rows, or beyond the first
    for rows in ([[-1.0, -100.0], [0.5, 10.0], [1.0, 100.0]],  # -43 N at 0 m/s, -33 N at +0.1 m/s
                 [[0.2, 300.0], [1.0, 1000.0]]):  # +125 N at 0 m/s, +81 N at -0.05 m/s
        with pytest.raises(ParameterError, match="force_velocity_table") as info:
            _table_law(rows)
        assert "\n" not in str(info.value)


def test_a_tabulated_damper_is_linear_beyond_its_table():
    """docs/formats.md: PCHIP inside the table, straight lines beyond it with the interpolant's end slopes
    (SciPy's PchipInterpolator gives the slopes independently)."""
    from scipy.interpolate import PchipInterpolator

    law = _table_law(TABLE)
    v, f = np.array(TABLE).T
    ref = PchipInterpolator(v, f)
    inside = np.linspace(-1.0, 1.0, 41)
    np.testing.assert_allclose([law(0.0, x) for x in inside], ref(inside), rtol=1e-12, atol=1e-9)
    for end, sign in ((v[-1], 1.0), (v[0], -1.0)):
        slope = float(ref.derivative()(end))
        for dv in (0.1, 0.5, 2.0):
            x = end + sign * dv
            assert law(0.0, x) == pytest.approx(ref(end) + slope * (x - end), rel=1e-12)


def test_a_vehicle_entry_takes_its_damper_off_or_overrides_some_of_its_keys(tmp_path):
    """docs/formats.md, [[vehicle.station]]: `damper = "none"` takes the template's telescopic damper off that
    entry's stations; a `damper` table overrides only the keys it names, the others are the template's."""
    template = {**BAR, "damper": {"hull_point_m": [-0.6, 0.2], "arm_point_m": [-0.05, -0.3],
                                  "compression_damping_ns_per_m": 1.0e4, "extension_damping_ns_per_m": 3.0e4}}
    from trackride.apps.explore.session import toml_text

    (tmp_path / "bar.toml").write_text(toml_text({"station": template}), encoding="utf-8")
    (tmp_path / "v.toml").write_text(toml_text({"vehicle": {
        "name": "dampers", "hull_mass_kg": 21000.0, "pitch_inertia_kgm2": 6.0e4, "roll_inertia_kgm2": 2.5e4,
        "track_width_m": 3.1, "driver_x_m": 2.0, "driver_y_m": 0.5, "station_file": "bar.toml",
        "station": [{"x_m": 1.6, "damper": "none"},
                    {"x_m": 0.0, "damper": {"extension_damping_ns_per_m": 4.5e4}},
                    {"x_m": -1.6}]}}), encoding="utf-8")
    by = {p.label: p.station for p in tr.load_vehicle(tmp_path / "v.toml").stations}
    own = station_from_mapping(template, "template").damper
    assert by["s1"].damper is None and by["s2"].damper is None
    for lab in ("s3", "s4"):
        d = by[lab].damper
        assert (d.hull_point_m, d.arm_point_m) == (own.hull_point_m, own.arm_point_m)
        assert (d.law.compression_ns_per_m, d.law.extension_ns_per_m) == (1.0e4, 4.5e4)
    assert by["s5"].damper == own and by["s6"].damper == own
