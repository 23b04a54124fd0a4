"""The results of an uncertainty study: tables, ``summary.json``, figures and the report (docs/uq.md).

``DIR/results/`` holds ``samples.csv`` and ``samples.parquet`` (one row per sample: its
factor values ``x.<name>``, outputs, status, reason, runs), ``summary.json`` (per output:
mean, sd, 5/50/95 % quantiles with bootstrap intervals, a censored output's as bounds;
indices with intervals; censored and failed counts; the failure-bias statement; for ``pce`` the surrogate's held-out error),
``distributions.png``, ``indices.png``, ``convergence.png``, ``report.md`` and ``report.html``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import methods

__all__ = ["analyse", "write_results", "summary_lines"]


def _output_values(rows, name):
    return np.array([r.get(name, math.nan) if isinstance(r.get(name), (int, float)) else math.nan for r in rows], float)


def _censoring(rows, name, y):
    """(each sample's value or, if censored, its bound; mask "above the bound"; mask "at or below the bound").

    A censored speed is NaN with its bound in ``<name>.bound`` (a journal of before that held the bound in
    ``<name>`` itself reads the same)."""
    st = [r.get(f"{name}.status") for r in rows]
    above = np.array([s == "not reached" for s in st], bool)
    below = np.array([s == "at or below" for s in st], bool)
    bound = np.array([r.get(f"{name}.bound", r.get(name, math.nan)) for r in rows], float) if rows else np.zeros(0)
    return np.where(above | below, bound, y), above, below


def _censored_note(above, below, yb, unit):
    n = len(yb)
    parts = []
    if above.any():
        parts.append(f"{int(above.sum())} of {n} samples do not reach the limit up to the grid's top speed "
                     f"{np.nanmax(yb[above]):g} {unit} (their speed is only known to be above it: a lower bound)")
    if below.any():
        parts.append(f"{int(below.sum())} of {n} samples reach it at the grid's lowest speed {np.nanmin(yb[below]):g} "
                     f"{unit} already (their speed is at or below it: an upper bound)")
    return ("; ".join(parts) + ". A figure that depends on these samples is null, bounded by at_least / at_most "
            "where it can be; there are no indices of a censored output. Widen speeds_kmh until no sample is censored.")


def _convergence_sizes(n, lo):
    sizes = sorted({int(round(v)) for v in np.geomspace(max(lo, 2), n, 8)})
    return [s for s in sizes if s >= max(lo, 2)]


def analyse(study, plan, rows) -> dict:
    """The summary of a study's rows (in design order): statistics, indices, convergence, failures."""
    factors, method = study["factors"], study["method"]
    boot, conf, seed = study["bootstrap"], study["confidence"], study["seed"]
    d = len(factors)
    complete_rows = len(rows) == len(plan["u"])
    status = np.array([r.get("status") for r in rows])
    values = np.array([[r.get(f"x.{f['name']}", math.nan) for f in factors] for r in rows], float)
    failed = status != "complete"
    summary = {"study": study["name"], "method": method, "samples": study["samples"], "rows": len(rows),
               "factors": [{k: v for k, v in f.items() if k not in ("targets",)} for f in factors],
               "runs": int(sum(r.get("runs", 0) for r in rows)), "failures": methods.failure_bias(factors, values, failed),
               "failure_reasons": sorted({r.get("message", "") for r in rows if r.get("status") != "complete"})[:20],
               "confidence": conf, "outputs": {}}
    if not complete_rows:
        summary["note"] = f"only {len(rows)} of {len(plan['u'])} samples have rows"
    role = np.array(plan["role"][: len(rows)])
    for o in study["outputs"]:
        name = o["name"]
        y = _output_values(rows, name)
        yb, above, below = _censoring(rows, name, y)
        cens = above | below
        res = {"kind": o["kind"], "course": o["course"], "unit": o["unit"], "failed": int(np.sum(~np.isfinite(yb)))}
        finite = y[np.isfinite(y)]
        sizes = _convergence_sizes(len(finite), 8) if not cens.any() else []  # no running mean of censored values
        res["mean_convergence"] = {"n": sizes, "mean": [float(np.mean(finite[:n])) for n in sizes],
                                   "sd": [float(np.std(finite[:n], ddof=1)) for n in sizes]}
        constant = len(finite) > 1 and np.ptp(finite) <= 1e-12 * max(1.0, float(np.max(np.abs(finite))))
        if cens.any():
            res["censored"] = {"not reached": int(above.sum()), "at or below": int(below.sum())}
            res["censored_samples"] = int(cens.sum())
            res["censored_note"] = _censored_note(above, below, yb, o["unit"])
            sel = methods.saltelli_base_rows(len(y), d) if method == "sobol" else np.arange(len(y))
            res["statistics"] = methods.statistics(yb[sel], bootstrap=boot, confidence=conf, seed=seed,
                                                   above=above[sel], below=below[sel])
            res["statistics_of"] = ("the A and B matrices of the Saltelli design" if method == "sobol" else
                                    "all completed samples, the censored ones as bounds")
            res["indices_note"] = (f"{int(cens.sum())} samples censored: indices would be those of the speed cut off "
                                   "at the grid's ends, not of the speed: no indices")
        elif constant:  # no variance to share out: indices of rounding noise would mean nothing
            res["indices_note"] = (f"every completed sample gives {finite[0]:.6g} {o['unit']}: no variance, no "
                                   "indices")
            res["statistics"] = methods.statistics(y, bootstrap=boot, confidence=conf, seed=seed)
            res["statistics_of"] = "all completed samples"
        elif method == "sobol":
            base = methods.saltelli_base_rows(len(y), d)
            res["statistics"] = methods.statistics(y[base], bootstrap=boot, confidence=conf, seed=seed)
            res["statistics_of"] = "the A and B matrices of the Saltelli design (independent draws)"
            if complete_rows and np.all(np.isfinite(y)):
                res["indices"] = methods.sobol_indices(factors, y, bootstrap=boot, confidence=conf, seed=seed)
                n_base = len(y) // (d + 2)
                sizes = [2 ** k for k in range(3, int(math.log2(n_base)) + 1)]
                res["convergence"] = {"n": sizes, "indices": [methods.sobol_indices(
                    factors, y, bootstrap=min(boot, 100), confidence=conf, seed=seed, base_samples=n) for n in sizes],
                    "runs_per_n": d + 2}
            else:
                res["indices_note"] = (f"{res['failed']} samples have no value: Saltelli's estimators need every "
                                       "sample, so no indices (see the failures)")
        elif method == "morris":
            res["statistics"] = methods.statistics(y, bootstrap=boot, confidence=conf, seed=seed)
            res["statistics_of"] = "all trajectory points (not a random sample of the inputs: indicative only)"
            if complete_rows and np.all(np.isfinite(y)):
                res["morris"] = methods.morris_indices(factors, plan["u"], y, bootstrap=boot, confidence=conf,
                                                       seed=seed, levels=study["levels"])
            else:
                res["indices_note"] = f"{res['failed']} samples have no value: Morris's trajectories are broken"
        elif method == "pce":
            ok = np.isfinite(y)
            tr, ho = (role == "train") & ok, (role == "holdout") & ok
            res["statistics_real_runs"] = methods.statistics(y[ok], bootstrap=boot, confidence=conf, seed=seed)
            terms = math.comb(d + study["order"], study["order"])
            if tr.sum() < 2 * terms or ho.sum() < 2:
                res["indices_note"] = (f"only {int(tr.sum())} training and {int(ho.sum())} held-out runs completed; "
                                       f"a surrogate of {terms} terms needs {2 * terms} and 2: no surrogate")
                _numerical_summary(rows, name, res)
                summary["outputs"][name] = res
                continue
            fit = methods.fit_pce(factors, study["order"], values[tr], y[tr], values[ho], y[ho],
                                  bootstrap=min(boot, 200), confidence=conf, seed=seed)
            res["statistics"], res["indices"], res["holdout"] = fit["statistics"], fit["indices"], fit["holdout"]
            res["statistics_of"] = f"the surrogate (order {study['order']}) under the factors' distributions"
            res["surrogate"] = {"order": study["order"], "terms": len(fit["pce"].coefficients),
                                "training_runs": int(tr.sum()), "held_out_runs": int(ho.sum()),
                                "bootstrap_fits": fit["bootstrap_fits"]}
            yt = y[tr]
            sizes = _convergence_sizes(len(yt), 2 * len(fit["pce"].coefficients))
            conv = []
            for n in sizes:
                p = fit["pce"].refit(np.arange(n), yt[:n])
                s1, stt = p.indices()
                conv.append({f["name"]: {"S1": float(s1[j]), "ST": float(stt[j])} for j, f in enumerate(factors)})
            res["convergence"] = {"n": sizes, "indices": conv, "runs_per_n": 1}
        else:
            res["statistics"] = methods.statistics(y, bootstrap=boot, confidence=conf, seed=seed)
            res["statistics_of"] = f"{study['sampler']} Monte Carlo sample"
        _numerical_summary(rows, name, res)
        summary["outputs"][name] = res
    return summary


def _numerical_summary(rows, name, res):
    """check_convergence (plant._numerical_check): the output's largest numerical change over the samples,
    how many change by more than CONVERGENCE_WARN, and a ConvergenceWarning if any does."""
    import warnings

    from ...options import CONVERGENCE_WARN
    from ...solvers.simulate import ConvergenceWarning

    change = np.array([r.get(f"{name}.numerical_change", math.nan) for r in rows], float)
    if not any(f"{name}.numerical_change" in r for r in rows):
        return
    ok = np.isfinite(change)
    speed = np.array([r.get(f"{name}.numerical_speed_change_kmh", math.nan) for r in rows], float)
    above = int(np.sum(np.abs(change[ok]) > CONVERGENCE_WARN))
    setting = next((r["numerical_check"] for r in rows if r.get("numerical_check")), "")
    check = {"checked_samples": int(ok.sum()), "max_abs_change": float(np.max(np.abs(change[ok]), initial=0.0)),
             "samples_above_threshold": above, "threshold": CONVERGENCE_WARN, "tighter_setting": setting}
    if np.isfinite(speed).any():
        check["max_abs_speed_change_kmh"] = float(np.nanmax(np.abs(speed)))
    res["numerical_check"] = check
    if above:
        res["numerical_note"] = (f"numerical check: {above} of {int(ok.sum())} samples' {name} changes by more than "
                                 f"{100 * CONVERGENCE_WARN:g} % when rerun at {setting} (largest "
                                 f"{100 * check['max_abs_change']:.3g} %): the runs are not converged")
        warnings.warn(res["numerical_note"], ConvergenceWarning, stacklevel=3)


def _figures(study, rows, summary, folder):
    from matplotlib.ticker import LogFormatter

    from ..report import figures

    outs = study["outputs"]
    written = []
    fig, axes = figures.subplots(len(outs), 2, figsize=(9, 3.0 * len(outs)), squeeze=False)
    for i, o in enumerate(outs):
        y = _output_values(rows, o["name"])
        yb, above, below = _censoring(rows, o["name"], y)
        n_all = int(np.sum(np.isfinite(yb)))  # completed samples, censored ones among them
        y = np.sort(y[np.isfinite(y)])
        ax, ax2 = axes[i]
        if len(y):
            ax.hist(y, bins=min(40, max(5, len(y) // 10)), color="#1f77b4", alpha=0.8)
            # the empirical CDF of all completed samples: the censored ones lie beyond the grid's ends
            ax2.plot(y, (int(below.sum()) + np.arange(1, len(y) + 1)) / n_all, color="#1f77b4", lw=1.2)
            s = summary["outputs"][o["name"]].get("statistics", {})
            for q in ("q05", "q50", "q95"):
                if q in s and s[q].get("value") is not None:
                    ax2.axvline(s[q]["value"], color="k", lw=0.7, ls="--")
        if above.any() or below.any():
            ax.set_title(f"{int(above.sum() + below.sum())} of {n_all} samples censored (not shown)", fontsize=8)
        for a in (ax, ax2):
            a.set_xlabel(f"{o['name']} [{o['unit']}]")
            a.grid(alpha=0.3)
        ax.set_ylabel("samples")
        ax2.set_ylabel("cumulative share")
    written.append(figures.save(fig, folder / "distributions.png"))
    with_indices = [o for o in outs if "indices" in summary["outputs"][o["name"]] or "morris" in summary["outputs"][o["name"]]]
    if with_indices:
        names = [f["name"] for f in study["factors"]]
        fig, axes = figures.subplots(len(with_indices), 1, figsize=(max(6, 0.9 * len(names) + 2), 3.2 * len(with_indices)),
                                     squeeze=False)
        for ax, o in zip(axes[:, 0], with_indices):
            res = summary["outputs"][o["name"]]
            x = np.arange(len(names))
            if "indices" in res:
                for k, (key, color) in enumerate((("S1", "#1f77b4"), ("ST", "#d62728"))):
                    v = np.array([res["indices"][n][key] for n in names])
                    lo = np.array([res["indices"][n][f"{key}_low"] for n in names])
                    hi = np.array([res["indices"][n][f"{key}_high"] for n in names])
                    ax.bar(x + (k - 0.5) * 0.38, v, 0.38, yerr=[np.maximum(v - lo, 0), np.maximum(hi - v, 0)],
                           capsize=3, color=color, label="first order" if key == "S1" else "total")
                ax.set_ylabel("Sobol' index")
            else:
                v = np.array([res["morris"][n]["mu_star"] for n in names])
                lo = np.array([res["morris"][n]["mu_star_low"] for n in names])
                hi = np.array([res["morris"][n]["mu_star_high"] for n in names])
                ax.bar(x, v, 0.6, yerr=[np.maximum(v - lo, 0), np.maximum(hi - v, 0)], capsize=3, label="mu*")
                ax.set_ylabel(f"mu* [{o['unit']}]")
            ax.set_xticks(x, names, rotation=20, ha="right", fontsize=8)
            ax.set_title(o["name"], fontsize=9)
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3, axis="y")
        written.append(figures.save(fig, folder / "indices.png"))
    fig, axes = figures.subplots(len(outs), 2, figsize=(9, 3.0 * len(outs)), squeeze=False)
    for i, o in enumerate(outs):
        res = summary["outputs"][o["name"]]
        ax, ax2 = axes[i]
        mc = res["mean_convergence"]
        if mc["n"]:
            ax.semilogx(mc["n"], mc["mean"], marker="o", ms=3)
        ax.set_xlabel("samples")
        ax.set_ylabel(f"mean [{o['unit']}]")
        ax.grid(alpha=0.3)
        conv = res.get("convergence")
        if conv and conv["n"]:
            runs = [n * conv["runs_per_n"] for n in conv["n"]]
            for f in study["factors"]:
                ax2.semilogx(runs, [c[f["name"]]["S1"] for c in conv["indices"]], marker="o", ms=3, label=f"S1 {f['name']}")
                ax2.semilogx(runs, [c[f["name"]]["ST"] for c in conv["indices"]], ls="--", lw=0.8)
            ax2.set_xlabel("samples of the estimate")
            ax2.set_ylabel("index (S1 solid, ST dashed)")
            ax2.legend(fontsize=6)
        else:
            ax2.set_axis_off()
        ax2.grid(alpha=0.3)
        for a in (ax, ax2):  # sample counts as plain numbers: less than a decade got "1.2 x 10^1" labels over each other
            a.xaxis.set_major_formatter(LogFormatter())
            a.xaxis.set_minor_formatter(LogFormatter(labelOnlyBase=False))
    written.append(figures.save(fig, folder / "convergence.png"))
    return written


def _fmt(s):
    """A statistic with its interval; a censored one as its bounds (methods.statistics)."""
    if not s:
        return "-"

    def num(v):
        return "censored" if v is None else f"{v:.4g}"

    if s.get("value") is None:
        bounds = [f">= {s['at_least']:.4g}"] if "at_least" in s else []
        bounds += [f"<= {s['at_most']:.4g}"] if "at_most" in s else []
        return "censored" + (f" ({', '.join(bounds)})" if bounds else "")
    return f"{num(s['value'])} [{num(s['low'])}, {num(s['high'])}]"


def summary_lines(summary) -> list:
    """The command line's account of a study's summary: counts, the failures' bias statement, each output's mean
    and 5-95 % with their intervals (a censored one as its bounds, :func:`_fmt`), the surrogate's held-out error,
    the indices or Morris's mu*."""
    lines = [f"{summary['rows']} samples, {summary['runs']} real runs, {summary['failures']['n_failed']} failed"
             + (f" in {summary['wall_time_s']:.1f} s" if summary.get("wall_time_s") is not None else "")]
    if summary["failures"]["n_failed"]:  # how many, and whether they bias the statistics (methods.failure_bias)
        lines.append(f"failures: {summary['failures']['statement']}")
    for name, res in summary["outputs"].items():
        s = res.get("statistics", {})
        cens = f" ({res['censored_samples']} censored)" if res.get("censored_samples") else ""
        lines.append(f"{name} [{res['unit']}]: mean {_fmt(s.get('mean'))}, 5 % {_fmt(s.get('q05'))}, 95 % "
                     f"{_fmt(s.get('q95'))}{cens}")
        if "holdout" in res:
            h = res["holdout"]
            lines.append(f"  surrogate on {h['n']} held-out real runs: RMSE {h['rmse']:.4g} {res['unit']}, Q2 = "
                         f"{h['q2']:.4f}")
        for f, v in res.get("indices", {}).items():
            lines.append(f"  {f}: S1 {v['S1']:.3f} [{v['S1_low']:.3f}, {v['S1_high']:.3f}], ST {v['ST']:.3f} "
                         f"[{v['ST_low']:.3f}, {v['ST_high']:.3f}]")
        for f, v in res.get("morris", {}).items():
            lines.append(f"  {f}: mu* {v['mu_star']:.4g} [{v['mu_star_low']:.4g}, {v['mu_star_high']:.4g}] "
                         f"{res['unit']}, sigma {v['sigma']:.4g}")
    return lines


def _report_text(study, summary):
    conf = f"{100 * summary['confidence']:g} %"
    lines = [f"# Uncertainty study: {study['name']}", "",
             f"Method **{study['method']}**, {summary['rows']} samples, {summary['runs']} real runs, "
             f"{summary['failures']['n_failed']} failed. Every sample is a row of [samples.csv](samples.csv).", "",
             f"Failures: {summary['failures']['statement']}", "", "## Factors", "",
             "| factor | distribution |", "|---|---|"]
    for f in study["factors"]:
        spec = ", ".join(f"{k} = {v}" for k, v in f.items() if k in ("mean", "sd", "low", "high", "mode", "truncate",
                                                                      "class", "course"))
        lines.append(f"| {f['name']} | {f['distribution']} {spec} |")
    lines += ["", f"## Outputs (value [{conf} bootstrap interval])", "",
              "| output | mean | sd | 5 % | 50 % | 95 % | failed | censored |", "|---|---|---|---|---|---|---|---|"]
    for name, res in summary["outputs"].items():
        s = res.get("statistics", {})
        lines.append(f"| {name} [{res['unit']}] | " + " | ".join(_fmt(s.get(k)) for k in ("mean", "sd", "q05", "q50", "q95"))
                     + f" | {res['failed']} | {res.get('censored_samples', 0) or '-'} |")
    for name, res in summary["outputs"].items():
        lines += ["", f"### {name}", "", f"Statistics of {res.get('statistics_of', '-')}."]
        if "holdout" in res:
            h = res["holdout"]
            lines.append(f"Surrogate: {res['surrogate']['terms']} terms fitted to {res['surrogate']['training_runs']} "
                         f"runs; on {h['n']} held-out real runs RMSE {h['rmse']:.4g} {res['unit']} "
                         f"({100 * h['rmse_over_sd']:.3g} % of their sd), largest error {h['max_abs_error']:.4g}, "
                         f"Q2 = {h['q2']:.4f}.")
        if "indices" in res:
            lines += ["", "| factor | S1 | ST |", "|---|---|---|"]
            for f, v in res["indices"].items():
                lines.append(f"| {f} | {v['S1']:.3f} [{v['S1_low']:.3f}, {v['S1_high']:.3f}] | "
                             f"{v['ST']:.3f} [{v['ST_low']:.3f}, {v['ST_high']:.3f}] |")
        if "morris" in res:
            lines += ["", "| factor | mu* | sigma |", "|---|---|---|"]
            for f, v in res["morris"].items():
                lines.append(f"| {f} | {v['mu_star']:.4g} [{v['mu_star_low']:.4g}, {v['mu_star_high']:.4g}] | "
                             f"{v['sigma']:.4g} |")
        if "numerical_check" in res:
            c = res["numerical_check"]
            lines += ["", f"Numerical check ({c['checked_samples']} samples rerun at {c['tighter_setting']}): largest "
                      f"change of the metric {100 * c['max_abs_change']:.3g} %" + (
                          f", of the speed {c['max_abs_speed_change_kmh']:.3g} km/h" if "max_abs_speed_change_kmh" in c
                          else "") + "."]
        for key in ("indices_note", "censored_note", "numerical_note"):
            if key in res:
                lines += ["", res[key]]
    lines += ["", "![distributions](distributions.png)"]
    if any("indices" in r or "morris" in r for r in summary["outputs"].values()):
        lines += ["", "![indices](indices.png)"]
    lines += ["", "![convergence](convergence.png)"]
    return "\n".join(lines) + "\n"


def _json_safe(value):
    """The summary as strict JSON: NaN and infinities (an index of a constant output) become null."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_results(study, plan, rows, folder, *, wall_s=None, resumed=0, figures=True, report=True) -> dict:
    """Analyse the rows and write the results folder (module docstring) in one atomic step; returns the summary."""
    import pandas as pd

    from ...io import atomic_write_text, replace_folder, write_table
    from ..sweep import _table_columns

    from threadpoolctl import threadpool_limits

    # the analysis is many small least-squares fits and resamples: one BLAS thread each is fastest, and a
    # multi-threaded BLAS on a loaded machine spins (a 720 x 165 QR: 3 s on 2 busy cores, 0.02 s on one thread)
    with threadpool_limits(1):
        summary = analyse(study, plan, rows)
    summary["wall_time_s"] = wall_s
    summary["resumed_samples"] = resumed
    frame = pd.DataFrame(_table_columns(rows))

    def write(tmp: Path):
        for name in ("samples.csv", "samples.parquet"):
            write_table(frame, tmp / name)
        atomic_write_text(tmp / "summary.json", json.dumps(_json_safe(summary), indent=2) + "\n")
        if figures:
            _figures(study, rows, summary, tmp)
        if report:
            from ..report.html import write_html_report

            text = _report_text(study, summary)
            atomic_write_text(tmp / "report.md", text)
            write_html_report(tmp, text, title=f"trackride uq: {study['name']}",
                              inputs={"method": study["method"], "samples": study["samples"], "seed": study["seed"],
                                      "factors": [f["name"] for f in study["factors"]],
                                      "outputs": [o["name"] for o in study["outputs"]], "command": "trackride uq"})

    replace_folder(folder, write, owned=("samples.csv", "samples.parquet", "summary.json", "distributions.png",
                                         "indices.png", "convergence.png", "report.md", "report.html"))
    return summary
