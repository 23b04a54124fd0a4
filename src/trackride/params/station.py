"""Station parameter sets: validation, presets and the TOML file format.

A station file has one ``[station]`` table whose keys carry their unit (angles in
degrees at this boundary only; the :class:`Station` object holds SI units, radians)::

    [station]
    name = "my-station"                # optional
    source = "where the numbers come from"   # optional
    sprung_mass_kg = 3700.0            # M
    unsprung_mass_kg = 300.0           # m_l
    arm_length_m = 0.50                # L
    arm_angle_rebound_deg = 55.0       # alpha_l, from the downward vertical
    crank_radius_m = 0.11              # L_c
    rod_length_m = 0.30                # L_p
    crank_angle_beta_deg = 40.0        # beta
    crank_angle_gamma_deg = 10.0       # gamma
    rod_angle_delta_deg = 15.0         # delta
    lever_arm_m = 0.1                  # L_o, optional: default f1(phi_st)
    piston_diameter_m = 0.10           # d
    gas_volume_m3 = 1.5e-3             # V_o
    polytropic_index = 1.4             # n
    charging_pressure_pa = 11.4e6      # P_reb
    damping_ns_per_m = 2.5e5           # c
    track_stiffness_n_per_m = 1.8e6    # k_t
    gravity_mps2 = 9.81                # optional
    bump_stop_deg = 60.0               # optional: default where V = 0.2 V_o
    stop_stiffness_nm_per_rad = 4.5e6  # optional: default 10 k_t L^2

Stops: the rebound stop sits at full rebound (phi = 0, x = 0), the bump stop at
``bump_stop_deg`` of arm rotation from full rebound. Both are elastic rotational springs
on the arm of stiffness ``stop_stiffness_nm_per_rad``; the default, 10 k_t L^2, makes a
stop ten times stiffer at the wheel than the track (a wheel-on-stop mode of a few tens
of Hz), stiff enough to hold the stroke and soft enough for an explicit integrator.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from dataclasses import field as dataclass_field
from functools import cached_property
from importlib import resources
from os import PathLike
from pathlib import Path

import numpy as np

from .._checks import is_file, is_number
from .base import SHARED_KEYS, StationBase
from ..errors import ParameterError

__all__ = ["Station", "STATION_TYPES", "load_station", "station_from_mapping", "PRESETS", "preset_names", "BUMP_STOP_VOLUME_FRACTION",
           "LeverMismatchWarning"]

#: Default bump stop: where the gas volume would fall to this fraction of V_o.
BUMP_STOP_VOLUME_FRACTION = 0.2
#: A given lever_arm_m further than this from f1(phi_st) gets a LeverMismatchWarning.
LEVER_WARN_FRACTION = 0.01


class LeverMismatchWarning(UserWarning):
    """A station's given L_o differs from its strut's true lever f1 at static equilibrium by more than 1 %."""


def _f1_text(station):
    from ..physics.kinematics import strut_lever_of

    return f"{float(strut_lever_of(station.equilibrium.phi_st_rad, station)):.4g} m"

# file key -> (Station field, converter to SI, required)
_DEG = math.radians
# (the keys every station family has are SHARED_KEYS', in this file's order)
_KEYS = {
    **{k: SHARED_KEYS[k] for k in ("sprung_mass_kg", "unsprung_mass_kg", "arm_length_m", "arm_angle_rebound_deg")},
    "crank_radius_m": ("crank_radius_m", float, True),
    "rod_length_m": ("rod_length_m", float, True),
    "crank_angle_beta_deg": ("crank_angle_beta_rad", _DEG, True),
    "crank_angle_gamma_deg": ("crank_angle_gamma_rad", _DEG, True),
    "rod_angle_delta_deg": ("rod_angle_delta_rad", _DEG, True),
    "lever_arm_m": ("lever_arm_m", float, False),
    "piston_diameter_m": ("piston_diameter_m", float, True),
    "gas_volume_m3": ("gas_volume_m3", float, True),
    "polytropic_index": ("polytropic_index", float, True),
    "charging_pressure_pa": ("charging_pressure_pa", float, True),
    "damping_ns_per_m": ("damping_ns_per_m", float, True),
    **{k: SHARED_KEYS[k] for k in ("track_stiffness_n_per_m", "gravity_mps2")},
    "bump_stop_deg": ("bump_stop_rad", _DEG, False),
    "stop_stiffness_nm_per_rad": SHARED_KEYS["stop_stiffness_nm_per_rad"],
}
_TEXT_KEYS = ("name", "source")

# Station field -> (lower, upper, lower inclusive, upper inclusive, allowed text, file key)
_RANGES = {
    "sprung_mass_kg": (0.0, math.inf, False, False, "> 0"),
    "unsprung_mass_kg": (0.0, math.inf, False, False, "> 0"),
    "arm_length_m": (0.0, math.inf, False, False, "> 0"),
    "arm_angle_rebound_rad": (0.0, math.pi, False, False, "between 0 and 180 deg, exclusive"),
    "crank_radius_m": (0.0, math.inf, False, False, "> 0"),
    "rod_length_m": (0.0, math.inf, False, False, "> 0"),
    "crank_angle_beta_rad": (-math.pi, math.pi, True, True, "between -180 and 180 deg"),
    "crank_angle_gamma_rad": (-math.pi, math.pi, True, True, "between -180 and 180 deg"),
    "rod_angle_delta_rad": (-math.pi / 2, math.pi / 2, False, False, "between -90 and 90 deg, exclusive"),
    "lever_arm_m": (0.0, math.inf, False, False, "> 0 (or absent: f1 at static equilibrium)"),
    "piston_diameter_m": (0.0, math.inf, False, False, "> 0"),
    "gas_volume_m3": (0.0, math.inf, False, False, "> 0"),
    "polytropic_index": (1.0, 2.0, True, True, "between 1 (isothermal) and 2"),
    "charging_pressure_pa": (0.0, math.inf, False, False, "> 0 (absolute pressure)"),
    "damping_ns_per_m": (0.0, math.inf, True, False, ">= 0"),
    "track_stiffness_n_per_m": (0.0, math.inf, False, False, "> 0"),
    "gravity_mps2": (0.0, math.inf, False, False, "> 0"),
    "bump_stop_rad": (0.0, math.pi, False, False, "between 0 and 180 deg, exclusive"),
    "stop_stiffness_nm_per_rad": (0.0, math.inf, False, False, "> 0"),
}
_FILE_KEY = {field: key for key, (field, _, _) in _KEYS.items()}
_IN_DEGREES = {field for key, (field, conv, _) in _KEYS.items() if conv is _DEG}


def _shown(field, value):
    """A value as the user wrote it: degrees for angles."""
    if value is None:
        return "None"
    return f"{math.degrees(value):.6g}" if field in _IN_DEGREES else f"{value:.6g}"


@dataclass(frozen=True)
class Station(StationBase):
    """One road-wheel station: hull share, trailing arm, hydro-gas strut, track. SI units.

    Built once and validated in full: ranges, the slider-crank of Eq. (1) over the
    whole stroke, the bump stop and the static equilibrium. Use :func:`load_station`
    to build one from a file or preset, and ``station.replace(**changes)`` for a
    variant (validated again).
    """

    sprung_mass_kg: float
    unsprung_mass_kg: float
    arm_length_m: float
    arm_angle_rebound_rad: float
    crank_radius_m: float
    rod_length_m: float
    crank_angle_beta_rad: float
    crank_angle_gamma_rad: float
    rod_angle_delta_rad: float
    piston_diameter_m: float
    gas_volume_m3: float
    polytropic_index: float
    charging_pressure_pa: float
    damping_ns_per_m: float
    track_stiffness_n_per_m: float
    lever_arm_m: float | None = None
    gravity_mps2: float = 9.81
    bump_stop_rad: float | None = None
    stop_stiffness_nm_per_rad: float | None = None
    name: str = "station"
    source: str = ""
    #: How the wheel and track filter the ground (a :class:`~trackride.envelope.TrackSpec`; None: point follower).
    track: object = dataclass_field(default=None, compare=False)
    #: False for a station placed on a vehicle: its single-station equilibrium (under ``sprung_mass_kg``, which
    #: plays no part there) is not a condition of its validity; the vehicle's statics set its load.
    standalone: bool = dataclass_field(default=True, compare=False, repr=False)

    def __post_init__(self):
        for f in fields(self):
            if f.name == "standalone":
                continue
            if f.name == "track":
                from ..terrain.envelope import TrackSpec

                if self.track is not None and not isinstance(self.track, TrackSpec):
                    raise ParameterError(f"track = {self.track!r}: must be a TrackSpec (a [track] table) or None",
                                         key="track", value=self.track)
                continue
            if f.name in _TEXT_KEYS:
                if not isinstance(getattr(self, f.name), str):
                    raise ParameterError(f"{f.name} = {getattr(self, f.name)!r}: must be text")
                continue
            value = getattr(self, f.name)
            key = _FILE_KEY[f.name]
            if value is None and f.name in ("lever_arm_m", "bump_stop_rad", "stop_stiffness_nm_per_rad"):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{key} = {value!r}: must be a number")
            if not math.isfinite(value):
                raise ParameterError(f"{key} = {value!r}: must be finite")
            lo, hi, lo_in, hi_in, allowed = _RANGES[f.name]
            if (value < lo or (value == lo and not lo_in)) or (value > hi or (value == hi and not hi_in)):
                raise ParameterError(f"{key} = {_shown(f.name, value)}: allowed {allowed}")
        if not math.isfinite(self.piston_area_m2) or not math.isfinite(self.gas_volume_m3 / self.piston_area_m2):
            raise ParameterError(f"piston_diameter_m = {self.piston_diameter_m:g}: the piston area overflows or "
                                 "the stroke V_o / A is not a finite length; allowed: a physical piston",
                                 key="piston_diameter_m", value=self.piston_diameter_m)
        # geometry over the stroke and the equilibrium; both raise ParameterError subclasses
        _ = self.bump_stop_angle_rad
        if not self.standalone:
            return
        _ = self.equilibrium
        if self.lever_mismatch > LEVER_WARN_FRACTION:
            import warnings

            warnings.warn(
                f"lever_arm_m = {self.lever_arm_m:g}: differs from the strut's true lever f1 = "
                f"{_f1_text(self)} at static equilibrium by "
                f"{100 * self.lever_mismatch:.1f} %; the paper's constant-lever model and the mechanism (multibody) "
                "then disagree for that reason alone (omit lever_arm_m to use f1 at static)",
                LeverMismatchWarning, stacklevel=4)

    type = "hydro-gas"
    #: The file key a user changes to move the static balance (named in statics errors).
    spring_key = "charging_pressure_pa"

    # ---- the parts ------------------------------------------------------------------

    def spring_moment(self, phi, lever="constant"):
        """The gas strut's moment about the pivot resisting bump [N m] at ``phi`` [rad] from full rebound, for the
        lever reading ``lever`` (Eqs. 4-9: F(x(phi)) L_o, or F f1(phi) with the mechanism's lever)."""
        from ..statics import gas_moment_at

        return gas_moment_at(phi, self, lever)

    def damper_law(self):
        """The strut damper's law: the paper's linear c x'."""
        from ..physics.laws import LinearDamper

        return LinearDamper(self.damping_ns_per_m)

    passive_rotary_damping_nms_per_rad = 0.0

    def static_fields(self, phi_st, lever):
        """(x_st [m], lever [m/rad], pressure [Pa]) at static: strut compression, the model's L_o (f1(phi_st) when
        derived or with the mechanism's lever), and the gas pressure."""
        from ..physics.gas_spring import gas_pressure_of
        from ..physics.kinematics import strut_compression_of, strut_lever_of

        x_st = float(strut_compression_of(phi_st, self))
        lever_m = float(strut_lever_of(phi_st, self)) if (self.lever_arm_m is None or lever == "mechanism") \
            else self.lever_arm_m
        return x_st, lever_m, float(gas_pressure_of(x_st, self))

    def row_fields(self, eq, series_terms=5) -> dict:
        """This station's own fields of a compiled row (:mod:`trackride.physics.assembly`): the slider-crank of
        Eq. (1), the gas spring of Eqs. (4)-(11) with ``series_terms`` binomial coefficients, and the strut as
        the damper's line."""
        import math as m

        from ..physics.gas_spring import binomial_coefficients
        from ..physics.kinematics import crank, strut_lever

        lc, lp, th0, delta = crank(self)
        h = 1e-6  # the small-angle limit of (f1 - f1_st) / phi_l: df1/dphi at static, central difference
        df1 = (strut_lever(eq.phi_st_rad + h, lc, lp, th0, delta) - strut_lever(eq.phi_st_rad - h, lc, lp, th0, delta)) / (2 * h)
        return {"R_SPRING": 0, "R_DGEOM": 0, "R_LC": lc, "R_LP": lp, "R_TH0": th0, "R_DELTA": delta,
                "R_COS_TH0": m.cos(th0), "R_SIN_TH0": m.sin(th0), "R_LP_SIN_D": lp * m.sin(delta),
                "R_LP_COS_D": lp * m.cos(delta), "R_AREA": self.piston_area_m2, "R_V0": self.gas_volume_m3,
                "R_N": self.polytropic_index, "R_PREB": self.charging_pressure_pa, "R_LO": eq.lever_arm_m,
                "R_TST": eq.moment_nm, "R_FST": eq.pressure_pa * self.piston_area_m2,
                "R_L2": self.gas_volume_m3 / self.piston_area_m2 - eq.x_st_m, "R_DF1": df1, "R_XST": eq.x_st_m,
                "R_COEF": binomial_coefficients(self.polytropic_index, series_terms)}

    # ---- derived quantities -------------------------------------------------------

    @cached_property
    def piston_area_m2(self) -> float:
        """Piston area A = pi d^2 / 4 [m^2] (Eq. 5; :func:`trackride.physics.gas_spring.piston_area`)."""
        from ..physics.gas_spring import piston_area

        return piston_area(self.piston_diameter_m)

    @cached_property
    def bump_stop_angle_rad(self) -> float:
        """Arm rotation of the bump stop from full rebound [rad] (given, or where V = 0.2 V_o)."""
        return _check_stroke(self)

    @cached_property
    def bump_stop_compression_m(self) -> float:
        """Strut compression at the bump stop [m]."""
        from ..physics.kinematics import strut_compression_of

        return float(strut_compression_of(self.bump_stop_angle_rad, self))

    def equilibrium_for(self, lever: str):
        """Static equilibrium for ``lever`` = "constant" (the paper's L_o) or "mechanism" (f1)."""
        if lever == "constant":
            return self.equilibrium
        return self._mechanism_equilibrium

    @cached_property
    def _mechanism_equilibrium(self):
        from ..statics import equilibrium

        return equilibrium(self, "mechanism")

    @cached_property
    def lever_mismatch(self) -> float:
        """Relative difference of a given L_o from f1 at static equilibrium (0 when L_o is derived)."""
        if self.lever_arm_m is None:
            return 0.0
        from ..physics.kinematics import strut_lever_of

        f1 = float(strut_lever_of(self.equilibrium.phi_st_rad, self))
        return abs(self.lever_arm_m - f1) / f1

    def to_file_mapping(self) -> dict:
        """The station as a ``[station]`` table of the file format (degrees, unit-named keys)."""
        out = {"name": self.name, "source": self.source}
        for key, (field, conv, _) in _KEYS.items():
            value = getattr(self, field)
            if value is None:
                continue
            out[key] = math.degrees(value) if conv is _DEG else value
        return out


def _check_stroke(station: Station) -> float:
    """Check Eq. (1) over the stroke and return the bump-stop rotation [rad].

    The mechanism must be assembled (the square root of Eq. (1) positive) and the strut
    must compress monotonically (f1 > 0) from full rebound to the bump stop. On the way
    to the dead point where the square root goes negative, f1 always falls through zero
    first (f1 -> -inf there), so both are reported.
    """
    from .._roots import brent_root

    from ..physics.kinematics import rod_offset_of as rod_offset
    from ..physics.kinematics import strut_compression_of as strut_compression
    from ..physics.kinematics import strut_lever_of as strut_lever

    s = station
    x_limit = (1.0 - BUMP_STOP_VOLUME_FRACTION) * s.gas_volume_m3 / s.piston_area_m2
    end = s.bump_stop_rad if s.bump_stop_rad is not None else math.pi
    grid = np.linspace(0.0, end, 20001)
    assembled = np.abs(rod_offset(grid, s)) < s.rod_length_m
    bad = ~assembled | ~(strut_lever(grid, s) > 0.0)
    x = strut_compression(grid, s)
    first_bad = int(np.argmax(bad)) if bad.any() else None
    if s.bump_stop_rad is None:
        reach = np.nonzero(x >= x_limit)[0]
        if reach.size and reach[0] == 0:
            raise ParameterError(
                f"crank_radius_m = {s.crank_radius_m:g}, rod_length_m = {s.rod_length_m:g}: Eq. (1) gives a "
                f"compression of {x[0]:.3g} m at full rebound (it must be 0; the lengths are too far apart for "
                "double precision); allowed: a physical slider-crank", key="rod_length_m", value=s.rod_length_m)
        if reach.size and (first_bad is None or reach[0] < first_bad):
            i = int(reach[0])
            return float(brent_root(lambda p: float(strut_compression(p, s)) - x_limit, grid[i - 1], grid[i], xtol=1e-14))
        stroke = (
            f"before the gas volume falls to {BUMP_STOP_VOLUME_FRACTION:.0%} of gas_volume_m3 "
            f"(x = {x_limit:.4g} m, the default bump stop)"
        )
    else:
        stroke = f"inside the stroke to bump_stop_deg = {math.degrees(end):g}"
    if first_bad is not None:
        where = f"f1 <= 0 (x stops growing) at {math.degrees(grid[first_bad]):.2f} deg of arm rotation"
        if not assembled.all():
            where += f" and the square root of Eq. (1) goes negative at {math.degrees(grid[np.argmin(assembled)]):.2f} deg"
        raise ParameterError(
            f"crank_radius_m = {s.crank_radius_m:g}, rod_length_m = {s.rod_length_m:g}, "
            f"rod_angle_delta_deg = {math.degrees(s.rod_angle_delta_rad):g}: the slider-crank of Eq. (1) "
            f"reaches its dead point, {where}, {stroke}; allowed: a mechanism that compresses the strut "
            "over the whole stroke (or a smaller bump_stop_deg)"
        )
    if s.bump_stop_rad is None:
        raise ParameterError(
            f"bump_stop_deg absent: the strut reaches only x = {np.max(x):.4g} m in 180 deg of arm rotation, {stroke}; "
            "allowed: give bump_stop_deg, or a geometry that reaches the default"
        )
    if x[-1] >= s.gas_volume_m3 / s.piston_area_m2:
        raise ParameterError(
            f"bump_stop_deg = {math.degrees(end):g}: the strut compression there ({x[-1]:.4g} m) exhausts "
            f"gas_volume_m3 = {s.gas_volume_m3:g}; allowed: a bump stop with gas volume left"
        )
    return float(end)


def _brief(value) -> str:
    """repr of a value, cut to a length a one-line message can carry."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def station_from_mapping(table, origin: str = "station", standalone: bool = True) -> Station:
    """Build a :class:`Station` from a ``[station]`` table (file keys, degrees).

    ``origin`` names the file or preset in error messages; ``standalone=False`` builds a station for a
    vehicle (:attr:`Station.standalone`). Numbers may be any real
    type (Python or NumPy scalars). Errors carry the offending file key and value in
    their ``key`` and ``value`` attributes.
    """
    if not isinstance(table, Mapping):
        raise ParameterError(f"{origin}: [station] must be a table, got {type(table).__name__}", key="station", value=table)
    kind = table.get("type", "hydro-gas")
    if kind == "torsion-bar":
        from .torsion_bar import torsion_station_from_mapping

        return torsion_station_from_mapping(table, origin, standalone)
    if kind != "hydro-gas":
        raise ParameterError(f"{origin}: type = {kind!r}: allowed \"hydro-gas\" (the default) or \"torsion-bar\"",
                             key="type", value=kind)
    table = {k: v for k, v in table.items() if k != "type"}
    unknown = [k for k in table if k not in _KEYS and k not in _TEXT_KEYS]
    if unknown:
        allowed = ", ".join(list(_KEYS) + list(_TEXT_KEYS))
        raise ParameterError(f"{origin}: unknown key {unknown[0]!r} in [station]; allowed keys: {allowed}",
                             key=unknown[0], value=table[unknown[0]])
    kwargs = {}
    for key, (field, conv, required) in _KEYS.items():
        if key not in table:
            if required:
                raise ParameterError(f"{origin}: missing key {key!r} in [station] (required)", key=key, value=None)
            continue
        value = table[key]
        if not is_number(value):
            raise ParameterError(f"{origin}: {key} = {_brief(value)}: must be a number", key=key, value=value)
        try:
            kwargs[field] = conv(float(value))
        except OverflowError:  # an integer beyond the float range
            raise ParameterError(f"{origin}: {key} = {_brief(value)}: too large for a float", key=key, value=value) from None
    for key in _TEXT_KEYS:
        if key in table:
            if not isinstance(table[key], str):
                raise ParameterError(f"{origin}: {key} = {table[key]!r}: must be text", key=key, value=table[key])
            kwargs[key] = table[key]
    try:
        return Station(**kwargs, standalone=standalone)
    except ParameterError as exc:
        key, value = exc.key, exc.value
        if key is None:
            # Station names the file key first ("key = value: ..."); the geometry checks name several keys, the first counts
            msg = str(exc)
            named = [k for k in table if msg.startswith(f"{k} = ") or f" {k} = " in msg]
            if named:
                key = min(named, key=lambda k: msg.find(f"{k} = "))
                value = table[key]
        raise type(exc)(f"{origin}: {exc}", key=key, value=value) from None


def preset_names() -> list[str]:
    """Names of the shipped station presets."""
    folder = resources.files("trackride") / "data" / "presets"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


PRESETS = tuple(preset_names())


def load_station(path_or_preset) -> Station:
    """A validated station from a TOML file path, a preset name (e.g. ``"representative-mbt"``),
    a Station, or a mapping holding the ``[station]`` table itself (or a document with one).
    """
    if isinstance(path_or_preset, STATION_TYPES):
        return path_or_preset
    if isinstance(path_or_preset, Mapping):
        doc = path_or_preset
        if "station" in doc and isinstance(doc["station"], Mapping):
            return _station_document(doc, "station mapping")
        return station_from_mapping(doc, "station mapping")
    if not isinstance(path_or_preset, (str, PathLike)):
        raise ParameterError(
            f"station = {path_or_preset!r}: must be a Station, a mapping (a [station] table), a TOML file path "
            f"or a preset name ({', '.join(PRESETS)})", key="station", value=path_or_preset)
    text = str(path_or_preset)
    if text in PRESETS:
        data = (resources.files("trackride") / "data" / "presets" / f"{text}.toml").read_text(encoding="utf-8")
        origin = f"preset {text!r}"
    else:
        path = Path(text)
        if not is_file(path):
            raise ParameterError(
                f"station = {text[:200]!r}: no such file, and not a preset (presets: {', '.join(PRESETS)})",
                key="station", value=path_or_preset,
            )
        try:
            data = path.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise ParameterError(f"{path}: not UTF-8 text (byte {exc.start}); a station file is UTF-8 TOML",
                                 key="station", value=str(path)) from None
        except OSError as exc:
            raise ParameterError(f"{path}: cannot be read ({exc.strerror})", key="station", value=str(path)) from None
        origin = str(path)
    try:
        doc = tomllib.loads(data)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{origin}: not valid TOML ({str(exc).splitlines()[0]})", key="station", value=origin) from None
    return _station_document(doc, origin)


def _station_document(doc, origin: str) -> Station:
    """The station of a parsed document: one ``[station]`` table and an optional ``[track]`` table."""
    extra = [k for k in doc if k not in ("station", "track")]
    if "station" not in doc:
        raise ParameterError(f"{origin}: no [station] table", key="station", value=None)
    if extra:
        raise ParameterError(f"{origin}: unknown table or key {extra[0]!r} (allowed: [station] and [track])",
                             key=extra[0], value=doc[extra[0]])
    station = station_from_mapping(doc["station"], origin)
    if "track" in doc:
        from ..terrain.envelope import TrackSpec

        station = replace(station, track=TrackSpec.from_mapping(doc["track"], origin))
    return station


from .torsion_bar import TorsionBarStation  # noqa: E402  (the second family; it imports nothing of this module)

#: The station families a file's ``type`` selects: hydro-gas (:class:`Station`) and torsion-bar.
STATION_TYPES = (Station, TorsionBarStation)
