"""The ``trackride`` command line: a thin shell over the library (click).

Every numeric option has its range (a value outside it is a usage error, exit code 2,
before anything runs); every output folder is checked before the computing starts; every
error trackride raises on purpose ends the command with a one-line message (exit code 1).
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import warnings
from pathlib import Path

import click

from .. import __version__
from ..errors import ParameterError, SimulationError, TrackrideError
from ..physics.laws import CONTACT_MODES
from ..models import MODEL_NAMES
from ..statics import LEVER_MODES

_MODEL = click.Choice(list(MODEL_NAMES))
_SHOCK_SIGNS = ("absolute", "up", "down")  # trackride.ride.SHOCK_SIGNS, not imported here to keep --help fast
_CRITERIA = ("auto", "absorbed-power", "shock", "both")  # trackride.ride_limit.CRITERIA
_CONTROLLERS = ("passive", "skyhook", "groundhook", "hybrid", "lqr")  # trackride.control.CONTROLLER_TYPES


class _Finite(click.FloatRange):
    """A float range that also refuses NaN and infinity (click's FloatRange lets NaN through)."""

    name = "float"

    def _describe_range(self):
        return "finite" if self.min is None and self.max is None else super()._describe_range()

    def convert(self, value, param, ctx):
        v = super().convert(value, param, ctx)
        if not math.isfinite(v):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return v


def _positive(upper=None):
    return _Finite(min=0.0, min_open=True, max=upper)


def _fail(exc):
    raise click.ClickException(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)


def _check_out(path):
    """Refuse an output folder that cannot be written (below a file, read-only, no permission), before computing.

    Walks up to the deepest existing ancestor, which must be a folder where a file can be
    created (probed with a temporary file, so read-only filesystems and ACLs count); the
    folder itself is not created here.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise click.ClickException(f"--out {path}: exists and is not a folder")
    probe = p
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise click.ClickException(f"--out {path}: {probe} is a file, so no folder can be made below it")
    try:
        fd, name = tempfile.mkstemp(dir=probe, prefix=".trackride-probe-")
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise click.ClickException(f"--out {path}: cannot write in {probe} ({exc.strerror})") from None
    return p


def _write_or_fail(write, *args):
    """Run a writer; a filesystem failure during the write becomes a one-line error."""
    try:
        return write(*args)
    except OSError as exc:
        raise click.ClickException(f"writing {exc.filename or args[-1]}: {exc.strerror or exc}") from None


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="trackride")
def main():
    """Ride dynamics of tracked vehicles with trailing-arm hydro-gas suspension: a station or the whole vehicle."""


def _option_type(opt):
    if opt.kind == "choice":
        return click.Choice(opt.choices)
    if opt.kind == "int":
        return click.IntRange(int(opt.low), int(opt.high))
    return _Finite(min=opt.low, max=opt.high)


def run_options(exclude=()):
    """Click options generated from trackride.options (the definitions simulate() validates against)."""
    from ..options import MODEL_OPTIONS, RUN_OPTIONS

    def decorate(fn):
        for opt in reversed(list(MODEL_OPTIONS.values()) + list(RUN_OPTIONS.values())):
            if opt.name in exclude:
                continue
            default = "" if opt.default is None else f" [default: {opt.default}]"
            help_text = f"{opt.help}{default}"
            if opt.kind == "bool":
                fn = click.option(f"{opt.flag}/--no-{opt.flag[2:]}", opt.name, default=None, help=help_text)(fn)
            else:
                fn = click.option(opt.flag, opt.name, type=_option_type(opt), default=None, help=help_text)(fn)
        return fn

    return decorate


def _given(options):
    """The options the user gave (the rest take the library's defaults, defined once in trackride.options)."""
    return {k: v for k, v in options.items() if v is not None}


def _plant(station, vehicle):
    if (station is None) == (vehicle is None):
        raise click.UsageError("give one of --station (a station file or preset) or --vehicle (a vehicle file or preset)")
    return station if vehicle is None else vehicle


@main.command(short_help="Simulate a station or a vehicle over a terrain.")
@click.option("--station", default=None, help="Station TOML file or preset name (e.g. representative-mbt).")
@click.option("--vehicle", default=None, help="Vehicle TOML file or preset name (e.g. representative-mbt-vehicle).")
@click.option("--terrain", required=True, help="Terrain CSV (distance_m,elevation_m) or shipped name (e.g. rms-course-2in); a vehicle's left track.")
@click.option("--terrain-right", default=None, help="Vehicle: the right track's terrain (default: the left one, no roll input).")
@click.option("--speed-kmh", type=_positive(), required=True, help="Vehicle speed [km/h], > 0.")
@click.option("--duration-s", type=_positive(), required=True, help="Simulated time [s], > 0.")
@click.option("--start-m", type=_Finite(), default=0.0, show_default=True, help="Distance along the terrain of the station (the vehicle's CG) at t = 0 [m].")
@click.option("--model", type=_MODEL, default="state-space", show_default=True, help="Model: the paper's Eq. (20), its exact counterpart, or the Exudyn multibody mechanism.")
@run_options()
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder for timeseries.csv and summary.json.")
@click.option("--controller", "controller_name", type=click.Choice(_CONTROLLERS), default=None,
              help="A controller in the loop, with its tuned gains (trackride.control).")
@click.option("--controller-file", type=click.Path(exists=True, dir_okay=False), default=None,
              help="A TOML file with a [controller] table (its type and parameters).")
def simulate(station, vehicle, terrain, terrain_right, speed_kmh, duration_s, start_m, model, out_dir, controller_name,
             controller_file, **options):
    """Simulate a station or a vehicle over a terrain; write DIR/timeseries.csv and DIR/summary.json."""
    from ..solvers.simulate import simulate as run

    plant = _plant(station, vehicle)
    if controller_name is not None and controller_file is not None:
        raise click.UsageError("give --controller NAME or --controller-file FILE, not both")
    controller = controller_file if controller_file is not None else controller_name
    _check_out(out_dir)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = run(plant, terrain, terrain_right=terrain_right, speed_kmh=speed_kmh, duration_s=duration_s,
                         start_m=start_m, model=model, controller=controller, **_given(options))
    except SimulationError as exc:
        if exc.partial_result is not None:
            _write_or_fail(exc.partial_result.write, out_dir)
            click.echo(f"partial result up to t = {exc.partial_result.time_s[-1]:.4g} s written to {out_dir}", err=True)
        _fail(exc)
    except TrackrideError as exc:
        _fail(exc)
    for w in caught:
        click.echo(f"warning: {w.message}", err=True)
    _write_or_fail(result.write, out_dir)
    _print_summary(result.summary)
    for k in ("actuator_energy_j", "actuator_peak_power_w"):
        if k in result.summary:
            click.echo(f"{k}  {result.summary[k]:.6g}")
    click.echo(f"wrote {Path(out_dir) / 'timeseries.csv'} and {Path(out_dir) / 'summary.json'}")


_SUMMARY_KEYS = ["model", "speed_kmh", "duration_s", "static_arm_angle_deg", "lever_arm_m", "static_pitch_deg",
                 "peak_acceleration_mps2", "rms_acceleration_mps2", "driver_peak_acceleration_mps2",
                 "driver_rms_acceleration_mps2", "rms_pitch_acceleration_radps2", "peak_bounce_m", "rms_bounce_m",
                 "max_gas_pressure_pa", "min_track_force_n", "tensile_track_time_fraction", "rebound_stop_count",
                 "bump_stop_count", "stop_contact_s", "liftoff_count", "liftoff_s", "series_range_exceeded_s",
                 "events_located", "numerical_change_max"]


def _print_summary(summary):
    keys = [k for k in _SUMMARY_KEYS if k in summary and not isinstance(summary[k], dict)]
    width = max(len(k) for k in keys)
    for k in keys:
        v = summary[k]
        click.echo(f"{k:<{width}}  {v:.6g}" if isinstance(v, float) else f"{k:<{width}}  {v}")


@main.command(short_help="The paper's study (Sect. 7), every model.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder for figures, table and report.")
@click.option("--station", default="representative-mbt", show_default=True, help="Station TOML file or preset.")
@click.option("--terrain", default=None, help="Terrain CSV or shipped name replacing the APG stand-in (default rms-course-2in).")
@click.option("--start-m", type=_Finite(), default=None, help="Where on the terrain the runs start [m] (default 100, the rough section).")
@click.option("--model", "models", type=_MODEL, multiple=True, help="Models to run (repeatable; default: every model).")
def reproduce(out_dir, station, terrain, start_m, models):
    """The paper's study (Sect. 7): 20 km/h for 20 s and 30 km/h for 14 s at 11.4 MPa, every model."""
    from .report.reproduce import DEFAULT_START_M, DEFAULT_TERRAIN, reproduce as run, table_markdown

    _check_out(out_dir)
    try:
        rows = run(out_dir, station=station, terrain=terrain or DEFAULT_TERRAIN,
                   start_m=DEFAULT_START_M if start_m is None else start_m, models=models or None)
    except TrackrideError as exc:
        _fail(exc)
    click.echo(table_markdown(rows))
    click.echo(f"\nreport: {Path(out_dir) / 'report.md'} and {Path(out_dir) / 'report.html'}")


@main.command(short_help="Three models side by side, error budget.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder for the validation report.")
@click.option("--station", default="representative-mbt", show_default=True, help="Station TOML file or preset.")
@click.option("--vehicle", default=None, help="Vehicle TOML file or preset: validate the vehicle (lumped vs multibody) instead.")
def validate(out_dir, station, vehicle):
    """State-space, exact and multibody models side by side, with the error budget (a few minutes; a vehicle of
    12-14 stations: 15-20 minutes, the budget runs the multibody vehicle four times per case)."""
    from .report.validate import validate as run
    from .report.validate import validate_vehicle

    _check_out(out_dir)
    try:
        res = validate_vehicle(out_dir, vehicle=vehicle) if vehicle is not None else run(out_dir, station=station)
    except TrackrideError as exc:
        _fail(exc)
    if vehicle is not None:
        for r in res["pairs"]:
            click.echo(f"{r['case']:<26} {r['pair']:<40} driver rms {r['driver_rms_difference_pct']:+.2f} %  "
                       f"peak {r['driver_peak_difference_pct']:+.2f} %  pitch rms {r['pitch_rms_difference_pct']:+.2f} %")
        from .report.validate import budget_text

        click.echo("\nerror budget (bilateral track, no stops; change in % of the multibody vehicle's value):")
        click.echo(budget_text(res["budget"]))
        click.echo(f"\nreport: {Path(out_dir) / 'vehicle_validation.md'}")
        return
    for r in res["pairs"]:
        click.echo(f"{r['case']:<26} {r['pair']:<30} nrms {r['nrms_difference']:.2e}  corr {r['correlation']:.6f}  "
                   f"peak {r['peak_difference_pct']:+.2f} %  rms {r['rms_difference_pct']:+.2f} %")
    for r in res["budget"]:
        click.echo(f"{r['case']:<16} {r['step']:<70} rms {r['rms_change_pct_of_multibody']:+.3f} %  "
                   f"peak {r['peak_change_pct_of_multibody']:+.3f} %")
    click.echo(f"\nreport: {Path(out_dir) / 'validation.md'}")


def _mode_fields(modes, labels):
    out = {}
    for label, m in zip(labels, modes):
        out.update({f"{label}_frequency_hz": float(m["frequency_hz"]), f"{label}_damping_ratio": m["damping_ratio"],
                    f"{label}_natural_frequency_hz": float(m["natural_frequency_hz"]), f"{label}_mode": m["kind"]})
    return out


@main.command(short_help="Static equilibrium and linear modes of a station.")
@click.option("--station", default="representative-mbt", show_default=True, help="Station TOML file or preset.")
@click.option("--lever", type=click.Choice(LEVER_MODES), default="constant", show_default=True, help="Lever reading of the statics.")
def station(station, lever):
    """Print a station's static equilibrium and linear modes (an overdamped mode: frequency 0, damping ratio > 1)."""
    from ..models import build_model
    from ..params.station import load_station

    try:
        st = load_station(station)
        eq = st.equilibrium_for(lever)
        modes = build_model("exact", st, lever=lever).linearize().modes()
    except TrackrideError as exc:
        _fail(exc)
    info = {
        "name": st.name,
        **eq.as_dict(),
        "bump_stop_deg": math.degrees(st.bump_stop_angle_rad),
        "stop_stiffness_nm_per_rad": st.stop_stiffness,
        **_mode_fields(modes, ("bounce", "wheel_hop")),
    }
    click.echo(json.dumps(info, indent=2))


@main.command(short_help="Static attitude, loads and linear modes of a vehicle.")
@click.option("--vehicle", default="representative-mbt-vehicle", show_default=True, help="Vehicle TOML file or preset.")
@click.option("--lever", type=click.Choice(LEVER_MODES), default="constant", show_default=True, help="Lever reading of the statics.")
def vehicle(vehicle, lever):
    """Print a vehicle's whole-vehicle statics (height, pitch, roll, every arm angle and track load) and its
    linear modes (bounce, pitch, roll and wheel hop: frequencies and damping ratios)."""
    from ..models import build_model
    from ..params.vehicle import load_vehicle

    try:
        v = load_vehicle(vehicle)
        eq = v.equilibrium_for(lever)
        modes = build_model("exact", v, lever=lever).linearize().modes()
    except TrackrideError as exc:
        _fail(exc)
    labels = [p.label for p in v.stations]
    info = {"name": v.name, "mass_kg": v.mass_kg, **eq.as_dict(labels)}
    hull = {"bounce_m": "bounce", "pitch_rad": "pitch", "roll_rad": "roll"}
    info["modes"] = [{"mode": hull.get(m["dominant"], "wheel hop " + m["dominant"].split("_")[0]),
                      "frequency_hz": float(m["frequency_hz"]), "natural_frequency_hz": float(m["natural_frequency_hz"]),
                      "damping_ratio": m["damping_ratio"], "kind": m["kind"]} for m in modes]
    for m in info["modes"]:
        if m["mode"] in ("bounce", "pitch", "roll") and f"{m['mode']}_frequency_hz" not in info:
            info[f"{m['mode']}_frequency_hz"] = m["frequency_hz"]
            info[f"{m['mode']}_damping_ratio"] = m["damping_ratio"]
    hops = [m for m in info["modes"] if m["mode"].startswith("wheel hop")]
    if hops:
        info["wheel_hop_frequency_hz"] = [min(m["frequency_hz"] for m in hops), max(m["frequency_hz"] for m in hops)]
    click.echo(json.dumps(info, indent=2))


@main.command("ride-limit", short_help="Ride-limit speeds: absorbed power, shock.")
@click.option("--station", default=None, help="Station TOML file or preset [default: representative-mbt].")
@click.option("--vehicle", default=None, help="Vehicle TOML file or preset: the limits at the driver's seat.")
@click.option("--terrain", "terrains", multiple=True,
              help="Course (shipped name, CSV, or iso8608:CLASS); repeatable. Default: the shipped RMS courses and "
                   "the 8 in half-round.")
@click.option("--limit-w", type=_positive(), default=6.0, show_default=True, help="Absorbed-power limit [W].")
@click.option("--shock-g", type=_positive(), default=2.5, show_default=True, help="Shock limit, peak after 30 Hz low-pass [g].")
@click.option("--criterion", type=click.Choice(_CRITERIA), default="auto", show_default=True,
              help="auto: absorbed power on rough courses, shock on obstacles (halfround*, bump*, step*, ramp*).")
@click.option("--shock-sign", type=click.Choice(_SHOCK_SIGNS), default="absolute", show_default=True,
              help="Shock peak: largest |peak|, largest upward (Project Chrono's) or downward.")
@click.option("--model", type=click.Choice(["state-space", "exact"]), default="exact", show_default=True, help="Model.")
@click.option("--contact", type=click.Choice(CONTACT_MODES), default="unilateral", show_default=True, help="Track contact.")
@click.option("--lever", type=click.Choice(LEVER_MODES), default="mechanism", show_default=True,
              help="Strut lever (mechanism: the true dx/dphi = f1).")
@click.option("--gravity/--no-gravity", default=True, show_default=True, help="Gravity terms.")
@click.option("--geometry", type=click.Choice(["notes", "as-built"]), default=None,
              help="A vehicle's geometry [default: as-built where its file gives cg_height_m, else notes].")
@click.option("--tol-kmh", type=_Finite(min=1e-3, max=10.0), default=0.1, show_default=True,
              help="Speed tolerance of the search [km/h], 0.001 to 10.")
@click.option("--curve", is_flag=True, help="Also the ISO 8608 classes C-F, and the curve against roughness.")
@click.option("--obstacles", is_flag=True, help="Also the shock limit against half-round height (2 to 16 in), and its "
              "curve, for each track model (point, wheel, shoes, fixed-footprint; parameters from the [track] table).")
@click.option("--track-model", type=click.Choice(["point", "wheel", "shoes", "fixed-footprint"]), default=None,
              help="How the wheels and track filter the ground [default: the station's [track] model, else point].")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None, help="Folder for ride_limits.csv and the figure.")
def ride_limit_cmd(station, vehicle, terrains, limit_w, shock_g, criterion, shock_sign, model, contact, lever, gravity,
                   geometry, tol_kmh, curve, obstacles, track_model, out_dir):
    """Speeds at which absorbed power reaches its limit (6 W) on rough courses and the shock peak 2.5 g on obstacles.

    Defaults are the physical options: the exact model, the mechanism lever, gravity, a
    unilateral track and the stops, and a vehicle with cg_height_m as built. "<= v" means
    the limit is reached already at the lowest speed tried.
    """
    from ..analysis.ride_limit import DEFAULT_CURVE_TERRAINS, ride_limit_curve
    from .report.ride_limit import numerical_text, write_ride_limits

    station = _plant(station or (None if vehicle else "representative-mbt"), vehicle)
    if geometry is not None and not hasattr(station, "stations"):
        _fail(ParameterError(f"--geometry {geometry}: a single station has no hull rotation; allowed with --vehicle"))
    shape = {} if geometry is None else {"geometry": geometry}
    names = list(terrains) or ["rms-course-1in", "rms-course-2in", "rms-course-4in", "halfround-8in"]
    if curve:
        names += [t for t in DEFAULT_CURVE_TERRAINS if t not in names]
    if out_dir:
        _check_out(out_dir)
    try:
        # each limit speed states its numerical error: its traverse rerun at a 100 times tighter tolerance
        limits = ride_limit_curve(station, names, limit_w=limit_w, shock_limit_g=shock_g, tol_kmh=tol_kmh,
                                  criterion=criterion, model=model, contact=contact, lever=lever, gravity=gravity,
                                  shock_sign=shock_sign, track_model=track_model, check_convergence=True, **shape)
    except TrackrideError as exc:
        _fail(exc)
    click.echo(f"{'course':<22} {'RMS [in]':>8} {'RMS [mm]':>8} {limit_w:g} W speed [km/h]  {shock_g:g} g speed [km/h]"
               "  numerical change [km/h]")
    for lim in limits:
        click.echo(f"{lim.terrain:<22} {lim.roughness_rms_m / 0.0254:>8.2f} {lim.roughness_rms_m * 1e3:>8.1f} "
                   f"{lim.describe('absorbed-power'):>20} {lim.describe('shock'):>18}  {numerical_text(lim)}")
    if out_dir:
        paths = _write_or_fail(write_ride_limits, limits, out_dir)
        click.echo(f"wrote {paths[0]} and {paths[1]}")
    curves = None
    if obstacles:
        from ..analysis.ride_limit import obstacle_curve
        from .report.ride_limit import write_obstacle_curves

        models = [track_model] if track_model else ["point", "wheel", "shoes", "fixed-footprint"]
        try:
            curves = {m: obstacle_curve(station, shock_limit_g=shock_g, tol_kmh=tol_kmh, model=model, contact=contact,
                                        lever=lever, gravity=gravity, shock_sign=shock_sign, track_model=m,
                                        check_convergence=True, **shape)
                      for m in models}
        except TrackrideError as exc:
            _fail(exc)
        click.echo(f"\n{'half-round [in]':>15}  " + "  ".join(f"{k:>20}" for k in curves))
        for i, (h, _) in enumerate(next(iter(curves.values()))):
            click.echo(f"{h:>15g}  " + "  ".join(f"{c[i][1].describe('shock'):>20}" for c in curves.values()))
        if out_dir:
            paths = _write_or_fail(write_obstacle_curves, curves, out_dir)
            click.echo(f"wrote {paths[0]} and {paths[1]}")
    if out_dir:
        from .report.ride_limit import write_ride_limit_report

        inputs = {"plant": station, "courses": names, "model": model, "contact": contact, "lever": lever,
                  "gravity": gravity, "criterion": criterion, "shock sign": shock_sign, "tol_kmh": tol_kmh,
                  "track model": track_model or "the stations' own", "command": "trackride ride-limit"}
        click.echo(f"wrote {_write_or_fail(write_ride_limit_report, limits, curves, inputs, out_dir)}")


@main.command(short_help="Ride metrics of an acceleration in a CSV file.")
@click.argument("csv_file", type=click.Path(exists=True, dir_okay=False))
@click.option("--column", default="bounce_acceleration_mps2", show_default=True, help="Acceleration column [m/s^2].")
@click.option("--time-column", default="time_s", show_default=True, help="Time column [s] (gives the sample rate).")
@click.option("--sample-hz", type=_positive(1e7), default=None, help="Sample rate [Hz] when the file has no time column.")
@click.option("--settle-s", type=_Finite(min=0.0), default=0.0, show_default=True,
              help="Drop the filters' start-up transient: metrics from this time on [s].")
@click.option("--shock-sign", type=click.Choice(_SHOCK_SIGNS), default="absolute", show_default=True,
              help="Shock peak: largest |peak|, largest upward (Project Chrono's) or downward.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None, help="Folder for metrics.json and a figure.")
def metrics(csv_file, column, time_column, sample_hz, settle_s, shock_sign, out_dir):
    """Ride metrics of an acceleration signal in a CSV file (ISO 2631-1, absorbed power, shock)."""
    from ..analysis.ride import _write_text, read_signal_csv, ride_metrics

    if out_dir:
        _check_out(out_dir)
    try:
        x, sample_hz = read_signal_csv(csv_file, column, time_column, sample_hz)
        res = ride_metrics(x, sample_hz, settle_s=settle_s, shock_sign=shock_sign)
    except TrackrideError as exc:
        msg = str(exc)
        _fail(msg if msg.startswith(str(csv_file)) else f"{csv_file}: {msg}")
    width = max(len(k) for k in res)
    for k, v in res.items():
        click.echo(f"{k:<{width}}  {v:.6g}")
    if out_dir:
        from .report import figures

        out = Path(out_dir)
        _write_or_fail(lambda d: d.mkdir(parents=True, exist_ok=True), out)
        _write_or_fail(_write_text, out / "metrics.json", json.dumps(res, indent=2) + "\n")
        _write_or_fail(figures.save, figures.metrics_signal(x, sample_hz, column), out / "metrics.png")
        click.echo(f"wrote {out / 'metrics.json'} and {out / 'metrics.png'}")


def _scheduler_address(ctx, param, value):
    """A dask.distributed address ``[tcp|tls|ws|wss|ucx|inproc]://host:port`` (or host:port), checked for its form."""
    if value is None:
        return None
    import re

    m = re.fullmatch(r"(?:(tcp|tls|ws|wss|ucx|inproc)://)?(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+)(?::(\d{1,5}))?", value)
    if not m or (m.group(1) != "inproc" and (m.group(3) is None or not 0 < int(m.group(3)) < 65536)):
        raise click.BadParameter(f"{value!r}: expected an address like tcp://host:8786")
    return value


@main.command(short_help="Run a sweep file on Dask (resumable).")
@click.argument("config", type=click.Path(exists=True, dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder (resumable).")
@click.option("--scheduler", default=None, callback=_scheduler_address,
              help="Address of a running dask.distributed scheduler, e.g. tcp://host:8786 (default: a local cluster).")
@click.option("--workers", type=click.IntRange(1, 256), default=2, show_default=True, help="Worker processes of the local cluster, 1 to 256.")
@click.option("--figures", is_flag=True, help="Also write sweep.png (absorbed power against speed).")
@click.option("--time-limit-s", type=_Finite(), default=None,
              help="Wall time one case may take [s], 0.5 to 86400; past it the case is stopped and its row says "
                   "'timeout' (default: the file's time_limit_s, else 600).")
def sweep(config, out_dir, scheduler, workers, figures, time_limit_s):
    """Run a sweep file on Dask; writes sweep.csv and sweep.parquet (rows already done are kept)."""
    from .sweep import expand, load_sweep_config, plot_sweep, run_sweep, sweep_time_limit, table_lines

    _check_out(out_dir)
    try:
        table = load_sweep_config(config)
        cases = expand(table)
        limit = sweep_time_limit(table) if time_limit_s is None else time_limit_s
        rows = run_sweep(cases, out_dir, scheduler=scheduler, n_workers=workers, time_limit_s=limit)
    except TrackrideError as exc:
        _fail(exc)
    varied, station_keys = (cases[0]["varied"], set(cases[0]["station"])) if cases else ([], set())
    for line in table_lines(rows, varied, station_keys):
        click.echo(line)
    if figures:
        click.echo(f"wrote {plot_sweep(rows, Path(out_dir) / 'sweep.png', varied, station_keys)}")
    from .sweep import write_sweep_report

    try:
        click.echo(f"wrote {_write_or_fail(write_sweep_report, rows, out_dir, varied, station_keys, config)}")
    except ImportError as exc:  # the sweep extra alone: the tables are written, the page needs the report extra
        click.echo(f"report.html not written: it needs the report extra (pip install 'trackride[report]'): {exc}",
                   err=True)
    failed = sum(1 for r in rows if r["status"] != "complete")
    click.echo(f"{len(rows)} rows ({failed} failed): {Path(out_dir) / 'sweep.csv'}, {Path(out_dir) / 'sweep.parquet'}")



@main.command(short_help="Uncertainty of ride limits (Sobol', PCE; resumable, on Dask).")
@click.argument("study", type=click.Path(exists=True, dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder (resumable).")
@click.option("--workers", type=click.IntRange(1, 256), default=None, help="Worker processes of the local cluster "
              "(default: the study's workers, else 2).")
@click.option("--scheduler", default=None, callback=_scheduler_address,
              help="Address of a running dask.distributed scheduler, e.g. tcp://host:8786 (default: a local cluster).")
def uq(study, out_dir, workers, scheduler):
    """Run a [uq] study file (docs/uq.md); writes DIR/results/ (samples, summary.json, figures, report)."""
    from .uq import run_uq

    _check_out(out_dir)
    try:
        summary = run_uq(study, out_dir, scheduler=scheduler, n_workers=workers)
    except TrackrideError as exc:
        _fail(exc)
    from .uq.results import summary_lines

    for line in summary_lines(summary):
        click.echo(line)
    click.echo(f"wrote {Path(out_dir) / 'results'}")


@main.command(short_help="The interactive ride explorer in the browser.")
@click.option("--station", default=None, help="Station TOML file or preset [default: representative-mbt].")
@click.option("--vehicle", default=None, help="Vehicle TOML file or preset (e.g. representative-mbt-vehicle).")
@click.option("--port", type=click.IntRange(1, 65535), default=5006, show_default=True, help="Port on 127.0.0.1.")
@click.option("--no-open", is_flag=True, help="Do not open a browser (serve only).")
def explore(station, vehicle, port, no_open):
    """Serve the ride explorer at http://127.0.0.1:PORT/ (the explore extra: Panel and Bokeh); Ctrl-C stops it."""
    try:
        from .explore.app import serve
    except ImportError as exc:  # pragma: no cover - the extra is missing
        _fail(f"trackride explore needs the explore extra (pip install 'trackride[explore]'): {exc}")
    plant = _plant(station or (None if vehicle else "representative-mbt"), vehicle)
    click.echo(f"trackride explore: http://127.0.0.1:{port}/ (Ctrl-C stops)")
    try:
        serve(plant, port=port, open_browser=not no_open)
    except TrackrideError as exc:
        _fail(exc)
    except OSError as exc:
        _fail(f"--port {port}: cannot serve ({exc.strerror or exc})")


@main.command(short_help="Optimise suspension parameters (Optuna; resumable, on Dask).")
@click.argument("study_file", type=click.Path(exists=True, dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Output folder: the study's storage (study.db) and results/ (resumable).")
@click.option("--storage", default=None, help="Optuna storage URL (default sqlite:///DIR/study.db); another process "
                                              "given the same storage joins the study.")
@click.option("--scheduler", default=None, callback=_scheduler_address,
              help="Address of a running dask.distributed scheduler, e.g. tcp://host:8786 (default: a local cluster).")
@click.option("--workers", type=click.IntRange(1, 256), default=None, help="Local worker processes, 1 to 256 "
                                                                            "(default: the study's workers, 2).")
@click.option("--trials", type=click.IntRange(1, 100_000), default=None, help="Trials in all (default: the study's).")
@click.option("--heartbeat-s", type=click.IntRange(1, 600), default=10, show_default=True,
              help="Heartbeat of running trials [s]; a trial silent for 3 beats (its process was killed) is run again.")
def optimize(study_file, out_dir, storage, scheduler, workers, trials, heartbeat_s):
    """Run the study in STUDY_FILE (docs/optimize.md); writes DIR/results: trials, best design, figures, report.html."""
    from .optimize import load_study, run_study

    _check_out(out_dir)
    try:
        study = load_study(study_file)
        if trials is not None:
            study["trials"] = trials
        run_study(study, out_dir, storage=storage, scheduler=scheduler, n_workers=workers, heartbeat_s=heartbeat_s)
    except TrackrideError as exc:
        _fail(exc)
    summary = json.loads((Path(out_dir) / "results" / "summary.json").read_text())
    click.echo(f"{summary['trials']} trials ({summary['feasible']} feasible, {summary['failed']} failed)")
    for o, v in zip(summary["objectives"], summary["start"]["values"] or []):
        click.echo(f"start  {o['name']}: {v:.6g} {o['unit']}")
    if summary["best"] is None:
        click.echo("no feasible design found")
    else:
        b = summary["best"]
        for i, o in enumerate(summary["objectives"]):
            gain = b.get("gain_fraction", [None] * len(summary["objectives"]))[i]
            click.echo(f"best   {o['name']}: {b['values'][i]:.6g} {o['unit']} (trial {b['trial']}"
                       + (f", {100 * gain:+.1f} % on the start)" if gain is not None else ")"))
        click.echo("       " + ", ".join(f"{k} = {v:.6g}" for k, v in b["params"].items()))
    click.echo(f"wrote {Path(out_dir) / 'results'} (best_design.toml, trials.csv, trials.parquet, report.html)")


@main.group(short_help="Semi-active and active suspension control.")
def control():
    """Controllers in the loop: compare them with the passive suspension."""


@control.command("compare", short_help="Passive and each controller over a course: table, figure, 6 W speeds.")
@click.option("--station", default=None, help="Station TOML file or preset [default: representative-mbt].")
@click.option("--vehicle", default=None, help="Vehicle TOML file or preset: judged at the driver's seat.")
@click.option("--terrain", default="rms-course-2in", show_default=True, help="Terrain CSV or shipped name.")
@click.option("--speed-kmh", "speeds", type=_positive(), multiple=True, help="Speeds [km/h] (repeatable; default 10 20 30 40).")
@click.option("--controller", "names", type=click.Choice(_CONTROLLERS[1:]), multiple=True,
              help="Controllers beside passive (repeatable; default: every one, and the on-off skyhook).")
@click.option("--controller-file", "files", type=click.Path(exists=True, dir_okay=False), multiple=True,
              help="More controllers from TOML [controller] files (repeatable; labelled by file name).")
@click.option("--tune", is_flag=True, help="Also run the gain sweep at 20 km/h and write control_tuning.csv/.md.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder.")
def control_compare_cmd(station, vehicle, terrain, speeds, names, files, tune, out_dir):
    """Write DIR/control_compare.md, .csv and .png; print the table and the 6 W speed per controller."""
    from .report.control_compare import (LIMIT_SPEEDS_KMH, compare_table, control_compare, default_controllers,
                                         tune_gains, write_tuning)

    if station is None and vehicle is None:
        station = "representative-mbt"
    plant = _plant(station, vehicle)
    _check_out(out_dir)
    try:
        if tune:
            best, rows = tune_gains(plant, terrain)
            for path in write_tuning(rows, best, out_dir):
                click.echo(f"wrote {path}")
        ctls = default_controllers()
        if names or files:
            ctls = {"passive": ctls["passive"], **{n: ctls[n] for n in names}, **{Path(f).stem: f for f in files}}
        rows, limits = control_compare(plant, terrain, speeds_kmh=speeds or (10, 20, 30, 40), controllers=ctls,
                                       out_dir=out_dir, limit_speeds_kmh=LIMIT_SPEEDS_KMH)
    except TrackrideError as exc:
        _fail(exc)
    for line in compare_table(rows, limits, top_kmh=max(LIMIT_SPEEDS_KMH)):
        click.echo(line)
    click.echo(f"wrote {Path(out_dir) / 'control_compare.md'}, .csv, .png and report.html")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
