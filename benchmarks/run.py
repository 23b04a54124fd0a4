"""trackride benchmarks: measured ratios, side by side in one process (and fresh processes for the CLI).

    python benchmarks/run.py [--repeats 5] [--sweep-cases 1000] [--skip-multibody] [--skip-sweep]

1. Single station, 20 s at 20 km/h on rms-course-2in from 100 m (state-space model):
   after a warm-up, the median of several runs of the compiled kernel alone
   (``solvers.fast.integrate_model``), the full ``trackride.simulate`` returning a Result,
   ``scipy.integrate.solve_ivp`` (RK45) over the whole run calling the model's right-hand
   side from Python, trackride's SciPy engine (DOP853 between terrain knots) and the Exudyn
   multibody model. Accuracy: RMS of the acceleration difference to a tight reference of
   the same model (SciPy engine, rtol 1e-12), relative to the RMS acceleration; for the
   multibody model the exact model with the mechanism's lever and gravity (same physics).
2. The 14-station vehicle preset, same course and speed: ``simulate`` on the compiled path
   at its default tolerance against a tight reference (rtol 1e-11), and the multibody
   vehicle (timed over 2 s, scaled).
3. What a user meets: a fresh process running ``trackride simulate`` (20 s), after a first
   run has filled the compiled cache, against a bare ``python -c "import numpy, scipy.integrate"``.
4. A sweep of ``--sweep-cases`` single-station cases through ``trackride sweep`` (a fresh
   process, the Dask cluster's start included).
5. Event location (issue 24): the compiled kernel with events on and off, at the default rtol and
   against the default before events (rtol 1e-6, no events), on a case with wheels lifting off
   (``tests/data/symmetric-torsion-5x2.toml`` on 3-in and 1.5-in courses at 15 km/h) and on one
   without (the station of part 1); and the limit of the station's computation on this machine:
   the right-hand side's own cost (on the run's own sampled states) times the evaluations the
   knots and samples need at least, and times those the error control needs.

``--only speed`` runs parts 1 and 5 and ends with issue 24's speed goals from that one run: plain
``solve_ivp`` / ``simulate`` (goal >= 500x), the events' cost on the lift-off case (the default
against the default before events, goal <= 2x) and on the lift-off-free station (events on
against off, <= 1.1x). The machine's load average is printed before and after: on a shared
machine the times move together with it, and the ratios within one run are what to compare
(``--cpu-time`` times the in-process parts by CPU time, which time slicing does not inflate).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import trackride as tr
from trackride.analysis.metrics import rms_difference
from trackride.models import build_model
from trackride.solvers.fast import integrate_model
from trackride.solvers.inputs import ground_inputs
from trackride.solvers.simulate import FAST_RTOL


#: The clock of the in-process timings: wall time, or with ``--cpu-time`` the process's CPU time (on a shared
#: machine the other processes' load then counts only through the caches and cores they share).
CLOCK = [time.perf_counter]


def median_time(fn, repeats):
    fn()  # warm-up (compilation, caches)
    times, out = [], None
    clock = CLOCK[0]
    for _ in range(repeats):
        t0 = clock()
        out = fn()
        times.append(clock() - t0)
    return statistics.median(times), out


def plain_solve_ivp(model, T, W, duration, t_eval, rtol):
    from scipy.integrate import solve_ivp

    def fun(t, z):
        return model.rhs(t, z, np.array([np.interp(t, T, W[:, 0])]))

    sol = solve_ivp(fun, (0.0, duration), model.initial_state(), method="RK45", t_eval=t_eval, rtol=rtol,
                    atol=rtol * model.state_scale)
    w = np.interp(t_eval, T, W[:, 0])
    return np.array([model.rhs(0.0, z, np.array([wi]))[1] for z, wi in zip(sol.y.T, w)])


def table(title, rows, base, duration):
    print(f"\n{title}")
    print(f"{'method':<62} {'time [ms]':>10} {'x real time':>12} {'x kernel':>9} {'accuracy':>9}")
    for name, t, err in rows:
        print(f"{name:<62} {1e3 * t:>10.1f} {duration / t:>12.0f} {t / base:>9.1f} {err:>9.1e}")


def cli_times(repeats):
    """(median seconds of a fresh `trackride simulate` of 20 s, of a bare numpy + scipy.integrate import)."""
    exe = [sys.executable, "-m", "trackride.apps.cli"]
    with tempfile.TemporaryDirectory() as d:
        cmd = exe + ["simulate", "--station", "representative-mbt", "--terrain", "rms-course-2in", "--speed-kmh", "20",
                     "--duration-s", "20", "--start-m", "100", "--out", str(Path(d) / "run")]
        subprocess.run(cmd, check=True, capture_output=True)  # fills the compiled cache if empty
        sim = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            sim.append(time.perf_counter() - t0)
    bare = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, scipy.integrate"], check=True)
        bare.append(time.perf_counter() - t0)
    return statistics.median(sim), statistics.median(bare)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="timed runs per method (median)")
    ap.add_argument("--sweep-cases", type=int, default=1000, help="cases in the sweep benchmark")
    ap.add_argument("--skip-multibody", action="store_true")
    ap.add_argument("--skip-sweep", action="store_true")
    ap.add_argument("--only", choices=("station", "vehicle", "cli", "sweep", "events", "speed"), default=None,
                    help="run one part only (speed: parts 1 and 5 and issue 24's goals)")
    ap.add_argument("--cpu-time", action="store_true",
                    help="time the in-process parts by the process's CPU time (a shared machine), not wall time")
    args = ap.parse_args()
    if args.cpu_time:
        CLOCK[0] = time.process_time
    import numba

    print(f"trackride {tr.__version__} benchmarks: {os.cpu_count()} cores, numba threads "
          f"{numba.config.NUMBA_NUM_THREADS}; {_load()}; in-process times are {'CPU' if args.cpu_time else 'wall'} time")
    st = tr.load_station("representative-mbt")
    prof = tr.load_terrain("rms-course-2in")
    speed, duration = 20.0, 20.0
    run = dict(speed_kmh=speed, duration_s=duration, start_m=100.0)
    T, W = ground_inputs([prof], [0.0], speed / 3.6, duration, 100.0)
    t_s = np.arange(int(duration * 1000) + 1) / 1000.0
    main_parts(args, st, prof, run, T, W, t_s, duration, speed)


def _load():
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min)"


def main_parts(args, st, prof, run, T, W, t_s, duration, speed):
    only = args.only
    station = events = None
    if only in (None, "station", "speed"):
        station = _station_part(args, st, prof, run, T, W, t_s, duration, speed)
    if only in (None, "vehicle"):
        _vehicle_part(args, prof, run, duration, speed)
    if only in (None, "cli"):
        cold, bare = cli_times(max(3, args.repeats))
        print(f"\n3. Fresh process: `trackride simulate` of 20 s (cache filled): {cold:.2f} s; "
              f"bare `python -c \"import numpy, scipy.integrate\"`: {bare:.2f} s; ratio {cold / bare:.1f}")
    if only in (None, "sweep") and not args.skip_sweep:
        _sweep_part(args)
    if only in (None, "events", "speed"):
        events = _events_part(args, st, T, W, t_s, duration)
    if station is not None and events is not None:
        _goals(station, events)
    print(f"\nafter the run: {_load()}")


def _goals(station, events):
    """Issue 24's speed goals, from the figures of one run."""
    ratio = station["plain"] / station["simulate"]
    print("\nIssue 24's speed goals, this run:")
    print(f"  plain solve_ivp (RK45, Python rhs, {station['plain_rtol']:g}) / simulate(): {ratio:.0f}x (goal >= 500x; "
          f"{1e3 * station['plain']:.0f} ms / {1e3 * station['simulate']:.2f} ms)")
    # the goals as issue 24 reads them: on the lift-off case the default against the default before events (its
    # tolerance is part of what events need to converge), on the lift-off-free station events on against off
    for label, (cost, on_off, goal_default, goal_on_off) in events["cost"].items():
        print(f"  events, {label}: the default (rtol {FAST_RTOL:g}, events) {cost:.2f}x the default before events "
              f"(rtol 1e-6, no events){goal_default}; events on / off at the default rtol {on_off:.2f}x{goal_on_off}")
    outside = max(0.0, station["simulate"] - station["kernel"])
    print(f"  simulate()'s time outside the kernel (inputs, outputs, Result): {1e3 * outside:.2f} ms")
    print(f"  the ratio with a kernel at the error control's own steps and the samples, nothing but the right-hand "
          f"side, no rejections: {station['plain'] / (events['steps_s'] + outside):.0f}x; at the floor of one step a "
          f"knot and one evaluation a sample (the kernel {events['above_floor']:.2f}x above it): "
          f"{station['plain'] / (events['floor_s'] + outside):.0f}x")


