"""Sweeps: grid expansion, case validation, a real Dask LocalCluster with a worker killed mid-sweep, failing
cases kept as rows, resuming (also after a cut journal line), bounded waits for workers and schedulers, the CLI."""

import json
import os
import signal
import time

import pandas as pd
import pytest

pytest.importorskip("dask.distributed")

from click.testing import CliRunner  # noqa: E402
from dask.distributed import Client, LocalCluster  # noqa: E402

import trackride as tr  # noqa: E402
import trackride.solvers.simulate as sim_module  # noqa: E402
import trackride.apps.sweep as sweep_module  # noqa: E402
from trackride.apps.cli import main  # noqa: E402
from trackride.apps.sweep import expand, run_case, run_sweep, validate_case  # noqa: E402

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
    good, bad = expand({**CONFIG, "terrain": "rms-course-1in", "speed_kmh": 10.0,
                        "station_params": {"sprung_mass_kg": [3700.0, -1.0]}})
    validate_case(good)
    with pytest.raises(tr.ParameterError, match="sprung_mass_kg = -1"):  # a case's station, checked per case
        validate_case(bad)
    with pytest.raises(tr.ParameterError, match="speed_kmh is an empty list"):
        expand({**CONFIG, "speed_kmh": []})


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
    done = _journal_ids(tmp_path)
    assert len(set(done)) == 3
    # a crash in the middle of the last line: the fragment must not swallow the next row
    journal = tmp_path / "rows.jsonl"
    text = journal.read_bytes()
    journal.write_bytes(text[: len(text) - len(text.splitlines()[-1]) // 2 - 1])
    cut = done[-1]
    second = []
    rows = run_sweep(cases, tmp_path, on_row=lambda row, n, t: second.append(row["case_id"]), progress=False)
    assert cut in second and not (set(second) & set(done[:-1])) and len(second) == len(cases) - 2
    lines = journal.read_text().splitlines()
    assert all(json.loads(line) for line in lines)  # every line whole again
    assert sorted(_journal_ids(tmp_path)) == sorted(c["case_id"] for c in cases)  # each once
    assert len(rows) == len(cases)
    third = []
    run_sweep(cases, tmp_path, on_row=lambda row, n, t: third.append(row), progress=False)
    assert third == []  # a finished sweep resumes to nothing (and starts no cluster)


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


# ---- issue 12: one bad case does not sink a sweep; journals; bounded waits ---------------

ISSUE12 = {"terrain": "rms-course-2in", "speed_kmh": [10.0, 20.0, 30.0, 90.0], "duration_s": 20.0, "start_m": 100.0}


def _step_file(path, height_m=0.5):
    path.write_text("distance_m,elevation_m\n0,0\n5,0\n5.001,%g\n60,%g\n" % (height_m, height_m))
    return path


def test_issue12_example_90kmh_off_the_course_and_a_failing_run_do_not_sink_the_sweep(tmp_path):
    """The issue's example: 90 km/h for 20 s from 100 m runs off the 505 m course.

    With it, a case that fails at run time (a 0.5 m step at 40 km/h without stops drives the
    arm past the dead point: a KinematicsError on the worker). The other three complete.
    """
    step = _step_file(tmp_path / "step.csv")
    cases = expand(ISSUE12) + expand({"terrain": str(step), "speed_kmh": 40.0, "duration_s": 3.0, "stops": False})
    events = []
    out = tmp_path / "out"
    rows = run_sweep(cases, out, progress=False, on_invalid=lambda row: events.append(("invalid", row["speed_kmh"])),
                     on_row=lambda row, n, t: events.append(("row", row["speed_kmh"])))
    assert events[0] == ("invalid", 90.0) and sum(e[0] == "row" for e in events) == 4  # reported before any run
    status = {(r["terrain"], r["speed_kmh"]): r for r in rows}
    assert [status["rms-course-2in", v]["status"] for v in (10.0, 20.0, 30.0)] == ["complete"] * 3
    bad = status["rms-course-2in", 90.0]
    assert bad["status"] == "invalid" and bad["error_type"] == "TerrainError"
    assert "100 m to 600 m" in bad["message"] and "504.75 m" in bad["message"] and "\n" not in bad["message"]
    failed = status[str(step), 40.0]
    assert failed["status"] == "failed" and failed["error_type"] == "KinematicsError" and 0 < failed["failed_at_s"] < 3
    for name in ("sweep.csv", "sweep.parquet"):
        table = pd.read_csv(out / name) if name.endswith(".csv") else pd.read_parquet(out / name)
        assert len(table) == 5 and list(table["case_id"]) == [c["case_id"] for c in cases]
        assert list(table["status"]) == ["complete"] * 3 + ["invalid", "failed"]
        assert table["rms_acceleration_mps2"].iloc[:3].between(0.5, 10).all()
    assert len(_journal_ids(out)) == 4  # invalid cases are checked again on a resume, not journaled


@pytest.mark.parametrize("override, match", [
    ({"terrain": "no-such-course"}, "terrain = 'no-such-course': no such file"),
    ({"terrain": 3}, "terrain = 3: must be a shipped profile name or a CSV file path"),
    ({"model": "exakt"}, "model = 'exakt': allowed values are state-space, exact, multibody"),
    ({"speed_kmh": 0.0}, r"speed_kmh = 0.0: must be a finite number > 0 \[km/h\]"),
    ({"speed_kmh": -5.0}, "speed_kmh = -5.0"),
    ({"speed_kmh": "fast"}, "speed_kmh = 'fast'"),
    ({"duration_s": float("nan")}, "duration_s = nan"),
    ({"start_m": "here"}, "start_m = 'here': must be a finite number"),
    ({"start_m": 500.0}, "rms-course-2in: the run covers 500 m to 505.556 m"),
    ({"start_m": -1.0}, "the run covers -1 m to"),
    ({"sample_hz": 0.1}, r"sample_hz = 0.1: below [0-9.]+ Hz, 2.5 times the model's highest linear mode"),
    ({"sample_hz": 4e9}, r"sample_hz = 4e\+09: 4e\+09 samples over duration_s = 1; allowed at most 2e\+06"),
    ({"sample_hz": 50.0}, r"sample_hz = 50: the ride metrics of a sweep row cannot use 51 samples at this rate .*above 60 Hz"),
    ({"contact": "sticky"}, "contact = 'sticky': allowed values are bilateral, unilateral"),
    ({"stops": "yes"}, "stops = 'yes': must be True or False"),
    ({"lever": "long"}, "lever = 'long': allowed values are constant, mechanism"),
    ({"gravity": 1}, "gravity = 1: must be True or False"),
    ({"series_terms": 0}, "series_terms = 0: allowed 1 to 40"),
    ({"model": "multibody", "lever": "constant"}, "lever = 'constant': the multibody model has the mechanism's own lever"),
    ({"model": "multibody", "series_terms": 3}, "series_terms = 3: does not apply to model = 'multibody'"),
    ({"station_params": {"damping_ns_per_m": -1.0}}, "damping_ns_per_m = -1"),
])
def test_every_case_is_validated_before_any_run(override, match):
    config = {"terrain": "rms-course-2in", "speed_kmh": 20.0, "duration_s": 1.0, "start_m": 100.0, **override}
    (case,) = expand(config)
    with pytest.raises(tr.TrackrideError, match=match) as info:
        validate_case(case)
    assert "\n" not in str(info.value)


def test_distance_m_with_a_bad_speed_is_a_case_error_not_a_crash():
    cases = expand({"terrain": "rms-course-2in", "speed_kmh": [0.0, 20.0], "distance_m": 50.0, "start_m": 100.0})
    with pytest.raises(tr.ParameterError, match="speed_kmh = 0.0"):
        validate_case(cases[0])
    validate_case(cases[1])
    assert cases[1]["duration_s"] == pytest.approx(9.0)


def test_a_sweep_with_no_valid_case_is_refused_before_the_cluster(tmp_path):
    out = tmp_path / "out"
    t0 = time.perf_counter()
    with pytest.raises(tr.ParameterError, match=r"^sweep: all 2 cases are invalid; the first, case \w+: speed_kmh = -1"):
        run_sweep({**ISSUE12, "speed_kmh": [-1.0, -2.0]}, out, progress=False)
    assert time.perf_counter() - t0 < 5 and not out.exists()


def test_output_location_is_checked_before_anything_runs(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(tr.ParameterError, match="is a file, so no folder can be made below it"):
        run_sweep(ISSUE12, tmp_path / "file" / "out", progress=False)


@pytest.mark.parametrize("n", [0, -1, 2.5, True, "2", None, 10**6])
def test_n_workers_must_be_a_whole_number_in_range(tmp_path, n):
    with pytest.raises(tr.ParameterError, match=r"^n_workers = .*: must be a whole number from 1 to \d+"):
        run_sweep(ISSUE12, tmp_path, n_workers=n, progress=False)


def test_n_workers_accepts_numpy_integers():
    import numpy as np

    from trackride.apps.sweep import _check_workers

    assert _check_workers(np.int64(2)) == 2


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:1", "nonsense", "foo://bar:1", ""])
def test_a_bad_scheduler_address_fails_fast_in_one_line(tmp_path, address):
    t0 = time.perf_counter()
    with pytest.raises(tr.ParameterError, match=r"^scheduler = ") as info:
        run_sweep({**ISSUE12, "speed_kmh": 10.0}, tmp_path, scheduler=address, connect_timeout_s=2.0, progress=False)
    assert time.perf_counter() - t0 < 10 and "\n" not in str(info.value)
    from trackride.apps.sweep import CONNECT_TIMEOUT_S

    assert CONNECT_TIMEOUT_S <= 10  # the default, not dask's 30 s


def test_run_case_records_every_kind_of_failure_with_its_type(monkeypatch):
    import trackride.solvers.simulate as sim

    (case,) = expand({**ISSUE12, "speed_kmh": 10.0, "duration_s": 1.0})
    for exc, status in ((tr.KinematicsError("t = 0.3 s: past the dead point\nmore", time_s=0.3), "failed"),
                        (tr.ParameterError("sample_hz = 5: below the model's highest mode"), "invalid"),
                        (ZeroDivisionError("float division by zero"), "error")):
        def boom(*args, _exc=exc, **kwargs):
            raise _exc

        monkeypatch.setattr(sim, "prepare", boom)
        row = run_case(case)
        assert (row["status"], row["error_type"], row["message"]) == (status, type(exc).__name__, str(exc).splitlines()[0])
        assert row["speed_kmh"] == 10.0 and "station.sprung_mass_kg" in row
    assert row.get("failed_at_s") is None


def _raise_for_20kmh(mdl, t, Z, D, T, W, U, inputs, *args):
    if inputs["speed_kmh"] == 20.0:
        raise MemoryError("worker ran out of memory")
    return ORIGINAL["make_result"](mdl, t, Z, D, T, W, U, inputs, *args)


def _lose_chunks_with_20kmh(cases):
    if any(c["speed_kmh"] == 20.0 for c in cases):
        raise RuntimeError("task lost")
    return ORIGINAL["run_cases"](cases)


ORIGINAL = {"make_result": sim_module.make_result, "run_cases": sweep_module.run_cases}


def test_exceptions_on_workers_become_error_rows_and_are_retried_on_resume(tmp_path, monkeypatch):
    cases = expand({**ISSUE12, "speed_kmh": [10.0, 20.0, 30.0], "duration_s": 1.0})
    # threads in this process, so the patched task functions reach the workers
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    try:
        # inside a chunk: the case's exception is its row, its neighbours complete
        monkeypatch.setattr(sim_module, "make_result", _raise_for_20kmh)
        # time_limit_s=None: the cases run in the worker (here this process), where the patches are
        rows = run_sweep(cases, tmp_path / "a", scheduler=cluster.scheduler_address, chunk_size=3, progress=False,
                         time_limit_s=None)
        assert [(r["status"], r["error_type"]) for r in rows] == [("complete", ""), ("error", "MemoryError"),
                                                                  ("complete", "")]
        # a whole task lost: each of its cases gets the error, the other tasks' rows are kept
        monkeypatch.setattr(sim_module, "make_result", ORIGINAL["make_result"])
        monkeypatch.setattr(sweep_module, "run_cases", _lose_chunks_with_20kmh)
        rows = run_sweep(cases, tmp_path / "b", scheduler=cluster.scheduler_address, chunk_size=1, progress=False,
                         time_limit_s=None)
        assert [(r["status"], r["error_type"]) for r in rows] == [("complete", ""), ("error", "RuntimeError"),
                                                                  ("complete", "")]
        monkeypatch.setattr(sweep_module, "run_cases", ORIGINAL["run_cases"])
        again = []
        rows = run_sweep(cases, tmp_path / "b", scheduler=cluster.scheduler_address, progress=False,
                         on_row=lambda row, n, t: again.append(row["speed_kmh"]), time_limit_s=None)
    finally:
        cluster.close()
    assert again == [20.0] and [r["status"] for r in rows] == ["complete"] * 3  # only the error row is retried
    assert pd.read_csv(tmp_path / "b" / "sweep.csv")["status"].tolist() == ["complete"] * 3


def test_local_workers_start_without_dasks_malloc_trim_threshold(monkeypatch):
    """Dask gives its workers MALLOC_TRIM_THRESHOLD_, which fixes glibc's mmap threshold: every signal of every
    Result is then mapped and faulted in afresh (sweep.LOCAL_WORKER_CONFIG). The local cluster's workers start
    without it."""
    import dask

    assert "MALLOC_TRIM_THRESHOLD_" in dask.config.get("distributed.nanny.pre-spawn-environ")  # Dask's default
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)  # a nanny of an earlier test may have set it here
    client, cluster = sweep_module._connect(None, 1, 5.0, 60.0)
    try:
        seen = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    finally:
        client.close()
        cluster.close()
    assert list(seen.values()) == [None]


def test_chunk_size_range(tmp_path):
    with pytest.raises(tr.ParameterError, match="chunk_size = 0: must be a whole number from 1 to 10000"):
        run_sweep(ISSUE12, tmp_path, chunk_size=0, progress=False)


def test_journal_repair_of_a_cut_last_line(tmp_path):
    from trackride.apps.sweep import _read_journal

    j = tmp_path / "rows.jsonl"
    a, b = json.dumps({"case_id": "a", "status": "complete"}), json.dumps({"case_id": "b", "status": "failed"})
    j.write_text(a + "\n" + b[:10])  # cut inside the second row
    assert list(_read_journal(j)) == ["a"] and j.read_text() == a + "\n"
    j.write_text(a + "\n" + b)  # whole row, only its newline lost
    assert list(_read_journal(j)) == ["a", "b"] and j.read_text() == a + "\n" + b + "\n"
    j.write_bytes(b"\xff\xfe{garbage\n" + (a + "\n").encode())  # an unreadable line elsewhere is skipped
    assert list(_read_journal(j)) == ["a"]


def test_case_id_follows_the_terrain_file_contents(tmp_path):
    path = _step_file(tmp_path / "t.csv", 0.05)
    config = {"terrain": str(path), "speed_kmh": 10.0, "duration_s": 1.0}
    first = expand(config)[0]["case_id"]
    assert expand(config)[0]["case_id"] == first
    path.write_text(path.read_text().replace("0.05", "5e-2"))  # same numbers, other spelling: the same run
    assert expand(config)[0]["case_id"] == first
    _step_file(path, 0.06)
    assert expand(config)[0]["case_id"] != first


# ---- properties -----------------------------------------------------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(),
                    st.text(max_size=8), st.none(), st.lists(st.integers(), max_size=2))


@settings(max_examples=150, deadline=None)
@given(key=st.sampled_from(["speed_kmh", "duration_s", "start_m", "sample_hz", "terrain", "model", "contact", "stops",
                            "lever", "gravity", "series_terms"]),
       value=_values)
def test_validate_case_accepts_or_refuses_in_one_line(key, value):
    """Any value of any key: the case validates, or a TrackrideError with a one-line message."""
    config = {"terrain": "rms-course-2in", "speed_kmh": 20.0, "duration_s": 1.0, "start_m": 100.0, key: value}
    if isinstance(value, list) or value is None and key in ("terrain", "speed_kmh", "duration_s"):
        return  # a list is an axis, and a missing required key is the whole config's error (tested above)
    (case,) = expand(config)
    try:
        validate_case(case)
    except tr.TrackrideError as exc:
        assert "\n" not in str(exc) and str(exc)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lines=st.lists(st.one_of(st.builds(lambda i, s: json.dumps({"case_id": f"c{i}", "status": s}),
                                          st.integers(0, 5), st.sampled_from(["complete", "failed", "error"])),
                                st.binary(max_size=12).map(lambda b: b.decode("latin-1"))), max_size=6),
       cut=st.integers(0, 400))
