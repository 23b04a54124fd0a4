"""The ``trackride`` command line: a thin shell over the library (click)."""

from __future__ import annotations

import json
import math
import sys
import warnings
from pathlib import Path

import click

from . import __version__
from .errors import SimulationError, TrackrideError
from .forces import CONTACT_MODES
from .models import MODEL_NAMES
from .statics import LEVER_MODES

_MODEL = click.Choice(list(MODEL_NAMES))


def _fail(exc):
    raise click.ClickException(str(exc).splitlines()[0])


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="trackride")
def main():
    """Ride dynamics of a tracked-vehicle road-wheel station with a trailing arm and hydro-gas strut."""


@main.command()
@click.option("--station", required=True, help="Station TOML file or preset name (e.g. representative-mbt).")
@click.option("--terrain", required=True, help="Terrain CSV (distance_m,elevation_m) or shipped name (e.g. rms-course-2in).")
@click.option("--speed-kmh", type=float, required=True, help="Vehicle speed [km/h].")
@click.option("--duration-s", type=float, required=True, help="Simulated time [s].")
@click.option("--start-m", type=float, default=0.0, show_default=True, help="Distance along the terrain where the run starts [m].")
@click.option("--model", type=_MODEL, default="state-space", show_default=True, help="Model: the paper's Eq. (20), its exact counterpart, or the Exudyn multibody mechanism.")
@click.option("--series-terms", type=int, default=5, show_default=True, help="Terms of the binomial series K(phi_l) (state-space model).")
@click.option("--sample-hz", type=float, default=1000.0, show_default=True, help="Output sample rate [Hz].")
@click.option("--contact", type=click.Choice(CONTACT_MODES), default="bilateral", show_default=True,
              help="Track contact: the paper's linear spring, or unilateral (lift-off).")
@click.option("--stops/--no-stops", default=True, show_default=True, help="Rebound and bump stops.")
@click.option("--lever", type=click.Choice(LEVER_MODES), default=None,
              help="Strut lever: the paper's constant L_o (default), or the mechanism's f1(phi) (the multibody model's).")
@click.option("--gravity/--no-gravity", default=None,
              help="Restore the gravity terms the paper drops (default: no; the multibody model always has gravity).")
@click.option("--step-s", type=float, default=None, help="Multibody model: generalized-alpha time step [s] (default 5e-4).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder for timeseries.csv and summary.json.")
def simulate(station, terrain, speed_kmh, duration_s, start_m, model, series_terms, sample_hz, contact, stops, lever, gravity, step_s, out_dir):
    """Simulate one station over a terrain; write DIR/timeseries.csv and DIR/summary.json."""
    from .simulation import simulate as run

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = run(station, terrain, speed_kmh=speed_kmh, duration_s=duration_s, start_m=start_m, model=model,
                         series_terms=series_terms, sample_hz=sample_hz, contact=contact, stops=stops, lever=lever,
                         gravity=gravity, step_s=step_s)
    except SimulationError as exc:
        if exc.partial_result is not None:
            exc.partial_result.write(out_dir)
            click.echo(f"partial result up to t = {exc.partial_result.time_s[-1]:.4g} s written to {out_dir}", err=True)
        _fail(exc)
    except TrackrideError as exc:
        _fail(exc)
    for w in caught:
        click.echo(f"warning: {w.message}", err=True)
    result.write(out_dir)
    _print_summary(result.summary)
    click.echo(f"wrote {Path(out_dir) / 'timeseries.csv'} and {Path(out_dir) / 'summary.json'}")


def _print_summary(summary):
    keys = ["model", "speed_kmh", "duration_s", "static_arm_angle_deg", "lever_arm_m", "peak_acceleration_mps2",
            "rms_acceleration_mps2", "peak_bounce_m", "rms_bounce_m", "max_gas_pressure_pa", "min_track_force_n",
            "tensile_track_time_fraction", "rebound_stop_count", "bump_stop_count", "liftoff_count", "liftoff_s",
            "series_range_exceeded_s"]
    width = max(len(k) for k in keys)
    for k in keys:
        v = summary[k]
        click.echo(f"{k:<{width}}  {v:.6g}" if isinstance(v, float) else f"{k:<{width}}  {v}")


