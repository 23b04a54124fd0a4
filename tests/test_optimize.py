"""trackride optimize: a one-parameter study against a brute-force grid of simulate, the best design read back by
`trackride simulate`, a study killed mid-way and resumed, several objectives, the study file's errors."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

optuna = pytest.importorskip("optuna")
pytest.importorskip("dask.distributed")

from click.testing import CliRunner  # noqa: E402

import trackride as tr  # noqa: E402
from trackride.analysis import ride  # noqa: E402
from trackride.analysis.ride_limit import PHYSICAL_OPTIONS, _traverse  # noqa: E402
from trackride.apps.cli import main  # noqa: E402
from trackride.apps.optimize import design_mapping, load_study, run_study, study_from_mapping  # noqa: E402
from trackride.apps.optimize.runner import counted_trials, evaluate_task  # noqa: E402
from trackride.terrain.profile import load_terrain  # noqa: E402

COURSE, SPEED = "rms-course-2in", 30.0
DAMPING = {"key": "damping_ns_per_m", "low": 2.0e4, "high": 1.0e6, "scale": "log"}


def _damping_study(**kw):
    table = {"name": "damping", "station": "representative-mbt", "algorithm": "scipy", "trials": 25, "workers": 1,
             "parameter": [DAMPING], "objective": [{"kind": "absorbed-power", "course": COURSE, "speed_kmh": SPEED}]}
    table.update(kw)
    return study_from_mapping(table)


def _absorbed_power(stations):
    """Absorbed power [W] of each station on the ride-limit traverse of COURSE at SPEED, by plain simulate runs."""
    prof = load_terrain(COURSE)
    start, dist = _traverse(stations[0], prof, None, None)
    results = tr.simulate_many([dict(plant=s, terrain=prof, speed_kmh=SPEED, duration_s=dist / (SPEED / 3.6),
                                     start_m=start, **PHYSICAL_OPTIONS, sample_hz=1000.0) for s in stations])
    return np.array([ride.absorbed_power(r["bounce_acceleration_mps2"], 1000.0) for r in results]), start, dist


def test_one_parameter_study_agrees_with_a_brute_force_grid_and_the_best_design_reproduces(tmp_path):
    run_study(_damping_study(), tmp_path, progress=False)
    res = tmp_path / "results"
    summary = json.loads((res / "summary.json").read_text())
    found = summary["best"]["params"]["damping_ns_per_m"]
    # brute force: a coarse log grid over the bounds, then 0.5 % steps around its best point
    base = tr.load_station("representative-mbt")
    coarse = np.geomspace(DAMPING["low"], DAMPING["high"], 40)
    p, _, _ = _absorbed_power([base.replace(damping_ns_per_m=float(c)) for c in coarse])
    fine = np.geomspace(coarse[p.argmin()] / 1.1, coarse[p.argmin()] * 1.1, 41)
    pf, start, dist = _absorbed_power([base.replace(damping_ns_per_m=float(c)) for c in fine])
    grid_best = fine[pf.argmin()]
    assert abs(found / grid_best - 1) < 0.01
    assert summary["best"]["values"][0] <= pf.min() * (1 + 1e-6)
    # the written design, read back by `trackride simulate`, gives the same objective
    run = tmp_path / "run"
    result = CliRunner().invoke(main, ["simulate", "--station", str(res / "best_design.toml"), "--terrain", COURSE,
                                       "--speed-kmh", str(SPEED), "--duration-s", repr(dist / (SPEED / 3.6)),
                                       "--start-m", repr(start), "--model", "exact", "--lever", "mechanism", "--gravity",
                                       "--contact", "unilateral", "--out", str(run)])
    assert result.exit_code == 0, result.output
    acc = pd.read_csv(run / "timeseries.csv")["bounce_acceleration_mps2"].to_numpy()
    assert ride.absorbed_power(acc, 1000.0) == pytest.approx(summary["best"]["values"][0], rel=1e-6)
    assert summary["best"]["values_from_file"] == pytest.approx(summary["best"]["values"], rel=1e-12)
    assert tr.load_station(res / "best_design.toml").damping_ns_per_m == found
    frame = pd.read_parquet(res / "trials.parquet")
    assert len(frame) == summary["trials"] <= 25 and set(frame["outcome"]) == {"feasible"}
    assert (res / "report.html").read_text().count("data:image/png;base64,") >= 2
    # a second run of the finished study computes nothing again
    seen = []
    run_study(_damping_study(), tmp_path, progress=False, on_trial=lambda n, told: seen.append(n))
    assert seen == []


def _stored_study(url):
    """The study named "kill" in ``url``, read without creating tables (the process under test is making them)."""
    from optuna.storages import RDBStorage

    return optuna.load_study(study_name="kill", storage=RDBStorage(url, skip_table_creation=True))


def _kill_study_file(path):
    path.write_text(
        '[study]\nname = "kill"\nstation = "representative-mbt"\nalgorithm = "tpe"\ntrials = 8\nworkers = 1\nseed = 3\n'
        '[[study.parameter]]\nkey = "charging_pressure_pa"\nlow = 9e6\nhigh = 14e6\n'
        '[[study.parameter]]\nkey = "damping_ns_per_m"\nlow = 5e4\nhigh = 5e5\nscale = "log"\n'
        '[[study.objective]]\nkind = "ride-speed-6w"\ncourses = ["rms-course-2in"]\n'
        "speeds_kmh = [10.0, 20.0, 30.0, 40.0, 50.0]\ntol_kmh = 0.5\n"
        '[[study.constraint]]\nkind = "no-bump-stop"\n')
    return path


def test_a_killed_study_resumes_without_losing_or_repeating_a_trial(tmp_path):
    study_file = _kill_study_file(tmp_path / "kill.toml")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "trackride.apps.cli", "optimize", str(study_file), "--out", str(out),
           "--heartbeat-s", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    url = f"sqlite:///{(out / 'study.db').resolve()}"
    ostudy = None
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            if ostudy is None and (out / "study.db").exists():
                try:
                    ostudy = _stored_study(url)
                except Exception:  # noqa: BLE001 - its tables or the study not made yet
                    continue
            if ostudy is not None:
                finished, running = counted_trials(ostudy)
                # kill with a trial in flight, once its parameters are stored (Optuna writes them one by one
                # after creating the trial: killed before that, the retry has no parameters to run again)
                if len(finished) >= 3 and running and all(len(t.params) == 2 for t in running):
                    break
        assert proc.poll() is None, "the study ended before it could be killed"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the driver and its local Dask workers, mid-trial
        proc.wait()
    before = {t.number: t for t in counted_trials(ostudy)[0]}
    cut = [t for t in ostudy.get_trials() if t.state.name == "RUNNING"]
    assert cut and len(before) < 8
    # and a driver killed between asking for a trial and its first heartbeat
    from trackride.apps.optimize.runner import _distributions

    orphan = ostudy.ask(_distributions(load_study(study_file)))
    cut.append(ostudy.get_trials()[orphan.number])
    resumed = CliRunner().invoke(main, ["optimize", str(study_file), "--out", str(out), "--heartbeat-s", "1"])
    assert resumed.exit_code == 0, resumed.output
    assert "8 trials (" in resumed.output and "start  ride-speed-6w:rms-course-2in:" in resumed.output
    assert "best   ride-speed-6w:rms-course-2in:" in resumed.output and "wrote " in resumed.output
    trials = optuna.load_study(study_name="kill", storage=url).get_trials()
    counted = [t for t in trials if "outcome" in t.user_attrs]
    assert len(counted) == 8  # the budget, exactly
    # the best design is the best feasible trial's (the highest 6 W speed; the first such trial on a tie), the
    # preset with that trial's two parameters and nothing else changed
    exact = pd.read_parquet(out / "results" / "trials.parquet")  # the parameters as stored, to the last bit
    feasible = exact[exact["outcome"] == "feasible"].sort_values("number")
    best = feasible.loc[feasible["objective.ride-speed-6w:rms-course-2in"].idxmax()]
    design = tr.load_station(out / "results" / "best_design.toml")
    assert (design.charging_pressure_pa, design.damping_ns_per_m) == (best["param.charging_pressure_pa"],
                                                                        best["param.damping_ns_per_m"])
    preset = tr.load_station("representative-mbt").replace(charging_pressure_pa=design.charging_pressure_pa,
                                                           damping_ns_per_m=design.damping_ns_per_m)
    assert design.replace(name=preset.name) == preset
    for n, t in before.items():  # nothing done before the kill was done again or changed
        assert trials[n].params == t.params and trials[n].user_attrs["objective_values"] == \
            t.user_attrs["objective_values"]
    points = [tuple(sorted(t.params.items())) for t in counted]
    assert len(set(points)) == len(points)  # no trial repeated
    for t in cut:  # the interrupted trials were run again, with their parameters, exactly once
        assert trials[t.number].state.name == "FAIL" and "outcome" not in trials[t.number].user_attrs
        assert points.count(tuple(sorted(t.params.items()))) == 1
    frame = pd.read_csv(out / "results" / "trials.csv")
    assert (frame["outcome"] == "interrupted").sum() == len(cut)


def test_a_second_process_joins_the_study_and_shares_its_budget(tmp_path):
    from dask.distributed import LocalCluster

    from trackride.apps.optimize.runner import DRIVER

    study_file = tmp_path / "join.toml"
    study_file.write_text(_kill_study_file(tmp_path / "k.toml").read_text().replace("trials = 8", "trials = 10"))
    out = tmp_path / "out"
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)
    proc = None
    try:
        proc = subprocess.Popen([sys.executable, "-m", "trackride.apps.cli", "optimize", str(study_file), "--out",
                                 str(out), "--scheduler", cluster.scheduler_address, "--heartbeat-s", "1"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        url = f"sqlite:///{(out / 'study.db').resolve()}"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:  # join once the other process has made the study
            time.sleep(0.1)
            try:
                _stored_study(url)
                break
            except Exception:  # noqa: BLE001 - no database or no study in it yet
                continue
        run_study(load_study(study_file), out, scheduler=cluster.scheduler_address, progress=False, heartbeat_s=1,
                  outputs=False)
        assert proc.wait(timeout=240) == 0
    finally:
        if proc is not None and proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        cluster.close()
    counted = [t for t in optuna.load_study(study_name="kill", storage=url).get_trials() if "outcome" in t.user_attrs]
    # one budget for both; the check and the ask are not one atomic step in the storage, so two drivers deciding
    # at once may each start the last trial: at most the other driver's trials in flight (2 workers) over it
    assert 10 <= len(counted) <= 12
    assert len({tuple(sorted(t.params.items())) for t in counted}) == len(counted)
    drivers = {t.user_attrs["driver"] for t in counted}
    assert len(drivers) == 2 and DRIVER in drivers  # both processes ran trials
    assert set(pd.read_csv(out / "results" / "trials.csv")["driver"]) == drivers


#: The Pareto study's ride-height window [m]: it binds. The preset station rests at -0.327 m with its 1.5 l of gas
#: and at -0.229 m with 1.0 l (study._ride_height_m), so the study's volumes above about 1.3 l settle below it.
#: (The volumes stop at 1.6 l: above about 1.75 l the station check refuses them, the slider-crank reaching its
#: dead point first, and such failed trials would leave the front too few feasible ones to judge.)
RIDE_HEIGHT_WINDOW_M = (-0.29, 0.0)


def test_two_objectives_give_a_pareto_front_of_loadable_designs(tmp_path):
    lo, hi = RIDE_HEIGHT_WINDOW_M
    study = study_from_mapping({
        "name": "two", "station": "representative-mbt", "algorithm": "nsga2", "trials": 10, "workers": 1, "seed": 1,
        "parameter": [DAMPING, {"key": "gas_volume_m3", "low": 1.0e-3, "high": 1.6e-3}],
        "objective": [{"kind": "absorbed-power", "course": COURSE, "speed_kmh": SPEED},
                      {"kind": "peak-strut-force", "course": COURSE, "speed_kmh": SPEED}],
        "constraint": [{"kind": "ride-height", "min_m": lo, "max_m": hi}, {"kind": "tensile-track", "max_fraction": 0.05}]})
    run_study(study, tmp_path, progress=False)
    res = tmp_path / "results"
    objectives = ["objective.absorbed-power:rms-course-2in", "objective.peak-strut-force:rms-course-2in"]
    trials = pd.read_parquet(res / "trials.parquet")
    assert len(trials) == 10 and set(trials["outcome"]) == {"feasible", "infeasible"}
    # the window binds: the trials that settle outside it are infeasible, with its reason and their own height
    infeasible = trials[trials["outcome"] == "infeasible"]
    assert len(infeasible) >= 1
    for _, t in infeasible.iterrows():
        h = t["metric.ride_height_m"]
        assert not lo <= h <= hi and t["constraint.1.ride-height"] == pytest.approx(max(lo - h, h - hi))
        assert t["reason"] == f"static ride height {h:.4g} m outside {lo:g} to {hi:g} m"
    feasible = trials[trials["outcome"] == "feasible"]
    assert len(feasible) >= 2 and all(lo <= h <= hi for h in feasible["metric.ride_height_m"])
    assert (feasible["constraint.1.ride-height"] <= 0).all() and (feasible["reason"] == "").all()
    front = pd.read_csv(res / "pareto.csv")
    assert len(front) >= 1 and (front["outcome"] == "feasible").all()
    values = front[objectives].to_numpy()
    for a in values:  # no front member dominates another
        assert not any((b <= a).all() and (b < a).any() for b in values)
    # and every feasible trial off the front is dominated by a member of it (both objectives minimised)
    off = feasible[~feasible["number"].isin(front["number"])]
    assert len(off) >= 1  # (so that this check holds something)
    for number, a in zip(off["number"], off[objectives].to_numpy()):
        assert any((b <= a).all() and (b < a).any() for b in values), f"trial {number} is left off the front"
    for n in front["number"]:
        st = tr.load_station(res / "pareto" / f"trial_{n}.toml")
        row = front[front["number"] == n].iloc[0]
        assert st.damping_ns_per_m == row["param.damping_ns_per_m"] and st.gas_volume_m3 == row["param.gas_volume_m3"]
    assert (res / "pareto.png").exists() and (res / "importance.png").exists()


def _short_courses(folder):
    """60 m of the rough sections of the 2-in and 4-in RMS courses as CSV courses (the ride-limit traverse of a
    course that is not a shipped RMS course is its whole profile): light objective runs."""
    paths = []
    for name in ("rms-course-2in", "rms-course-4in"):
        p = load_terrain(name)
        keep = (p.distance_m >= 100.0) & (p.distance_m <= 160.0)
        path = folder / f"{name}-60m.csv"
        path.write_text("distance_m,elevation_m\n" + "\n".join(
            f"{x - 100.0:.17g},{z:.17g}" for x, z in zip(p.distance_m[keep], p.elevation_m[keep])), encoding="utf-8")
        paths.append(str(path))
    return paths


def _traverse_signals(station, course, speeds_kmh):
    """The hull's acceleration [m/s^2], the track force [N] and the static load [N] of plain simulate runs of
    ``station`` on the ride-limit traverse of ``course`` at each speed."""
    prof = load_terrain(course)
    start, dist = _traverse(station, prof, None, None)
    results = tr.simulate_many([dict(plant=station, terrain=prof, speed_kmh=v, duration_s=dist / (v / 3.6),
                                     start_m=start, **PHYSICAL_OPTIONS, sample_hz=1000.0) for v in speeds_kmh])
    return [(r["bounce_acceleration_mps2"], r["track_force_n"], r.summary["static_track_load_n"]) for r in results]


def test_the_speed_objectives_their_statuses_and_the_track_load_objective(tmp_path):
    """docs/optimize.md's objectives other than absorbed power and strut force, against plain simulate runs:
    `ride-speed-6w` with `combine = "mean"` over two courses, `shock-speed` on a half-round, `rms-track-load`,
    and the statuses of a limit not reached on the grid (the grid's top speed) and reached at its lowest speed
    (that speed, `at or below`)."""
    from trackride.apps.optimize.study import evaluate_design

    two_in, four_in = _short_courses(tmp_path)
    grid, tol = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0], 0.5
    study = study_from_mapping({
        "name": "objectives", "station": "representative-mbt", "trials": 1,
        "parameter": [{"key": "damping_ns_per_m", "low": 1e5, "high": 4e5}],
        "objective": [
            {"kind": "ride-speed-6w", "courses": [two_in, four_in], "combine": "mean", "speeds_kmh": grid, "tol_kmh": tol,
             "name": "mean"},
            {"kind": "shock-speed", "course": "halfround-8in", "speeds_kmh": [5.0, 10.0, 15.0, 20.0, 30.0, 40.0],
             "tol_kmh": tol, "name": "shock"},
            {"kind": "rms-track-load", "course": two_in, "speed_kmh": 30.0, "name": "track"},
            {"kind": "ride-speed-6w", "course": two_in, "limit": 1e4, "speeds_kmh": grid, "name": "never"},
            {"kind": "ride-speed-6w", "course": two_in, "limit": 1e-6, "speeds_kmh": grid, "name": "always"}]})
    out = evaluate_design(study, {"damping_ns_per_m": 2.5e5})
    m, (mean, shock, track, never, always) = out["metrics"], out["values"]
    st = tr.load_station("representative-mbt")
    # each course's 6 W speed brackets the crossing of plain runs to the search's tolerance, and the objective
    # is their mean (the lower alone would be `min`'s)
    speeds = []
    for course in (two_in, four_in):
        assert m[f"mean.{course}.status"] == "crossed"
        v = m[f"mean.{course}.speed_kmh"]
        below, above = (ride.absorbed_power(a, 1000.0) for a, _, _ in _traverse_signals(st, course, [v - tol, v + tol]))
        assert below < 6.0 <= above, (course, v, below, above)
        speeds.append(v)
    assert abs(speeds[0] - speeds[1]) > 2 * tol and mean == pytest.approx(sum(speeds) / 2, rel=1e-12)
    # the shock speed: the 30 Hz low-passed peak crosses 2.5 g there
    assert m["shock.halfround-8in.status"] == "crossed" and shock == m["shock.halfround-8in.speed_kmh"]
    below, above = (ride.shock_peak_g(a, 1000.0) for a, _, _ in _traverse_signals(st, "halfround-8in",
                                                                                   [shock - tol, shock + tol]))
    assert below < 2.5 <= above, (shock, below, above)
    # the RMS of the track force's deviation from its static load
    [(_, force, static)] = _traverse_signals(st, two_in, [30.0])
    assert track == pytest.approx(np.sqrt(np.mean((force - static) ** 2)), rel=1e-9)
    assert track < 0.5 * np.sqrt(np.mean(force**2))  # (the deviation, not the whole force)
    # a limit not reached on the grid counts as its top speed, one reached at its lowest speed as that speed
    assert m[f"never.{two_in}.status"] == "not reached" and never == grid[-1]
    assert m[f"always.{two_in}.status"] == "at or below" and always == grid[0]


def test_a_resumed_or_joining_process_reseeds_its_sampler(tmp_path, monkeypatch):
    """docs/optimize.md: a new study's sampler is seeded with the study's seed; a resumed or joining process seeds
    its own from the seed, the trials stored and the process, so it does not replay another run's random numbers
    (which would propose points already evaluated). Optuna's asks only (TPE's random start-up), no runs."""
    import shutil

    from trackride.apps.optimize import runner

    study = study_from_mapping({"name": "seeded", "station": "representative-mbt", "algorithm": "tpe", "trials": 100,
                                "seed": 3, "parameter": [DAMPING, {"key": "gas_volume_m3", "low": 1.0e-3, "high": 1.6e-3}],
                                "objective": [{"kind": "absorbed-power", "course": COURSE, "speed_kmh": SPEED}]})

    def proposals(db, n=3):
        """The next ``n`` points this process's sampler proposes from the study in ``db`` (each told a value)."""
        ostudy = runner.open_study(study, f"sqlite:///{db}")
        points = []
        for _ in range(n):
            trial = ostudy.ask(runner._distributions(study))
            points.append(tuple(sorted(trial.params.items())))
            ostudy.tell(trial, [1.0])
        return points

    first = proposals(tmp_path / "a.db")
    assert proposals(tmp_path / "b.db") == first  # a new study: its seed, so one worker's study repeats
    for name in ("c.db", "d.db", "e.db"):
        shutil.copy(tmp_path / "a.db", tmp_path / name)  # the same stored study, resumed three times
    resumed = proposals(tmp_path / "a.db")
    assert not set(resumed) & set(first)  # no replay of the first run's numbers
    assert proposals(tmp_path / "c.db") == resumed  # the seed, the 3 trials stored and this process: the same
    monkeypatch.setattr(runner, "DRIVER", "another-host:4242")
    joined = proposals(tmp_path / "d.db")
    assert not set(joined) & (set(first) | set(resumed))  # another process at the same point draws its own
    assert proposals(tmp_path / "e.db", 4)[:3] == joined


