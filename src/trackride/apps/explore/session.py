"""The explorer's state and its computations, without any user interface (docs/explore.md).

An :class:`Explorer` holds one setup: the plant as its file tables (``to_file_mapping()``,
so every parameter is edited in the units of the file format), the course, the speed and
the run options. :meth:`Explorer.compute` rebuilds the plant from the tables (validated
as a file would be), runs :func:`trackride.simulate` and the ride-limit search
(:func:`trackride.analysis.ride_limit.ride_limit`, whose grid runs as one batch of
:func:`trackride.simulate_many`), and returns the arrays the views draw. It holds no
physics: the signals, the ride metrics and the Wk weighting come from trackride itself.

The sliders are data-driven: :meth:`Explorer.sliders` offers one for every key of
:data:`SLIDER_KEYS` the plant's file tables actually carry, so a station type with other
keys (a torsion bar's ``torsion_stiffness_nm_per_rad``) gets its sliders without code here.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import ParameterError
from ...io import atomic_write_text

__all__ = ["Explorer", "SliderSpec", "SLIDER_KEYS", "VIEW_MODELS", "CONTROLLERS", "TRACK_MODELS", "toml_text"]

#: Models the explorer runs: the lumped models on the compiled path (the multibody model takes seconds to minutes).
VIEW_MODELS = ("exact", "state-space")
CONTROLLERS = ("passive", "skyhook", "groundhook", "hybrid", "lqr")
TRACK_MODELS = ("station's own", "point", "wheel", "shoes", "fixed-footprint")

#: File key -> (label, display unit, display scale: shown = file value * scale, slider span as multiples of the
#: plant's own value). Keys absent from a plant's tables get no slider.
SLIDER_KEYS = {
    "charging_pressure_pa": ("charge pressure", "MPa", 1e-6, (0.25, 2.5)),
    "gas_volume_m3": ("gas volume", "l", 1e3, (0.25, 2.5)),
    "damping_ns_per_m": ("damping", "kN s/m", 1e-3, (0.0, 3.0)),
    "torsion_stiffness_nm_per_rad": ("torsion stiffness", "kN m/rad", 1e-3, (0.25, 2.5)),
    "torsion_preload_nm": ("torsion preload", "kN m", 1e-3, (0.0, 2.5)),
    "rotary_damping_nms_per_rad": ("rotary damping", "kN m s/rad", 1e-3, (0.0, 3.0)),
    "sprung_mass_kg": ("hull share (sprung mass)", "t", 1e-3, (0.5, 2.0)),
    "hull_mass_kg": ("hull mass", "t", 1e-3, (0.5, 2.0)),
}
#: The vehicle's CG shift forward [m]: the stations and the driver's seat move back by it (a move of the CG
#: along the hull is a move of everything measured from it).
CG_SHIFT_KEY = "cg_shift_forward_m"
CG_SHIFT_RANGE_M = (-1.0, 1.0)
#: Keys of a vehicle's own table (the others are station keys, set per station or for all).
VEHICLE_KEYS = ("hull_mass_kg", CG_SHIFT_KEY)

#: Speed grid of the absorbed-power curve [km/h] and its traverse [m]; chosen so that the curve of the preset
#: vehicle computes within the explorer's update budget on 2 cores (benchmarks/explore.py).
CURVE_SPEEDS_KMH = {"station": (6.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0),
                    "vehicle": (8.0, 15.0, 25.0, 35.0, 50.0)}
CURVE_DISTANCE_M = {"station": 60.0, "vehicle": 40.0}
#: Speed tolerance of the ride-limit search in the explorer [km/h] (the CLI's default is 0.1).
CURVE_TOL_KMH = 0.5


@dataclass(frozen=True)
class SliderSpec:
    """One slider: a file key, shown as ``value * scale`` in ``unit`` between ``start`` and ``end``."""

    key: str
    label: str
    unit: str
    scale: float
    start: float
    end: float
    value: float

    @property
    def title(self) -> str:
        return f"{self.label} [{self.unit}]"


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ParameterError(f"value {v!r}: a TOML file holds finite numbers only", value=v)
        return repr(v)  # repr round-trips a double exactly
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, np.generic):
        return _toml_value(v.item())
    raise ParameterError(f"value {v!r}: no TOML form for {type(v).__name__}", value=v)


def _toml_table(name, table, lines):
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict) and not _is_table_array(v)}
    lines.append(f"[{name}]")
    lines += [f"{k} = {_toml_value(v)}" for k, v in scalars.items()]
    for k, v in table.items():
        if isinstance(v, dict):
            lines.append("")
            _toml_table(f"{name}.{k}", v, lines)
    for k, v in table.items():
        if _is_table_array(v):
            for entry in v:
                lines.append("")
                lines.append(f"[[{name}.{k}]]")
                sub = {kk: vv for kk, vv in entry.items() if not isinstance(vv, dict)}
                lines += [f"{kk} = {_toml_value(vv)}" for kk, vv in sub.items()]
                for kk, vv in entry.items():
                    if isinstance(vv, dict):
                        lines.append("")
                        _toml_table(f"{name}.{k}.{kk}", vv, lines)


def _is_table_array(v):
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def toml_text(document: dict, comment: str = "") -> str:
    """A document of tables ({"station": {...}, "track": {...}}) as TOML text that ``tomllib`` reads back equal."""
    lines = [f"# {line}" if line else "#" for line in comment.splitlines()]
    for name, table in document.items():
        if lines:
            lines.append("")
        _toml_table(name, table, lines)
    return "\n".join(lines) + "\n"


@dataclass
class View:
    """What one computation gives the views (SI inside; the arrays are for drawing)."""

    result: object
    kind: str
    labels: list
    ride: dict
    limit: object
    psd: tuple
    wk_gain: np.ndarray
    bump_stop_deg: dict
    compute_s: float
    warnings: list = field(default_factory=list)

    @property
    def driver_rms_mps2(self) -> float:
        """The driver's RMS vertical acceleration [m/s^2] (the hull at a station)."""
        s = self.result.summary
        return s["driver_rms_acceleration_mps2"] if self.kind == "vehicle" else s["rms_acceleration_mps2"]


