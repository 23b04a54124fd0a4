"""Each bad input gets one clear, one-line error naming the parameter or file and the value."""

import math

import numpy as np
import pytest

import trackride as tr
from trackride.terrain import profile as trn
from trackride.params.station import station_from_mapping


@pytest.fixture
def table(station):
    return station.to_file_mapping()


def _error(table, exc=tr.ParameterError, **changes):
    d = dict(table)
    for k, v in changes.items():
        if v is None:
            d.pop(k)
        else:
            d[k] = v
    with pytest.raises(exc) as info:
        station_from_mapping(d, "test.toml")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("test.toml")
    return msg


def test_preset_loads_and_round_trips(station, tmp_path):
    import tomllib

    assert station.name == "representative-mbt"
    lines = ["[station]"] + [f"{k} = {v!r}" if isinstance(v, str) else f"{k} = {v!r}" for k, v in station.to_file_mapping().items()]
    p = tmp_path / "s.toml"
    p.write_text("\n".join(lines).replace("'", '"') + "\n")
    again = tr.load_station(p)
    assert tomllib.loads(p.read_text())["station"]["sprung_mass_kg"] == 3700.0
    assert again.equilibrium.phi_st_rad == pytest.approx(station.equilibrium.phi_st_rad, rel=1e-12)


def test_missing_key(table):
    msg = _error(table, crank_radius_m=None)
    assert "missing key 'crank_radius_m'" in msg


def test_unknown_key(table):
    msg = _error(table, spring_rate=3.0)
    assert "unknown key 'spring_rate'" in msg and "allowed keys" in msg


def test_wrong_type(table):
    msg = _error(table, damping_ns_per_m="stiff")
    assert "damping_ns_per_m = 'stiff'" in msg and "number" in msg


def test_non_positive_mass(table):
    msg = _error(table, unsprung_mass_kg=0.0)
    assert "unsprung_mass_kg = 0" in msg and "> 0" in msg


def test_angle_out_of_range(table):
    msg = _error(table, arm_angle_rebound_deg=185.0)
    assert "arm_angle_rebound_deg = 185" in msg and "180" in msg


def test_geometry_square_root_negative_inside_stroke(table):
    msg = _error(table, rod_length_m=0.05, rod_angle_delta_deg=-20.0, bump_stop_deg=80.0)
    assert "rod_length_m = 0.05" in msg and "square root of Eq. (1) goes negative" in msg


def test_load_the_gas_cannot_carry(table):
    msg = _error(table, exc=tr.EquilibriumError, sprung_mass_kg=30000.0)
    assert "sprung_mass_kg = 30000" in msg and "cannot carry" in msg


def test_load_too_light_rests_on_rebound_stop(table):
    msg = _error(table, exc=tr.EquilibriumError, sprung_mass_kg=500.0)
    assert "rebound stop" in msg


def test_bump_stop_past_gas_volume(table):
    msg = _error(table, gas_volume_m3=1.2e-3, bump_stop_deg=100.0)
    assert "bump_stop_deg" in msg


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(tr.ParameterError, match="no such file, and not a preset"):
        tr.load_station(tmp_path / "nope.toml")
    p = tmp_path / "bad.toml"
    p.write_text("[station\n")
    with pytest.raises(tr.ParameterError, match="not valid TOML"):
        tr.load_station(p)


def test_simulate_argument_errors(station):
    flat = trn.flat(100.0)
    with pytest.raises(tr.ParameterError, match="speed_kmh = -5"):
        tr.simulate(station, flat, speed_kmh=-5, duration_s=1)
    with pytest.raises(tr.ParameterError, match="model = 'adams'"):
        tr.simulate(station, flat, speed_kmh=5, duration_s=1, model="adams")
    with pytest.raises(tr.ParameterError, match="contact = 'glue'"):
        tr.simulate(station, flat, speed_kmh=5, duration_s=1, contact="glue")
    with pytest.raises(tr.ParameterError, match="series_terms = 0"):
        tr.simulate(station, flat, speed_kmh=5, duration_s=1, series_terms=0)


# ---- terrain ----------------------------------------------------------------------------

def _csv(tmp_path, body, name="t.csv"):
    p = tmp_path / name
    p.write_text("distance_m,elevation_m\n" + body)
    return p


def test_terrain_unsorted(tmp_path):
    with pytest.raises(tr.TerrainError, match=r"t\.csv: distance 1 m at point 2 is below.*sorted"):
        tr.load_terrain(_csv(tmp_path, "0,0\n2,0\n1,0\n"))


def test_terrain_duplicated(tmp_path):
    with pytest.raises(tr.TerrainError, match=r"distance 1 m is duplicated"):
        tr.load_terrain(_csv(tmp_path, "0,0\n1,0\n1,0.1\n"))


def test_terrain_non_numeric(tmp_path):
    with pytest.raises(tr.TerrainError, match=r"line 3: '1,abc' is not numeric"):
        tr.load_terrain(_csv(tmp_path, "0,0\n1,abc\n"))