def test_cmaes_is_told_that_an_infeasible_trial_failed():
    """CMA-ES has no constraint handling: an infeasible trial is told to it as failed (docs/optimize.md), so it
    samples elsewhere; the trial still counts, with its outcome, values and reason. TPE is told the values and
    the constraints."""
    from optuna.trial import TrialState

    from trackride.apps.optimize.runner import _distributions, _tell

    gas = {"key": "gas_volume_m3", "low": 1.0e-3, "high": 1.6e-3}
    out = {"values": [3.5], "constraints": [0.02, -1.0], "metrics": {"ride_height_m": -0.31}, "duration_s": 0.1,
           "reason": "static ride height -0.31 m outside -0.29 to 0 m"}
    for algorithm, outcome, state in (("cmaes", "infeasible", TrialState.FAIL), ("tpe", "infeasible", TrialState.COMPLETE),
                                      ("cmaes", "feasible", TrialState.COMPLETE)):
        study = _damping_study(algorithm=algorithm, parameter=[DAMPING, gas],
                               constraint=[{"kind": "ride-height", "min_m": -0.29, "max_m": 0.0},
                                           {"kind": "tensile-track", "max_fraction": 0.05}])
        ostudy = optuna.create_study(directions=["minimize"])
        told = _tell(ostudy, ostudy.ask(_distributions(study)), study,
                     out if outcome == "infeasible" else {**out, "constraints": [-0.01, -1.0], "reason": ""})
        [t] = ostudy.get_trials()
        assert (t.state, told["outcome"], t.user_attrs["outcome"]) == (state, outcome, outcome), algorithm
        assert t.user_attrs["objective_values"] == [3.5] and counted_trials(ostudy)[0] == [t]
        assert t.values == (None if state == TrialState.FAIL else [3.5])
        if algorithm == "tpe":
            assert t.constraints == {"1.ride-height": 0.02, "2.tensile-track": -1.0}  # set_constraint


