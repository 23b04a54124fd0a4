"""Parameter sweeps on Dask: grids over station parameters, speed, terrain, model and options.

A sweep file (TOML)::

    [sweep]
    station = "representative-mbt"         # base station: preset or file
    terrain = ["rms-course-1in", "rms-course-2in"]
    speed_kmh = [10.0, 20.0, 30.0]
    model = "state-space"                  # any key below may be one value or a list
    duration_s = 20.0                      # or distance_m: the run covers that distance
    start_m = 100.0
    contact = "bilateral"

    [sweep.station_params]                 # station file keys to vary (lists make the grid)
    charging_pressure_pa = [11.4e6, 13.0e6]

Every list spans one axis of the grid; the cases are their product. Each case becomes one
row of a tidy table that carries every input and the results (summary metrics and the
ride metrics of :mod:`trackride.ride`), written as ``sweep.csv`` and ``sweep.parquet``.

One bad case does not sink a sweep. Every case is checked by :func:`validate_case` in the
driver before the cluster starts (station, terrain name or file, model name, option
values, speed, duration, start, that the run stays on the terrain, and a sample rate the
ride metrics can use). A malformed sweep file (unknown or missing key, an empty or
repeated axis value, a base station that does not load) is refused whole with one line.
A case that fails the check becomes a row with status ``"invalid"`` and the error, and
the other cases run: a grid is a product, so one infeasible corner (90 km/h runs off a
short course) would otherwise force splitting the file into several sweeps. If no case
is valid, the sweep is refused with a :class:`ParameterError` naming the first bad case.
The ``status`` of a row is one of :data:`STATUSES`:

* ``"complete"``: the run reached its end;
* ``"failed"``: a physical or solver failure (:class:`SimulationError`) during the run;
* ``"invalid"``: bad input, found before the run (or by ``simulate`` itself);
* ``"error"``: any other exception on a worker, or a task Dask lost (e.g. ``KilledWorker``);
* ``"timeout"``: the case ran past the sweep's per-case time limit and was stopped.

Time limit. ``time_limit_s`` in the [sweep] table (or ``--time-limit-s``; default
:data:`DEFAULT_TIME_LIMIT_S`, allowed :data:`TIME_LIMIT_RANGE_S`) bounds the wall time of
each case. On the worker, the cases then run one at a time in a child process
(:mod:`trackride.apps._case_process`) that is killed when a case passes the limit: the
compiled engine's loop and Exudyn's solver hold no point where a thread could be
interrupted, so ending the process is the only stop that always works. The case becomes a
``"timeout"`` row (``time_limit_s`` holds the limit it met), a fresh child takes the next
case, and the other cases complete. A resume retries a timeout row only under a larger
limit. ``time_limit_s=None`` (library only) runs the cases in the worker itself, batched,
without a limit.

``message`` holds the error's first line and ``error_type`` its class name.

Execution: the cases run in chunks (:func:`run_cases`, one Dask task each, one row per
case whatever happens to the others), on a ``LocalCluster`` of this machine by default or
on a running ``dask.distributed`` scheduler (``scheduler="tcp://host:8786"``; an address
nobody answers at fails within ``connect_timeout_s``, a scheduler without workers within
``worker_timeout_s``). The driver appends each arriving row to the journal ``rows.jsonl``
at once (one line each, flushed), so an interrupted sweep resumes where it stopped: rows
already there are not computed again, except ``"error"`` rows, which are retried. A
resume first repairs a last line cut by a crash (kept if it is a whole row missing its
newline, else truncated away). A case id is a hash of every input, including a hash of
the terrain's data, so it changes when a terrain file changes. A worker lost mid-sweep
has its tasks rescheduled by Dask; the driver writes each case id once. The tables are
written atomically and together (:func:`trackride.io.replace_folder`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import numbers
import os
import threading
from functools import lru_cache
from pathlib import Path

from .._checks import checked_number, is_finite_number
from ..errors import ParameterError, SimulationError, TerrainError, TrackrideError
from ..io import check_output_dir, read_toml_table, replace_folder, resolve_path, write_table

__all__ = ["expand", "validate_case", "run_case", "run_cases", "run_sweep", "load_sweep_config", "sweep_time_limit",
           "check_time_limit", "SWEEP_KEYS", "STATUSES", "DEFAULT_TIME_LIMIT_S", "TIME_LIMIT_RANGE_S",
           "table_lines", "plot_sweep"]

#: Keys of the [sweep] table other than ``station`` and its sub-table, with defaults.
SWEEP_KEYS = {
    "terrain": None,
    "speed_kmh": None,
    "model": "state-space",
    "duration_s": None,
    "distance_m": None,
    "start_m": 0.0,
    "contact": "bilateral",
    "stops": True,
    "lever": None,
    "gravity": None,
    "series_terms": 5,
    "sample_hz": 1000.0,
    "check_convergence": False,
}
#: Row statuses, see the module docstring.
STATUSES = ("complete", "failed", "invalid", "error", "timeout")
#: Default per-case wall-time limit [s]: ten minutes, ~60 000 times a 20 s station run and
#: ~4 times a 2000 s multibody station run (the longest the sample cap allows at 1 kHz).
DEFAULT_TIME_LIMIT_S = 600.0
#: Allowed per-case limits [s]: from half a second (a case's own overhead is ~10 ms once the
#: child process is up) to one day.
TIME_LIMIT_RANGE_S = (0.5, 86400.0)
#: Seconds to wait for a given scheduler to answer (dask's own default is 30 s).
CONNECT_TIMEOUT_S = 5.0
#: Seconds to wait for a given scheduler to have at least one worker.
WORKER_TIMEOUT_S = 60.0
#: Local worker processes allowed per CPU: each is a Python process of ~100 MB, and more
#: than a few per core only adds switching; the bound keeps a typo from forking thousands.
MAX_WORKERS_PER_CPU = 4
#: Most samples of one run: its ~18 signals of float64 then hold ~290 MB on a worker (a
#: 2000 s run at 1 kHz); beyond that a typo in sample_hz exhausts memory instead of running.
MAX_SAMPLES = 2_000_000
#: Most cases in one Dask task: a task's rows reach the journal when it ends, so this bounds
#: what an interruption loses, while chunks spare the per-task overhead of ~15 ms runs.
CHUNK_MAX = 100
#: Dask settings of the local cluster's workers. Dask starts each worker with glibc's
#: MALLOC_TRIM_THRESHOLD_=65536 (``distributed.nanny.pre-spawn-environ``, to hand freed memory
#: back to the OS); setting it also fixes glibc's mmap threshold at 128 kB, so every signal of
#: a Result (27 000 samples of float64, 216 kB) is a fresh mapping, page-faulted in and
#: unmapped again. Measured on a station study's chunks of 100 samples (one 27 s run each),
#: each chunk after a worker's first: 135 000 minor faults, 0.6-0.9 s system time and 5.9-6.2 s
#: CPU; with the variable unset 31 000 faults in the second chunk and 200-800 after, 0.01-0.09 s,
#: 4.1-4.5 s (docs/uq.md). Unset here, so glibc's
#: own thresholds hold (a worker may keep the heap of its largest batch, ``RESULTS_HELD`` runs in
#: :mod:`trackride.apps.uq.plant`); a variable set in the driver's environment still reaches the workers.
LOCAL_WORKER_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}
TABLES = ("sweep.csv", "sweep.parquet")
JOURNAL = "rows.jsonl"


def load_sweep_config(path) -> dict:
    """The [sweep] table of a sweep file, its ``station``, ``base_station`` and ``terrain`` paths resolved
    against the file's folder (:func:`trackride.io.resolve_path`)."""
    from ..params.station import PRESETS
    from ..terrain.profile import shipped_terrains

    table, p = read_toml_table(path, "sweep", "sweep config")
    table = dict(table)
    for key, names in (("station", PRESETS), ("base_station", PRESETS), ("terrain", shipped_terrains())):
        value = table.get(key)
        if isinstance(value, list):
            table[key] = [resolve_path(v, p.parent, names) for v in value]
        elif isinstance(value, str):
            table[key] = resolve_path(value, p.parent, names)
    return table


