"""Convergence and mirror image of runs with wheels lifting off (issue 24): the tables, before and after events.

    python benchmarks/convergence.py [--cases 12] [--duration-s 8] [--rtols 1e-6,3e-7,1e-7] [--seed 24]

Draws left-right symmetric vehicles of both families (``tests/symmetric_vehicles.py``: light damping on some
axles, so their wheels lift off and reach their stops) over two different rough courses, with the physical
options (unilateral track, gravity, the mechanism's lever, stops). For each case:

* the converged answer: the SciPy engine (DOP853, events on) at rtol 1e-11;
* the compiled engine at each ``--rtols``, with event location on and off: the relative error of the CG,
  driver and pitch RMS and peak against the converged answer;
* the mirror image: the same run over the swapped tracks, the relative change of bounce and pitch RMS and
  peak, and of the roll's RMS and peak (its sign turned).

Prints per case and the worst over the cases, and the work (rhs evaluations) of each setting relative to the
compiled default with events off (today's default before events).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import symmetric_vehicles as sv  # noqa: E402

import trackride as tr  # noqa: E402
from trackride.params.vehicle import vehicle_from_mapping  # noqa: E402

KEYS = {"CG rms": "rms_acceleration_mps2", "CG peak": "peak_acceleration_mps2",
        "drv rms": "driver_rms_acceleration_mps2", "drv peak": "driver_peak_acceleration_mps2",
        "pitch rms": "rms_pitch_acceleration_radps2"}
MIRROR = {"bounce rms": "rms_acceleration_mps2", "bounce peak": "peak_acceleration_mps2",
          "pitch rms": "rms_pitch_acceleration_radps2", "pitch peak": "peak_pitch_rad",
          "roll rms": "rms_roll_acceleration_radps2", "roll peak": "peak_roll_rad"}
PHYSICAL = dict(model="exact", contact="unilateral", gravity=True, lever="mechanism")


def draw_case(rng, k):
    family = sv.FAMILIES[k % 2]
    n_axles = int(rng.integers(4, 8))
    table = sv.vehicle_table(family, sv.rng_axles(rng, n_axles), float(rng.uniform(0.7, 0.95)),
                             float(rng.uniform(-0.08, 0.08)), float(rng.uniform(3000.0, 4200.0)), name=f"case{k}")
    courses = ["rms-course-1in", "rms-course-2in", "rms-course-4in"]
    i, j = rng.choice(3, size=2, replace=False)
    left = sv.course(courses[i], float(rng.uniform(0.7, 1.5)))
    right = sv.course(courses[j], float(rng.uniform(0.7, 1.5)))
    return dict(family=family, table=table, left=left, right=right, speed_kmh=float(rng.uniform(6.0, 25.0)),
                stops=bool(rng.random() < 0.75), start_m=float(rng.uniform(105.0, 300.0)))


def run(case, vehicle, duration, swap=False, events=True, **kw):
    import trackride.solvers.fast as fast
    import trackride.solvers.scipy_engine as se

    l, r = (case["right"], case["left"]) if swap else (case["left"], case["right"])
    saved = fast.integrate_model, se.integrate_scipy
    if not events:  # the integrators as they were before event location
        fast.integrate_model = lambda *a, **k: saved[0](*a, **{**k, "events": False})
        se.integrate_scipy = lambda *a, **k: saved[1](*a, **{**k, "events": False})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = tr.simulate(vehicle, l, terrain_right=r, speed_kmh=case["speed_kmh"], duration_s=duration,
                              start_m=case["start_m"], stops=case["stops"], **PHYSICAL, **kw)
    finally:
        fast.integrate_model, se.integrate_scipy = saved
    return res.summary


def rel(a, b):
    return 100.0 * (a / b - 1.0) if b else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=12)
    ap.add_argument("--duration-s", type=float, default=8.0)
    ap.add_argument("--rtols", default="1e-6")
    ap.add_argument("--seed", type=int, default=24)
    args = ap.parse_args()
    rtols = [float(x) for x in args.rtols.split(",")]
    rng = np.random.default_rng(args.seed)
    worst = {}
    work = {}
    for k in range(args.cases):
        case = draw_case(rng, k)
        try:
            vehicle = vehicle_from_mapping(case["table"], f"case {k}")
        except tr.TrackrideError as exc:
            print(f"case {k}: no rest ({exc})")
            continue
        t0 = time.perf_counter()
        ref = run(case, vehicle, args.duration_s, engine="scipy", rtol=1e-11)
        lift = ref["liftoff_s"]
        print(f"case {k} {case['family']:<11} {vehicle.n_stations:>2} stations {case['speed_kmh']:5.1f} km/h "
              f"{case['left'].name} | {case['right'].name} stops={case['stops']}: lift-off {lift:.2f} s, "
              f"stops {ref['stop_contact_s']:.2f} s, {ref['events_located']} events (ref {time.perf_counter() - t0:.0f} s)")
        base = run(case, vehicle, args.duration_s, events=False)["rhs_evaluations"]
        for rtol in rtols:
            for events in (False, True):
                s = run(case, vehicle, args.duration_s, events=events, rtol=rtol)
                m = run(case, vehicle, args.duration_s, events=events, rtol=rtol, swap=True)
                errs = {name: rel(s[key], ref[key]) for name, key in KEYS.items()}
                mirr = {name: rel(m[key], s[key]) for name, key in MIRROR.items()}
                label = f"rtol {rtol:g} events {'on ' if events else 'off'}"
                work.setdefault(label, []).append(s["rhs_evaluations"] / base)
                w = worst.setdefault(label, {})
                for name, v in {**errs, **{"mirror " + n: v for n, v in mirr.items()}}.items():
                    w[name] = max(w.get(name, 0.0), abs(v))
                print(f"   {label}: " + " ".join(f"{n} {v:+.2f}" for n, v in errs.items())
                      + " | mirror " + " ".join(f"{n} {v:+.3f}" for n, v in mirr.items())
                      + f" | work x{s['rhs_evaluations'] / base:.2f}, {s['events_located']} events", flush=True)
    print("\nworst over the cases [%] (errors against SciPy rtol 1e-11; mirror: swapped tracks against the run)")
    for label, w in worst.items():
        print(f"{label}: " + " ".join(f"{n} {v:.2f}" for n, v in w.items())
              + f" | work x{np.median(work[label]):.2f} median, x{np.max(work[label]):.2f} max")


if __name__ == "__main__":
    main()