@pytest.mark.parametrize("body", [
    None,  # the shipped 2-in course
    "distance_m,elevation_m\n0,0\n\n0.05,0.001,extra\n0.1,-2e-3\n",
    "distance_m,elevation_m\r\n0,0\r\n0.05,1.25e-3\r\n",
    'distance_m,elevation_m\n"0","0"\n0.05, 0.1 \n1_0,0\n',  # a quoted cell, spaces, an underscore (line by line)
])
def test_the_fast_terrain_reader_reads_what_the_line_by_line_reader_does(body):
    """A terrain CSV parsed by NumPy's C reader gives the very numbers the line-by-line reader gives, and whatever it
    refuses is read (and judged) line by line."""
    from importlib import resources

    from trackride.terrain import profile as P

    text = (resources.files("trackride") / "data" / "terrain" / "rms_course_2in.csv").read_text() if body is None else body
    by_rows = P._read_csv_rows(text, "t")
    for got, want in zip(P._read_csv(text, "t"), by_rows):
        assert got.dtype == want.dtype and np.array_equal(got, want)
    if body is None:
        assert P._read_csv_fast(text) is not None and by_rows[0].size > 10_000


def test_terrain_nan(tmp_path):
    with pytest.raises(tr.TerrainError, match=r"point 1 .*not finite"):
        tr.load_terrain(_csv(tmp_path, "0,0\n1,nan\n2,0\n"))


def test_terrain_too_short_for_run(tmp_path, station):
    prof = tr.load_terrain(_csv(tmp_path, "0,0\n10,0\n"))
    with pytest.raises(tr.TerrainError, match=r"t\.csv: the run covers 0 m to 27\.7778 m .*spans 0 m to 10 m"):
        tr.simulate(station, prof, speed_kmh=20, duration_s=5)


def test_terrain_bad_header(tmp_path):
    p = tmp_path / "h.csv"
    p.write_text("x,z\n0,0\n1,0\n")
    with pytest.raises(tr.TerrainError, match="expected 'distance_m,elevation_m'"):
        tr.load_terrain(p)


def test_shipped_terrain_and_base_input():
    prof = tr.load_terrain("rms-course-2in")
    assert prof.distance_m[0] == 0.0 and prof.distance_m[-1] == pytest.approx(504.75)
    t, y = prof.base_input(20 / 3.6, 20.0, 100.0)
    assert t[0] == 0.0 and t[-1] == pytest.approx(20.0) and y[0] == 0.0
    # Y(t) = z(start + v t) - z(start) at an arbitrary time
    tt = 7.3
    assert np.interp(tt, t, y) == pytest.approx(prof.elevation(100.0 + 20 / 3.6 * tt) - prof.elevation(100.0), abs=1e-12)


def test_generators():
    b = trn.half_sine_bump(0.1, 2.0, at_m=1.0, length_m=5.0)
    assert np.max(b.elevation_m) == pytest.approx(0.1, abs=1e-6)
    assert b.elevation(2.0) == pytest.approx(0.1)
    s = trn.sinusoid(0.05, 4.0, length_m=20.0)
    assert s.elevation(1.0) == pytest.approx(0.05)
    r = trn.ramp(0.2, 1.0, at_m=2.0, length_m=5.0)
    assert r.elevation(2.5) == pytest.approx(0.1) and r.elevation(4.0) == pytest.approx(0.2)
    st = trn.step(0.1, at_m=2.0, length_m=5.0)
    assert st.elevation(1.99) == 0.0 and st.elevation(2.02) == pytest.approx(0.1)


def test_failed_run_keeps_partial_result(station):
    # a soft strut, no stops, and a violent arm kick: the arm passes the slider-crank's dead point
    soft = station.replace(gas_volume_m3=4e-3, bump_stop_rad=math.radians(100.0), charging_pressure_pa=17e6)
    z0 = np.array([120.0, 0.0, 0.0, 0.0])
    with pytest.raises(tr.KinematicsError) as info:
        tr.simulate(soft, trn.flat(100.0), speed_kmh=30.0, duration_s=1.0, model="exact", stops=False, initial_state=z0)
    err = info.value
    assert err.time_s is not None and 0.0 < err.time_s < 3.0
    part = err.partial_result
    assert part.status == "failed" and part.time_s[-1] <= err.time_s
    assert part.time_s.size > 10 and np.all(np.isfinite(part["bounce_acceleration_mps2"]))
    assert "dead point" in str(err)
    assert str(err).startswith("t = ")


# ---- API types and error attributes (issue 12, class 7) -------------------------------------------

def test_station_as_a_mapping_and_numpy_scalars(station, table):
    assert tr.load_station(table) == station
    assert tr.load_station({"station": table}) == station
    t = dict(table, sprung_mass_kg=np.float64(3700.0), unsprung_mass_kg=np.int64(300))
    st = tr.load_station(t)
    assert st.unsprung_mass_kg == 300.0 and type(st.unsprung_mass_kg) is float
    with pytest.raises(tr.ParameterError, match="must be a number") as info:
        station_from_mapping(dict(table, sprung_mass_kg=np.bool_(True)))
    assert info.value.key == "sprung_mass_kg"