def check_time_limit(value) -> float:
    """A per-case time limit [s], checked against :data:`TIME_LIMIT_RANGE_S`."""
    lo, hi = TIME_LIMIT_RANGE_S
    if not (_is_real(value) and lo <= value <= hi):
        raise ParameterError(f"time_limit_s = {value!r}: allowed a number of seconds from {lo:g} to {hi:g} "
                             "(the wall time one case may take)", key="time_limit_s", value=value)
    return float(value)


def sweep_time_limit(config: dict) -> float:
    """The per-case time limit [s] of a [sweep] table: its ``time_limit_s``, else :data:`DEFAULT_TIME_LIMIT_S`."""
    return check_time_limit(config.get("time_limit_s", DEFAULT_TIME_LIMIT_S)) if isinstance(config, dict) \
        else DEFAULT_TIME_LIMIT_S


def _as_list(value):
    return list(value) if isinstance(value, list) else [value]


_is_real = is_finite_number
_positive = checked_number  # (name, value, unit): a finite number > 0


def _file_stamp(terrain: str):
    """(device, inode, size, mtime) of a terrain file, so cached loads notice an edited file."""
    try:
        st = os.stat(terrain)
    except (OSError, ValueError):
        return None
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


@lru_cache(maxsize=32)
def _profile(terrain: str, stamp):
    from ..terrain.profile import load_terrain

    return load_terrain(terrain)


def _terrain_digest(terrain) -> str | None:
    """SHA-256 of the terrain's data (its distances and elevations as float64); None if it does not load.

    Hashing the data rather than the text keeps an id when only the number formatting of a
    file changes (the run is the same) and changes it whenever a value changes.
    """
    if not isinstance(terrain, str):
        return None
    try:
        p = _profile(terrain, _file_stamp(terrain))
    except TrackrideError:
        return None
    return hashlib.sha256(p.distance_m.tobytes() + p.elevation_m.tobytes()).hexdigest()


