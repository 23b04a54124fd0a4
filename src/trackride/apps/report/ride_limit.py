"""The ride-limit outputs: tables and figures of :mod:`trackride.analysis.ride_limit` written to a folder."""

from __future__ import annotations

from pathlib import Path

from ...analysis import ride_limit as rl
from ...io import atomic_write_text
from . import figures

__all__ = ["write_ride_limits", "write_obstacle_curves", "plot_ride_limit_curve", "write_ride_limit_report",
           "numerical_text"]


def numerical_text(lim):
    """A limit's numerical check as text: each crossed limit speed's shift [km/h] when rerun at a 100 times
    tighter tolerance (``"-"`` where no limit was crossed or it was not checked)."""
    parts = []
    for key, label in (("absorbed_power", "W"), ("shock", "g")):
        dv = lim.numerical.get(f"{key}_speed_change_kmh")
        if dv is not None:
            parts.append(f"{label} {dv:+.2g}" if dv == dv else f"{label} n/a")
    return ", ".join(parts) or "-"


def write_obstacle_curves(curves, out_dir):
    """Write ``obstacle_limits.csv`` and ``obstacle_curve.png`` into ``out_dir``; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "obstacle_limits.csv"
    atomic_write_text(csv_path, rl.obstacle_curve_table(curves).to_csv(index=False, float_format="%.6g"))
    return csv_path, figures.save(figures.obstacle_curve(curves), out / "obstacle_curve.png")


def write_ride_limits(limits, out_dir):
    """Write ``ride_limits.csv`` and ``ride_limit_curve.png`` into ``out_dir``; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "ride_limits.csv"
    atomic_write_text(csv_path, rl.ride_limits_table(limits).to_csv(index=False, float_format="%.6g"))
    return csv_path, plot_ride_limit_curve(limits, out / "ride_limit_curve.png")


def plot_ride_limit_curve(limits, path, title="Ride-limit speed against course roughness"):
    """The NRMM-style curve (ride-limit speeds [km/h] against detrended RMS roughness [in]) as a PNG at ``path``."""
    return figures.save(figures.ride_limit_curve(limits, title), path)


def write_ride_limit_report(limits, curves, inputs, out_dir):
    """Write ``report.md`` and the self-contained ``report.html`` of a ride-limit run into ``out_dir``.

    ``limits``: the courses' :class:`~trackride.analysis.ride_limit.RideLimit`; ``curves``: the obstacle curves
    ({track model: obstacle_curve(...)}) or None; ``inputs``: the run's options, shown on the page. The figures
    are those :func:`write_ride_limits` and :func:`write_obstacle_curves` wrote. Returns the HTML file's path.
    """
    from .html import speed_curves, write_html_report

    out = Path(out_dir)
    lines = ["# trackride ride-limit speeds", "",
             f"Limits: absorbed power {limits[0].limit_w:g} W on rough courses, shock {limits[0].shock_limit_g:g} g "
             "on obstacles (trackride.analysis.ride_limit). \"at or below\": reached at the lowest speed tried; "
             "\"not reached\": not up to the top of the speed grid.", "",
             "The numerical change is each limit speed's own error: the speed found less the speed its traverse "
             "gives when rerun at a 100 times tighter tolerance [km/h].", "",
             "| course | RMS roughness [mm] | absorbed-power speed [km/h] | shock speed [km/h] | numerical change [km/h] |",
             "|---|---|---|---|---|"]
    lines += [f"| {lim.terrain} | {lim.roughness_rms_m * 1e3:.1f} | {lim.describe('absorbed-power')} | "
              f"{lim.describe('shock')} | {numerical_text(lim)} |" for lim in limits]
    lines += ["", "Data: [ride_limits.csv](ride_limits.csv).", "", "![ride-limit curve](ride_limit_curve.png)"]
    if curves:
        heights = [h for h, _ in next(iter(curves.values()))]
        lines += ["", "## Shock ride limit against half-round height [km/h]", "",
                  "| half-round [in] | " + " | ".join(curves) + " |", "|---" * (len(curves) + 1) + "|"]
        lines += [f"| {h:g} | " + " | ".join(c[i][1].describe("shock") for c in curves.values()) + " |"
                  for i, h in enumerate(heights)]
        lines += ["", "Data: [obstacle_limits.csv](obstacle_limits.csv).", "", "![obstacle curve](obstacle_curve.png)"]
    text = "\n".join(lines) + "\n"
    atomic_write_text(out / "report.md", text)
    interactive = []
    for key, name, limit, unit in (("absorbed_power_w", "absorbed-power", limits[0].limit_w, "W"),
                                   ("shock_peak_g", "shock", limits[0].shock_limit_g, "g")):
        series = {lim.terrain: ([g["speed_kmh"] for g in lim.grid], [g[key] for g in lim.grid]) for lim in limits
                  if getattr(lim, f"{name.replace('-', '_')}_status") != rl.NOT_ASSESSED}
        if series:
            interactive.append((f"{'Absorbed power' if key == 'absorbed_power_w' else 'Shock peak'} against speed, "
                                "every speed evaluated", speed_curves(series, "", f"{key.rsplit('_', 1)[0]} [{unit}]",
                                                                       limit, f"{limit:g} {unit}")))
    return write_html_report(out, text, title="trackride ride-limit speeds",
                             inputs=inputs, interactive=interactive)