class Explorer:
    """One setup of the explorer and its computations (module docstring).

    ``plant``: a station or vehicle preset name or TOML file, or a Station or Vehicle.
    """

    def __init__(self, plant="representative-mbt"):
        self.terrain = "rms-course-2in"   # shipped name, "iso8608", or "file"
        self.terrain_file = None          # an uploaded CSV, saved under the session's folder
        self.iso_class = "E"
        self.iso_length_m = 400.0
        self.iso_seed = 1
        self.speed_kmh = 20.0
        self.duration_s = 20.0
        self.start_m = 100.0
        self.model = "exact"
        self.track_model = TRACK_MODELS[0]
        self.controller = "passive"
        # the physical options of the ride-limit search (trackride.analysis.ride_limit.PHYSICAL_OPTIONS)
        self.contact = "unilateral"
        self.lever = "mechanism"
        self.gravity = True
        self.curve = True
        self._folder = None
        self.load(plant)

    # ---- the plant ----------------------------------------------------------------

    def load(self, plant):
        """Take a new plant (preset, file, Station or Vehicle); its tables become the edited setup."""
        from ...solvers.simulate import load_plant

        p = load_plant(plant)
        self.source = plant  # what reset() loads again
        self.kind = "vehicle" if hasattr(p, "stations") else "station"
        self.name = p.name
        self.tables = p.to_file_mapping()
        track = p.stations[0].station.track if self.kind == "vehicle" else p.track
        self.track_table = None if track is None else track.as_dict()
        self.cg_shift_m = 0.0
        self.scope = "all"
        self._plant = p
        self._built = (None, None)

    def reset(self):
        """Back to the plant as loaded: every slider's change undone."""
        self.load(self.source)

    @property
    def station_labels(self) -> list:
        """Labels of a vehicle's stations (s1, s2, ...: file order, left before right); [] for a station."""
        if self.kind != "vehicle":
            return []
        return [f"s{i + 1}" for i in range(len(self.tables["station"]))]

    def _station_tables(self, scope=None):
        scope = self.scope if scope is None else scope
        if self.kind == "station":
            return [self.tables]
        entries = self.tables["station"]
        if scope == "all":
            return entries
        if scope not in self.station_labels:
            raise ParameterError(f"scope = {scope!r}: allowed 'all' or a station label ({', '.join(self.station_labels)})",
                                 key="scope", value=scope)
        return [entries[self.station_labels.index(scope)]]

    def sliders(self) -> list:
        """One :class:`SliderSpec` per adjustable key the plant's tables carry (for the current scope)."""
        out = []
        tables = self._station_tables()
        for key, (label, unit, scale, (lo, hi)) in SLIDER_KEYS.items():
            if key in VEHICLE_KEYS:
                if self.kind != "vehicle" or key not in self.tables:
                    continue
                value = float(self.tables[key])
            else:
                if key == "sprung_mass_kg" and self.kind == "vehicle":
                    continue  # a vehicle's statics set each station's load; the template's hull share plays no part
                present = [t[key] for t in tables if key in t]
                if not present:
                    continue
                value = float(present[0])
            base = float(self._reference(key))
            base = base if base > 0 else 1.0 / scale
            out.append(SliderSpec(key, label, unit, scale, lo * base * scale, hi * base * scale, value * scale))
        if self.kind == "vehicle":
            out.append(SliderSpec(CG_SHIFT_KEY, "CG shift forward", "m", 1.0, CG_SHIFT_RANGE_M[0], CG_SHIFT_RANGE_M[1],
                                  self.cg_shift_m))
        return out

    def _reference(self, key):
        """The loaded plant's own value of a key (slider spans are multiples of it)."""
        ref = self._plant.to_file_mapping()
        if key in ref:
            return ref[key]
        for entry in ref.get("station", []):
            if key in entry:
                return entry[key]
        return 0.0

    def set(self, key, shown_value):
        """Set a slider's key to ``shown_value`` (in the slider's display unit) for the current scope."""
        spec = {s.key: s for s in self.sliders()}.get(key)
        if spec is None:
            raise ParameterError(f"{key}: no slider for this plant; allowed: {', '.join(s.key for s in self.sliders())}",
                                 key=key, value=shown_value)
        value = float(shown_value) / spec.scale
        if key == CG_SHIFT_KEY:
            self.cg_shift_m = value
        elif key in VEHICLE_KEYS:
            self.tables[key] = value
        else:
            for t in self._station_tables():
                t[key] = value

    # ---- building the inputs ---------------------------------------------------------

    def document(self) -> dict:
        """The plant's file document ({"station": ...} or {"vehicle": ...}, and "track" when it has one)."""
        import copy

        tables = copy.deepcopy(self.tables)
        if self.kind == "vehicle" and self.cg_shift_m:
            tables["driver_x_m"] = tables["driver_x_m"] - self.cg_shift_m
            for entry in tables["station"]:
                entry["x_m"] = entry["x_m"] - self.cg_shift_m
        doc = {self.kind: tables}
        if self.track_table is not None:
            doc["track"] = dict(self.track_table)
        return doc

    def plant(self):
        """The edited plant, built and validated from :meth:`document` as a file would be."""
        from ...params.station import load_station
        from ...params.vehicle import load_vehicle

        doc = self.document()
        key = json.dumps(doc, sort_keys=True)
        if key != self._built[0]:  # a vehicle's statics take a tenth of a second: rebuilt only on a change
            self._built = (key, load_vehicle(doc) if self.kind == "vehicle" else load_station(doc))
        return self._built[1]

    def folder(self) -> Path:
        """A private folder for uploaded files, removed when the Explorer goes (or at the process's exit)."""
        if self._folder is None:
            self._folder = tempfile.TemporaryDirectory(prefix="trackride-explore-")
        return Path(self._folder.name)

    def use_terrain_text(self, text: str, filename: str = "uploaded.csv"):
        """Take an uploaded terrain CSV (``distance_m,elevation_m``); checked when read by :func:`trackride.load_terrain`."""
        from ...terrain.profile import load_terrain

        path = atomic_write_text(self.folder() / (Path(filename).stem + ".csv"), text)
        load_terrain(str(path))  # a bad file is refused now, with the reader's one-line error
        self.terrain_file = path
        self.terrain = "file"

    def use_plant_text(self, text: str, filename: str = "uploaded.toml"):
        """Take an uploaded station or vehicle TOML file (read by trackride's loaders)."""
        self.load(str(atomic_write_text(self.folder() / (Path(filename).stem + ".toml"), text)))

    def terrains(self, plant=None):
        """(left or only profile, right profile or None) of the chosen course."""
        from ...terrain.profile import iso8608, load_terrain
        from ...terrain.two_track import iso8608_two_track

        if self.terrain == "iso8608":
            if self.kind == "vehicle":
                width = (plant or self.plant()).track_width_m
                return iso8608_two_track(self.iso_class, self.iso_length_m, width, seed=int(self.iso_seed))
            return iso8608(self.iso_class, self.iso_length_m, seed=int(self.iso_seed)), None
        if self.terrain == "file":
            if self.terrain_file is None:
                raise ParameterError("terrain = 'file': no CSV uploaded yet", key="terrain", value="file")
            return load_terrain(str(self.terrain_file)), None
        return load_terrain(self.terrain), None

    def options(self) -> dict:
        """The model options of the run, as :func:`trackride.simulate` takes them."""
        opts = {"model": self.model, "contact": self.contact, "lever": self.lever, "gravity": self.gravity}
        if self.track_model != TRACK_MODELS[0]:
            opts["track_model"] = self.track_model
        return opts

    def simulate_kwargs(self, plant=None) -> dict:
        """Every argument of the :func:`trackride.simulate` call behind the views (a vehicle with cg_height_m as
        built, as its ride limit: :func:`trackride.analysis.ride_limit.physical_options`)."""
        from ...analysis.ride_limit import physical_options

        plant = self.plant() if plant is None else plant
        left, right = self.terrains(plant)
        kw = dict(plant=plant, terrain=left, speed_kmh=float(self.speed_kmh), duration_s=float(self.duration_s),
                  start_m=float(self.start_m), **physical_options(plant, self.options()))  # the ride limit's geometry
        if right is not None:
            kw["terrain_right"] = right
        if self.controller != "passive":
            kw["controller"] = self.controller
        return kw

    def command(self, toml_name="setup.toml") -> str:
        """The ``trackride simulate`` command that repeats the run from the saved file."""
        flag = "--vehicle" if self.kind == "vehicle" else "--station"
        if self.terrain == "iso8608":
            course = f"COURSE.csv (ISO 8608 class {self.iso_class}, {self.iso_length_m:g} m, seed {self.iso_seed})"
        elif self.terrain == "file":
            course = str(self.terrain_file)
        else:
            course = self.terrain
        parts = [f"trackride simulate {flag} {toml_name} --terrain {course} --speed-kmh {self.speed_kmh!r}",
                 f"--duration-s {float(self.duration_s)!r} --start-m {float(self.start_m)!r} --model {self.model}",
                 f"--contact {self.contact} --lever {self.lever} {'--gravity' if self.gravity else '--no-gravity'}"]
        if self.track_model != TRACK_MODELS[0]:
            parts.append(f"--track-model {self.track_model}")
        if self.controller != "passive":
            parts.append(f"--controller {self.controller}")
        return " ".join(parts) + " --out out/run"

    def save_text(self) -> str:
        """The setup as a station or vehicle TOML file (the run's command in its first lines)."""
        comment = (f"{self.kind} setup saved by trackride explore from {self.name!r}.\n"
                   f"The explorer's run: {self.command()}")
        return toml_text(self.document(), comment)

    # ---- computing ------------------------------------------------------------------

    def compute(self) -> View:
        """Run the setup: the run behind the views and the absorbed-power curve. Raises TrackrideError on bad input."""
        from ...analysis import ride
        from ...analysis.ride_limit import ride_limit
        from ...solvers.simulate import simulate

        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            plant = self.plant()
            kw = self.simulate_kwargs(plant)
            course = kw["terrain"]
            result = simulate(kw.pop("plant"), kw.pop("terrain"), **kw)
            acc = result[_signal_name(result)]
            hz = result.inputs["sample_hz"]
            metrics = ride.ride_metrics(acc, hz)
            limit = None
            if self.curve:
                # ride_limit takes one course: a vehicle's curve runs the left track under both sides
                limit = ride_limit(plant, course, speeds_kmh=CURVE_SPEEDS_KMH[self.kind], start_m=float(self.start_m),
                                   distance_m=CURVE_DISTANCE_M[self.kind], tol_kmh=CURVE_TOL_KMH,
                                   criterion="absorbed-power", **self.options())
        f, psd = result.psd(_signal_name(result))
        wk = np.abs(ride.iso_weighting("Wk").response(f))
        if self.kind == "vehicle":
            bump = {p.label: math.degrees(p.station.bump_stop_angle_rad) for p in plant.stations}
        else:
            bump = {"": math.degrees(plant.bump_stop_angle_rad)}
        return View(result=result, kind=self.kind, labels=list(bump), ride=metrics, limit=limit, psd=(f, psd),
                    wk_gain=wk, bump_stop_deg=bump, compute_s=time.perf_counter() - t0,
                    warnings=list(dict.fromkeys(str(w.message).splitlines()[0] for w in caught)))


def _signal_name(result):
    return "driver_acceleration_mps2" if "driver_acceleration_mps2" in result.signals else "bounce_acceleration_mps2"