def test_journal_read_never_fails_and_leaves_whole_lines(tmp_path, lines, cut):
    """Any journal cut anywhere: reading repairs it to whole lines, and reading again changes nothing."""
    from trackride.apps.sweep import _read_journal

    j = tmp_path / "rows.jsonl"
    data = "\n".join(lines).encode("utf-8", "surrogateescape")[:cut]
    j.write_bytes(data)
    rows = _read_journal(j)
    repaired = j.read_bytes()
    assert repaired == b"" or repaired.endswith(b"\n")
    assert data.startswith(repaired.rstrip(b"\n")) or repaired == data + b"\n"
    assert _read_journal(j) == rows and j.read_bytes() == repaired
    assert all(r["case_id"] == k for k, r in rows.items())


def test_a_case_past_the_time_limit_is_killed_and_the_others_complete(tmp_path):
    import psutil

    quick = expand({"terrain": "rms-course-1in", "speed_kmh": [10.0, 20.0], "duration_s": 2.0, "start_m": 100.0})
    # ~1000 s of wall time in Exudyn's solver, which never returns to Python until the run ends
    runaway = expand({"terrain": "rms-course-1in", "speed_kmh": 1.0, "duration_s": 1000.0, "start_m": 100.0,
                      "model": "multibody", "sample_hz": 100.0})
    cases = [quick[0], *runaway, quick[1]]
    out = tmp_path / "limited"
    # the limit counts a child's start (interpreter, imports, the compiled cache): 5 s timed the quick 2 s cases out
    # on the shared 2-core machine at a load of 14, so the limit leaves room for a loaded machine
    rows = run_sweep(cases, out, n_workers=1, chunk_size=3, time_limit_s=10.0, progress=False)  # one task, in order
    assert [r["status"] for r in rows] == ["complete", "timeout", "complete"]
    cut = rows[1]
    assert cut["time_limit_s"] == 10.0 and cut["error_type"] == "TimeoutError"
    assert "ran past time_limit_s = 10 s" in cut["message"]
    pid = int(cut["message"].split("process ")[1].split()[0])
    assert not psutil.pid_exists(pid)  # really stopped, not left running
    for row, case in zip((rows[0], rows[2]), quick):  # a child's row is the row of the same case run here
        here = run_case(case)
        assert row["rms_acceleration_mps2"] == here["rms_acceleration_mps2"]
        assert row["absorbed_power_w"] == here["absorbed_power_w"]
    assert pd.read_csv(out / "sweep.csv")["status"].tolist() == ["complete", "timeout", "complete"]
    again = []
    run_sweep(cases, out, n_workers=1, time_limit_s=10.0, progress=False, on_row=lambda row, n, t: again.append(row))
    assert again == []  # a timeout under the same limit is final; only a larger limit retries it
    assert sweep_module._retry(cut, 11.0) and sweep_module._retry(cut, None) and not sweep_module._retry(cut, 10.0)


