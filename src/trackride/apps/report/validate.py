"""Three-way validation: state-space, exact and multibody models side by side, and the error budget.

For every case the three models run on the same input; the table gives peak and RMS
acceleration and RMS bounce per model, and for each model pair the normalised RMS
difference of the acceleration histories and their correlation. The best state-space
option (Eq. 20 with the mechanism's lever f1 and the gravity terms restored, still the
paper's form) runs beside them.

The error budget (on the reproduction runs) explains the state-space vs multibody
difference by switching one simplification at a time, from the paper's model to the
mechanism:

    state-space (paper)                          series truncation
    -> exact (paper form)                        constant lever L_o instead of dx/dphi
    -> exact, lever f1                           dropped gravity terms
    -> exact, lever f1, gravity                  lumped masses (rod and piston -> 0)
    -> multibody, rod/piston masses ~0           integrator (generalized-alpha step)
    -> multibody, step / 2                       ... back to the default step
    -> multibody (default)

Each row is the change between two runs, so the rows add up exactly to the total. Every
model of the chain lumps the wheel mass at the wheel centre, as the paper does; one more
row, outside the chain, measures what that costs: the multibody model with a third of m_l
in a uniform arm from the pivot to the wheel.

The vehicle's validation (:func:`validate_vehicle`) has its own budget
(:func:`vehicle_budget`): the same lumped chain, the multibody vehicle with the notes'
geometry (the default), then the physical geometry's extra physics (the static attitude
turning the arms, the wheels' inertia below the CG, the hull's rotation turning the loaded
wheels, the arms' swing) switched on one item at a time (docs/vehicle.md, "Error budget of
the multibody vehicle").
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from ...analysis import metrics
from ...io import atomic_write_text
from ...models.multibody import DEFAULT_STEP_S
from ...solvers.simulate import simulate
from ...params.station import load_station
from ...terrain.profile import half_sine_bump, load_terrain
from . import figures
from .reproduce import CASES, DEFAULT_START_M, DEFAULT_TERRAIN, write_csv

__all__ = ["Case", "default_cases", "validate", "validate_vehicle", "vehicle_budget", "budget_text", "BEST_STATE_SPACE"]

#: Share of the unsprung mass put in a uniform arm to measure what the paper's lumping costs.
ARM_MASS_FRACTION = 1.0 / 3.0
#: The state-space options that bring Eq. (20) to the mechanism without leaving its form.
BEST_STATE_SPACE = {"lever": "mechanism", "gravity": True}


@dataclass(frozen=True)
class Case:
    """One validation input: terrain (name, path or Profile; a vehicle's left track), speed [km/h], duration [s],
    start [m] (of the station, or the vehicle's CG), and for a vehicle the right track (default: the left one)."""

    label: str
    terrain: object
    speed_kmh: float
    duration_s: float
    start_m: float = 0.0
    budget: bool = False
    terrain_right: object = None


def default_cases():
    """Reproduction runs, a half-sine bump and the measured courses at two speeds each."""
    cases = [Case(f"repro-{v:g}kmh", DEFAULT_TERRAIN, v, d, DEFAULT_START_M, budget=True) for v, d in CASES]
    cases.append(Case("bump-0.1m-20kmh", half_sine_bump(0.10, 1.0, at_m=5.0, length_m=60.0), 20.0, 4.0))
    for name, speeds in (("rms-course-1in", (20.0, 30.0)), ("rms-course-2in", (10.0, 20.0)), ("rms-course-4in", (5.0, 10.0))):
        for v in speeds:
            cases.append(Case(f"{name}-{v:g}kmh", name, v, 10.0, 100.0))
    for v in (10.0, 20.0):
        cases.append(Case(f"halfround-8in-{v:g}kmh", "halfround-8in", v, 4.0, 45.0))
    return cases


def _run(st, case, model, **options):
    # every run states its numerical error: rerun at a 100 times tighter tolerance (multibody: half the step)
    return simulate(st, load_terrain(case.terrain), speed_kmh=case.speed_kmh, duration_s=case.duration_s,
                    start_m=case.start_m, model=model, check_convergence=True, **options)


def _numerical(summary, keys):
    """The runs' numerical change of ``keys`` [%] (check_convergence), and the largest of any figure [%]."""
    change = summary.get("numerical_change", {})
    return {f"numerical_change_{k}_pct": 100 * change.get(k, float("nan")) for k in keys} | {
        "numerical_change_max_pct": 100 * summary.get("numerical_change_max", float("nan"))}


def _pct(value):
    """A numerical change [%] for the tables: two significant digits, signed."""
    return "n/a" if value != value else f"{value:+.2g}"


def _pair(a, b):
    return metrics.compare(a["bounce_acceleration_mps2"], b["bounce_acceleration_mps2"])


def validate(out_dir, *, station="representative-mbt", cases=None):
    """Run the validation; write ``validation.md``, ``models.csv``, ``pairs.csv``, ``budget.csv`` and figures."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    st = load_station(station)
    cases = list(cases or default_cases())
    model_rows, pair_rows, budget_rows, as_built_rows = [], [], [], []
    shown_runs = {}
    t_start = time.perf_counter()
    for case in cases:
        runs = {
            "state-space": _run(st, case, "state-space"),
            "exact": _run(st, case, "exact"),
            "multibody": _run(st, case, "multibody"),
            "state-space best": _run(st, case, "state-space", **BEST_STATE_SPACE),
        }
        for name, r in runs.items():
            s = r.summary
            model_rows.append({
                "case": case.label, "model": name, "peak_acceleration_mps2": s["peak_acceleration_mps2"],
                "rms_acceleration_mps2": s["rms_acceleration_mps2"], "rms_bounce_m": s["rms_bounce_m"],
                "max_abs_arm_angle_deg": s["max_abs_arm_angle_deg"], "bump_stop_count": s["bump_stop_count"],
                "rebound_stop_count": s["rebound_stop_count"], "tensile_track_time_fraction": s["tensile_track_time_fraction"],
                **_numerical(s, ("rms_acceleration_mps2", "peak_acceleration_mps2")),
            })
        for a, b in (("state-space", "multibody"), ("exact", "multibody"), ("state-space", "exact"), ("state-space best", "multibody")):
            pair_rows.append({"case": case.label, "pair": f"{a} vs {b}", **_pair(runs[a], runs[b])})
        shown = shown_runs[case.label] = {k: runs[k] for k in ("state-space", "exact", "multibody")}
        figures.save(figures.spectrum(shown, f"{case.label}: spectrum of bounce acceleration"), out / f"spectrum_{case.label}.png")
        figures.save(figures.overlay(shown, "bounce_acceleration_mps2", 1.0, "bounce acceleration X'' [m/s^2]",
                                     f"{case.label}: bounce acceleration"), out / f"acceleration_{case.label}.png")
        if case.budget:
            budget_rows += _budget(st, case, runs)
    figures.save(figures.track_inputs(load_terrain("halfround-8in"), st, 49.0, 51.5,
                                      "Track models over the 8 in half-round"), out / "track_inputs_halfround-8in.png")
    figures.save(figures.track_inputs(load_terrain(DEFAULT_TERRAIN), st, DEFAULT_START_M, DEFAULT_START_M + 8.0,
                                      f"Track models over {DEFAULT_TERRAIN}"), out / "track_inputs_course.png")
    elapsed = time.perf_counter() - t_start
    write_csv(out / "models.csv", model_rows)
    write_csv(out / "pairs.csv", pair_rows)
    if budget_rows:
        write_csv(out / "budget.csv", budget_rows)
    text = _write_report(out, st, cases, model_rows, pair_rows, budget_rows, elapsed)
    _write_html(out, text, "trackride validation: state-space, exact and multibody models",
                {"station": f"{st.name} ({st.source})", "cases": [c.label for c in cases],
                 "multibody step_s": DEFAULT_STEP_S, "command": "trackride validate"},
                shown_runs, "bounce_acceleration_mps2", "bounce acceleration X'' [m/s²]", spectra=True)
    return {"models": model_rows, "pairs": pair_rows, "budget": budget_rows}


def _write_html(out, text, title, inputs, shown_runs, signal, y_label, spectra=False):
    """report.html beside the Markdown: its tables and figures, and each case's runs as interactive figures."""
    from . import html

    interactive = []
    for label, shown in shown_runs.items():
        interactive.append((f"{label}: {y_label}", html.time_series({m: (r.time_s, r[signal]) for m, r in shown.items()},
                                                                    label, y_label)))
        if spectra:
            interactive.append((f"{label}: spectrum", html.spectra({m: r.spectrum(signal) for m, r in shown.items()},
                                                                   label, "amplitude [m/s²]")))
    html.write_html_report(out, text, title=title, inputs=inputs, interactive=interactive)


def _budget(st, case, runs):
    chain = [
        ("state-space (paper)", runs["state-space"], None),
        ("exact (paper form)", runs["exact"], "series truncation of Eqs. (11), (13)-(14)"),
        ("exact, lever f1", _run(st, case, "exact", lever="mechanism"), "constant lever L_o instead of dx/dphi = f1"),
        ("exact, lever f1, gravity", _run(st, case, "exact", lever="mechanism", gravity=True), "dropped gravity terms"),
        ("multibody, rod/piston mass 1e-7 kg, step / 2", _run(st, case, "multibody", link_mass_kg=1e-7, step_s=DEFAULT_STEP_S / 2),
         "lumped-mass model vs mechanism with massless links (formulation; should be ~0)"),
        ("multibody, step / 2", _run(st, case, "multibody", step_s=DEFAULT_STEP_S / 2), "rod and piston masses (default)"),
        ("multibody (default)", runs["multibody"], f"integrator: generalized-alpha step {DEFAULT_STEP_S:g} s vs half of it"),
    ]
    ref = runs["multibody"]
    rows = []
    for (name_a, a, _), (name_b, b, why) in zip(chain, chain[1:]):
        d = _pair(a, ref)
        e = _pair(b, ref)
        rows.append({
            "case": case.label, "step": why, "from": name_a, "to": name_b,
            "rms_change_pct_of_multibody": d["rms_difference_pct"] - e["rms_difference_pct"],
            "peak_change_pct_of_multibody": d["peak_difference_pct"] - e["peak_difference_pct"],
            "nrms_difference_between_runs": metrics.rms_difference(a["bounce_acceleration_mps2"], b["bounce_acceleration_mps2"]),
        })
    total = _pair(runs["state-space"], ref)
    rows.append({"case": case.label, "step": "total: state-space (paper) vs multibody", "from": "state-space (paper)",
                 "to": "multibody (default)", "rms_change_pct_of_multibody": total["rms_difference_pct"],
                 "peak_change_pct_of_multibody": total["peak_difference_pct"], "nrms_difference_between_runs": total["nrms_difference"]})
    # not in the chain (every model above lumps the wheel mass as the paper does): what lumping costs
    arm = _run(st, case, "multibody", arm_mass_fraction=ARM_MASS_FRACTION)
    d = _pair(arm, ref)
    rows.append({"case": case.label, "step": f"outside the chain: the paper's lumping, vs {ARM_MASS_FRACTION:.2f} of m_l in a uniform arm (multibody)",
                 "from": "multibody (default)", "to": "multibody, distributed arm",
                 "rms_change_pct_of_multibody": d["rms_difference_pct"], "peak_change_pct_of_multibody": d["peak_difference_pct"],
                 "nrms_difference_between_runs": d["nrms_difference"]})
    return rows


def _write_report(out, st, cases, model_rows, pair_rows, budget_rows, elapsed):
    lines = [
        "# trackride validation: state-space, exact and multibody models",
        "",
        f"Station `{st.name}` ({st.source}). Multibody: Exudyn, generalized-alpha, step {DEFAULT_STEP_S:g} s.",
        "`state-space best` is Eq. (20) with the mechanism's lever f1 and the gravity terms restored "
        "(`lever='mechanism', gravity=True`).",
        "The numerical change is each run's own error: the relative change of its figure when rerun at a 100 times "
        "tighter tolerance (the multibody model at half its step).",
        "",
        "## Peak and RMS acceleration, RMS bounce",
        "",
        "| case | model | peak X'' [m/s^2] | RMS X'' [m/s^2] | RMS X [mm] | max abs phi_l [deg] | stops (bump/rebound) | tensile track [%] | numerical change RMS / peak [%] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in model_rows:
        lines.append(
            f"| {r['case']} | {r['model']} | {r['peak_acceleration_mps2']:.3f} | {r['rms_acceleration_mps2']:.4f} | "
            f"{r['rms_bounce_m'] * 1e3:.2f} | {r['max_abs_arm_angle_deg']:.1f} | {r['bump_stop_count']}/{r['rebound_stop_count']} | "
            f"{100 * r['tensile_track_time_fraction']:.2f} | {_pct(r['numerical_change_rms_acceleration_mps2_pct'])} / "
            f"{_pct(r['numerical_change_peak_acceleration_mps2_pct'])} |"
        )
    lines += [
        "",
        "## Model pairs: acceleration time histories",
        "",
        "| case | pair | normalised RMS difference | correlation | peak diff [%] | RMS diff [%] |",
        "|---|---|---|---|---|---|",
    ]
    for r in pair_rows:
        lines.append(
            f"| {r['case']} | {r['pair']} | {r['nrms_difference']:.2e} | {r['correlation']:.6f} | "
            f"{r['peak_difference_pct']:+.3f} | {r['rms_difference_pct']:+.3f} |"
        )
    if budget_rows:
        lines += [
            "",
            "## Error budget: state-space (paper form) vs multibody, one simplification at a time",
            "",
            "Each row switches one simplification off; its change of RMS and peak acceleration is given in % of the "
            "multibody value, and the rows add up to the total. The last row is outside the chain.",
            "",
            "| case | simplification removed | RMS change [%] | peak change [%] | normalised RMS difference between the two runs |",
            "|---|---|---|---|---|",
        ]
        for r in budget_rows:
            lines.append(
                f"| {r['case']} | {r['step']} | {r['rms_change_pct_of_multibody']:+.3f} | {r['peak_change_pct_of_multibody']:+.3f} | "
                f"{r['nrms_difference_between_runs']:.2e} |"
            )
    lines += ["", f"Wall time {elapsed:.0f} s.", "", "## Figures", ""]
    for p in sorted(out.glob("*.png")):
        lines.append(f"![{p.stem}]({p.name})")
    atomic_write_text(out / "validation.md", "\n".join(lines) + "\n")
    atomic_write_text(out / "validation.json", json.dumps({"models": model_rows, "pairs": pair_rows,
                                                           "budget": budget_rows}, indent=2) + "\n")
    return "\n".join(lines) + "\n"


# ---- the vehicle ------------------------------------------------------------------------------

#: The accelerations a vehicle's validation compares: hull CG bounce, the driver's seat and pitch.
VEHICLE_SIGNALS = ("bounce_acceleration_mps2", "driver_acceleration_mps2", "pitch_acceleration_radps2",
                   "roll_acceleration_radps2")


def default_vehicle_cases():
    """The 2-in course at 20 and 30 km/h, and a two-track run (2-in left, 4-in right) for roll."""
    return [Case("rms-course-2in-20kmh", "rms-course-2in", 20.0, 5.0, 100.0),
            Case("rms-course-2in-30kmh", "rms-course-2in", 30.0, 5.0, 100.0),
            Case("2in-left-4in-right-20kmh", "rms-course-2in", 20.0, 3.0, 100.0, terrain_right="rms-course-4in")]


def _vehicle_pairs(a, b):
    out = {}
    for k in VEHICLE_SIGNALS:
        c = metrics.compare(a[k], b[k])
        short = k.split("_acceleration")[0]
        out.update({f"{short}_{name}": value for name, value in c.items()})
    return out


#: The lumped chain of the vehicle budget: (name, model, options, the simplification the step removes).
_LUMPED_CHAIN = (("state-space (paper)", "state-space", {}, None),
                 ("exact (paper form)", "exact", {}, "series truncation of Eqs. (11), (13)-(14), station by station"),
                 ("exact, lever f1", "exact", {"lever": "mechanism"}, "constant lever L_o instead of dx/dphi = f1"),
                 ("exact, lever f1, gravity", "exact", {"lever": "mechanism", "gravity": True}, "dropped gravity terms"))
#: The multibody chain: (name, switches of MultibodyVehicle, what the step adds), from the lumped model's physics
#: (the default, notes geometry) to the mechanism as built (the physical geometry), one item at a time
#: (docs/vehicle.md, "Error budget of the multibody vehicle").
MULTIBODY_CHAIN = (
    ("multibody (notes geometry)", {"geometry": "notes"},
     "what remains with the notes' conventions (the default multibody vehicle): second-order terms (finite "
     "rotations, the arms' travel in the hull's turned frame), rod/piston masses, integrator"),
    ("multibody, hull resting pitched on flat ground", {"geometry": "notes", "level_hull": False},
     "the static attitude: an uneven vehicle's hull resting pitched and rolled on flat ground turns every arm "
     "against the vertical (the lumped models take the static pose as level)"),
    ("multibody, lumped levers, pivots at CG height", {"geometry": "physical", "load_levers": "lumped"},
     "the wheels' fore-aft and lateral inertia about the hull's axes (wheels below the CG)"),
    ("multibody, hull-frame levers", {"geometry": "physical", "load_levers": "hull"},
     "the hull's rotation turning the loaded wheels and arms (the loads' levers about the CG and the pivots, and "
     "the wheels' heights by where the arms have swung them)"),
    ("multibody (physical geometry)", {"geometry": "physical"},
     "the arms' fore-aft swing moving the contact points (L cos(rho) phi_l)"),
)
_BUDGET_SIGNALS = ("bounce", "driver", "pitch")


def vehicle_budget(v, case):
    """The vehicle's error budget on one case: bilateral track, no stops, one simplification at a time.

    The chain runs from the paper's state-space model through the lumped exact model and the
    multibody vehicle with the notes' geometry (the default) to the mechanism as built (the
    physical geometry), switching its extra physics on one item at a time
    (:data:`MULTIBODY_CHAIN`). Each row is the change of the CG's, the driver's and the
    pitch acceleration's RMS and peak between two runs, in % of the physical multibody
    vehicle's, so the rows add up to the totals (the last two rows: from the lumped exact
    model, and from the paper's). Returns the rows.
    """
    from ...solvers.multibody_vehicle_run import budget_switches

    kw = dict(speed_kmh=case.speed_kmh, duration_s=case.duration_s, start_m=case.start_m, contact="bilateral",
              stops=False, terrain_right=case.terrain_right)
    runs = [(name, simulate(v, case.terrain, model=model, **kw, **opts), why) for name, model, opts, why in _LUMPED_CHAIN]
    for name, switches, why in MULTIBODY_CHAIN:
        with budget_switches(**switches):
            runs.append((name, simulate(v, case.terrain, model="multibody", **kw), why))
    ref = runs[-1][1]
    rows = []

    def row(step, name_a, name_b, a, b):
        out = {"case": case.label, "step": step, "from": name_a, "to": name_b}
        for sig in _BUDGET_SIGNALS:
            for what in ("rms", "peak"):
                key = f"{sig}_{what}_difference_pct"
                out[f"{sig}_{what}_change_pct"] = a[key] - (b[key] if b is not None else 0.0)
        return out

    for (name_a, a, _), (name_b, b, why) in zip(runs, runs[1:]):
        rows.append(row(why, name_a, name_b, _vehicle_pairs(a, ref), _vehicle_pairs(b, ref)))
    lumped = next(r for n, r, _ in runs if n == _LUMPED_CHAIN[-1][0])
    last = MULTIBODY_CHAIN[-1][0]
    rows.append(row("total: lumped exact (lever f1, gravity) vs multibody (physical geometry)", _LUMPED_CHAIN[-1][0],
                    last, _vehicle_pairs(lumped, ref), None))
    rows.append(row("total: state-space (paper) vs multibody (physical geometry)", runs[0][0], last,
                    _vehicle_pairs(runs[0][1], ref), None))
    return rows


def budget_text(rows):
    """The vehicle budget as a Markdown table (RMS and peak changes in % of the physical multibody vehicle's)."""
    lines = ["| case | step (what it adds) | CG rms / peak [%] | driver rms / peak [%] | pitch rms / peak [%] |",
             "|---|---|---|---|---|"]
    for r in rows:
        cells = [f"{r[f'{s}_rms_change_pct']:+.3f} / {r[f'{s}_peak_change_pct']:+.3f}" for s in _BUDGET_SIGNALS]
        lines.append(f"| {r['case']} | {r['step']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def validate_vehicle(out_dir, *, vehicle="representative-mbt-vehicle", cases=None):
    """The vehicle's validation: the lumped models against the multibody vehicle, and the error budget.

    Models (unilateral track, stops): the state-space model in the paper's form, the exact
    model in the paper's form, with the mechanism's lever, with the lever and gravity
    (the notes' equations), the best state-space option, and the Exudyn vehicle with the
    notes' geometry (the reference of the pairs) and with the physical one. Pairs compare
    the CG bounce, driver's-seat, pitch and roll accelerations. The budget
    (:func:`vehicle_budget`: bilateral track, no stops, so that every step is the
    kinematics and inertia it names) switches one simplification at a time, from the
    paper's model to the physical multibody vehicle. A vehicle with ``[vehicle.track]`` runs those
    without it (:meth:`~trackride.params.vehicle.Vehicle.without_track_system`) and adds the track
    system's check: its statics and the lumped exact vehicle against the multibody vehicle, both
    with it, notes' and as-built geometry (``vehicle_track_system.csv``). Writes
    ``vehicle_validation.md`` and its CSV/JSON and figures; returns the rows.
    """
    from ...params.vehicle import load_vehicle

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    v = load_vehicle(vehicle)
    folded, full = "", v
    if v.track_system is not None:  # the paper's chain and the budget (bilateral track) cannot carry it
        v = v.without_track_system()
        folded = (" Its `[vehicle.track]` (docs/track.md) is folded away for the sections up to the error budget (the "
                  "paper's chain and the budget's bilateral track cannot carry a lossy contact): there every model "
                  "runs the stations' track springs and the belts' riding mass in the hull; the section \"The track as "
                  "a system\" checks the lumped exact vehicle with it against the multibody vehicle with it.")
    cases = list(cases or default_vehicle_cases())
    model_rows, pair_rows, budget_rows, as_built_rows, track_rows = [], [], [], [], []
    track_statics = _track_system_statics(full) if full.track_system is not None else []
    shown_runs = {}
    t_start = time.perf_counter()
    chain = list(_LUMPED_CHAIN) + [("multibody", "multibody", {}, None),
                                   ("multibody, physical geometry", "multibody", {"geometry": "physical"}, None)]
    for case in cases:
        kw = dict(speed_kmh=case.speed_kmh, duration_s=case.duration_s, start_m=case.start_m, contact="unilateral",
                  terrain_right=case.terrain_right)
        kw["check_convergence"] = True  # each run states its numerical error (the multibody vehicle at half its step)
        runs = {name: simulate(v, case.terrain, model=model, **kw, **opts) for name, model, opts, _ in chain}
        runs["state-space best"] = simulate(v, case.terrain, model="state-space", **kw, **BEST_STATE_SPACE)
        for name, r in runs.items():
            s = r.summary
            model_rows.append({"case": case.label, "model": name,
                               "rms_cg_acceleration_mps2": s["rms_acceleration_mps2"],
                               "peak_cg_acceleration_mps2": s["peak_acceleration_mps2"],
                               "rms_driver_acceleration_mps2": s["driver_rms_acceleration_mps2"],
                               "peak_driver_acceleration_mps2": s["driver_peak_acceleration_mps2"],
                               "rms_pitch_acceleration_radps2": s["rms_pitch_acceleration_radps2"],
                               "rms_roll_acceleration_radps2": s["rms_roll_acceleration_radps2"],
                               "liftoff_s": s.get("liftoff_s", float("nan")),
                               "stop_contact_s": s.get("stop_contact_s", float("nan")),
                               **_numerical(s, ("driver_rms_acceleration_mps2", "driver_peak_acceleration_mps2"))})
        ref = runs["multibody"]
        for a in ("state-space (paper)", "exact (paper form)", "exact, lever f1, gravity", "state-space best",
                  "multibody, physical geometry"):
            pair_rows.append({"case": case.label, "pair": f"{a} vs multibody", **_vehicle_pairs(runs[a], ref)})
        as_built_rows += _as_built_pairs(v, case, kw, runs["exact, lever f1, gravity"])
        if full.track_system is not None:
            track_rows += _track_system_pairs(full, case, kw)
        budget_rows += vehicle_budget(v, case)
        shown = shown_runs[case.label] = {k: runs[k] for k in ("state-space (paper)", "exact, lever f1, gravity",
                                                                "multibody")}
        figures.save(figures.overlay(shown, "driver_acceleration_mps2", 1.0, "driver's seat acceleration [m/s^2]",
                                     f"{case.label}: driver's seat"), out / f"vehicle_driver_{case.label}.png")
    elapsed = time.perf_counter() - t_start
    write_csv(out / "vehicle_models.csv", model_rows)
    write_csv(out / "vehicle_pairs.csv", pair_rows)
    write_csv(out / "vehicle_budget.csv", budget_rows)
    lines = ["# trackride validation: the vehicle", "",
             f"Vehicle `{v.name}` ({v.n_stations} stations).{folded} Unilateral track, stops on. `exact, lever f1, gravity` "
             "is the lumped model of the vehicle notes' equations; the multibody vehicle (the notes' geometry, the "
             "default) is the independent check, and the multibody vehicle with the physical geometry measures what "
             "the notes' conventions leave out. The numerical change is each run's own error: the relative change of "
             "its figure when rerun at a 100 times tighter tolerance (the multibody vehicle at half its step).", "",
             "## Accelerations per model", "",
             "| case | model | RMS CG [m/s^2] | peak CG | RMS driver [m/s^2] | peak driver | RMS pitch [rad/s^2] | "
             "RMS roll [rad/s^2] | numerical change driver RMS / peak [%] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in model_rows:
        lines.append(f"| {r['case']} | {r['model']} | {r['rms_cg_acceleration_mps2']:.4f} | "
                     f"{r['peak_cg_acceleration_mps2']:.3f} | {r['rms_driver_acceleration_mps2']:.4f} | "
                     f"{r['peak_driver_acceleration_mps2']:.3f} | {r['rms_pitch_acceleration_radps2']:.4f} | "
                     f"{r['rms_roll_acceleration_radps2']:.4f} | "
                     f"{_pct(r['numerical_change_driver_rms_acceleration_mps2_pct'])} / "
                     f"{_pct(r['numerical_change_driver_peak_acceleration_mps2_pct'])} |")
    lines += ["", "## Against the multibody vehicle (RMS and peak differences in %, normalised RMS of the difference)",
              "", "| case | pair | CG rms / peak / nrms | driver rms / peak / nrms | pitch rms / peak / nrms |",
              "|---|---|---|---|---|"]
    for r in pair_rows:
        cells = [f"{r[f'{s}_rms_difference_pct']:+.2f} / {r[f'{s}_peak_difference_pct']:+.2f} / "
                 f"{r[f'{s}_nrms_difference']:.2e}" for s in ("bounce", "driver", "pitch")]
        lines.append(f"| {r['case']} | {r['pair']} | " + " | ".join(cells) + " |")
    lines += ["", "## The lumped vehicle as built against the multibody vehicle as built", "",
              "The lumped exact model (lever f1, gravity) in the notes' geometry and in the as-built one (docs/vehicle.md, "
              "\"The vehicle as built\") against the multibody vehicle with the physical mechanism at the vehicle's "
              f"cg_height_m (geometry = 'as-built'; cg_height_m = {v.cg_height_m} m); RMS and peak differences in %, "
              "normalised RMS of the difference.", ""]
    if as_built_rows:
        lines += _pair_table(as_built_rows)
    else:
        lines.append("Not run: the vehicle file gives no cg_height_m.")
    if any("error" not in r for r in as_built_rows):
        write_csv(out / "vehicle_as_built.csv", [r for r in as_built_rows if "error" not in r])
    if full.track_system is not None:
        lines += _track_system_text(full, track_statics, track_rows)
        if any("error" not in r for r in track_rows):
            write_csv(out / "vehicle_track_system.csv", [r for r in track_rows if "error" not in r])
    lines += ["", "## Error budget: one simplification at a time (bilateral track, no stops)", "",
              "Each row adds one item of physics, from the paper's model through the multibody vehicle (notes' "
              "geometry) to the multibody vehicle with the physical geometry; its change of RMS and peak acceleration "
              "is in % of the physical multibody value, and the rows up to the totals add up to them "
              "(docs/vehicle.md, \"Error budget of the multibody vehicle\").", "", budget_text(budget_rows)]
    lines += ["", f"Wall time {elapsed:.0f} s.", ""]
    lines += [f"![{p.stem}]({p.name})" for p in sorted(out.glob("vehicle_driver_*.png"))]
    atomic_write_text(out / "vehicle_validation.md", "\n".join(lines) + "\n")
    atomic_write_text(out / "vehicle_validation.json", json.dumps({"models": model_rows, "pairs": pair_rows,
                                                                   "as_built": as_built_rows, "budget": budget_rows,
                                                                   "track_system": track_rows,
                                                                   "track_system_statics": track_statics},
                                                                  indent=2) + "\n")
    _write_html(out, "\n".join(lines) + "\n", "trackride validation: the vehicle",
                {"vehicle": f"{v.name} ({v.n_stations} stations)", "cases": [c.label for c in cases],
                 "command": "trackride validate --vehicle"}, shown_runs, "driver_acceleration_mps2",
                "driver's seat acceleration [m/s²]")
    return {"models": model_rows, "pairs": pair_rows, "as_built": as_built_rows, "budget": budget_rows,
            "track_system": track_rows, "track_system_statics": track_statics}


def _lumped_and_multibody(v, case, kw, geometry):
    """(the lumped exact vehicle's run (lever f1, gravity), the multibody vehicle's) of ``case`` in ``geometry``,
    both in the same geometry, unilateral track (``kw``: the case's run keywords)."""
    from ...models import build_model

    built = build_model("exact", v, lever="mechanism", gravity=True, contact="unilateral", geometry=geometry)
    lumped = simulate(v, case.terrain, model=built, **{k: x for k, x in kw.items() if k != "contact"})
    return lumped, simulate(v, case.terrain, model="multibody", geometry=geometry, **kw)


def _track_geometries(v):
    """The geometries of the track system's check, each for the lumped and the multibody vehicle: the notes', and
    as built where the vehicle gives cg_height_m."""
    return ["notes"] + (["as-built"] if v.cg_height_m is not None else [])


def _track_system_statics(v):
    """The multibody vehicle's static rest with the track system against the lumped statics with it, per geometry:
    the largest differences of the arms' static angles [deg] and the track loads [N], beside what the belt's static
    moment turns the arms by (the lumped statics without the track system) and the belt's static moments [N m]."""
    import math

    import numpy as np

    from ...errors import TrackrideError
    from ...models.multibody_vehicle import MultibodyVehicle
    from ...physics import assembly as asm

    rows = []
    for geometry in _track_geometries(v):
        try:
            m = MultibodyVehicle(v, contact="unilateral", geometry=geometry)
        except TrackrideError as exc:
            rows.append({"geometry": geometry, "error": str(exc)})
            continue
        eq = v.equilibrium_for("mechanism", geometry)
        bare = v.without_track_system().equilibrium_for("mechanism", geometry)
        phi = np.array([e.phi_st_rad for e in eq.stations])
        moments = m.belt_model.S[:, asm.R_BM0] if m.belt_model is not None else np.zeros(v.n_stations)
        rows.append({"geometry": geometry,
                     "max_arm_angle_difference_deg": float(np.degrees(np.abs(m.static.phi_st_rad - phi).max())),
                     "max_track_load_difference_n": float(np.abs(m.static.track_load_n
                                                                 - [e.track_load_n for e in eq.stations]).max()),
                     "pitch_difference_deg": math.degrees(m.static.pitch_rad - eq.pitch_rad),
                     "max_track_system_arm_turn_deg": float(np.degrees(np.abs(phi - [e.phi_st_rad for e in bare.stations]).max())),
                     "belt_static_moment_min_nm": float(moments.min()) + 0.0, "belt_static_moment_max_nm": float(moments.max())})
    return rows


def _track_system_pairs(v, case, kw):
    """The lumped exact vehicle (lever f1, gravity) with the track system against the multibody vehicle with it, in
    the notes' geometry and as built (with the vehicle's cg_height_m): one row per geometry, an ``error`` row where a
    model cannot be built or run."""
    from ...errors import TrackrideError

    rows = []
    for geometry in _track_geometries(v):
        name = f"exact, lever f1, gravity ({geometry}) vs multibody ({geometry}), with the track system"
        try:
            lumped, reference = _lumped_and_multibody(v, case, kw, geometry)
        except TrackrideError as exc:
            rows.append({"case": case.label, "pair": name, "error": str(exc)})
            continue
        rows.append({"case": case.label, "pair": name, **_vehicle_pairs(lumped, reference)})
    return rows


def _track_system_text(v, statics, rows):
    """The report's section on the track as a system (docs/track.md, "The three-way check")."""
    lines = ["", "## The track as a system", "",
             f"The vehicle with its `[vehicle.track]` ({'a belt and ' if v.belt is not None else ''}"
             f"{'a lossy contact' if v.track_system.contact is not None else 'the stations’ track springs'}): the "
             "lumped exact model (lever f1, gravity) against the multibody vehicle carrying the same contact law and "
             "the belt's kernel at its own wheels' places (docs/track.md, \"The three-way check\").", "",
             "Statics: the multibody rest against the lumped statics with the track system.", "",
             "| geometry | max arm angle difference [deg] | max track load difference [N] | pitch difference [deg] | "
             "arm turn by the track system [deg] | belt static moments [N m] |", "|---|---|---|---|---|---|"]
    for r in statics:
        if "error" in r:
            lines.append(f"| {r['geometry']} | {r['error']} | | | | |")
            continue
        lines.append(f"| {r['geometry']} | {r['max_arm_angle_difference_deg']:.2e} | {r['max_track_load_difference_n']:.2e} | "
                     f"{r['pitch_difference_deg']:.2e} | {r['max_track_system_arm_turn_deg']:.3f} | "
                     f"{r['belt_static_moment_min_nm']:.0f} to {r['belt_static_moment_max_nm']:.0f} |")
    lines += ["", "Runs (RMS and peak differences in %, normalised RMS of the difference):", ""]
    return lines + _pair_table(rows)


def _pair_table(rows):
    """Pair rows (or their ``error``) as a Markdown table of the CG, driver and pitch differences."""
    lines = ["| case | pair | CG rms / peak / nrms | driver rms / peak / nrms | pitch rms / peak / nrms |",
             "|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['case']} | {r['pair']} | {r['error']} | | |")
            continue
        cells = [f"{r[f'{s}_rms_difference_pct']:+.2f} / {r[f'{s}_peak_difference_pct']:+.2f} / "
                 f"{r[f'{s}_nrms_difference']:.2e}" for s in ("bounce", "driver", "pitch")]
        lines.append(f"| {r['case']} | {r['pair']} | " + " | ".join(cells) + " |")
    return lines


def _as_built_pairs(v, case, kw, notes_run):
    """The lumped exact vehicle (lever f1, gravity) in the notes' and the as-built geometry against the multibody
    vehicle as built (its physical mechanism at the vehicle's cg_height_m), unilateral track, stops: one row per
    pair; none where the vehicle gives no cg_height_m, an ``error`` row where a model cannot be built or run."""
    from ...errors import TrackrideError

    if v.cg_height_m is None:
        return []
    try:
        lumped, reference = _lumped_and_multibody(v, case, kw, "as-built")
    except TrackrideError as exc:
        return [{"case": case.label, "pair": "as-built", "error": str(exc)}]
    return [{"case": case.label, "pair": f"{name} vs multibody as built", **_vehicle_pairs(run, reference)}
            for name, run in (("exact, lever f1, gravity (notes)", notes_run), ("exact as built", lumped))]