def _station_part(args, st, prof, run, T, W, t_s, duration, speed):
    # ---- 1. single station ----------------------------------------------------------------
    ref = tr.simulate(st, prof, model="state-space", engine="scipy", rtol=1e-12, **run)["bounce_acceleration_mps2"]
    model = build_model("state-space", st)
    U = np.zeros((T.size, 2))
    rows = []
    t_kernel, out = median_time(lambda: integrate_model(model, T, W, U, model.initial_state(), t_s, FAST_RTOL),
                                args.repeats)
    err_fast = rms_difference(out[1][:, 1], ref)
    rows.append((f"compiled kernel (solvers.fast.integrate_model), rtol {FAST_RTOL:g}", t_kernel, err_fast))
    t_sim, r = median_time(lambda: tr.simulate(st, prof, **run), args.repeats)
    rows.append(("trackride.simulate -> Result (compiled path)", t_sim, rms_difference(r["bounce_acceleration_mps2"], ref)))
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9):  # the loosest tolerance that reaches the fast path's accuracy
        acc = plain_solve_ivp(model, T, W, duration, t_s, rtol)
        if rms_difference(acc, ref) <= max(err_fast, 1e-6):
            break
    reps = max(1, args.repeats // 2)
    t_plain, acc = median_time(lambda: plain_solve_ivp(model, T, W, duration, t_s, rtol), reps)
    rows.append((f"plain solve_ivp RK45, rhs called from Python, rtol {rtol:g}", t_plain, rms_difference(acc, ref)))
    t_scipy, r = median_time(lambda: tr.simulate(st, prof, engine="scipy", **run), reps)
    rows.append(("trackride SciPy engine (DOP853 between knots, rtol 1e-9)", t_scipy,
                 rms_difference(r["bounce_acceleration_mps2"], ref)))
    t_mb = None
    if not args.skip_multibody:
        ref_mech = tr.simulate(st, prof, model="exact", lever="mechanism", gravity=True, engine="scipy", rtol=1e-12,
                               **run)["bounce_acceleration_mps2"]
        t_mb, r = median_time(lambda: tr.simulate(st, prof, model="multibody", **run), 1)
        rows.append(("multibody (Exudyn generalized-alpha, step 5e-4 s)", t_mb,
                     rms_difference(r["bounce_acceleration_mps2"], ref_mech)))
    table(f"1. Single station, state-space model, {duration:g} s at {speed:g} km/h on rms-course-2in from 100 m",
          rows, t_kernel, duration)
    print(f"simulate() runs at {duration / t_sim:.0f}x real time; plain solve_ivp / simulate: {t_plain / t_sim:.0f}x"
          + (f"; multibody / simulate: {t_mb / t_sim:.0f}x" if t_mb else ""))
    return {"kernel": t_kernel, "simulate": t_sim, "plain": t_plain, "plain_rtol": rtol}


def _documented_tracked(preset):
    """A vehicle preset with its documented track table enabled, its shoes' mass left out (docs/track.md)."""
    import tomllib
    from importlib import resources

    from trackride.params.vehicle import documented_track_table

    doc = tomllib.loads((resources.files("trackride") / "data" / "vehicles" / f"{preset}.toml").read_text())
    table = documented_track_table(preset)
    table.pop("shoe_mass_kg", None)
    doc["vehicle"]["track"] = table
    return tr.load_vehicle(doc)


def _vehicle_part(args, prof, run, duration, speed):
    # ---- 2. vehicle -----------------------------------------------------------------------
    v = tr.load_vehicle("representative-mbt-vehicle")
    opts = dict(model="exact", lever="mechanism", gravity=True, contact="unilateral")
    vref = tr.simulate(v, prof, rtol=1e-11, **opts, **run)
    t_v, r = median_time(lambda: tr.simulate(v, prof, **opts, **run), args.repeats)
    vrows = [("vehicle, trackride.simulate -> Result (compiled path)", t_v,
              max(rms_difference(r[k], vref[k]) for k in ("bounce_acceleration_mps2", "driver_acceleration_mps2",
                                                           "pitch_acceleration_radps2")))]
    # the same vehicle as built (issue 26: at least 50x real time); a built model, which carries its geometry
    built = tr.ExactModel(v, geometry="as-built", lever="mechanism", gravity=True, contact="unilateral")
    abref = tr.simulate(v, prof, model=built, rtol=1e-11, **run)
    t_ab, r_ab = median_time(lambda: tr.simulate(v, prof, model=built, **run), args.repeats)
    vrows.append(("vehicle as built (geometry = 'as-built'), same options", t_ab,
                  max(rms_difference(r_ab[k], abref[k]) for k in ("bounce_acceleration_mps2", "driver_acceleration_mps2",
                                                                   "pitch_acceleration_radps2"))))
    # the torsion-bar vehicle of 14 stations side by side (issue 16: within 1.2x of the strut vehicle)
    tb = tr.load_vehicle("torsion-bar-mbt")
    tbref = tr.simulate(tb, prof, rtol=1e-11, **opts, **run)
    t_tb, r_tb = median_time(lambda: tr.simulate(tb, prof, **opts, **run), args.repeats)
    vrows.append((f"torsion-bar vehicle {tb.name} ({tb.n_stations} stations), same options", t_tb,
                  max(rms_difference(r_tb[k], tbref[k]) for k in ("bounce_acceleration_mps2", "driver_acceleration_mps2",
                                                                   "pitch_acceleration_radps2"))))
    # the same 14 stations with the track as a system (issue 25: at least 50x real time): the preset's documented
    # belt and lossy contact (its shoes' mass left out, as tests/test_track_system.py rides it)
    tracked = _documented_tracked("torsion-bar-mbt")
    tkref = tr.simulate(tracked, prof, rtol=1e-11, **opts, **run)
    t_tk, r_tk = median_time(lambda: tr.simulate(tracked, prof, **opts, **run), args.repeats)
    vrows.append((f"{tb.name} with its track as a system (belt, tensioner, lossy contact)", t_tk,
                  max(rms_difference(r_tk[k], tkref[k]) for k in ("bounce_acceleration_mps2", "driver_acceleration_mps2",
                                                                   "pitch_acceleration_radps2"))))
    t_vmb = None
    if not args.skip_multibody:
        short = dict(run, duration_s=2.0)
        t0 = time.perf_counter()
        tr.simulate(v, prof, model="multibody", contact="unilateral", **short)
        t_vmb = (time.perf_counter() - t0) * duration / 2.0
        vrows.append(("multibody vehicle (Exudyn, notes' geometry; 2 s timed, scaled to 20 s)", t_vmb, float("nan")))
        t0 = time.perf_counter()
        tr.simulate(v, prof, model="multibody", contact="unilateral", geometry="physical", **short)
        t_vmb_physical = (time.perf_counter() - t0) * duration / 2.0
        vrows.append(("multibody vehicle, physical geometry (its baseline: no Python lever torques)", t_vmb_physical,
                      float("nan")))
    table(f"2. Vehicle {v.name} ({v.n_stations} stations), exact model (mechanism lever, gravity, unilateral), "
          f"{duration:g} s at {speed:g} km/h; accuracy = worst of CG, driver and pitch acceleration vs rtol 1e-11",
          vrows, t_v, duration)
    print(f"torsion-bar vehicle / strut vehicle: {t_tb / t_v:.2f}x")
    print(f"{tb.name} with its track as a system: {duration / t_tk:.0f}x real time ({t_tk / t_tb:.2f}x without it)")
    print(f"vehicle as built: {duration / t_ab:.0f}x real time ({t_ab / t_v:.2f}x the notes' geometry)")
    print(f"vehicle simulate() runs at {duration / t_v:.0f}x real time"
          + (f"; multibody vehicle / lumped: {t_vmb / t_v:.0f}x; notes' / physical geometry: "
             f"{t_vmb / t_vmb_physical:.2f}x" if t_vmb else ""))


def _sweep_part(args):
    # ---- 4. a sweep through the CLI -------------------------------------------------------
    n = args.sweep_cases
    speeds = list(np.linspace(5.0, 40.0, 20))
    n_p = max(1, int(np.ceil(n / (3 * len(speeds)))))
    pressures = list(np.linspace(9e6, 14e6, n_p))
    with tempfile.TemporaryDirectory() as d:
        cfg = Path(d) / "sweep.toml"
        cfg.write_text("[sweep]\nstation = \"representative-mbt\"\n"
                       "terrain = [\"rms-course-1in\", \"rms-course-2in\", \"rms-course-4in\"]\n"
                       f"speed_kmh = {[float(round(x, 6)) for x in speeds]}\nduration_s = 20.0\nstart_m = 100.0\n"
                       f"[sweep.station_params]\ncharging_pressure_pa = {[float(p) for p in pressures]}\n")
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-m", "trackride.apps.cli", "sweep", str(cfg), "--out", str(Path(d) / "o")],
                             capture_output=True, text=True)
        wall = time.perf_counter() - t0
        last = (res.stdout.strip().splitlines() or [f"failed: {res.stderr.strip().splitlines()[-1:]}"])[-1]
    print(f"\n4. `trackride sweep` of {3 * n_p * len(speeds)} cases of 20 s (a fresh process, cluster start "
          f"included): {wall:.1f} s wall; {last}")