@pytest.mark.parametrize("key,value,exc", [
    ("unsprung_mass_kg", 0.0, tr.ParameterError),
    ("arm_angle_rebound_deg", 185.0, tr.ParameterError),
    ("damping_ns_per_m", "stiff", tr.ParameterError),
    ("sprung_mass_kg", 30000.0, tr.EquilibriumError),
    ("polytropic_index", np.float64(2.5), tr.ParameterError),
])
def test_station_errors_carry_key_and_value(table, key, value, exc):
    with pytest.raises(exc) as info:
        station_from_mapping(dict(table, **{key: value}), "test.toml")
    assert info.value.key == key and info.value.value == value


def test_missing_and_unknown_keys_carry_the_key(table):
    t = dict(table)
    t.pop("crank_radius_m")
    with pytest.raises(tr.ParameterError) as info:
        station_from_mapping(t)
    assert info.value.key == "crank_radius_m" and info.value.value is None
    with pytest.raises(tr.ParameterError) as info:
        station_from_mapping(dict(table, spring_rate=3.0))
    assert info.value.key == "spring_rate" and info.value.value == 3.0


def test_station_of_the_wrong_type_or_an_impossible_name():
    for bad in (42, 3.5, None, ["representative-mbt"]):
        with pytest.raises(tr.ParameterError, match="must be a Station, a mapping"):
            tr.load_station(bad)
    with pytest.raises(tr.ParameterError, match="no such file, and not a preset") as info:
        tr.load_station("x" * 5000)  # OSError: File name too long, before
    assert "\n" not in str(info.value) and len(str(info.value)) < 400
    with pytest.raises(tr.TerrainError, match="no such file"):
        tr.load_terrain("x" * 5000)
    with pytest.raises(tr.TerrainError, match="must be a Profile"):
        tr.load_terrain(12)


def test_files_that_are_not_utf8(tmp_path):
    p = tmp_path / "latin1.toml"
    p.write_bytes('[station]\nname = "Gel\xe4nde"\n'.encode("latin-1"))
    with pytest.raises(tr.ParameterError, match=r"latin1\.toml: not UTF-8") as info:
        tr.load_station(p)
    assert info.value.key == "station"
    c = tmp_path / "t.csv"
    c.write_bytes(b"distance_m,elevation_m\n0,0\n1,\xb50\n")
    with pytest.raises(tr.TerrainError, match=r"t\.csv: not UTF-8 text \(byte 29\)"):
        tr.load_terrain(c)


def test_files_with_a_byte_order_mark_are_read(tmp_path, station):
    p = tmp_path / "t.csv"
    p.write_bytes(b"\xef\xbb\xbfdistance_m,elevation_m\n0,0\n10,0\n")
    assert tr.load_terrain(p).length_m == 10.0
    s = tmp_path / "s.toml"
    body = "[station]\n" + "".join(f'{k} = "{v}"\n' if isinstance(v, str) else f"{k} = {v!r}\n"
                                   for k, v in station.to_file_mapping().items())
    s.write_bytes(b"\xef\xbb\xbf" + body.encode())
    assert tr.load_station(s) == station


def test_terrain_errors_carry_key_and_value(tmp_path):
    with pytest.raises(tr.TerrainError) as info:
        tr.load_terrain(_csv(tmp_path, "0,0\n1,abc\n"))
    assert info.value.key == "elevation_m" and info.value.value == "abc"
    p = tmp_path / "h.csv"
    p.write_text("x,z\n0,0\n")
    with pytest.raises(tr.TerrainError) as info:
        tr.load_terrain(p)
    assert info.value.key == "header" and info.value.value == "x,z"
    with pytest.raises(tr.TerrainError) as info:
        tr.load_terrain(_csv(tmp_path, "0,0\n1\n"))
    assert info.value.key == "line 3"


def test_error_attributes_survive_pickling():
    # sweeps send errors between processes
    import pickle

    err = pickle.loads(pickle.dumps(tr.ParameterError("m", key="k", value=1.5)))
    assert (str(err), err.key, err.value) == ("m", "k", 1.5)
    assert tr.TerrainError("plain").key is None and isinstance(tr.TerrainError("x"), ValueError)


def test_simulate_accepts_numpy_integer_speed(station):
    r = tr.simulate(station, trn.flat(100.0), speed_kmh=np.int64(20), duration_s=0.5)
    assert r.summary["speed_kmh"] == 20.0


def test_station_values_beyond_floats_are_refused_cleanly(table):
    with pytest.raises(tr.ParameterError, match=r"sprung_mass_kg = 1000.*\.\.\.: too large for a float") as info:
        station_from_mapping(dict(table, sprung_mass_kg=10**400))
    assert info.value.key == "sprung_mass_kg" and len(str(info.value)) < 200
