"""The command line, end to end (click's runner, in process)."""

import csv
import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from trackride.apps.cli import main
from trackride.apps.report.reproduce import PAPER_VALUES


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


# ---- robustness: every bad input is a one-line error, no traceback, no hang (issue 12) ----------------

def _one_line_error(r, *needles, code=1):
    """The command failed with ``code`` and one line of output holding every needle."""
    assert r.exit_code == code, (r.exit_code, r.output)
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    if code == 1:
        assert len(lines) == 1, r.output
    for n in needles:
        assert n in r.output, (n, r.output)


@pytest.mark.parametrize("args,needle", [
    (["ride-limit", "--tol-kmh", "1e-20"], "--tol-kmh"),
    (["ride-limit", "--limit-w", "-1"], "--limit-w"),
    (["ride-limit", "--shock-g", "nan"], "--shock-g"),
    (["simulate", "--station", "representative-mbt", "--terrain", "flat", "--speed-kmh", "nan", "--duration-s", "1",
      "--out", "o"], "--speed-kmh"),
    (["simulate", "--station", "representative-mbt", "--terrain", "flat", "--speed-kmh", "10", "--duration-s", "inf",
      "--out", "o"], "--duration-s"),
    (["simulate", "--station", "representative-mbt", "--terrain", "flat", "--speed-kmh", "10", "--duration-s", "1",
      "--sample-hz", "0", "--out", "o"], "--sample-hz"),
    (["simulate", "--station", "representative-mbt", "--terrain", "flat", "--speed-kmh", "10", "--duration-s", "1",
      "--series-terms", "0", "--out", "o"], "--series-terms"),
    (["sweep", "README.md", "--out", "o", "--workers", "0"], "--workers"),
    (["metrics", "README.md", "--settle-s", "-1"], "--settle-s"),
])
def test_arguments_out_of_range_are_usage_errors(args, needle):
    r = CliRunner().invoke(main, args)
    _one_line_error(r, needle, code=2)


def _not_utf8(path):
    path.write_bytes(b"\xff\xfe[station]\nsprung_mass_kg = 1\n")
    return path


def test_files_that_are_not_utf8_name_the_file(tmp_path):
    bad = _not_utf8(tmp_path / "bad.toml")
    r = CliRunner().invoke(main, ["station", "--station", str(bad)])
    _one_line_error(r, str(bad), "UTF-8")
    r = CliRunner().invoke(main, ["simulate", "--station", "representative-mbt", "--terrain", str(bad), "--speed-kmh", "10",
                                  "--duration-s", "1", "--out", str(tmp_path / "o")])
    _one_line_error(r, str(bad), "UTF-8")
    r = CliRunner().invoke(main, ["metrics", str(bad)])
    _one_line_error(r, str(bad), "UTF-8")


_TS = "time_s,bounce_acceleration_mps2\n"


@pytest.mark.parametrize("body,needle", [
    ("", "2 samples"),                                   # header only
    ("0,1\n0.001,2,3\n0.002,1\n", "line 3: 3 field(s)"),  # wrong field count
    ("0,1\n0.001,x\n0.002,1\n", "is not a number"),
    ("0,1\n0.001,2\n0.005,1\n0.006,1\n", "not uniformly sampled"),
    ("0,1\n0.001,2\n0.002,1\n0.002,1\n", "does not increase"),
    ("0,1\n0.001,2\n0.002,1\n0.003,1", "truncated"),     # cut inside the last line
    ("0,1\n0.001,nan\n0.002,1\n", "NaN"),
    ("0,1\n0.02,2\n0.04,1\n", "above 60 Hz"),           # 50 Hz: too slow for the 30 Hz shock filter
])
def test_metrics_malformed_csv_is_one_line(tmp_path, body, needle):
    p = tmp_path / "ts.csv"
    p.write_text(_TS + body)
    r = CliRunner().invoke(main, ["metrics", str(p)])
    _one_line_error(r, needle, str(p))


