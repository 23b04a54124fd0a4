"""Sweeps: grid expansion, a real Dask LocalCluster with a worker killed mid-sweep, resuming, the CLI."""

import json
import os
import signal

import pytest

pytest.importorskip("dask.distributed")

from click.testing import CliRunner  # noqa: E402
from dask.distributed import Client, LocalCluster  # noqa: E402

import trackride as tr  # noqa: E402
from trackride.cli import main  # noqa: E402
from trackride.sweep import expand, run_sweep  # noqa: E402

CONFIG = {
    "station": "representative-mbt",
    "terrain": ["rms-course-1in", "rms-course-2in"],
    "speed_kmh": [10.0, 20.0, 30.0, 40.0, 50.0],
    "duration_s": 3.0,
    "start_m": 100.0,
    "station_params": {"charging_pressure_pa": [10e6, 11.4e6, 13e6]},
}


def _journal_ids(out):
    return [json.loads(line)["case_id"] for line in (out / "rows.jsonl").read_text().splitlines() if line.strip()]


def test_expand_grid_and_validation():
    cases = expand(CONFIG)
    assert len(cases) == 2 * 5 * 3
    assert len({c["case_id"] for c in cases}) == len(cases)
    assert {c["station"]["charging_pressure_pa"] for c in cases} == {10e6, 11.4e6, 13e6}
    with pytest.raises(tr.ParameterError, match="unknown key 'speed'"):
        expand({**CONFIG, "speed": 3})
    with pytest.raises(tr.ParameterError, match="sprung_mass_kg = -1"):
        expand({**CONFIG, "station_params": {"sprung_mass_kg": [3700.0, -1.0]}})


def test_worker_killed_mid_sweep_every_row_exactly_once(tmp_path):
    cases = expand(CONFIG)
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)
    killer = Client(cluster)
    try:
        pids = killer.run(os.getpid)
        killed = []

        def on_row(row, n_done, n_total):
            if n_done == 4 and not killed:
                addr, pid = next(iter(pids.items()))
                os.kill(pid, signal.SIGKILL)  # a hard worker death, not a clean shutdown
                killed.append(addr)

        rows = run_sweep(cases, tmp_path, scheduler=cluster.scheduler_address, on_row=on_row, progress=False)
    finally:
        killer.close()
        cluster.close()
    assert killed
    ids = _journal_ids(tmp_path)
    assert sorted(ids) == sorted(c["case_id"] for c in cases)  # every row, exactly once
    assert [r["case_id"] for r in rows] == [c["case_id"] for c in cases]
    assert all(r["status"] == "complete" for r in rows)
    import pyarrow.parquet as pq

    table = pq.read_table(tmp_path / "sweep.parquet")
    assert table.num_rows == len(cases) and "station.charging_pressure_pa" in table.column_names
    assert "station.sprung_mass_kg" in table.column_names  # every input, varied or not
    assert "absorbed_power_w" in table.column_names


def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    cases = expand({**CONFIG, "terrain": "rms-course-1in", "station_params": {}})
    calls = []

    def stop_after_three(row, n_done, n_total):
        calls.append(row["case_id"])
        if len(calls) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(cases, tmp_path, on_row=stop_after_three, progress=False)
    done = set(_journal_ids(tmp_path))
    assert len(done) == 3
    second = []
    rows = run_sweep(cases, tmp_path, on_row=lambda row, n, t: second.append(row["case_id"]), progress=False)
    assert not (set(second) & done) and len(second) == len(cases) - 3
    assert sorted(_journal_ids(tmp_path)) == sorted(c["case_id"] for c in cases)
    assert len(rows) == len(cases)


def test_200_run_sweep_from_the_cli_prints_progress(tmp_path):
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(
        "[sweep]\n"
        'station = "representative-mbt"\n'
        'terrain = ["rms-course-2in", "rms-course-4in"]\n'
        "speed_kmh = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0]\n"
        "distance_m = 30.0\n"
        "start_m = 100.0\n"
        "[sweep.station_params]\n"
        "charging_pressure_pa = [9.0e6, 9.5e6, 10.0e6, 10.5e6, 11.0e6, 11.4e6, 12.0e6, 12.5e6, 13.0e6, 14.0e6]\n"
    )
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["sweep", str(cfg), "--out", str(out), "--figures"])
    assert res.exit_code == 0, res.output
    assert (out / "sweep.png").exists() and "absorbed_power_w" in res.output
    assert len(_journal_ids(out)) == 200
    assert "sweep:" in res.output and "200/200" in res.output  # tqdm's progress bar
    assert "200 rows (0 failed)" in res.output


def test_duplicate_axis_values_are_rejected():
    with pytest.raises(tr.ParameterError, match="speed_kmh lists 10.0 twice"):
        expand({**CONFIG, "speed_kmh": [10.0, 10.0]})
