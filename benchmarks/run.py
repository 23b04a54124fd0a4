"""trackride benchmarks: measured ratios, side by side in one process.

    python benchmarks/run.py [--repeats 5] [--sweep-cases 1000]

For the 20 s reproduction run at 20 km/h on the rms-course-2in stand-in (state-space
model) it times, after a warm-up, the median of several runs of:

* the compiled fast path, kernel only (``fast.integrate``: what a sweep or a driving
  simulator calls) and the full ``trackride.simulate`` call returning a Result;
* the plain SciPy path: ``scipy.integrate.solve_ivp`` (RK45) over the whole run with the
  model's Python right-hand side, at the tolerance that gives the fast path's accuracy
  or better, and trackride's own SciPy engine (DOP853 between terrain knots);
* the Exudyn multibody model at its default step.

Accuracy is the RMS of the acceleration difference to a tight-tolerance reference of
the same model (SciPy, rtol 1e-12), relative to the RMS acceleration; for the multibody
model the reference is the exact model with the mechanism's lever and gravity (the
same physics), at rtol 1e-12.

Then a sweep of ``--sweep-cases`` 20 s runs (speed x charging pressure x course) on the
batched fast path over all cores, with the SciPy engine timed on a few cases of it and
extrapolated (said so in the output).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import warnings

import numpy as np
from scipy.integrate import solve_ivp

import trackride as tr
from trackride import fast
from trackride.metrics import rms_difference
from trackride.models import build_model


def median_time(fn, repeats):
    fn()  # warm-up (compilation, caches)
    times = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def plain_solve_ivp(model, t_knots, y_knots, duration, t_eval, rtol):
    def fun(t, z):
        return model.rhs(t, z, np.interp(t, t_knots, y_knots))

    sol = solve_ivp(fun, (0.0, duration), model.initial_state(), method="RK45", t_eval=t_eval, rtol=rtol,
                    atol=rtol * np.array([1.0, 0.1, 0.1, 0.01]))
    Z = sol.y.T
    return model.derivatives(Z, np.interp(t_eval, t_knots, y_knots))[:, 1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="timed runs per method (median)")
    ap.add_argument("--sweep-cases", type=int, default=1000, help="cases in the sweep benchmark")
    args = ap.parse_args()
    print(f"trackride benchmarks: {os.cpu_count()} cores, numba threads {fast.numba.config.NUMBA_NUM_THREADS}")

    st = tr.load_station("representative-mbt")
    prof = tr.load_terrain("rms-course-2in")
    speed, duration = 20.0, 20.0
    t_knots, y_knots = prof.base_input(speed / 3.6, duration, 100.0)
    t_s = np.arange(int(duration * 1000) + 1) / 1000.0
    run = dict(speed_kmh=speed, duration_s=duration, start_m=100.0)

    ref = tr.simulate(st, prof, model="state-space", engine="scipy", rtol=1e-12, **run)["bounce_acceleration_mps2"]
    ref_mech = tr.simulate(st, prof, model="exact", lever="mechanism", gravity=True, engine="scipy", rtol=1e-12,
                           **run)["bounce_acceleration_mps2"]
    model = build_model("state-space", st)
    case = fast.FastCase(model, t_knots, y_knots, t_s)

    rows = []
    for rtol in (1e-5, 1e-7):
        t, out = median_time(lambda: fast.integrate(case, rtol=rtol), args.repeats)
        rows.append((f"fast path, kernel, rtol {rtol:g}", t, rms_difference(out[1][:, 1], ref)))
    t_kernel, out = median_time(lambda: fast.integrate(case, rtol=tr.simulation.FAST_RTOL), args.repeats)
    err_fast = rms_difference(out[1][:, 1], ref)
    rows.insert(0, (f"fast path, kernel (fast.integrate), default rtol {tr.simulation.FAST_RTOL:g}", t_kernel, err_fast))
    t_sim, r = median_time(lambda: tr.simulate(st, prof, model="state-space", engine="fast", **run), args.repeats)
    rows.append(("fast path, trackride.simulate -> Result", t_sim, rms_difference(r["bounce_acceleration_mps2"], ref)))
    # plain solve_ivp at the loosest tolerance that reaches the fast path's accuracy or better
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9):
        acc = plain_solve_ivp(model, t_knots, y_knots, duration, t_s, rtol)
        if rms_difference(acc, ref) <= max(err_fast, 1e-6):
            break
    reps = max(1, args.repeats // 2)
    t_plain, acc = median_time(lambda: plain_solve_ivp(model, t_knots, y_knots, duration, t_s, rtol), reps)
    rows.append((f"plain solve_ivp RK45, Python rhs, rtol {rtol:g}", t_plain, rms_difference(acc, ref)))
    t_scipy, r = median_time(lambda: tr.simulate(st, prof, model="state-space", engine="scipy", **run), reps)
    rows.append(("trackride SciPy engine (DOP853 between knots, rtol 1e-9)", t_scipy, rms_difference(r["bounce_acceleration_mps2"], ref)))
    t_mb, r = median_time(lambda: tr.simulate(st, prof, model="multibody", **run), max(1, args.repeats // 3))
    rows.append(("multibody (Exudyn generalized-alpha, step 5e-4 s)", t_mb, rms_difference(r["bounce_acceleration_mps2"], ref_mech)))

    print(f"\nSingle station, state-space model, {duration:g} s at {speed:g} km/h on rms-course-2in from 100 m")
    print(f"{'method':<58} {'time [ms]':>10} {'x real time':>12} {'kernel is x faster':>19} {'accuracy':>10}")
    for name, t, err in rows:
        print(f"{name:<58} {1e3 * t:>10.2f} {duration / t:>12.0f} {t / t_kernel:>19.1f} {err:>10.1e}")
    print(f"ratio plain solve_ivp / fast kernel: {t_plain / t_kernel:.0f}x;  SciPy engine / fast kernel: {t_scipy / t_kernel:.0f}x;  "
          f"multibody / fast kernel: {t_mb / t_kernel:.0f}x;  multibody / fast simulate: {t_mb / t_sim:.0f}x")

    # ---- sweep ---------------------------------------------------------------------------
    courses = ["rms-course-1in", "rms-course-2in", "rms-course-4in"]
    n = args.sweep_cases
    speeds = np.linspace(5.0, 40.0, 20)
    pressures = np.linspace(9e6, 14e6, max(1, int(np.ceil(n / (len(speeds) * len(courses))))))
    grid = [(c, v, p) for c in courses for p in pressures for v in speeds][:n]
    stations = {p: st.replace(charging_pressure_pa=float(p)) for p in pressures}
    profiles = {c: tr.load_terrain(c) for c in courses}

    def build_cases():
        cases = []
        for c, v, p in grid:
            dur = min(20.0, (profiles[c].distance_m[-1] - 100.0) / (v / 3.6))
            tk, yk = profiles[c].base_input(v / 3.6, dur, 100.0)
            cases.append(fast.FastCase(build_model("state-space", stations[p]), tk, yk, np.arange(int(dur * 1000) + 1) / 1000.0))
        return cases

    t0 = time.perf_counter()
    cases = build_cases()
    t_build = time.perf_counter() - t0
    fast.integrate_batch(cases[:4])  # warm-up of the parallel kernel
    t0 = time.perf_counter()
    results = fast.integrate_batch(cases)
    t_batch = time.perf_counter() - t0
    failed = sum(1 for r in results if r[3] is not None)
    simulated = sum(c.t_samples[-1] for c in cases)
    k = 4
    t0 = time.perf_counter()
    for c, v, p in grid[:: max(1, n // k)][:k]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", tr.SeriesRangeWarning)
            tr.simulate(stations[p], profiles[c], speed_kmh=v, duration_s=min(20.0, (profiles[c].distance_m[-1] - 100.0) / (v / 3.6)),
                        start_m=100.0, engine="scipy")
    t_scipy_each = (time.perf_counter() - t0) / k
    print(f"\nSweep: {n} cases (3 courses x {len(pressures)} pressures x {len(speeds)} speeds), {simulated:.0f} s simulated, "
          f"{failed} failed")
    print(f"  batched fast path on {fast.numba.config.NUMBA_NUM_THREADS} threads: {t_batch:.2f} s wall "
          f"(+ {t_build:.2f} s building the cases in Python) = {simulated / t_batch:.0f}x real time")
    print(f"  SciPy engine: {t_scipy_each:.2f} s per case measured on {k} cases -> {t_scipy_each * n:.0f} s extrapolated "
          f"for {n} on one core; ratio {t_scipy_each * n / (t_batch + t_build):.0f}x")


if __name__ == "__main__":
    main()
