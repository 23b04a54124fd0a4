"""Where the M113's run time goes on the Chrono comparison's cases (issue 25's speed goals), measured, not asserted.

For each case (default: ``rms2in_20kmh`` and ``rms1in_15kmh`` of validation/chrono/runs) and each track-system row
of ``validation/chrono/compare.py`` (its own run span, options and ground filter), warm, in one process:

* ``simulate()`` whole, as compare.py times it, and its parts: ``prepare`` (the model, its statics, the ground
  inputs), the compiled integration, and the Result (outputs, belts' signals, summary);
* the integration's counts: accepted and rejected steps, steps retaken to end on a kink, located events by kind,
  right-hand side evaluations and where they go (six per step tried, the first stage anew at each knot where the
  ground's rate jumps, one per sample for the accelerations);
* the right-hand side's cost per call at the run's states, with the belts and with them folded away (the contacts
  kept), and the belts' switching functions' (``belt_slack_margins``, evaluated once per accepted step);
* what limits the step: the knots' spacing, the steps at looser tolerances and without events, and the explicit
  method's stability limit from the eigenvalues of the right-hand side's Jacobian at static (the stiff lossy
  contact's spring and damper under each wheel).

    PYTHONPATH=src python benchmarks/m113_profile.py [--runs rms2in_20kmh rms1in_15kmh] [--repeats 5]

Times are the best of ``--repeats`` (wall and CPU seconds of this process); each line prints the 1-minute load.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "validation" / "chrono"))
sys.path.insert(0, str(REPO / "benchmarks"))

import compare  # noqa: E402  (validation/chrono/compare.py: the comparison's own run spans and options)
from belt_rhs import _ns  # noqa: E402  (the best of several timings of a compiled loop)

import trackride as tr  # noqa: E402
from trackride.physics import assembly as asm  # noqa: E402
from trackride.physics import switches as sw  # noqa: E402
from trackride.solvers.fast import integrate_model  # noqa: E402
from trackride.solvers.simulate import FAST_RTOL, prepare, run_result, run_setup  # noqa: E402

#: DOPRI5's stability polynomial R(z) = sum_{k<=5} z^k / k! + z^6 / 600 (Hairer, Norsett and Wanner, Solving ODEs I,
#: Sect. II.4: the 7-stage FSAL method's 6th-order term)
_R = np.array([1.0, 1.0, 1 / 2, 1 / 6, 1 / 24, 1 / 120, 1 / 600])


def _best(fn, repeats):
    """(best wall [s], best CPU [s], the last result) over ``repeats`` calls."""
    wall, cpu, out = np.inf, np.inf, None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall, cpu = min(wall, time.perf_counter() - w0), min(cpu, time.process_time() - c0)
    return wall, cpu, out


@numba.njit(cache=False)
def _rhs_loop(Zs, Ws, u, H, S, work, out, n):
    acc = 0.0
    m = Zs.shape[0]
    for k in range(n):
        asm.rhs(Zs[k % m], Ws[k % m], u, H, S, work, out)
        acc += out[0]
    return acc


@numba.njit(cache=False)
def _slack_loop(Zs, H, S, g, n):
    acc = 0.0
    m = Zs.shape[0]
    for k in range(n):
        asm.belt_slack_margins(Zs[k % m], H, S, g)
        acc += g[0]
    return acc


def stability_step(mdl, z, w):
    """The largest step [s] at which every eigenvalue of the right-hand side's Jacobian at (z, w) lies in DOPRI5's
    stability region, and the eigenvalue that sets it (central differences of the compiled right-hand side)."""
    n = z.size
    u = np.zeros(2 * mdl.n_stations)
    J = np.empty((n, n))
    for j in range(n):
        h = 1e-6 * mdl.state_scale[j % mdl.state_scale.size] if j < mdl.state_scale.size else 1e-7
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        J[:, j] = (mdl.evaluate(zp, w, u)[0] - mdl.evaluate(zm, w, u)[0]) / (2 * h)
    lam = np.linalg.eigvals(J)
    hs = np.logspace(-5, -1, 4000)
    ok = [np.all(np.abs(np.polyval(_R[::-1], h * lam)) <= 1.0 + 1e-12) for h in hs]
    limit = hs[np.argmin(ok)] if not all(ok) else np.inf
    worst = lam[np.argmax(np.abs(lam))]
    return limit, worst, lam


def profile(name, track_model, repeats, calls):
    meta = json.loads((compare.RUNS / f"{name}.json").read_text())
    span = compare.run_span(meta)
    o = meta["options"]
    plant, ground = compare.plant_for(track_model)
    opts = {**compare.TRACKRIDE_OPTIONS, **compare.ROW_OPTIONS.get(track_model, {})}
    args = dict(terrain_right=str(compare.REPO / o["right"]), speed_kmh=float(o["speed_kmh"]),
                duration_s=span.duration_s, start_m=span.start_m, model="exact", track_model=ground,
                sample_hz=float(o["log_hz"]), **opts)
    left = str(compare.REPO / o["left"])

    def whole():
        return tr.simulate(plant, left, **args)

    r = whole()  # warm: the compiled cache loaded, the terrain files read once
    w_all, c_all, r = _best(whole, repeats)
    w_prep, c_prep, job = _best(lambda: prepare(plant, left, **args), repeats)
    mdl, T, W, z0 = job[:4]
    sample_hz, rtol, inputs = job[4], job[7], job[10]
    U, t, inputs = run_setup(mdl, T, z0, sample_hz, "fast", "DOP853", rtol, inputs, False)
    w_int, c_int, integrated = _best(lambda: integrate_model(mdl, T, W, U, z0, t, rtol, event_log=200_000), repeats)
    w_res, c_res, _ = _best(lambda: run_result(mdl, t, T, W, U, inputs, integrated), repeats)
    Z, D, filled, err, c = integrated
    assert err is None and filled == t.size, err
    load = os.getloadavg()[0]
    print(f"\n== {name}, {track_model}: {span.duration_s:.2f} s simulated, {T.size - 1} knot intervals "
          f"({1e3 * np.median(np.diff(T)):.2f} ms median), {t.size} samples, rtol {rtol:g}  [load {load:.1f}]")
    chrono_per_s = None
    timing = meta.get("timing", {})
    if "wall_total_s" in timing:
        chrono_per_s = float(timing["wall_total_s"]) / float(timing["simulated_s"])
    ratio = "" if chrono_per_s is None else (f"; against Chrono's {chrono_per_s:.1f} s per simulated second: "
                                             f"{chrono_per_s / (w_all / span.duration_s):.0f}x wall, "
                                             f"{chrono_per_s / (c_all / span.duration_s):.0f}x CPU; 1000x needs "
                                             f"{1e3 * chrono_per_s * span.duration_s / 1000:.0f} ms")
    print(f"simulate() {1e3 * w_all:.0f} ms wall / {1e3 * c_all:.0f} ms CPU{ratio}")
    print(f"  prepare {1e3 * w_prep:.0f} / {1e3 * c_prep:.0f} ms; integration {1e3 * w_int:.0f} / {1e3 * c_int:.0f} ms; "
          f"Result (outputs, summary) {1e3 * w_res:.0f} / {1e3 * c_res:.0f} ms")
    kinds = {}
    for _, k in c.events[:, :]:
        k = int(k)
        key = "belt slack" if k >= sw.N_SWITCH * mdl.n_stations else sw.SWITCH_NAMES[k % sw.N_SWITCH]
        kinds[key] = kinds.get(key, 0) + 1
    tried = c.steps + c.rejected_steps + c.event_cuts
    knots_anew = T.size - 1 if mdl.input_rates else 0
    print(f"  steps {c.steps} accepted, {c.rejected_steps} rejected, {c.event_cuts} retaken to end on a kink, "
          f"{c.grazes} grazes; {c.steps / (T.size - 1):.2f} accepted a knot interval; mean accepted step "
          f"{1e3 * span.duration_s / c.steps:.3f} ms")
    print(f"  events located {c.events_located}: " + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())))
    print(f"  rhs evaluations {c.rhs_evaluations}: up to 6 x {tried} steps tried = {6 * tried} (fewer where a trial "
          f"stage left the domain), the first stage anew at {knots_anew} knots (the ground's rates jump), the rest "
          f"{c.rhs_evaluations - 1 - 6 * tried - knots_anew} the accelerations at the {t.size} samples (those on a "
          "knot take its first stage)")
    # the right-hand side's own cost at the run's states
    Zs = np.ascontiguousarray(Z[:: max(1, Z.shape[0] // 400)])
    from trackride.solvers.simulate import sample_input_rates, sample_inputs

    ts = t[:: max(1, Z.shape[0] // 400)][: Zs.shape[0]]
    Ws = sample_inputs(T, W, ts)
    if mdl.input_rates:
        Ws = np.hstack([Ws, sample_input_rates(T, W, ts)])
    Ws = np.ascontiguousarray(Ws)
    u = np.zeros(2 * mdl.n_stations)
    work, out = np.zeros(asm.work_size(mdl.n_stations)), np.empty(mdl.n_states)
    rhs_ns = _ns(lambda n: _rhs_loop(Zs, Ws, u, mdl.H, mdl.S, work, out, n), calls, repeats)
    H0 = mdl.H.copy()
    H0[asm.H_NBELT] = 0.0
    bare_ns = _ns(lambda n: _rhs_loop(Zs, Ws, u, H0, mdl.S, work, out, n), calls, repeats)
    nb = int(mdl.H[asm.H_NBELT])
    g = np.empty(max(nb, 1))
    slack_ns = _ns(lambda n: _slack_loop(Zs, mdl.H, mdl.S, g, n), calls // 4, repeats) if nb else float("nan")
    own = c.rhs_evaluations * rhs_ns * 1e-9
    print(f"  rhs {rhs_ns:.0f} ns a call with the belts, {bare_ns:.0f} without them (contacts kept): the belts "
          f"{(rhs_ns - bare_ns) / rhs_ns:.0%}; the evaluations alone {1e3 * own:.0f} ms ({own / c_int:.0%} of the "
          f"integration's CPU); belt_slack_margins {slack_ns:.0f} ns a call x {c.steps} accepted steps = "
          f"{1e-6 * slack_ns * c.steps:.0f} ms  [load {os.getloadavg()[0]:.1f}]")
    return dict(mdl=mdl, T=T, W=W, U=U, z0=z0, t=t, rtol=rtol, counts=c)


def step_limits(p):
    """The step's limit: steps at looser tolerances, without events, and the stability step at static."""
    mdl, T, W, U, z0, t, rtol = (p[k] for k in ("mdl", "T", "W", "U", "z0", "t", "rtol"))
    line = []
    for rt in (rtol, 10 * rtol, 100 * rtol):
        c = integrate_model(mdl, T, W, U, z0, t, rt)[4]
        line.append(f"rtol {rt:g}: {c.steps} steps, {c.rejected_steps} rejected")
    c = integrate_model(mdl, T, W, U, z0, t, rtol, events=False)[4]
    line.append(f"events off: {c.steps} steps, {c.rejected_steps} rejected")
    w0 = np.zeros(mdl.n_stations)
    h_stab, worst, lam = stability_step(mdl, mdl.initial_state(), w0)
    fast = lam[np.argsort(-np.abs(lam))[:3]]
    print("  " + "; ".join(line))
    print(f"  DOPRI5's stability limit at static: h <= {1e3 * h_stab:.2f} ms (fastest eigenvalues "
          + ", ".join(f"{x.real:.0f}{x.imag:+.0f}j" for x in fast) + f" 1/s; |lambda| {abs(worst):.0f} 1/s = "
          f"{abs(worst) / (2 * np.pi):.1f} Hz); knot spacing {1e3 * np.median(np.diff(T)):.2f} ms")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", nargs="+", default=["rms2in_20kmh", "rms1in_15kmh"])
    ap.add_argument("--rows", nargs="+", default=["track-system", "track-system, as built"])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--calls", type=int, default=40_000)
    ap.add_argument("--no-limits", action="store_true", help="skip the step-limit runs")
    a = ap.parse_args(argv)
    print(f"trackride {tr.__version__} from {Path(tr.__file__).parent}; {os.cpu_count()} cores")
    for name in a.runs:
        for row in a.rows:
            p = profile(name, row, a.repeats, a.calls)
            if not a.no_limits:
                step_limits(p)


if __name__ == "__main__":
    main()
