"""The explorer's session (no browser): data-driven sliders, per-station edits, the saved setup read back by
``trackride simulate`` to the same numbers, refused inputs, and a light import."""

import json
import math
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import trackride as tr
from trackride.apps.cli import main
from trackride.apps.explore.session import SLIDER_KEYS, Explorer, toml_text
from trackride.apps.report.html import decimate

#: The shipped example station, found from this file (the tests may run from any folder).
MY_STATION = Path(__file__).resolve().parents[1] / "examples" / "my_station.toml"


def test_toml_text_reads_back_equal():
    doc = {"vehicle": {"name": 'a "quoted" name', "hull_mass_kg": 51800.0, "n": 3, "flag": True,
                       "table": [[0.0, 1.5e-3], [0.1, 2.0]],
                       "station": [{"x_m": 2.4, "sides": ["left"], "damper": {"c_ns_per_m": 0.1 + 0.2}},
                                   {"x_m": -2.4, "sides": ["right"]}]},
           "track": {"model": "wheel", "wheel_radius_m": 0.35}}
    assert tomllib.loads(toml_text(doc, "two\nlines")) == doc


def test_sliders_follow_the_file_keys():
    ex = Explorer("representative-mbt")
    keys = [s.key for s in ex.sliders()]
    assert keys == ["charging_pressure_pa", "gas_volume_m3", "damping_ns_per_m", "sprung_mass_kg"]
    spec = ex.sliders()[0]
    assert spec.value == pytest.approx(11.4) and spec.unit == "MPa" and spec.start < spec.value < spec.end
    # a key of another station type (a torsion bar's) gets its slider when the tables carry it
    ex.tables["torsion_stiffness_nm_per_rad"] = 8.0e4
    spec = {s.key: s for s in ex.sliders()}["torsion_stiffness_nm_per_rad"]
    assert spec.value == pytest.approx(80.0) and spec.label == SLIDER_KEYS[spec.key][0]
    with pytest.raises(tr.ParameterError, match="no slider"):
        ex.set("arm_length_m", 0.4)


def test_an_infeasible_pressure_is_refused_with_its_key():
    ex = Explorer("representative-mbt")
    ex.curve = False
    ex.set("charging_pressure_pa", 25.0)  # MPa: the gas alone carries the load at full rebound
    with pytest.raises(tr.ParameterError, match="charging_pressure_pa = 2.5e\\+07: .*rebound stop"):
        ex.compute()


def test_station_view_is_simulate_and_the_saved_file_runs_to_it(tmp_path):
    ex = Explorer("representative-mbt")
    ex.set("damping_ns_per_m", 180.0)  # kN s/m
    ex.speed_kmh = 27.0
    view = ex.compute()
    ref = tr.simulate(tr.load_station("representative-mbt").replace(damping_ns_per_m=1.8e5), "rms-course-2in",
                      speed_kmh=27.0, duration_s=20.0, start_m=100.0, model="exact", contact="unilateral",
                      lever="mechanism", gravity=True)
    assert view.driver_rms_mps2 == ref.summary["rms_acceleration_mps2"]
    assert view.ride["weighted_rms_wk_mps2"] > 0 and view.limit.limit_w == 6.0
    assert [g["speed_kmh"] for g in view.limit.grid][:3] == [6.0, 10.0, 15.0]
    f, psd = view.psd
    assert f.shape == psd.shape == view.wk_gain.shape and 0.9 < view.wk_gain.max() < 1.2
    # the saved file, through the command the page shows
    path = tmp_path / "setup.toml"
    path.write_text(ex.save_text())
    args = shlex.split(ex.command(str(path)))[1:]
    args[args.index("out/run")] = str(tmp_path / "run")
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["rms_acceleration_mps2"] == pytest.approx(view.driver_rms_mps2, rel=1e-12)