def test_metrics_settle_and_sign(tmp_path):
    import numpy as np

    t = np.arange(0, 6.0, 1e-3)
    x = 3.0 + np.sin(2 * np.pi * 2.0 * t)  # does not start at rest: an offset of 3 m/s^2
    p = tmp_path / "ts.csv"
    p.write_text(_TS + "".join(f"{a:.10g},{b:.10g}\n" for a, b in zip(t, x)))
    out = {}
    for args in ([], ["--settle-s", "3"], ["--shock-sign", "down"]):
        r = CliRunner().invoke(main, ["metrics", str(p), *args, "--out", str(tmp_path / "m")])
        assert r.exit_code == 0, r.output
        out[tuple(args)] = json.loads((tmp_path / "m" / "metrics.json").read_text())
    # settled: the weighting's high-pass has removed the offset, so a_w is the 2 Hz sinusoid's alone
    from trackride.analysis.ride import iso_weighting

    expected = abs(iso_weighting("Wk").response(2.0)) / 2**0.5
    assert out[("--settle-s", "3")]["weighted_rms_wk_mps2"] == pytest.approx(expected, rel=0.01)
    assert abs(out[()]["weighted_rms_wk_mps2"] / expected - 1) > 0.05  # the transient of the 3 m/s^2 step
    # the signal is positive throughout: the low-passed downward peak is the filter's undershoot only
    assert out[("--shock-sign", "down")]["shock_peak_g"] < 0.1 * out[()]["shock_peak_g"]