class _Stopped(Exception):
    """The driver stopping after a stored point (the test's kill)."""


def test_the_scipy_path_replays_after_a_kill_and_failed_or_infeasible_points_do_not_stop_it(tmp_path):
    """docs/optimize.md: the SciPy path stores each point whole once computed and, on a resume, replays its
    deterministic iteration, reading the stored points back; a failed or infeasible trial never stops the study.
    The driver is stopped right after its third point is stored, which leaves the storage as a kill during the
    fourth evaluation does (that point is not stored); the resumed study must be, trial for trial, the study run
    without a stop, and compute only the points not stored. The pressure range holds designs with no rest inside
    the stroke (failed) and ride heights on both sides of the window (infeasible)."""
    from dask.distributed import LocalCluster

    study = study_from_mapping({
        "name": "replay", "station": "representative-mbt", "algorithm": "scipy", "trials": 8, "workers": 1,
        "parameter": [{"key": "charging_pressure_pa", "low": 2.0e6, "high": 2.6e7}],
        "objective": [{"kind": "absorbed-power", "course": _short_courses(tmp_path)[0], "speed_kmh": SPEED}],
        "constraint": [{"kind": "ride-height", "min_m": -0.30, "max_m": -0.10}]})

    def stored(out):
        trials = optuna.load_study(study_name="replay", storage=f"sqlite:///{out / 'study.db'}").get_trials()
        return [(t.params["charging_pressure_pa"], t.user_attrs["outcome"], t.user_attrs["reason"]) for t in trials]

    def stop_after_three(number, told):
        if number == 2:
            raise _Stopped

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0")
    try:
        kw = dict(scheduler=cluster.scheduler_address, progress=False, outputs=False)
        run_study(study, tmp_path / "whole", **kw)
        with pytest.raises(_Stopped):
            run_study(study, tmp_path / "cut", on_trial=stop_after_three, **kw)
        assert len(stored(tmp_path / "cut")) == 3
        computed = []
        run_study(study, tmp_path / "cut", on_trial=lambda number, told: computed.append(number), **kw)
    finally:
        cluster.close()
    whole = stored(tmp_path / "whole")
    assert len(whole) == 8  # the budget, through the failed and infeasible points
    outcomes = [o for _, o, _ in whole]
    assert {"feasible", "failed", "infeasible"} <= set(outcomes), outcomes
    for pressure, outcome, reason in whole:
        if outcome == "failed":  # no rest inside the stroke: the statics' first line
            assert reason.startswith("EquilibriumError: ") and "charging_pressure_pa" in reason, reason
        elif outcome == "infeasible":
            assert reason.startswith("static ride height ") and reason.endswith(" m outside -0.3 to -0.1 m"), reason
    assert stored(tmp_path / "cut") == whole  # the same points in the same order, the same outcomes
    assert computed == [3, 4, 5, 6, 7]  # the three stored points read back, not computed again