def _kernel_case(plant, left, right, speed, duration, start, **opts):
    from trackride.solvers.simulate import prepare, run_setup

    job = prepare(plant, left, terrain_right=right, speed_kmh=speed, duration_s=duration, start_m=start, **opts)
    mdl, T, W, z0 = job[:4]
    U, t, _ = run_setup(mdl, T, z0, 1000.0, "fast", "DOP853", job[7], job[10], False)
    return mdl, T, W, U, z0, t


def _rhs_ns(model, Z, Ws, u, repeats=10):
    """The compiled right-hand side's own cost [ns per call] at the states ``Z`` (n, n_states) and inputs ``Ws``
    (n, n_w) of a run, in a compiled loop (no Python between calls); the best of ``repeats`` passes."""
    import numba

    from trackride.physics import assembly as asm

    @numba.njit(cache=False)
    def loop(Z, Ws, u, H, S, work, z, w, out):
        acc = 0.0
        for k in range(Z.shape[0]):
            for i in range(z.shape[0]):  # copied, as the kernel's stages are (a row view would be reference-counted)
                z[i] = Z[k, i]
            for i in range(w.shape[0]):
                w[i] = Ws[k, i]
            asm.rhs(z, w, u, H, S, work, out)
            acc += out[0]
        return acc

    work, out = np.empty(asm.work_size(model.n_stations)), np.empty(model.n_states)
    z, w = np.empty(model.n_states), np.empty(Ws.shape[1])
    loop(Z[:10], Ws[:10], u, model.H, model.S, work, z, w, out)
    best = math.inf
    clock = CLOCK[0]
    for _ in range(repeats):
        t0 = clock()
        loop(Z, Ws, u, model.H, model.S, work, z, w, out)
        best = min(best, clock() - t0)
    return 1e9 * best / Z.shape[0]