def expand(config: dict) -> list[dict]:
    """The cases of a sweep config: one dict per grid point, with its ``case_id``.

    Refuses (:class:`ParameterError`) a malformed config as a whole; the cases themselves
    are checked by :func:`validate_case`.
    """
    from ..params.station import load_station

    if not isinstance(config, dict):
        raise ParameterError(f"sweep: the [sweep] table must be a table, got {type(config).__name__}")
    config = dict(config)
    base = config.pop("station", "representative-mbt")
    if isinstance(base, dict):  # [sweep.station] sub-table
        overrides, base = base, config.pop("base_station", "representative-mbt")
    else:
        overrides = config.pop("station_params", {})
    if not isinstance(overrides, dict):
        raise ParameterError(f"sweep: station_params = {overrides!r}: must be a table of station keys")
    config.pop("time_limit_s", None)  # a setting of the whole sweep (sweep_time_limit), not an axis
    unknown = sorted(set(config) - set(SWEEP_KEYS) - {"name", "base_station"})
    if unknown:
        raise ParameterError(f"sweep: unknown key {unknown[0]!r}; allowed: station, {', '.join(SWEEP_KEYS)}, "
                             "time_limit_s")
    for key in ("terrain", "speed_kmh"):
        if config.get(key) is None:
            raise ParameterError(f"sweep: missing key {key!r}")
    if (config.get("duration_s") is None) == (config.get("distance_m") is None):
        raise ParameterError("sweep: give exactly one of duration_s and distance_m")
    base_table = load_station(base).to_file_mapping()
    axes = {k: _as_list(config.get(k, d)) for k, d in SWEEP_KEYS.items()}
    station_axes = {k: _as_list(v) for k, v in overrides.items()}
    for key, values in {**station_axes, **axes}.items():
        if not values:
            raise ParameterError(f"sweep: {key} is an empty list; give at least one value")
        for i, v in enumerate(values):
            if v in values[:i]:
                raise ParameterError(f"sweep: {key} lists {v!r} twice; each grid value once")
    names = list(station_axes) + list(axes)
    digests = {}
    cases = []
    for values in itertools.product(*station_axes.values(), *axes.values()):
        point = dict(zip(names, values))
        table = dict(base_table)
        table.update({k: point[k] for k in station_axes})
        case = {"station": table, "station_params": {k: point[k] for k in station_axes}, "varied": list(station_axes)}
        case.update({k: point[k] for k in axes})
        if case["duration_s"] is None and _is_real(case["distance_m"]) and _is_real(case["speed_kmh"]) \
                and case["speed_kmh"] > 0:
            case["duration_s"] = case["distance_m"] / (case["speed_kmh"] / 3.6)
        case["varied"] += [k for k, v in axes.items() if len(v) > 1]
        terrain_key = json.dumps(case["terrain"], default=str)
        if terrain_key not in digests:
            digests[terrain_key] = _terrain_digest(case["terrain"])
        case["terrain_sha256"] = digests[terrain_key]
        # (check_convergence enters the id only when on, so the ids of sweeps written before it stay the same)
        key = json.dumps({k: v for k, v in case.items() if k not in ("station_params", "varied")
                          and not (k == "check_convergence" and v is False)}, sort_keys=True, default=str)
        case["case_id"] = hashlib.sha1(key.encode()).hexdigest()[:16]
        cases.append(case)
    return cases


def _station_key(case: dict) -> str:
    # default=str: a value JSON cannot hold (a TOML date) reaches the station check as text and is refused there
    return json.dumps(case["station"], sort_keys=True, default=str)


@lru_cache(maxsize=64)
def _station(key: str):
    from ..params.station import station_from_mapping

    return station_from_mapping(json.loads(key), "sweep station")


@lru_cache(maxsize=64)
def _check_ride_metrics(sample_hz: float, n_samples: int):
    """Each row carries the ride metrics; their filters need enough samples at a high enough rate."""
    import numpy as np

    from ..analysis.ride import ride_metrics

    try:
        ride_metrics(np.cos(0.5 * np.arange(n_samples)), sample_hz)  # non-zero: a crest factor needs RMS > 0
    except ValueError as exc:
        raise ParameterError(f"sample_hz = {sample_hz:g}: the ride metrics of a sweep row cannot use "
                             f"{n_samples} samples at this rate ({exc})") from None


