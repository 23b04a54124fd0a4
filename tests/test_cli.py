"""The command line, end to end (click's runner, in process)."""

import csv
import json

import pytest
from click.testing import CliRunner

from trackride.cli import main
from trackride.report.reproduce import PAPER_VALUES


def test_help_for_every_command():
    runner = CliRunner()
    for cmd in ([], ["simulate"], ["reproduce"], ["validate"], ["station"], ["ride-limit"], ["metrics"], ["sweep"]):
        r = runner.invoke(main, cmd + ["--help"])
        assert r.exit_code == 0 and "Usage" in r.output


def _simulate(out, terrain, speed_kmh, duration_s, start_m, model):
    """`trackride simulate` of the preset, asserting success."""
    r = CliRunner().invoke(main, ["simulate", "--station", "representative-mbt", "--terrain", terrain,
                                  "--speed-kmh", str(speed_kmh), "--duration-s", str(duration_s), "--start-m", str(start_m),
                                  "--model", model, "--out", str(out)])
    assert r.exit_code == 0, r.output
    return r


def test_simulate_writes_timeseries_and_summary(tmp_path):
    out = tmp_path / "run"
    _simulate(out, "rms-course-1in", 20, 2, 100, "exact")
    with (out / "timeseries.csv").open() as fh:
        rows = list(csv.reader(fh))
    need = ["time_s", "terrain_m", "bounce_m", "bounce_velocity_mps", "bounce_acceleration_mps2", "arm_angle_rad", "arm_rate_radps"]
    assert rows[0][: len(need)] == need
    assert len(rows) == 2 * 1000 + 2
    summary = json.loads((out / "summary.json").read_text())
    for key in ("model", "speed_kmh", "duration_s", "static_arm_angle_deg", "lever_arm_m", "peak_acceleration_mps2",
                "rms_acceleration_mps2", "peak_bounce_m", "rms_bounce_m", "arm_angle_range_deg", "max_gas_pressure_pa"):
        assert key in summary
    assert summary["model"] == "exact" and summary["status"] == "complete"


def test_simulate_bad_input_is_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[station]\nsprung_mass_kg = 3700.0\n")
    r = CliRunner().invoke(main, ["simulate", "--station", str(bad), "--terrain", "rms-course-1in", "--speed-kmh", "20",
                                  "--duration-s", "1", "--out", str(tmp_path / "o")])
    assert r.exit_code == 1
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "missing key 'unsprung_mass_kg'" in lines[0]


def test_station_command():
    r = CliRunner().invoke(main, ["station"])
    assert r.exit_code == 0
    info = json.loads(r.output)
    assert 0.3 < info["bounce_frequency_hz"] < 2.0 and info["lever_arm_derived"] is True


@pytest.mark.slow
def test_reproduce_end_to_end(tmp_path):
    out = tmp_path / "rep"
    r = CliRunner().invoke(main, ["reproduce", "--out", str(out)])
    assert r.exit_code == 0, r.output
    for n in (3, 6, 7, 8, 9, 10, 11, 12, 13, 14):
        assert list(out.glob(f"fig{n:02d}_*.png")), n
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert {(r["speed_kmh"], r["model"]) for r in rows} == {(s, m) for s in (20.0, 30.0) for m in ("state-space", "exact", "multibody")}
    for row in rows:
        assert row["rms_acceleration_mps2"] > 0.5 and row["peak_acceleration_mps2"] > 2 * row["rms_acceleration_mps2"]
    report = (out / "report.md").read_text()
    assert "paper, MBD (ADAMS)" in report and f"{PAPER_VALUES[20.0]['MBD (ADAMS)'][0]:.1f}" in report


def test_metrics_command_on_a_timeseries(tmp_path):
    out = tmp_path / "run"
    _simulate(out, "rms-course-2in", 20, 5, 100, "state-space")
    r = CliRunner().invoke(main, ["metrics", str(out / "timeseries.csv"), "--out", str(tmp_path / "m")])
    assert r.exit_code == 0, r.output
    res = json.loads((tmp_path / "m" / "metrics.json").read_text())
    assert res["absorbed_power_w"] > 0 and res["weighted_rms_wk_mps2"] < res["rms_acceleration_mps2"]
    assert (tmp_path / "m" / "metrics.png").exists()
    r = CliRunner().invoke(main, ["metrics", str(out / "timeseries.csv"), "--column", "nope"])
    assert r.exit_code == 1 and "no column 'nope'" in r.output


def test_ride_limit_command(tmp_path):
    r = CliRunner().invoke(main, ["ride-limit", "--terrain", "rms-course-4in", "--tol-kmh", "0.5", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "rms-course-4in" in r.output and (tmp_path / "ride_limit_curve.png").exists()
    line = (tmp_path / "ride_limits.csv").read_text().splitlines()[1].split(",")
    assert 5.0 < float(line[2]) < 40.0


def test_simulate_multibody_from_the_cli(tmp_path):
    out = tmp_path / "mb"
    _simulate(out, "halfround-8in", 10, 2, 45, "multibody")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "multibody" and summary["lever"] == "mechanism" and summary["gravity"] is True