@main.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder for figures, table and report.")
@click.option("--station", default="representative-mbt", show_default=True, help="Station TOML file or preset.")
@click.option("--terrain", default=None, help="Terrain CSV or shipped name replacing the APG stand-in (default rms-course-2in).")
@click.option("--start-m", type=float, default=None, help="Where on the terrain the runs start [m] (default 100, the rough section).")
@click.option("--model", "models", type=_MODEL, multiple=True, help="Models to run (repeatable; default: every model).")
def reproduce(out_dir, station, terrain, start_m, models):
    """The paper's study (Sect. 7): 20 km/h for 20 s and 30 km/h for 14 s at 11.4 MPa, every model."""
    from .report.reproduce import DEFAULT_START_M, DEFAULT_TERRAIN, reproduce as run, table_markdown

    try:
        rows = run(out_dir, station=station, terrain=terrain or DEFAULT_TERRAIN,
                   start_m=DEFAULT_START_M if start_m is None else start_m, models=models or None)
    except TrackrideError as exc:
        _fail(exc)
    click.echo(table_markdown(rows))
    click.echo(f"\nreport: {Path(out_dir) / 'report.md'}")


@main.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder for the validation report.")
@click.option("--station", default="representative-mbt", show_default=True, help="Station TOML file or preset.")
def validate(out_dir, station):
    """State-space, exact and multibody models side by side, with the error budget (a few minutes)."""
    from .report.validate import validate as run

    try:
        res = run(out_dir, station=station)
    except TrackrideError as exc:
        _fail(exc)
    for r in res["pairs"]:
        click.echo(f"{r['case']:<26} {r['pair']:<30} nrms {r['nrms_difference']:.2e}  corr {r['correlation']:.6f}  "
                   f"peak {r['peak_difference_pct']:+.2f} %  rms {r['rms_difference_pct']:+.2f} %")
    for r in res["budget"]:
        click.echo(f"{r['case']:<16} {r['step']:<70} rms {r['rms_change_pct_of_multibody']:+.3f} %  "
                   f"peak {r['peak_change_pct_of_multibody']:+.3f} %")
    click.echo(f"\nreport: {Path(out_dir) / 'validation.md'}")


@main.command()
@click.option("--station", default="representative-mbt", show_default=True, help="Station TOML file or preset.")
@click.option("--lever", type=click.Choice(LEVER_MODES), default="constant", show_default=True, help="Lever reading of the statics.")
def station(station, lever):
    """Print a station's static equilibrium and linear modes."""
    from .linear import linearize
    from .models import build_model
    from .station import load_station

    try:
        st = load_station(station)
        eq = st.equilibrium_for(lever)
        f_d, zeta = linearize(build_model("exact", st, lever=lever)).damped_modes()
    except TrackrideError as exc:
        _fail(exc)
    info = {
        "name": st.name,
        "static_arm_angle_deg": math.degrees(eq.phi_st_rad),
        "static_arm_angle_from_vertical_deg": math.degrees(eq.rho_l_rad),
        "static_strut_compression_m": eq.x_st_m,
        "static_gas_pressure_pa": eq.pressure_pa,
        "lever_arm_m": eq.lever_arm_m,
        "lever_arm_derived": eq.lever_derived,
        "bump_stop_deg": math.degrees(st.bump_stop_angle_rad),
        "stop_stiffness_nm_per_rad": st.stop_stiffness,
        "bounce_frequency_hz": float(f_d[0]),
        "bounce_damping_ratio": float(zeta[0]),
        "wheel_hop_frequency_hz": float(f_d[1]),
        "wheel_hop_damping_ratio": float(zeta[1]),
    }
    click.echo(json.dumps(info, indent=2))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