def validate_case(case: dict) -> None:
    """Raise the input error (:class:`ParameterError`, :class:`TerrainError`) the case would meet; None if it can run.

    Checks, in this order: the station, the model name, distance, speed, duration, start
    and sample rate, the terrain (name or file, readable, valid), that the run stays on it
    (:meth:`Profile.check_run`), contact and stops, the model options (by building the
    model as ``simulate`` does), at most ``MAX_SAMPLES`` samples, and that the ride metrics
    of the row can be computed at the sample rate (the shock metric's 30 Hz low-pass needs
    more than 60 Hz).
    """
    from ..models import MODEL_NAMES
    from ..options import RUN_OPTIONS, check_option
    from ..solvers.simulate import prepare

    station = _station(_station_key(case))
    model = case["model"]
    if model not in MODEL_NAMES:
        raise ParameterError(f"model = {model!r}: allowed values are {', '.join(MODEL_NAMES)}", key="model", value=model)
    if case.get("distance_m") is not None:
        _positive("distance_m", case["distance_m"], "m")
    _positive("speed_kmh", case["speed_kmh"], "km/h")
    duration_s = _positive("duration_s", case["duration_s"], "s")
    sample_hz = _positive("sample_hz", case["sample_hz"], "Hz")
    terrain = case["terrain"]
    if not isinstance(terrain, str):
        raise TerrainError(f"terrain = {terrain!r}: must be a shipped profile name or a CSV file path (text)",
                           key="terrain", value=terrain)
    profile = _profile(terrain, _file_stamp(terrain))
    n_samples = int(math.floor(duration_s * sample_hz + 1e-9)) + 1  # as simulate() samples
    if n_samples > MAX_SAMPLES:
        raise ParameterError(f"sample_hz = {sample_hz:g}: {n_samples:.4g} samples over duration_s = {duration_s:g}; "
                             f"allowed at most {MAX_SAMPLES:.0e} samples per run (lower sample_hz or split the run)",
                             key="sample_hz", value=sample_hz)
    try:
        # every check simulate() makes, without running: one definition of what a valid run is
        args = _simulate_args(case)
        check_option(RUN_OPTIONS["check_convergence"], args.pop("check_convergence", False))
        prepare(station, profile, **args)
    except TypeError:  # an unhashable or odd option value (a table or list inside a list)
        raise ParameterError(f"options of case {case['case_id']}: a value is a table or list; "
                             "each grid value must be a number, text or true/false", key="options", value=None) from None
    _check_ride_metrics(sample_hz, n_samples)


def _one_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def _input_row(case: dict) -> dict:
    row = {"case_id": case["case_id"]}
    row.update({k: case.get(k) for k in SWEEP_KEYS})
    row["terrain_sha256"] = case.get("terrain_sha256")
    row.update({f"station.{k}": v for k, v in case["station"].items()})  # every input, varied or not
    return row


def _status_row(case: dict, status: str, exc: BaseException) -> dict:
    """The row of a case that did not complete: its inputs, status, first line of the error and its type."""
    row = _input_row(case)
    row.update(status=status, message=_one_line(exc), error_type=type(exc).__name__)
    return row


def _simulate_args(case: dict) -> dict:
    """The keyword arguments of :func:`trackride.simulate` for a case (options left unset take its defaults)."""
    args = {k: case[k] for k in ("speed_kmh", "duration_s", "start_m", "model", "contact", "stops", "sample_hz")}
    for k in ("lever", "gravity"):
        if case.get(k) is not None:
            args[k] = case[k]
    if case.get("series_terms") is not None:
        args["series_terms"] = case["series_terms"]  # refused by simulate() for models it does not apply to
    if case.get("check_convergence") is not None and case.get("check_convergence") is not False:
        args["check_convergence"] = case["check_convergence"]  # checked by simulate(): True or False
    return args


_SUMMARY_KEYS = ("peak_acceleration_mps2", "rms_acceleration_mps2", "peak_bounce_m", "rms_bounce_m",
                 "max_abs_arm_angle_deg", "max_gas_pressure_pa", "min_track_force_n", "tensile_track_time_fraction",
                 "bump_stop_count", "rebound_stop_count", "liftoff_count", "liftoff_s", "static_arm_angle_deg",
                 "lever_arm_m")


def _result_row(case: dict, outcome, notes) -> dict:
    """The row of one case from its Result or its error (statuses: module docstring)."""
    import numpy as np

    from ..analysis.ride import ride_metrics

    row = _input_row(case)
    try:
        if isinstance(outcome, BaseException):
            raise outcome
        row.update(status="complete", message="", error_type="", engine=outcome.inputs.get("engine", "exudyn"))
        for k in _SUMMARY_KEYS:
            row[k] = outcome.summary[k]
        if "numerical_change" in outcome.summary:  # check_convergence: the run's own numerical error
            row["numerical_change_max"] = outcome.summary["numerical_change_max"]
            for k in ("rms_acceleration_mps2", "peak_acceleration_mps2"):
                row[f"numerical_change_{k}"] = outcome.summary["numerical_change"].get(k)
        rm = ride_metrics(outcome["bounce_acceleration_mps2"], case["sample_hz"])
        row.update({k: v for k, v in rm.items() if k not in row})
    except SimulationError as exc:
        row.update(_status_row(case, "failed", exc), failed_at_s=exc.time_s)
    except (ParameterError, TerrainError) as exc:
        row.update(_status_row(case, "invalid", exc))
    except Exception as exc:  # noqa: BLE001 - one case's bug must not sink the sweep; kept with its type
        row.update(_status_row(case, "error", exc))
    row["warnings"] = " | ".join(dict.fromkeys(str(w).splitlines()[0] for w in notes if str(w)))
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in row.items()}