def test_a_failing_design_is_a_recorded_trial_with_its_reason():
    study = _damping_study(parameter=[{"key": "charging_pressure_pa", "low": 1e5, "high": 2e7}])
    out = evaluate_task(study, {"charging_pressure_pa": 1e5})  # far too soft: no rest inside the stroke
    assert "error" in out and "\n" not in out["error"] and out["duration_s"] > 0
    ok = evaluate_task(study, {"charging_pressure_pa": 11.4e6})
    assert ok["values"][0] > 0 and ok["constraints"] == []


def test_parameter_targets_on_a_vehicle():
    base = {"name": "v", "vehicle": "representative-mbt-vehicle", "trials": 4,
            "objective": [{"kind": "absorbed-power", "course": COURSE, "speed_kmh": SPEED}]}
    study = study_from_mapping({**base, "parameter": [
        {"key": "damping_ns_per_m", "low": 1e5, "high": 4e5, "apply_to": "front-pair", "name": "front"},
        {"key": "damping_ns_per_m", "low": 1e5, "high": 4e5, "apply_to": "rear-pair", "name": "rear"},
        {"key": "charging_pressure_pa", "low": 9e6, "high": 14e6, "apply_to": "left"},
        {"key": "gas_volume_m3", "low": 1e-3, "high": 2e-3, "apply_to": ["s3", "s4"]}]})
    assert [p["targets"] for p in study["parameters"]] == [["s1", "s2"], ["s13", "s14"],
                                                           [f"s{i}" for i in range(1, 15, 2)], ["s3", "s4"]]
    v = tr.load_vehicle(design_mapping(study, {"front": 1.1e5, "rear": 3.9e5, "charging_pressure_pa@left": 12e6,
                                               "gas_volume_m3@s3+s4": 1.7e-3}))
    by = {p.label: p.station for p in v.stations}
    assert by["s1"].damping_ns_per_m == by["s2"].damping_ns_per_m == 1.1e5 and by["s14"].damping_ns_per_m == 3.9e5
    assert by["s7"].damping_ns_per_m == 2.5e5  # untouched
    assert by["s1"].charging_pressure_pa == 12e6 and by["s2"].charging_pressure_pa == 11.4e6
    assert by["s3"].gas_volume_m3 == by["s4"].gas_volume_m3 == 1.7e-3 and by["s5"].gas_volume_m3 == 1.5e-3
    assert v.stations[0].station.track == tr.load_vehicle("representative-mbt-vehicle").stations[0].station.track


