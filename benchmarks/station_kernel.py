"""The station kernel alone, as benchmarks/run.py's part 1 times it, at a fixed rtol: to compare builds.

    python benchmarks/station_kernel.py [--rtol 1e-7] [--events] [--repeats 41]

Prints the medians and minima of the wall, process-CPU and thread-CPU times of ``solvers.fast.integrate_model``
on the station case of ``benchmarks/run.py`` (representative-mbt, state-space model, rms-course-2in from 100 m,
20 km/h, 20 s, 1 kHz samples), its work counts and the right-hand side alone at the run's own states. Process
and thread CPU time agreeing says no other thread of the process (Numba's or BLAS's) is counted. Run it with
``PYTHONPATH=<a checkout>/src`` to time another commit (its ``integrate_model`` without ``events`` too); on a
shared machine compare builds in interleaved runs, since the same build's CPU time moves with the others' load.
"""

from __future__ import annotations

import argparse
import inspect
import os
import statistics
import time

import numpy as np

import trackride as tr
from trackride.models import build_model
from trackride.solvers.fast import integrate_model
from trackride.solvers.inputs import ground_inputs

from run import CLOCK, _rhs_ns


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rtol", type=float, default=1e-7)
    ap.add_argument("--events", action="store_true", help="events on (where this build has them)")
    ap.add_argument("--repeats", type=int, default=41)
    args = ap.parse_args()
    st = tr.load_station("representative-mbt")
    T, W = ground_inputs([tr.load_terrain("rms-course-2in")], [0.0], 20.0 / 3.6, 20.0, 100.0)
    t_s = np.arange(20001) / 1000.0
    model = build_model("state-space", st)
    U = np.zeros((T.size, 2))
    kw = {"events": args.events} if "events" in inspect.signature(integrate_model).parameters else {}
    out = integrate_model(model, T, W, U, model.initial_state(), t_s, args.rtol, **kw)  # compiles or loads
    clocks = {"wall": time.perf_counter, "process CPU": time.process_time, "thread CPU": time.thread_time}
    times = {k: [] for k in clocks}
    for _ in range(args.repeats):
        start = {k: c() for k, c in clocks.items()}
        out = integrate_model(model, T, W, U, model.initial_state(), t_s, args.rtol, **kw)
        for k, c in clocks.items():
            times[k].append(c() - start[k])
    CLOCK[0] = time.thread_time
    ns = _rhs_ns(model, out[0], np.interp(t_s, T, W[:, 0])[:, None], np.zeros(2))
    counts = out[4]
    work = (f"{counts.rhs_evaluations} rhs evaluations, {counts.steps} steps, {counts.rejected_steps} rejected"
            if hasattr(counts, "steps") else f"{counts} rhs evaluations")
    print(f"{tr.__file__}: rtol {args.rtol:g}, events {'on' if kw.get('events') else 'off'}; "
          + "; ".join(f"{k} {1e3 * statistics.median(v):.2f} ms (min {1e3 * min(v):.2f})" for k, v in times.items())
          + f"; rhs alone {ns:.0f} ns; {work}; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