def run_case(case: dict) -> dict:
    """Run one case (on a worker): a row with every input, the status, the summary and the ride metrics.

    Never raises for a failing case: a :class:`SimulationError` gives status "failed"
    (``failed_at_s`` the time it happened), an input error "invalid", any other exception
    "error"; ``error_type`` names the exception class. Warnings of the run are kept,
    deduplicated, in ``warnings``.
    """
    return run_cases([case])[0]


_LOCAL = threading.local()  # each worker thread's case process, reused from task to task


def _guarded_rows(cases: list[dict], time_limit_s: float) -> list[dict]:
    """The rows of ``cases``, each run in this thread's child process and cut at ``time_limit_s`` [s]."""
    from ._case_process import CaseProcess

    rows = []
    for case in cases:
        try:
            proc = getattr(_LOCAL, "proc", None)
            if proc is None or not proc.alive():
                try:
                    proc = _LOCAL.proc = CaseProcess()
                except TimeoutError as exc:  # the child's start, not the case: an error row, not a timeout
                    raise RuntimeError(f"the case process did not start: {exc}") from None
            rows.append(proc.run(case, time_limit_s))
        except TimeoutError:
            _LOCAL.proc = None
            row = _status_row(case, "timeout", TimeoutError(
                f"case {case['case_id']} ran past time_limit_s = {time_limit_s:g} s; its process "
                f"{proc.pid} was killed"))
            rows.append({**row, "time_limit_s": time_limit_s})
        except Exception as exc:  # noqa: BLE001 - the child died or did not start: this case's error row
            _LOCAL.proc = None
            rows.append(_status_row(case, "error", exc))
    return rows


def run_cases(cases: list[dict], time_limit_s: float | None = None) -> list[dict]:
    """Run several cases in one task (on a worker): one row each, in order; one case's failure never stops the rest.

    Without a time limit the cases go through :func:`trackride.simulate_many`, so the
    compiled runs of a chunk integrate in parallel batches. With ``time_limit_s`` [s] each
    case runs in a child process that is killed past the limit (module docstring).
    """
    from ..solvers.batch import simulate_many

    if time_limit_s is not None:
        return _guarded_rows(cases, check_time_limit(time_limit_s))

    jobs, rows = [], [None] * len(cases)
    for i, case in enumerate(cases):
        try:
            jobs.append((i, dict(plant=_station(_station_key(case)), terrain=_profile(case["terrain"],
                                 _file_stamp(case["terrain"])), **_simulate_args(case))))
        except Exception as exc:  # noqa: BLE001 - e.g. a malformed case; kept as its row
            rows[i] = _result_row(case, exc, [])
    try:
        outcomes = simulate_many([j for _, j in jobs])
    except Exception as exc:  # noqa: BLE001 - kept, case by case
        outcomes = [exc] * len(jobs)
    for (i, _), outcome in zip(jobs, outcomes):
        rows[i] = _result_row(cases[i], outcome, getattr(outcome, "warnings", []))
    return rows