@pytest.mark.parametrize("change, match", [
    ({"parameter": [{**DAMPING, "key": "damping"}]}, "key = 'damping': not a numeric key of the plant's stations"),
    ({"parameter": [{**DAMPING, "low": 2e6}]}, "high = 1000000.0: must be above low"),
    ({"parameter": [{**DAMPING, "scale": "exp"}]}, "scale = 'exp': allowed 'linear' or 'log'"),
    ({"parameter": [{**DAMPING, "apply_to": "front-pair"}]}, "apply_to = 'front-pair': a station plant has one station"),
    ({"objective": [{"kind": "comfort", "course": COURSE}]}, "kind = 'comfort': allowed ride-speed-6w"),
    ({"objective": [{"kind": "absorbed-power", "course": COURSE}]}, "speed_kmh = None: required"),
    ({"objective": [{"kind": "absorbed-power", "course": "nowhere", "speed_kmh": 3.0}]}, "nowhere"),
    ({"constraint": [{"kind": "stroke-use", "max_fraction": 2.0}]}, "max_fraction = 2.0: allowed 0 to 1"),
    ({"algorithm": "cmaes"}, "CMA-ES needs at least 2 parameters"),
    ({"trials": 0}, "trials = 0: a whole number from 1 to 100000"),
    ({"options": {"model": "multibody"}}, "options.model = 'multibody': allowed 'exact', 'state-space'"),
    ({"vehicle": "representative-mbt-vehicle"}, "give exactly one of station and vehicle"),
    ({"budget": 3}, "budget = 3: unknown key in \\[study\\]"),
])
def test_study_file_errors_are_one_line(change, match):
    with pytest.raises(tr.TrackrideError, match=match) as info:  # ParameterError, TerrainError for a course
        _damping_study(**change)
    assert "\n" not in str(info.value)


def test_the_shipped_example_study_loads():
    from pathlib import Path

    examples = Path(__file__).resolve().parents[1] / "examples"
    for path in sorted(examples.glob("optimize*.toml")):
        study = load_study(path)
        assert study["parameters"] and study["objectives"]
