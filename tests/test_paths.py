"""Paths inside input files resolve against the file that names them (docs/formats.md, "Paths inside files").

Each test writes an input file and the files it names into one folder, then works from
another folder (``monkeypatch.chdir``): the load must find the named files beside the
input file, and the loaded data must be theirs (not a preset or shipped profile).
"""

from pathlib import Path

import numpy as np
import pytest

import trackride as tr
from trackride.errors import ParameterError, TerrainError
from trackride.io import resolve_path

_MBT = Path(tr.__file__).parent / "data" / "presets" / "representative-mbt.toml"


def _station_file(folder: Path, pressure_pa: float = 12.3e6) -> Path:
    """A copy of the representative-mbt preset with another charging pressure, so a load from it is recognisable."""
    text = _MBT.read_text(encoding="utf-8")
    lines = [f"charging_pressure_pa = {pressure_pa!r}" if ln.split("=")[0].strip() == "charging_pressure_pa" else ln
             for ln in text.splitlines()]
    path = folder / "station_b.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert tr.load_station(path).charging_pressure_pa == pressure_pa
    return path


def _course_file(folder: Path) -> Path:
    d = np.arange(0.0, 400.0, 0.5)
    z = 0.02 * np.sin(2 * np.pi * d / 7.0)
    path = folder / "course.csv"
    path.write_text("distance_m,elevation_m\n" + "".join(f"{a:.3f},{b:.6f}\n" for a, b in zip(d, z)), encoding="utf-8")
    return path


@pytest.fixture
def elsewhere(tmp_path, monkeypatch):
    """(the input files' folder, with a subfolder; the working folder, elsewhere)."""
    inputs = tmp_path / "inputs"
    (inputs / "sub").mkdir(parents=True)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    return inputs


def test_resolve_path_prefers_the_files_folder_keeps_names_and_names_where_it_looked(tmp_path):
    (tmp_path / "rms-course-2in").write_text("x")
    assert resolve_path("rms-course-2in", tmp_path, ("rms-course-2in",)) == str(tmp_path / "rms-course-2in")
    assert resolve_path("rms-course-1in", tmp_path, ("rms-course-1in",)) == "rms-course-1in"
    assert resolve_path("missing.csv", tmp_path, ()) == str(tmp_path / "missing.csv")
    assert resolve_path("/abs/x.csv", tmp_path, ()) == "/abs/x.csv"
    assert resolve_path("x.csv", None, ()) == "x.csv"


def test_a_sweep_file_finds_its_station_and_terrain_beside_it(elsewhere):
    from trackride.apps.sweep import expand, load_sweep_config, validate_case

    _station_file(elsewhere / "sub")
    _course_file(elsewhere / "sub")
    sweep = elsewhere / "sweep.toml"
    sweep.write_text('[sweep]\nstation = "sub/station_b.toml"\nterrain = ["sub/course.csv", "rms-course-1in"]\n'
                     "speed_kmh = 20.0\nduration_s = 1.0\n", encoding="utf-8")
    cases = expand(load_sweep_config(sweep))
    assert [Path(c["terrain"]).name for c in cases] == ["course.csv", "rms-course-1in"]
    assert cases[0]["terrain"] == str(elsewhere / "sub" / "course.csv")
    assert {c["station"]["charging_pressure_pa"] for c in cases} == {12.3e6}
    for c in cases:
        validate_case(c)
    sweep.write_text('[sweep]\nstation = "sub/station_b.toml"\nterrain = "course.csv"\nspeed_kmh = 20.0\n'
                     "duration_s = 1.0\n", encoding="utf-8")  # course.csv is in sub/, not beside the sweep file
    (case,) = expand(load_sweep_config(sweep))
    with pytest.raises(TerrainError, match=str(elsewhere / "course.csv")):
        validate_case(case)


def test_a_vehicle_file_finds_its_station_template_beside_it(elsewhere):
    _station_file(elsewhere / "sub")
    vehicle_text = (Path(tr.__file__).parent / "data" / "vehicles" / "representative-mbt-vehicle.toml").read_text()
    assert 'station_file = "representative-mbt"' in vehicle_text
    path = elsewhere / "vehicle.toml"
    path.write_text(vehicle_text.replace('station_file = "representative-mbt"', 'station_file = "sub/station_b.toml"'),
                    encoding="utf-8")
    v = tr.load_vehicle(path)
    assert {p.station.charging_pressure_pa for p in v.stations} == {12.3e6}
    path.write_text(vehicle_text.replace('station_file = "representative-mbt"', 'station_file = "station_b.toml"'))
    with pytest.raises(ParameterError, match=str(elsewhere / "station_b.toml")):
        tr.load_vehicle(path)


def test_an_optimiser_study_finds_its_plant_and_courses_beside_it(elsewhere):
    from trackride.apps.optimize.study import load_study

    _station_file(elsewhere / "sub")
    _course_file(elsewhere / "sub")
    path = elsewhere / "study.toml"
    path.write_text('[study]\nstation = "sub/station_b.toml"\ntrials = 2\n'
                    '[[study.parameter]]\nkey = "damping_ns_per_m"\nlow = 1e4\nhigh = 4e4\n'
                    '[[study.objective]]\nkind = "absorbed-power"\ncourses = ["sub/course.csv", "rms-course-2in"]\n'
                    "speed_kmh = 20.0\n", encoding="utf-8")
    study = load_study(path)
    assert study["plant"]["station"]["charging_pressure_pa"] == 12.3e6
    assert study["objectives"][0]["courses"] == [str(elsewhere / "sub" / "course.csv"), "rms-course-2in"]



def test_a_uq_study_finds_its_plant_and_courses_beside_it(elsewhere):
    from trackride.apps.uq.study import load_uq_study

    _station_file(elsewhere / "sub")
    _course_file(elsewhere / "sub")
    path = elsewhere / "uq.toml"
    path.write_text('[uq]\nstation = "sub/station_b.toml"\nmethod = "monte-carlo"\nsamples = 4\n'
                    '[[uq.parameter]]\nkey = "damping_ns_per_m"\ndistribution = "uniform"\nlow = 1e4\nhigh = 4e4\n'
                    '[[uq.output]]\nkind = "absorbed-power"\ncourse = "sub/course.csv"\nspeed_kmh = 20.0\n'
                    '[[uq.terrain]]\nkind = "offset"\ncourse = "sub/course.csv"\nmax_offset_m = 10.0\n',
                    encoding="utf-8")
    study = load_uq_study(path)
    assert study["plant"]["station"]["charging_pressure_pa"] == 12.3e6
    assert study["outputs"][0]["course"] == str(elsewhere / "sub" / "course.csv")
    (offset,) = [f for f in study["factors"] if f["kind"] == "offset"]
    assert offset["course"] == str(elsewhere / "sub" / "course.csv")