def _parse_row(line: bytes):
    try:
        row = json.loads(line.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None
    return row if isinstance(row, dict) and isinstance(row.get("case_id"), str) else None


def _read_journal(path: Path) -> dict:
    """The journal's rows by case id, after repairing a last line cut by a crash.

    A last line without its newline is kept (the newline added) if it is a whole row, else
    truncated away, so the rows appended next start on a line of their own. An unreadable
    line elsewhere is skipped (its case runs again). For a case with several rows the first
    one counts, unless it is an "error" or "timeout" row (those may be retried and replaced).
    """
    rows = {}
    if not path.exists():
        return rows
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        if _parse_row(data[cut:]) is not None:
            with path.open("ab") as fh:
                fh.write(b"\n")
            data += b"\n"
        else:
            os.truncate(path, cut)
            data = data[:cut]
    for line in data.splitlines():
        row = _parse_row(line)
        if row is not None and (row["case_id"] not in rows or rows[row["case_id"]].get("status") in ("error", "timeout")):
            rows[row["case_id"]] = row
    return rows


def _table_columns(ordered: list[dict]) -> dict:
    """Columns of one type each, as Parquet needs: numbers (None as NaN), true/false, or text."""
    fields = list(dict.fromkeys(k for r in ordered for k in r))
    columns = {}
    for k in fields:
        vals = [r.get(k) for r in ordered]
        if all(isinstance(v, (int, float)) or v is None for v in vals) and any(isinstance(v, float) for v in vals):
            vals = [math.nan if v is None else float(v) for v in vals]
        elif not all(isinstance(v, (bool, int, float)) or v is None for v in vals):
            vals = [None if v is None else str(v) for v in vals]
        columns[k] = vals
    return columns


def _write_tables(out: Path, cases, rows):
    """``sweep.csv`` and ``sweep.parquet`` of the rows in case order, replaced together."""
    import pandas as pd

    frame = pd.DataFrame(_table_columns([rows[c["case_id"]] for c in cases if c["case_id"] in rows]))

    def write(folder: Path):
        for name in TABLES:
            write_table(frame, folder / name)

    replace_folder(out, write, owned=TABLES)


def _check_workers(n_workers) -> int:
    cap = MAX_WORKERS_PER_CPU * (os.cpu_count() or 1)
    if isinstance(n_workers, bool) or not isinstance(n_workers, numbers.Integral) or not 1 <= n_workers <= cap:
        raise ParameterError(f"n_workers = {n_workers!r}: must be a whole number from 1 to {cap} "
                             f"({MAX_WORKERS_PER_CPU} per CPU of this machine)")
    return int(n_workers)


def _probe_scheduler(address: str, timeout_s: float) -> None:
    """Connect to ``address`` and shake hands as a dask client would, in a private event loop.

    Probing before ``Client(address)`` keeps a failed attempt from leaving a half-made
    client behind (it prints a traceback when collected), and bounds the wait by
    ``timeout_s`` however the far end misbehaves (silent, refusing, or not dask at all).
    """
    import asyncio
    import concurrent.futures

    from distributed.comm import connect

    async def shake():
        comm = await connect(address, timeout=timeout_s)
        await comm.close()

    pool = concurrent.futures.ThreadPoolExecutor(1)  # a thread: the caller may run an event loop itself
    try:
        pool.submit(asyncio.run, shake()).result(timeout=timeout_s + 5.0)
    except Exception as exc:  # noqa: BLE001 - whatever the far end did, the answer is one line
        raise ParameterError(f"scheduler = {address!r}: no dask scheduler answered within {timeout_s:g} s "
                             f"({type(exc).__name__}: {_one_line(exc)[:200]})") from None
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _connect(scheduler, n_workers, connect_timeout_s, worker_timeout_s):
    """A Client (and the LocalCluster it owns, or None) for the sweep."""
    from dask.distributed import Client, LocalCluster

    if scheduler is None:
        import dask

        with dask.config.set(LOCAL_WORKER_CONFIG):  # read when the nannies are made, here
            cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None)
        return Client(cluster), cluster
    _probe_scheduler(scheduler, connect_timeout_s)
    try:
        client = Client(scheduler, timeout=connect_timeout_s)
    except Exception as exc:  # noqa: BLE001 - it answered the probe, then failed: still one line
        raise ParameterError(f"scheduler = {scheduler!r}: connecting failed ({type(exc).__name__}: "
                             f"{_one_line(exc)[:200]})") from None
    try:
        client.wait_for_workers(1, timeout=worker_timeout_s)
    except TimeoutError:
        client.close()
        raise ParameterError(f"scheduler = {scheduler!r}: no worker joined within {worker_timeout_s:g} s; "
                             "start dask workers for this scheduler") from None
    return client, None


def _cases_of(config_or_cases) -> list[dict]:
    if isinstance(config_or_cases, (str, Path)):
        return expand(load_sweep_config(config_or_cases))
    if isinstance(config_or_cases, dict):
        return expand(config_or_cases)
    cases = list(config_or_cases)
    for i, case in enumerate(cases):
        missing = [k for k in ("case_id", "station", *SWEEP_KEYS) if not isinstance(case, dict) or k not in case]
        if missing or not isinstance(case["station"], dict):
            raise ParameterError(f"sweep case {i}: missing key {(missing or ['station'])[0]!r}; "
                                 "cases come from trackride.sweep.expand")
    return cases


_FROM_FILE = object()


def run_sweep(config_or_cases, out_dir, *, scheduler=None, n_workers=2, chunk_size=None, progress=True, on_row=None,
              on_invalid=None, connect_timeout_s=CONNECT_TIMEOUT_S, worker_timeout_s=WORKER_TIMEOUT_S,
              time_limit_s=_FROM_FILE):
    """Run a sweep on Dask; returns the rows in case order (every case, whatever its status). See the module docstring.

    ``config_or_cases``: a sweep file path, a [sweep] dict, or the list of :func:`expand`.
    ``scheduler``: address of a running ``dask.distributed`` scheduler; default a
    ``LocalCluster`` of ``n_workers`` (a whole number from 1 to ``MAX_WORKERS_PER_CPU`` per
    CPU) single-threaded worker processes on loopback. ``connect_timeout_s`` [s] bounds the
    wait for the scheduler to answer, ``worker_timeout_s`` [s] for it to have a worker.
    ``chunk_size``: cases per Dask task (default: about four tasks per worker, at most
    ``CHUNK_MAX`` cases each; an interruption loses at most the chunks in flight).
    ``on_invalid(row)`` is called for each invalid case before the cluster starts;
    ``on_row(row, n_done, n_total)`` in the driver as each computed row arrives.
    ``time_limit_s`` [s]: the per-case wall-time limit (module docstring); default the
    file's ``time_limit_s``, else :data:`DEFAULT_TIME_LIMIT_S`; None runs without a limit.
    Raises :class:`ParameterError` before any run for bad arguments, a bad output folder,
    a malformed config, or when no case is valid.
    """
    n_workers = _check_workers(n_workers)
    _check_chunk_size(chunk_size)
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise ParameterError(f"scheduler = {scheduler!r}: must be an address such as 'tcp://host:8786'")
    connect_timeout_s = _positive("connect_timeout_s", connect_timeout_s, "s")
    worker_timeout_s = _positive("worker_timeout_s", worker_timeout_s, "s")
    if time_limit_s is _FROM_FILE:
        config = load_sweep_config(config_or_cases) if isinstance(config_or_cases, (str, Path)) else config_or_cases
        time_limit_s = sweep_time_limit(config)
    elif time_limit_s is not None:
        time_limit_s = check_time_limit(time_limit_s)
    out = check_output_dir(out_dir)
    cases = _cases_of(config_or_cases)
    invalid = {}
    for case in cases:
        try:
            validate_case(case)
        except Exception as exc:  # noqa: BLE001 - a TrackrideError as a rule; anything else is kept with its type too
            invalid[case["case_id"]] = row = _status_row(case, "invalid", exc)
            if on_invalid is not None:
                on_invalid(row)
    if cases and len(invalid) == len(cases):
        first = next(iter(invalid.values()))
        raise ParameterError(f"sweep: all {len(cases)} cases are invalid; the first, case {first['case_id']}: {first['message']}")
    out.mkdir(parents=True, exist_ok=True)
    journal = out / JOURNAL
    rows = {k: v for k, v in _read_journal(journal).items() if k not in invalid}
    todo = list({c["case_id"]: c for c in cases if c["case_id"] not in invalid
                 and (c["case_id"] not in rows or _retry(rows[c["case_id"]], time_limit_s))}.values())
    rows.update(invalid)
    todo_ids = {c["case_id"] for c in todo}
    done = {c["case_id"] for c in cases if c["case_id"] in rows and c["case_id"] not in todo_ids}
    if todo:
        if scheduler is None:
            _warm_compiled()
        _run_cases(todo, journal, rows, done, len(cases), scheduler, n_workers, chunk_size, connect_timeout_s,
                   worker_timeout_s, progress, on_row, time_limit_s)
    _write_tables(out, cases, rows)
    return [rows[c["case_id"]] for c in cases]


