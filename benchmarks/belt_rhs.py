"""The belt's cost in the compiled right-hand side (issue 25's speed goals), measured, not asserted.

For the M113 (``m113-apc``, its ``[vehicle.track]``) and the 14-station ``torsion-bar-mbt`` with its documented
track table, with and without the track system, on one run each:

* the right-hand side's own cost [ns per call] in a compiled loop (no Python between calls), at states the run
  passes through, and the belt's share of it: ``belt_moments`` alone and ``side_tension`` alone per side;
* the run's integration: steps, rejected steps, right-hand side evaluations, located events, and its time;
* so, how much of the run's time is the belt's own arithmetic and how much is more steps.

    PYTHONPATH=src python benchmarks/belt_rhs.py [--calls N] [--repeats R]

Times are CPU seconds of this process (``time.process_time``; the compiled loops are single-threaded), the best
of several: on a loaded machine (2 shared cores) wall time measures the other work too. Each line prints the
1-minute load average with it.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

import trackride as tr
from trackride.physics import assembly as asm
from trackride.physics import belt
from trackride.solvers.fast import integrate_model
from trackride.solvers.simulate import FAST_RTOL, prepare, run_setup

REPO = Path(__file__).resolve().parents[1]
#: the committed Chrono run the M113 is slowest on (validation/chrono/results: rms2in_30kmh), its span from rest
M113_RUN = dict(terrain="rms-course-2in", speed_kmh=30.0, duration_s=16.0, start_m=62.67)
MBT_RUN = dict(terrain="rms-course-2in", speed_kmh=20.0, duration_s=20.0, start_m=100.0)
OPTS = dict(model="exact", lever="mechanism", gravity=True, contact="unilateral")


@numba.njit(cache=False)
def _rhs_loop(Zs, w, u, H, S, work, out, n):
    acc = 0.0
    m = Zs.shape[0]
    for k in range(n):
        asm.rhs(Zs[k % m], w, u, H, S, work, out)
        acc += out[0]
    return acc


@numba.njit(cache=False)
def _belt_loop(Zs, H, S, work, n, as_built):
    acc = 0.0
    m = Zs.shape[0]
    for k in range(n):
        asm.belt_moments(Zs[k % m], H, S, work, as_built)
        acc += work[-1]
    return acc


def _ns(fn, n, repeats):
    """The best of ``repeats`` timings of ``n`` calls [ns a call]: short timings, many, so that the best one is
    rarely preempted on a loaded machine."""
    fn(10)
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn(n)
        best = min(best, time.process_time() - t0)
    return 1e9 * best / n


def case(plant, terrain, track_model, calls, repeats, **run):
    job = prepare(plant, terrain, track_model=track_model, **OPTS, **run)
    mdl, T, W, z0 = job[:4]
    U, t, _ = run_setup(mdl, T, z0, 1000.0, "fast", "DOP853", FAST_RTOL, {}, False)
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.process_time()
        out = integrate_model(mdl, T, W, U, z0, t, FAST_RTOL)
        best = min(best, time.process_time() - t0)
    Z, c = out[0][:out[2]], out[4]
    Zs = np.ascontiguousarray(Z[:: max(1, Z.shape[0] // 200)])
    w, u = np.ascontiguousarray(W[W.shape[0] // 2]), np.zeros(2 * mdl.n_stations)
    work, res = np.zeros(asm.work_size(mdl.n_stations)), np.empty(mdl.n_states)
    rhs_ns = _ns(lambda n: _rhs_loop(Zs, w, u, mdl.H, mdl.S, work, res, n), calls, repeats)
    belt_ns = float("nan")
    if mdl.H[asm.H_NBELT] > 0:
        as_built = mdl.H[asm.H_GEOM] == asm.GEOMETRY_AS_BUILT
        belt_ns = _ns(lambda n: _belt_loop(Zs, mdl.H, mdl.S, work, n, as_built), calls, repeats)
    return dict(time_s=best, duration_s=float(T[-1] - T[0]), steps=c.steps, rejected=c.rejected_steps,
                rhs_evals=c.rhs_evaluations, events=c.events_located, rhs_ns=rhs_ns, belt_ns=belt_ns,
                n_belts=int(mdl.H[asm.H_NBELT]), Z=Z)


def report(label, r):
    own = r["rhs_evals"] * r["rhs_ns"] * 1e-9
    belt_part = "" if not np.isfinite(r["belt_ns"]) else (
        f"; belt_moments {r['belt_ns']:.0f} ns ({r['belt_ns'] / r['rhs_ns']:.0%} of the rhs, "
        f"{r['belt_ns'] / max(r['n_belts'], 1):.0f} ns a side)")
    print(f"{label:<44} {1e3 * r['time_s']:8.1f} ms CPU ({r['duration_s'] / r['time_s']:5.0f}x real time) "
          f"steps {r['steps']:6d} rejected {r['rejected']:5d} rhs {r['rhs_evals']:7d} events {r['events']:5d} | "
          f"rhs {r['rhs_ns']:6.0f} ns a call{belt_part}; rhs evaluations alone {1e3 * own:.1f} ms "
          f"({own / r['time_s']:.0%} of the run)  [load {os.getloadavg()[0]:.1f}]", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=50_000, help="right-hand side calls per timing")
    ap.add_argument("--repeats", type=int, default=15, help="timings of the right-hand side; the best is printed")
    ap.add_argument("--save", type=Path, default=None, help="save the runs' states to this .npz (a baseline)")
    ap.add_argument("--against", type=Path, default=None, help="compare the runs' states with this .npz")
    a = ap.parse_args(argv)
    print(f"trackride {tr.__version__}: {os.cpu_count()} cores; M113 {M113_RUN}; torsion-bar-mbt {MBT_RUN}; {OPTS}")
    sys.path.insert(0, str(REPO / "benchmarks"))
    from run import _documented_tracked

    m113 = tr.load_vehicle("m113-apc")
    mbt = _documented_tracked("torsion-bar-mbt")
    runs = {}
    for label, plant, tm, run in (("m113-apc, track system (shoes ground)", m113, "shoes", M113_RUN),
                                  ("m113-apc without it (shoes)", m113.without_track_system(), "shoes", M113_RUN),
                                  ("torsion-bar-mbt, documented track system", mbt, "point", MBT_RUN),
                                  ("torsion-bar-mbt without it", mbt.without_track_system(), "point", MBT_RUN)):
        r = case(plant, run["terrain"], tm, a.calls, a.repeats, **{k: v for k, v in run.items() if k != "terrain"})
        report(label, r)
        runs[label] = r["Z"]
    if a.save:
        np.savez(a.save, **{k: v for k, v in runs.items()})
    if a.against:
        base = np.load(a.against)
        for k, z in runs.items():
            b = base[k]
            n = min(len(b), len(z))
            scale = np.max(np.abs(b[:n]), axis=0)
            scale[scale == 0] = 1.0
            print(f"{k}: states against the baseline, worst |diff| / max|state| {np.max(np.abs(z[:n] - b[:n]) / scale):.2e}"
                  f" ({len(z)} / {len(b)} samples)")


if __name__ == "__main__":
    main()