def _events_part(args, st, T, W, t_s, duration):
    # ---- 5. events ------------------------------------------------------------------------
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    import symmetric_vehicles as sv

    veh = tr.load_vehicle(Path(__file__).resolve().parents[1] / "tests" / "data" / "symmetric-torsion-5x2.toml")
    left, right = sv.course("rms-course-2in", 1.5, "rms-3in"), sv.course("rms-course-1in", 1.5, "rms-1.5in")
    lift = _kernel_case(veh, left, right, 15.0, 10.0, 100.0, model="exact", contact="unilateral", lever="mechanism",
                        stops=True)
    smooth_model = build_model("state-space", st)
    smooth = (smooth_model, T, W, np.zeros((T.size, 2)), smooth_model.initial_state(), t_s)
    print("\n5. Event location: the compiled kernel, median of runs [ms] and rhs evaluations")
    print(f"{'case':<44} {'setting':<26} {'time [ms]':>10} {'rhs':>8} {'events':>7} {'x before':>9}")
    cost = {}
    goals = {"wheels lifting off (5x2 torsion, 15 km/h)": (" (goal <= 2x)", ""),
             "no lift-off (station, 20 km/h)": ("", " (goal <= 1.1x)")}
    for label, (mdl, T_, W_, U_, z0, t_) in zip(goals, (lift, smooth)):
        rows = {}
        for name, rtol, events in (("before: rtol 1e-6, no events", 1e-6, False), ("rtol 1e-6, events", 1e-6, True),
                                   (f"default: rtol {FAST_RTOL:g}, no events", FAST_RTOL, False),
                                   (f"default: rtol {FAST_RTOL:g}, events", FAST_RTOL, True)):
            t_run, out = median_time(lambda: integrate_model(mdl, T_, W_, U_, z0, t_, rtol, events=events),
                                     args.repeats)
            rows[name] = (t_run, out[4])
        base = rows["before: rtol 1e-6, no events"][0]
        for name, (t_run, c) in rows.items():
            print(f"{label:<44} {name:<26} {1e3 * t_run:>10.2f} {c.rhs_evaluations:>8} {c.events_located:>7} "
                  f"{t_run / base:>9.2f}")
        on, off = rows[f"default: rtol {FAST_RTOL:g}, events"][0], rows[f"default: rtol {FAST_RTOL:g}, no events"][0]
        print(f"{'':<44} cost of events at the default rtol: {on / off:.2f}x")
        cost[label] = (on / base, on / off, *goals[label])
    # the limit of the station's computation: every knot interval needs at least one step of 6 evaluations (FSAL),
    # every sample off a knot one evaluation for its derivative (a sample on a knot takes the step's own); the
    # right-hand side's cost is measured alone, at the run's own sampled states
    mdl = smooth_model
    t_kernel, out = median_time(lambda: integrate_model(mdl, T, W, smooth[3], mdl.initial_state(), t_s, FAST_RTOL),
                                args.repeats)
    c = out[4]
    ns = _rhs_ns(mdl, out[0], np.interp(t_s, T, W[:, 0])[:, None], np.zeros(2))
    near = np.clip(np.searchsorted(T, t_s), 1, T.size - 1)
    on_knot = np.minimum(np.abs(T[near] - t_s), np.abs(T[near - 1] - t_s)) <= 1e-12 * max(1.0, T[-1])
    off = int(t_s.size - np.count_nonzero(on_knot))
    floor = (6 * (T.size - 1) + off) * ns * 1e-9
    steps = (6 * c.steps + off) * ns * 1e-9
    at_work = c.rhs_evaluations * ns * 1e-9
    print(f"\nstation kernel: {1e3 * t_kernel:.2f} ms for {duration:g} s; {T.size - 1} knot intervals, {c.steps} steps "
          f"({c.steps / (T.size - 1):.2f} a knot), {c.rejected_steps} rejected, {c.rhs_evaluations} rhs evaluations "
          f"({off} of them for the derivatives at the {t_s.size} samples, those off a knot)")
    print(f"rhs alone: {ns:.0f} ns a call at the run's states; the kernel's own evaluations at that cost: "
          f"{1e3 * at_work:.2f} ms ({t_kernel / at_work:.2f}x of it in the kernel); the error control's accepted "
          f"steps and the samples, at that cost: {1e3 * steps:.2f} ms (the kernel {t_kernel / steps:.2f}x above it); "
          f"the floor of one step a knot and one evaluation a sample: {1e3 * floor:.2f} ms, the kernel "
          f"{t_kernel / floor:.2f}x above it")
    return {"cost": cost, "floor_s": floor, "steps_s": steps, "above_floor": t_kernel / floor}

if __name__ == "__main__":
    main()