def _retry(row: dict, time_limit_s) -> bool:
    """Whether a journal row is computed again: an "error" row, or a "timeout" row under a larger (or no) limit."""
    if row.get("status") == "error":
        return True
    if row.get("status") == "timeout":
        met = row.get("time_limit_s")
        return time_limit_s is None or not _is_real(met) or time_limit_s > met
    return False


def _check_chunk_size(chunk_size):
    """Refuse a ``chunk_size`` (cases per Dask task) that is not None or a whole number from 1 to 10000."""
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral)
                                   or not 1 <= chunk_size <= 10_000):
        raise ParameterError(f"chunk_size = {chunk_size!r}: must be a whole number from 1 to 10000 (cases per task)")


def _chunks(todo: list, chunk_size, n_workers: int) -> list[list]:
    """Split the cases into tasks: about four per worker for balance, at most ``CHUNK_MAX`` cases each."""
    if chunk_size is None:
        chunk_size = max(1, min(CHUNK_MAX, math.ceil(len(todo) / (4 * n_workers))))
    return [todo[i:i + chunk_size] for i in range(0, len(todo), chunk_size)]


def _warm_compiled():
    """Compile (or load) the compiled engine once here, so local workers load it from the on-disk cache
    instead of each compiling it again at the same time."""
    from ..solvers.batch import simulate_many
    from ..terrain.profile import flat

    prof = flat(10.0, 1.0)
    simulate_many([dict(plant="representative-mbt", terrain=prof, speed_kmh=10.0, duration_s=0.1, sample_hz=100.0,
                        model=m) for m in ("state-space", "exact")])


def _run_cases(todo, journal, rows, done, n_total, scheduler, n_workers, chunk_size, connect_timeout_s,
               worker_timeout_s, progress, on_row, time_limit_s=None, *, task=None, lost_row=None, desc="sweep"):
    """Run ``todo`` on Dask in chunks, appending each row to the journal and to ``rows`` as it arrives.

    ``task(chunk, **limit)`` computes a chunk's rows on a worker (default :func:`run_cases`);
    ``lost_row(case, exc)`` is the row of a case whose task Dask lost (default an "error" row).
    The uncertainty studies (:mod:`trackride.apps.uq`) run their samples through here, with the same journal.
    """
    from dask.distributed import as_completed

    task = run_cases if task is None else task
    lost_row = (lambda case, exc: _status_row(case, "error", exc)) if lost_row is None else lost_row
    client, cluster = _connect(scheduler, n_workers, connect_timeout_s, worker_timeout_s)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_total, initial=len(done), desc=desc, unit="run" if desc == "sweep" else "sample")
    try:
        workers = len(client.scheduler_info().get("workers", {})) or n_workers
        futures = {}
        for chunk in _chunks(todo, chunk_size, workers):
            key = hashlib.sha1("".join(c["case_id"] for c in chunk).encode()).hexdigest()[:16]
            limit = {} if time_limit_s is None else {"time_limit_s": time_limit_s}
            futures[client.submit(task, chunk, key=f"trackride-{desc}-{key}", pure=False, **limit)] = chunk
        with journal.open("a", encoding="utf-8") as fh:
            for fut in as_completed(list(futures)):  # bounded: one iteration per submitted chunk
                chunk = futures[fut]
                try:
                    chunk_rows = fut.result()
                except Exception as exc:  # noqa: BLE001 - a task Dask lost (KilledWorker, cancelled)
                    chunk_rows = [lost_row(case, exc) for case in chunk]
                for row in chunk_rows:
                    if row["case_id"] in done:
                        continue  # a rescheduled duplicate: written once only
                    rows[row["case_id"]] = row
                    done.add(row["case_id"])
                    fh.write(json.dumps(row, default=str) + "\n")  # one write per row: a kill cuts the last line only
                    fh.flush()
                    if bar is not None:
                        bar.update(1)
                    if on_row is not None:
                        on_row(row, len(done), n_total)
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()