def test_vehicle_edits_per_station_and_cg_shift(tmp_path):
    ex = Explorer("representative-mbt-vehicle")
    assert ex.station_labels[:2] == ["s1", "s2"] and len(ex.station_labels) == 14
    keys = [s.key for s in ex.sliders()]
    assert "hull_mass_kg" in keys and "cg_shift_forward_m" in keys and "sprung_mass_kg" not in keys
    ex.scope = "s3"
    ex.set("damping_ns_per_m", 100.0)
    ex.scope = "all"
    ex.set("charging_pressure_pa", 12.0)
    ex.set("cg_shift_forward_m", 0.2)
    doc = ex.document()["vehicle"]
    damping = [e["damping_ns_per_m"] for e in doc["station"]]
    assert damping[2] == 1e5 and all(d == 2.5e5 for i, d in enumerate(damping) if i != 2)
    assert all(e["charging_pressure_pa"] == pytest.approx(12e6) for e in doc["station"])
    assert doc["station"][0]["x_m"] == pytest.approx(2.2) and doc["driver_x_m"] == pytest.approx(2.0)
    ex.curve = False
    view = ex.compute()
    path = tmp_path / "vehicle.toml"
    path.write_text(ex.save_text())
    r = tr.simulate(tr.load_vehicle(path), "rms-course-2in", speed_kmh=20.0, duration_s=20.0, start_m=100.0,
                    model="exact", contact="unilateral", lever="mechanism", gravity=True, geometry="as-built")
    # a vehicle with cg_height_m rides as built, as its ride limit does (issue 26)
    assert view.result.inputs["geometry"] == "as-built"
    assert r.summary["driver_rms_acceleration_mps2"] == view.driver_rms_mps2
    assert set(view.bump_stop_deg) == set(ex.station_labels)


def test_decimate_keeps_the_extremes():
    t = np.linspace(0, 1, 100001)
    y = np.sin(40 * t) + (t == t[12345]) * 5.0
    x, z = decimate(t, y, 1000)
    assert x.size <= 1000 and z.max() == y.max() and z.min() == y.min() and np.all(np.diff(x) >= 0)


def test_importing_the_explorer_and_the_cli_loads_no_panel_or_bokeh():
    code = ("import sys, json\nimport trackride.apps.explore, trackride.apps.explore.session, trackride.apps.cli\n"
            "print(json.dumps(sorted(m for m in ('panel', 'bokeh') if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert json.loads(out.strip().splitlines()[-1]) == []


def test_explore_refuses_a_bad_plant_before_serving():
    res = CliRunner().invoke(main, ["explore", "--station", "no-such-station", "--port", "5999", "--no-open"])
    assert res.exit_code == 1 and "no-such-station" in res.output and "no such file" in res.output
    res = CliRunner().invoke(main, ["explore", "--station", "representative-mbt", "--vehicle", "x", "--no-open"])
    assert res.exit_code == 2


def test_uploads_are_read_by_trackride_loaders():
    ex = Explorer("representative-mbt")
    with pytest.raises(tr.TerrainError, match="header 'distance,height'"):
        ex.use_terrain_text("distance,height\n0,0\n1,0\n", "bad.csv")
    assert ex.terrain == "rms-course-2in"  # a refused file leaves the course as it was
    p = tr.load_terrain("rms-course-4in")
    rows = "\n".join(f"{d:.17g},{z:.17g}" for d, z in zip(p.distance_m, p.elevation_m))
    ex.use_terrain_text("distance_m,elevation_m\n" + rows, "my course.csv")
    assert ex.terrain == "file" and np.array_equal(ex.terrains()[0].elevation_m, p.elevation_m)
    ex.use_plant_text(MY_STATION.read_text(encoding="utf-8"), "mine.toml")
    assert ex.kind == "station" and ex.name == tr.load_station(MY_STATION).name
    folder = ex.folder()
    assert folder.is_dir()
    del ex
    import gc

    gc.collect()
    assert not folder.exists()  # the uploads go with the session