def test_time_limit_from_the_file_and_its_range(tmp_path):
    assert sweep_module.sweep_time_limit({**ISSUE12}) == sweep_module.DEFAULT_TIME_LIMIT_S
    assert sweep_module.sweep_time_limit({**ISSUE12, "time_limit_s": 30}) == 30.0
    assert len(expand({**ISSUE12, "time_limit_s": 30})) == 4  # a setting, not an axis
    for bad in (0.1, 1e6, "60", float("nan")):
        with pytest.raises(tr.ParameterError, match="time_limit_s = .*: allowed a number of seconds from 0.5 to 86400"):
            run_sweep({**ISSUE12, "time_limit_s": bad}, tmp_path, progress=False)
    result = CliRunner().invoke(main, ["sweep", str(_sweep_file(tmp_path)), "--out", str(tmp_path / "o"),
                                       "--time-limit-s", "0.1"])
    assert result.exit_code != 0 and "time_limit_s = 0.1: allowed" in result.output


def _sweep_file(tmp_path):
    cfg = tmp_path / "sweep.toml"
    cfg.write_text('[sweep]\nterrain = "rms-course-1in"\nspeed_kmh = 10.0\nduration_s = 1.0\nstart_m = 100.0\n'
                   "time_limit_s = 60.0\n")
    return cfg
