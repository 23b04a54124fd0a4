"""The measured runs of docs/uq.md: the goal study of issue 28 with a surrogate, and the cost of a sample.

    .venv/bin/python benchmarks/uq.py goal [--out out/bench-uq] [--samples 150] [--order 2] [--workers 2]
    .venv/bin/python benchmarks/uq.py saltelli [--out out/bench-uq-saltelli] [--samples 64] [--pce out/bench-uq] [--prefix] [--chunk 16]
    .venv/bin/python benchmarks/uq.py station [--out out/bench-uq-station] [--samples 10000] [--workers 2]

``goal``: the preset MBT vehicle (representative-mbt-vehicle) with seven uncertain
parameters, each uniform over its tolerance band about the preset's value (the issue gives
bands, not distributions): hull mass +-5 %, charging pressure +-5 %, gas volume +-3 %,
damping +-15 %, track stiffness +-20 % (the last four on every station), the CG +-0.1 m
fore and aft, the driver +-0.2 m fore and aft. Outputs: the 6 W speed on rms-course-2in
and the 2.5 g speed on halfround-8in, by a PCE fitted to real runs (method pce). Prints the
wall time, the number of real runs, the held-out error, the 5-95 % intervals and the
indices with their bootstrap intervals.

``saltelli``: the same parameters and the 6 W speed by Saltelli sampling of the real model (N
base samples, N (7 + 2) samples), the long check of the surrogate's indices: prints both
and whether their intervals overlap. This is the long benchmark: run it as large as the time allows
(it resumes from its journal when run again); ``--prefix`` analyses the largest complete
power-of-two prefix of a study stopped part way (the design of N base samples is the first
N (d + 2) rows of any larger one's).

``station``: a Monte Carlo study of the representative-mbt station (damping and charging
pressure uncertain, the absorbed power at 40 km/h on rms-course-2in) through ``trackride
uq`` on a local Dask cluster, against ``trackride.simulate_many`` of the same cases in this
process; prints both wall times and their ratio, and both CPU times (this process and its ended Dask
workers) and theirs.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import trackride as tr
from trackride.apps.uq import run_uq, uq_study_from_mapping
from trackride.apps.uq.results import _fmt


def _band(key, base, frac=None, abs_=None, **extra):
    lo, hi = (base * (1 - frac), base * (1 + frac)) if frac is not None else (base - abs_, base + abs_)
    return {"key": key, "distribution": "uniform", "low": lo, "high": hi, **extra}


def goal_study(samples, order, workers, method="pce", shock=True):
    v = tr.load_vehicle("representative-mbt-vehicle")
    st = v.stations[0].station
    params = [_band("hull_mass_kg", v.hull_mass_kg, 0.05), _band("charging_pressure_pa", st.charging_pressure_pa, 0.05),
              _band("gas_volume_m3", st.gas_volume_m3, 0.03), _band("damping_ns_per_m", st.damping_ns_per_m, 0.15),
              _band("track_stiffness_n_per_m", st.track_stiffness_n_per_m, 0.20),
              _band("cg_shift_m", 0.0, abs_=0.1), _band("driver_x_m", v.driver_x_m, abs_=0.2)]
    # grids from the preset's metrics (measured): 6 W is reached near 83 km/h on rms-course-2in; on halfround-8in
    # the 30 Hz shock peak stays near 1.2 g from 20 to 100 km/h, so 2.5 g is "not reached" (censored at 80 km/h)
    outputs = [{"kind": "ride-speed-6w", "course": "rms-course-2in", "speeds_kmh": [70.0, 80.0, 90.0, 100.0, 120.0],
                "tol_kmh": 0.2},
               {"kind": "shock-speed", "course": "halfround-8in", "speeds_kmh": [20.0, 50.0, 80.0]}][: 2 if shock else 1]
    return uq_study_from_mapping({"vehicle": "representative-mbt-vehicle", "method": method, "samples": samples,
                                  "order": order, "seed": 28, "bootstrap": 200, "workers": workers,
                                  "parameter": params, "output": outputs}, "goal")


def goal(args):
    study = goal_study(args.samples, args.order, args.workers)
    t0 = time.perf_counter()
    summary = run_uq(study, args.out, n_workers=args.workers, chunk_size=args.chunk)
    wall = time.perf_counter() - t0
    print(f"goal study: {summary['rows']} samples, {summary['runs']} real runs, {summary['failures']['n_failed']} failed,"
          f" wall time {wall:.0f} s ({summary['resumed_samples']} samples resumed from the journal)")
    for name, res in summary["outputs"].items():
        s = res["statistics"]
        print(f"{name} [{res['unit']}]: mean {_fmt(s['mean'])}, 5-95 %: {_fmt(s['q05'])} to {_fmt(s['q95'])}; "
              f"{res.get('censored_samples', 0)} samples censored {res.get('censored', '')}")
        for key in ("censored_note", "indices_note"):
            if key in res:
                print(f"  {res[key]}")
        if "holdout" in res:
            h = res["holdout"]
            print(f"  surrogate: {res['surrogate']['terms']} terms, {res['surrogate']['training_runs']} training samples;"
                  f" held out {h['n']}: RMSE {h['rmse']:.3g} {res['unit']} ({100 * h['rmse_over_sd']:.3g} % of sd), "
                  f"max {h['max_abs_error']:.3g}, Q2 {h['q2']:.3f}")
        for f, v in res.get("indices", {}).items():
            print(f"  {f:28s} S1 {v['S1']:.3f} [{v['S1_low']:.3f}, {v['S1_high']:.3f}]  "
                  f"ST {v['ST']:.3f} [{v['ST_low']:.3f}, {v['ST_high']:.3f}]")


def saltelli(args):
    """The goal study's 6 W speed by Saltelli sampling on the real model, to check the surrogate's indices."""
    study = goal_study(args.samples, args.order, args.workers, method="sobol", shock=False)
    if args.prefix:
        summary, n = _saltelli_prefix(study, Path(args.out), args)
        print(f"Saltelli study (journal of N = {args.samples}, not run): its largest complete prefix N = {n} base "
              f"samples, {summary['rows']} samples, {summary['runs']} real runs")
    else:
        t0 = time.perf_counter()
        summary = run_uq(study, args.out, n_workers=args.workers, chunk_size=args.chunk)
        wall = time.perf_counter() - t0
        print(f"Saltelli study: N = {args.samples} base samples, {summary['rows']} samples, {summary['runs']} real "
              f"runs, wall time {wall:.0f} s")
    pce = json.loads((Path(args.pce) / "results" / "summary.json").read_text()) if args.pce else None
    name = "ride-speed-6w:rms-course-2in"
    res = summary["outputs"][name]
    s = res["statistics"]
    print(f"{name}: mean {_fmt(s['mean'])}, 5-95 %: {_fmt(s['q05'])} to {_fmt(s['q95'])}")
    for f, v in res.get("indices", {}).items():
        line = (f"  {f:28s} Saltelli S1 {v['S1']:.3f} [{v['S1_low']:.3f}, {v['S1_high']:.3f}]  "
                f"ST {v['ST']:.3f} [{v['ST_low']:.3f}, {v['ST_high']:.3f}]")
        if pce:
            p = pce["outputs"][name]["indices"][f]
            overlap = all(max(v[f"{k}_low"], p[f"{k}_low"]) <= min(v[f"{k}_high"], p[f"{k}_high"]) for k in ("S1", "ST"))
            line += f" | PCE S1 {p['S1']:.3f} ST {p['ST']:.3f} {'intervals overlap' if overlap else 'DISAGREE beyond intervals'}"
        print(line)


def _saltelli_prefix(study, out, args):
    """The summary of the largest power-of-two prefix of a (stopped) Saltelli study's journal that is complete.

    SALib's Saltelli design of N base samples is the first N (d + 2) rows of the design of any larger
    power of two (its Sobol' sequence is drawn in order), so a long study stopped part way holds every
    smaller study whole."""
    from trackride.apps.sweep import _read_journal
    from trackride.apps.uq.methods import design
    from trackride.apps.uq.results import analyse
    from trackride.apps.uq.runner import JOURNAL, study_digest

    digest = study_digest(study)
    rows = {r["index"]: r for r in _read_journal(out / JOURNAL).values()
            if r["case_id"].startswith(digest) and r.get("status") != "error"}
    per = len(study["factors"]) + 2
    n = 1 << (study["samples"].bit_length() - 1)
    while n >= 2 and not all(i in rows for i in range(n * per)):
        n //= 2
    if n < 2:
        raise SystemExit(f"{out / JOURNAL}: no complete prefix of two or more base samples yet")
    sub = goal_study(n, args.order, args.workers, method="sobol", shock=False)
    plan = design(sub)
    assert (plan["values"] == design(study)["values"][: n * per]).all()
    return analyse(sub, plan, [rows[i] for i in range(n * per)]), n


def station(args):
    from trackride.apps.uq.methods import design
    from trackride.apps.uq.plant import _case, _terrains, sample_plant
    from trackride.solvers.batch import simulate_many

    st = tr.load_station("representative-mbt")
    study = uq_study_from_mapping({"station": "representative-mbt", "method": "monte-carlo", "samples": args.samples,
                                   "seed": 1, "workers": args.workers,
                                   "parameter": [_band("damping_ns_per_m", st.damping_ns_per_m, 0.15),
                                                 _band("charging_pressure_pa", st.charging_pressure_pa, 0.05)],
                                   "output": [{"kind": "absorbed-power", "course": "rms-course-2in",
                                               "speed_kmh": 40.0}]}, "station")
    load_uq = [os.getloadavg()[0]]
    c0, own0 = _cpu_s(), _cpu_s(own=True)
    t0 = time.perf_counter()
    summary = run_uq(study, args.out, n_workers=args.workers, figures=False, report=False)
    t_uq = time.perf_counter() - t0
    # this process (scheduler, journal, analysis) and its reaped Dask workers; this process alone
    c_uq, own_uq = _cpu_s() - c0, _cpu_s(own=True) - own0
    load_uq.append(os.getloadavg()[0])
    names = [f["name"] for f in study["factors"]]
    cases = []
    for row in design(study)["values"]:
        values = dict(zip(names, row))
        plant = sample_plant(study, values)
        cases.append(_case(plant, _terrains(study, plant, values)["rms-course-2in"], 40.0, dict(study["options"])))
    # simulate_many in its own batches of 256, each result reduced to its absorbed power and dropped (10 000 Results
    # of a 27 s run at 1 kHz would hold ~40 GB; a first attempt holding them all was killed by the OOM killer)
    from trackride.analysis.ride import absorbed_power

    load_many = [os.getloadavg()[0]]
    c0 = _cpu_s()
    t0 = time.perf_counter()
    bad = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in range(0, len(cases), 256):
            for r in simulate_many(cases[i:i + 256]):
                if isinstance(r, Exception):
                    bad += 1
                else:
                    absorbed_power(r["bounce_acceleration_mps2"], study["options"]["sample_hz"])
    t_many = time.perf_counter() - t0
    c_many = _cpu_s() - c0
    load_many.append(os.getloadavg()[0])
    print(f"station study: {summary['rows']} samples ({summary['resumed_samples']} resumed), uq {t_uq:.1f} s on "
          f"{args.workers} Dask workers; simulate_many of the same {len(cases)} cases in one process {t_many:.1f} s "
          f"({bad} failed); ratio uq / simulate_many = {t_uq / t_many:.2f}")
    print(f"CPU time (less sensitive than wall time to other load on a shared machine): uq {c_uq:.1f} s, "
          f"simulate_many {c_many:.1f} s, ratio {c_uq / c_many:.2f}; of uq's, this process {own_uq:.1f} s, the "
          f"workers {c_uq - own_uq:.1f} s ({1e3 * (c_uq - own_uq) / len(cases):.1f} ms a sample against "
          f"{1e3 * c_many / len(cases):.1f} ms a case in simulate_many)")
    print(f"1-minute load average at the start and end: uq {load_uq[0]:.1f}, {load_uq[1]:.1f}; simulate_many "
          f"{load_many[0]:.1f}, {load_many[1]:.1f} (on {os.cpu_count()} CPUs)")


def _cpu_s(own=False):
    """CPU seconds [s] of this process and of its children that have ended (the local Dask workers and their
    nannies, once the study's cluster has closed); ``own``: of this process only."""
    import resource

    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + (0.0 if own else kids.ru_utime + kids.ru_stime)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("part", choices=("goal", "saltelli", "station"))
    ap.add_argument("--pce", default=None, help="saltelli: the goal study's output folder, to compare its indices")
    ap.add_argument("--out", default=None)
    ap.add_argument("--samples", type=int, default=None)
    ap.add_argument("--order", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=None, help="samples per Dask task (default the sweep's: about four "
                    "tasks per worker, at most 100); a stopped study keeps every finished task's samples")
    ap.add_argument("--prefix", action="store_true", help="saltelli: analyse the largest complete power-of-two "
                    "prefix of the study's journal in --out (a long study stopped part way), without running")
    args = ap.parse_args()
    if args.part == "goal":
        args.out, args.samples = args.out or "out/bench-uq", args.samples or 150
        goal(args)
    elif args.part == "saltelli":
        args.out, args.samples = args.out or "out/bench-uq-saltelli", args.samples or 64
        saltelli(args)
    else:
        args.out, args.samples = args.out or "out/bench-uq-station", args.samples or 10000
        station(args)


if __name__ == "__main__":
    main()