def test_out_below_a_file_or_unwritable_is_refused_before_computing(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out, code in ((blocker / "run", 1), (blocker, 2)):  # the second one click refuses itself (a usage error)
        r = CliRunner().invoke(main, ["simulate", "--station", "representative-mbt", "--terrain", "rms-course-1in",
                                      "--speed-kmh", "20", "--duration-s", "1e9", "--out", str(out)])
        _one_line_error(r, "--out", code=code)  # 1e9 s would not finish: the check comes first
    r = CliRunner().invoke(main, ["metrics", str(blocker), "--out", str(blocker / "m")])
    _one_line_error(r, "--out")
    if Path("/proc/self").is_dir():  # not writable even by root
        r = CliRunner().invoke(main, ["ride-limit", "--out", "/proc/trackride-out"])
        _one_line_error(r, "--out", "cannot write")


def test_station_overdamped_mode_is_reported(tmp_path, station):
    m = station.to_file_mapping()
    m["damping_ns_per_m"] = 1e8
    p = tmp_path / "od.toml"
    p.write_text("[station]\n" + "".join(f'{k} = "{v}"\n' if isinstance(v, str) else f"{k} = {v!r}\n" for k, v in m.items()))
    r = CliRunner().invoke(main, ["station", "--station", str(p)])
    assert r.exit_code == 0, r.output
    info = json.loads(r.output)
    modes = {info["bounce_mode"], info["wheel_hop_mode"]}
    assert modes == {"overdamped", "oscillatory"}
    od = "bounce" if info["bounce_mode"] == "overdamped" else "wheel_hop"
    assert info[f"{od}_frequency_hz"] == 0.0 and info[f"{od}_damping_ratio"] > 1.0
    assert info[f"{od}_natural_frequency_hz"] > 0


def test_station_modes_match_the_linear_model(station):
    # the modes trackride station prints come from the model's linearisation; the analytic one agrees
    import numpy as np

    from trackride.linear import linearize_station
    from trackride.models import build_model

    m = build_model("exact", station)
    lam = np.linalg.eigvals(linearize_station(m).state_matrix())
    lam = sorted(lam[lam.imag > 0], key=abs)
    modes = m.linearize().modes()
    assert [x["frequency_hz"] for x in modes] == pytest.approx([l.imag / (2 * np.pi) for l in lam], rel=1e-6)
    assert [x["damping_ratio"] for x in modes] == pytest.approx([-l.real / abs(l) for l in lam], rel=1e-6)
    r = CliRunner().invoke(main, ["station"])
    assert json.loads(r.output)["bounce_frequency_hz"] == pytest.approx(modes[0]["frequency_hz"], rel=1e-12)


def test_ride_limit_at_or_below_the_lowest_speed(tmp_path):
    r = CliRunner().invoke(main, ["ride-limit", "--terrain", "rms-course-4in", "--limit-w", "0.01", "--tol-kmh", "1",
                                  "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "<= 2" in r.output
    import pandas as pd

    row = pd.read_csv(tmp_path / "ride_limits.csv").iloc[0]
    assert row["absorbed_power_status"] == "at or below" and row["absorbed_power_speed_kmh"] == 2.0
    assert row["shock_status"] == "not assessed" and row["limit_w"] == 0.01


def test_help_summaries_are_not_cut_off():
    r = CliRunner().invoke(main, ["--help"])
    commands = r.output.split("Commands:")[1].strip().splitlines()
    assert len(commands) == len(main.commands) == 12  # with explore, optimize and uq
    for line in commands:
        assert not line.rstrip().endswith("..."), line


def _readme_commands(text):
    """(command, [options]) of every `trackride ...` line in the code blocks of a README text (continuations joined)."""
    import re

    blocks, current, shell = [], None, False
    for line in text.splitlines():
        if line.startswith("```"):
            if current is None:  # an opening fence: keep shell blocks only
                current, shell = [], line.strip() in ("```", "```bash", "```sh", "```console")
            else:
                if shell:
                    blocks.append("\n".join(current))
                current = None
        elif current is not None:
            current.append(line)
    out = []
    for block in blocks:
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("#")[0]
            for m in re.finditer(r"(?:^|\s|/)trackride\s+([a-z-]+(?:\s+[a-z][a-z-]*)?)(.*?)(?:&&|$)", line):
                words = m.group(1).split()
                if len(words) == 2 and words[0] not in GROUPS:  # the second word was an argument (a file)
                    words, rest = words[:1], f" {words[1]}{m.group(2)}"
                else:
                    rest = m.group(2)
                out.append((" ".join(words), re.findall(r"(--[a-z][a-z0-9-]*)", rest)))
    return out


#: Commands of the CLI that are groups of subcommands.
GROUPS = ("control",)


def _missing_in_help(cmds):
    """README command lines whose command or option `trackride CMD --help` does not know."""
    runner = CliRunner()
    missing = []
    for cmd, options in cmds:
        r = runner.invoke(main, cmd.split() + ["--help"])
        if r.exit_code != 0:
            missing.append(cmd)
            continue
        missing += [f"{cmd} {opt}" for opt in options if not re.search(rf"(^|[\s,/]){re.escape(opt)}([\s,/=]|$)", r.output, re.M)]
    return missing


def test_readme_commands_and_options_exist_in_help():
    cmds = _readme_commands((Path(__file__).resolve().parents[1] / "README.md").read_text())
    assert {c for c, _ in cmds} >= {"simulate", "station", "reproduce", "validate", "ride-limit", "metrics", "sweep"}
    assert sum(len(o) for _, o in cmds) >= 15
    assert _missing_in_help(cmds) == []


def test_readme_check_can_fail():
    text = "```bash\ntrackride simulate --station x \\\n    --speed-kmh 3 --nope 1 --out o\ntrackride nonsense --out o\n```\n"
    cmds = _readme_commands(text)
    assert cmds == [("simulate", ["--station", "--speed-kmh", "--nope", "--out"]), ("nonsense", ["--out"])]
    assert _missing_in_help(cmds) == ["simulate --nope", "nonsense"]


@pytest.mark.parametrize("address", ["nonsense://x", "tcp://host", "tcp://host:99999", "tcp://:8786", "host name:1"])
def test_sweep_scheduler_address_form_is_checked(address):
    r = CliRunner().invoke(main, ["sweep", "README.md", "--out", "o", "--scheduler", address])
    _one_line_error(r, "--scheduler", code=2)



def test_sweep_scheduler_addresses_of_the_right_form_pass():
    from trackride.apps.cli import _scheduler_address

    for address in ("tcp://127.0.0.1:8786", "tls://scheduler.example.org:8786", "10.0.0.2:8786", "tcp://[::1]:8786",
                    "inproc://cluster"):
        assert _scheduler_address(None, None, address) == address