def _column(key, station_keys):
    return f"station.{key}" if key in station_keys else key


def table_lines(rows, varied, station_keys, limit=30):
    """A plain-text table of the sweep: the varied inputs and the headline results."""
    cols = [_column(k, station_keys) for k in varied] + ["status", "rms_acceleration_mps2", "peak_acceleration_mps2",
                                                          "absorbed_power_w", "shock_peak_g"]
    lines = ["  ".join(f"{c:>14}" for c in cols)]
    for r in rows[:limit]:
        cells = []
        for c in cols:
            v = r.get(c, "")
            cells.append(f"{v:>14.5g}" if isinstance(v, float) else f"{str(v)[-14:]:>14}")
        lines.append("  ".join(cells))
    if len(rows) > limit:
        lines.append(f"... {len(rows) - limit} more rows in sweep.csv")
    return lines


def plot_sweep(rows, path, varied, station_keys):
    """Absorbed power [W] against speed [km/h], one series per combination of the other varied inputs."""
    from .report import figures

    others = [_column(k, station_keys) for k in varied if k != "speed_kmh"]
    fig, ax = figures.subplots(figsize=(7, 4.4), constrained_layout=True)
    groups = {}
    for r in rows:
        if r["status"] == "complete" and r["absorbed_power_w"] > 0:
            groups.setdefault(tuple(r[c] for c in others), []).append((r["speed_kmh"], r["absorbed_power_w"]))
    for key, pts in groups.items():
        pts.sort()
        ax.plot(*zip(*pts), marker="o", ms=3, lw=1, label=", ".join(f"{c}={v:g}" if isinstance(v, float) else f"{v}"
                                                                  for c, v in zip(others, key)))
    ax.axhline(6.0, color="k", lw=0.8, ls="--", label="6 W")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("absorbed power [W]")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    if len(groups) <= 12:
        ax.legend(fontsize=7)
    return figures.save(fig, path)  # atomic


def write_sweep_report(rows, out_dir, varied, station_keys, config=None, max_rows=200):
    """``report.md`` and the self-contained ``report.html`` of a sweep in ``out_dir``: the varied inputs and the
    headline results of up to ``max_rows`` rows (all of them in sweep.csv), ``sweep.png`` when it was written,
    and absorbed power [W] against speed [km/h] to zoom into when speed is varied. Returns the HTML file's path."""
    from ..io import atomic_write_text
    from .report.html import speed_curves, write_html_report

    out = Path(out_dir)
    cols = [_column(k, station_keys) for k in varied] + ["status", "rms_acceleration_mps2", "peak_acceleration_mps2",
                                                          "absorbed_power_w", "shock_peak_g"]
    failed = sum(1 for r in rows if r["status"] != "complete")
    lines = ["# trackride sweep", "", f"{len(rows)} cases ({failed} not complete); every input and result of each "
             "case is a row of [sweep.csv](sweep.csv) and sweep.parquet.", "",
             "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows[:max_rows]:
        cells = [f"{r.get(c):.5g}" if isinstance(r.get(c), float) else str(r.get(c, "")) for c in cols]
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    if len(rows) > max_rows:
        lines += ["", f"... {len(rows) - max_rows} more rows in sweep.csv."]
    if (out / "sweep.png").is_file():
        lines += ["", "![absorbed power against speed](sweep.png)"]
    interactive = []
    if "speed_kmh" in varied:
        others = [_column(k, station_keys) for k in varied if k != "speed_kmh"]
        groups = {}
        for r in rows:
            if r["status"] == "complete":
                label = ", ".join(f"{c}={r[c]:g}" if isinstance(r[c], float) else f"{c}={r[c]}" for c in others)
                groups.setdefault(label or "all cases", []).append((r["speed_kmh"], r["absorbed_power_w"]))
        series = {k: tuple(zip(*sorted(v))) for k, v in groups.items()}
        if series:
            interactive.append(("Absorbed power against speed",
                                speed_curves(series, "", "absorbed power [W]", 6.0, "6 W")))
    text = "\n".join(lines) + "\n"
    atomic_write_text(out / "report.md", text)
    return write_html_report(out, text, title="trackride sweep", interactive=interactive,
                             inputs={"sweep file": str(config) if config else "-", "cases": len(rows),
                                     "varied": [_column(k, station_keys) for k in varied],
                                     "command": "trackride sweep"})
