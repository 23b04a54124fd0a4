"""Torsion-bar stations: a trailing arm sprung by a torsion bar, with a rotary damper on the arm and/or a
telescopic damper between the hull and the arm (the suspension of the M113, the BMP family, the M1, the
Leopard 2, the CV90, the T-72).

A station file selects the family with ``type = "torsion-bar"`` in its ``[station]`` table::

    [station]
    type = "torsion-bar"
    sprung_mass_kg = 1100.0              # M (the single-station model's hull share; no part in a vehicle)
    unsprung_mass_kg = 110.0             # m_l, lumped at the wheel centre
    arm_length_m = 0.318                 # L
    arm_angle_rebound_deg = 40.0         # alpha_l, from the downward vertical
    track_stiffness_n_per_m = 1.0e6      # k_t
    bump_stop_deg = 50.0                 # required: a bar has no gas volume to end its stroke
    torsion_stiffness_nm_per_rad = 2.5e4 # k_theta of a linear bar ...
    torsion_preload_nm = 1.0e4           # ... and its moment at full rebound: T(phi) = T_0 + k_theta phi
    # torsion_moment_table = [[0.0, 1.0e4], [25.0, 2.1e4], [50.0, 3.3e4]]   # instead: [deg, N m], monotone (PCHIP)
    rotary_damping_nms_per_rad = 500.0   # a rotary damper on the arm, c_theta phi'; 0 or absent: none
    gravity_mps2 = 9.81                  # optional
    stop_stiffness_nm_per_rad = 1.0e6    # optional: default 10 k_t L^2

    [station.damper]                     # optional: a telescopic damper between a hull point and an arm point
    hull_point_m = [-0.59, 0.17]         # (x forward, z up) from the arm's pivot [m]
    arm_point_m = [-0.10, -0.24]         # at full rebound; it turns with the arm
    damping_ns_per_m = 2.0e4             # linear, or:
    # compression_damping_ns_per_m, extension_damping_ns_per_m, blowoff_force_n, blowoff_damping_ns_per_m
    # force_velocity_table = [[-1.0, -8000.0], [0.0, 0.0], [1.0, 4000.0]]   # [compression rate m/s, N]

The rebound stop sits at full rebound (phi = 0), the bump stop at ``bump_stop_deg``; both are the elastic
stops of the hydro-gas station. The controlled damper (what a semi-active command adds damping to, and
what the strut columns of a run report) is the telescopic damper where there is one, else the rotary
damper, carried as its equivalent at the wheel centre (travel L phi, lever L, c = c_theta / L^2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from functools import cached_property

import numpy as np

from .._checks import is_number
from .base import SHARED_KEYS, StationBase
from ..errors import ParameterError
from ..physics.laws import BilinearDamper, LinearDamper, TabulatedDamper
from ..physics.parts import TabulatedTorsionBar, TelescopicMount, TorsionBar, WheelMount

__all__ = ["TorsionBarStation", "TelescopicDamper", "torsion_station_from_mapping", "TORSION_KEYS"]

_DEG = math.radians
# file key -> (field, converter, required)
_KEYS = {
    **SHARED_KEYS,
    "bump_stop_deg": ("bump_stop_rad", _DEG, True),
    "torsion_stiffness_nm_per_rad": ("torsion_stiffness_nm_per_rad", float, False),
    "torsion_preload_nm": ("torsion_preload_nm", float, False),
    "rotary_damping_nms_per_rad": ("rotary_damping_nms_per_rad", float, False),
}
TORSION_KEYS = tuple(_KEYS) + ("torsion_moment_table", "damper", "type", "name", "source")
_RANGES = {
    "sprung_mass_kg": (0.0, False, "> 0"),
    "unsprung_mass_kg": (0.0, False, "> 0"),
    "arm_length_m": (0.0, False, "> 0"),
    "track_stiffness_n_per_m": (0.0, False, "> 0"),
    "torsion_stiffness_nm_per_rad": (0.0, False, "> 0"),
    "rotary_damping_nms_per_rad": (0.0, True, ">= 0"),
    "gravity_mps2": (0.0, False, "> 0"),
    "stop_stiffness_nm_per_rad": (0.0, False, "> 0"),
}
_DAMPER_NUMBERS = ("damping_ns_per_m", "compression_damping_ns_per_m", "extension_damping_ns_per_m",
                   "blowoff_force_n", "blowoff_damping_ns_per_m")
_DAMPER_KEYS = ("hull_point_m", "arm_point_m", "force_velocity_table") + _DAMPER_NUMBERS
#: Largest number of knots of a tabulated moment or damper (the compiled station row holds this many).
MAX_TABLE_KNOTS, MAX_DAMPER_KNOTS = 32, 16


@dataclass(frozen=True)
class TelescopicDamper:
    """A telescopic damper: hull point and arm point (x forward, z up from the pivot, the arm point at full
    rebound) [m], and its force law (:mod:`trackride.physics.laws`) on its compression rate."""

    hull_point_m: tuple
    arm_point_m: tuple
    law: object

    @cached_property
    def mount(self):
        return TelescopicMount(self.hull_point_m, self.arm_point_m)

    def to_file_mapping(self) -> dict:
        out = {"hull_point_m": list(self.hull_point_m), "arm_point_m": list(self.arm_point_m)}
        law = self.law
        if isinstance(law, LinearDamper):
            out["damping_ns_per_m"] = law.damping_ns_per_m
        elif isinstance(law, BilinearDamper):
            out["compression_damping_ns_per_m"] = law.compression_ns_per_m
            out["extension_damping_ns_per_m"] = law.extension_ns_per_m
            if math.isfinite(law.blowoff_force_n):
                out["blowoff_force_n"] = law.blowoff_force_n
                out["blowoff_damping_ns_per_m"] = law.blowoff_ns_per_m
        else:
            out["force_velocity_table"] = [[v, f] for v, f in zip(law.velocities_mps, law.forces_n)]
        return out


@dataclass(frozen=True)
class TorsionBarStation(StationBase):
    """One road-wheel station on a torsion bar (module docstring). SI units; validated once when built."""

    sprung_mass_kg: float
    unsprung_mass_kg: float
    arm_length_m: float
    arm_angle_rebound_rad: float
    track_stiffness_n_per_m: float
    bump_stop_rad: float
    torsion_stiffness_nm_per_rad: float | None = None
    torsion_preload_nm: float | None = None
    torsion_moment_table: tuple | None = None  # ((phi [rad], T [N m]), ...)
    rotary_damping_nms_per_rad: float = 0.0
    damper: TelescopicDamper | None = None
    gravity_mps2: float = 9.81
    stop_stiffness_nm_per_rad: float | None = None
    name: str = "torsion-bar station"
    source: str = ""
    track: object = dataclass_field(default=None, compare=False)
    standalone: bool = dataclass_field(default=True, compare=False, repr=False)

    type = "torsion-bar"
    #: The file key a user changes to move the static balance (named in statics errors).
    spring_key = "torsion_preload_nm"

    def __post_init__(self):
        for key, (field, conv, _) in _KEYS.items():
            value = getattr(self, field)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"{key} = {value!r}: must be a finite number", key=key, value=value)
            if field in _RANGES:
                lo, inclusive, allowed = _RANGES[field]
                if value < lo or (value == lo and not inclusive):
                    raise ParameterError(f"{key} = {value:.6g}: allowed {allowed}", key=key, value=value)
        a = self.arm_angle_rebound_rad
        if not 0.0 < a < math.pi:
            raise ParameterError(f"arm_angle_rebound_deg = {math.degrees(a):.6g}: allowed between 0 and 180 deg, "
                                 "exclusive", key="arm_angle_rebound_deg", value=math.degrees(a))
        if not 0.0 < self.bump_stop_rad < math.pi - a:
            raise ParameterError(
                f"bump_stop_deg = {math.degrees(self.bump_stop_rad):.6g}: allowed above 0 and below "
                f"{180.0 - math.degrees(a):.6g} deg (180 deg less arm_angle_rebound_deg: the arm must trail)",
                key="bump_stop_deg", value=math.degrees(self.bump_stop_rad))
        if self.torsion_moment_table is not None:
            if self.torsion_stiffness_nm_per_rad is not None or self.torsion_preload_nm is not None:
                raise ParameterError("torsion_moment_table: give it instead of torsion_stiffness_nm_per_rad and "
                                     "torsion_preload_nm, not with them", key="torsion_moment_table",
                                     value="with torsion_stiffness_nm_per_rad")
            self._check_table()
        elif self.torsion_stiffness_nm_per_rad is None:
            raise ParameterError("torsion_stiffness_nm_per_rad: missing (required unless torsion_moment_table is "
                                 "given)", key="torsion_stiffness_nm_per_rad", value=None)
        if self.damper is not None:
            self._check_damper()
        if self.standalone:
            _ = self.equilibrium

    def _check_table(self):
        t = self.torsion_moment_table
        if len(t) < 2 or len(t) > MAX_TABLE_KNOTS:
            raise ParameterError(f"torsion_moment_table: {len(t)} rows; allowed 2 to {MAX_TABLE_KNOTS}",
                                 key="torsion_moment_table", value=len(t))
        phi = np.array([r[0] for r in t])
        moment = np.array([r[1] for r in t])
        if np.any(np.diff(phi) <= 0.0):
            raise ParameterError("torsion_moment_table: the angles must increase strictly", key="torsion_moment_table",
                                 value=[math.degrees(p) for p in phi])
        if np.any(np.diff(moment) < 0.0):
            raise ParameterError("torsion_moment_table: the moments must not fall as the arm rises (a bar stiffens "
                                 "or holds)", key="torsion_moment_table", value=list(moment))
        if phi[0] > 0.0 or phi[-1] < self.bump_stop_rad:
            raise ParameterError(
                f"torsion_moment_table: covers {math.degrees(phi[0]):.4g} to {math.degrees(phi[-1]):.4g} deg; allowed: "
                f"a table over the whole stroke, 0 to bump_stop_deg = {math.degrees(self.bump_stop_rad):.4g} deg",
                key="torsion_moment_table", value=[math.degrees(phi[0]), math.degrees(phi[-1])])

    def _check_damper(self):
        mount = self.damper.mount
        for phi in np.linspace(0.0, self.bump_stop_rad, 201):
            (hx, hz), (ax, az) = mount.hull_point_m, mount.arm_point_m
            c, s = math.cos(phi), math.sin(phi)
            if math.hypot(c * ax + s * az - hx, -s * ax + c * az - hz) < 1e-3:
                raise ParameterError(f"damper: the hull point and the arm point come within 1 mm at "
                                     f"{math.degrees(phi):.2f} deg of arm rotation; allowed: a damper of positive length "
                                     "over the stroke", key="damper", value=[mount.hull_point_m, mount.arm_point_m])

    # ---- the parts -------------------------------------------------------------------------

    @cached_property
    def spring(self):
        """The bar: :class:`~trackride.physics.parts.TorsionBar` or its tabulated form."""
        if self.torsion_moment_table is not None:
            return TabulatedTorsionBar([r[0] for r in self.torsion_moment_table], [r[1] for r in self.torsion_moment_table])
        return TorsionBar(self.torsion_stiffness_nm_per_rad, self.torsion_preload_nm or 0.0)

    @cached_property
    def damper_mount(self):
        """Where the controlled damper acts: the telescopic damper's line, or the rotary damper at the wheel."""
        return self.damper.mount if self.damper is not None else WheelMount(self.arm_length_m)

    def damper_law(self):
        """The controlled damper's law: the telescopic damper's, or the rotary damper as c_theta / L^2 at the wheel."""
        if self.damper is not None:
            return self.damper.law
        return LinearDamper(self.rotary_damping_nms_per_rad / self.arm_length_m**2)

    @property
    def passive_rotary_damping_nms_per_rad(self) -> float:
        """Rotary damping that acts beside a telescopic damper [N m s/rad] (0 where it is the controlled damper)."""
        return self.rotary_damping_nms_per_rad if self.damper is not None else 0.0

    def spring_moment(self, phi, lever="constant"):
        """The bar's moment resisting bump [N m] at ``phi`` [rad] from full rebound (``lever`` plays no part)."""
        return self.spring.moment(phi)

    def spring_energy(self, phi):
        """The bar's potential from full rebound [J]."""
        return self.spring.energy(phi)

    def row_fields(self, eq, series_terms=5) -> dict:
        """This station's own fields of a compiled row (the bar and the controlled damper's mount); a bar's
        moment needs no series (``series_terms`` plays no part)."""
        out = self.spring.row_fields()
        out.update(self.damper_mount.row_fields())
        out["R_CROT"] = self.passive_rotary_damping_nms_per_rad
        out["R_LO"] = self.damper_mount.geometry(eq.phi_st_rad)[1]
        out["R_XST"] = eq.x_st_m
        out["R_TST"] = eq.moment_nm
        return out

    def static_fields(self, phi_st, lever):
        """(x_st [m], lever [m/rad], pressure [Pa]) at static: the controlled damper's compression coordinate
        and lever; no gas pressure."""
        x, lev = self.damper_mount.geometry(phi_st)
        return float(x), math.nan, math.nan

    # ---- as the hydro-gas station -------------------------------------------------------------

    @property
    def lever_arm_m(self):
        return None

    @property
    def lever_mismatch(self) -> float:
        return 0.0

    @cached_property
    def bump_stop_angle_rad(self) -> float:
        return self.bump_stop_rad

    def equilibrium_for(self, lever: str):
        """The static equilibrium (the same for both lever readings: the bar has no strut lever)."""
        from ..statics import _check_lever

        _check_lever(lever)
        return self.equilibrium

    def to_file_mapping(self) -> dict:
        out = {"type": self.type, "name": self.name, "source": self.source}
        for key, (field, conv, _) in _KEYS.items():
            value = getattr(self, field)
            if value is None:
                continue
            out[key] = math.degrees(value) if conv is _DEG else value
        if self.torsion_moment_table is not None:
            out["torsion_moment_table"] = [[math.degrees(p), m] for p, m in self.torsion_moment_table]
        if self.damper is not None:
            out["damper"] = self.damper.to_file_mapping()
        return out


def _number(origin, key, value):
    if not is_number(value):
        raise ParameterError(f"{origin}: {key} = {value!r}: must be a number", key=key, value=value)
    return float(value)


def _pairs(origin, key, value, max_rows):
    if not isinstance(value, list) or not all(isinstance(r, list) and len(r) == 2 for r in value):
        raise ParameterError(f"{origin}: {key} must be a list of [x, y] pairs", key=key, value=value)
    if not 2 <= len(value) <= max_rows:
        raise ParameterError(f"{origin}: {key}: {len(value)} rows; allowed 2 to {max_rows}", key=key, value=len(value))
    rows = [(_number(origin, key, a), _number(origin, key, b)) for a, b in value]
    if not all(math.isfinite(a) and math.isfinite(b) for a, b in rows):
        raise ParameterError(f"{origin}: {key}: every entry must be finite", key=key, value=value)
    return rows


def _damper_from_mapping(table, origin):
    where = f"{origin}: [station.damper]"
    if not isinstance(table, Mapping):
        raise ParameterError(f"{where} must be a table", key="damper", value=table)
    unknown = [k for k in table if k not in _DAMPER_KEYS]
    if unknown:
        raise ParameterError(f"{where}: unknown key {unknown[0]!r}; allowed keys: {', '.join(_DAMPER_KEYS)}",
                             key=unknown[0], value=table[unknown[0]])
    points = {}
    for key in ("hull_point_m", "arm_point_m"):
        v = table.get(key)
        if not isinstance(v, list) or len(v) != 2:
            raise ParameterError(f"{where}: {key} = {v!r}: allowed [x forward, z up] from the pivot [m]", key=key, value=v)
        points[key] = tuple(_number(where, key, c) for c in v)
        if not all(math.isfinite(c) for c in points[key]):
            raise ParameterError(f"{where}: {key} = {v!r}: must be finite", key=key, value=v)
    given = [k for k in ("damping_ns_per_m", "compression_damping_ns_per_m", "force_velocity_table") if k in table]
    if len(given) != 1:
        raise ParameterError(f"{where}: give exactly one law: damping_ns_per_m (linear), compression_damping_ns_per_m "
                             "with extension_damping_ns_per_m (bilinear), or force_velocity_table", key="damper",
                             value=given)
    nums = {k: _number(where, k, table[k]) for k in _DAMPER_NUMBERS if k in table}
    for k, v in nums.items():
        if not (math.isfinite(v) and v >= 0.0):
            raise ParameterError(f"{where}: {k} = {v!r}: allowed >= 0", key=k, value=v)
    if given[0] == "damping_ns_per_m":
        extra = [k for k in nums if k != "damping_ns_per_m"]
        if extra:
            raise ParameterError(f"{where}: {extra[0]} belongs to the bilinear law, not with damping_ns_per_m",
                                 key=extra[0], value=nums[extra[0]])
        law = LinearDamper(nums["damping_ns_per_m"])
    elif given[0] == "compression_damping_ns_per_m":
        if "extension_damping_ns_per_m" not in nums:
            raise ParameterError(f"{where}: extension_damping_ns_per_m missing (the bilinear law needs both rates)",
                                 key="extension_damping_ns_per_m", value=None)
        if ("blowoff_force_n" in nums) != ("blowoff_damping_ns_per_m" in nums):
            raise ParameterError(f"{where}: blowoff_force_n and blowoff_damping_ns_per_m go together",
                                 key="blowoff_force_n", value=nums.get("blowoff_force_n"))
        if min(nums["compression_damping_ns_per_m"], nums["extension_damping_ns_per_m"]) <= 0.0:
            raise ParameterError(f"{where}: the bilinear rates must be > 0", key="compression_damping_ns_per_m",
                                 value=nums["compression_damping_ns_per_m"])
        law = BilinearDamper(nums["compression_damping_ns_per_m"], nums["extension_damping_ns_per_m"],
                             nums.get("blowoff_force_n", math.inf), nums.get("blowoff_damping_ns_per_m", 0.0))
    else:
        rows = _pairs(where, "force_velocity_table", table["force_velocity_table"], MAX_DAMPER_KNOTS)
        v = np.array([r[0] for r in rows])
        f = np.array([r[1] for r in rows])
        if np.any(np.diff(v) <= 0.0) or np.any(np.diff(f) < 0.0) or np.any(f * v < 0.0):
            raise ParameterError(f"{where}: force_velocity_table must rise with velocity, strictly in velocity, with "
                                 "the force's sign that of the velocity (a damper only dissipates)",
                                 key="force_velocity_table", value=table["force_velocity_table"])
        if not np.any((v == 0.0) & (f == 0.0)):
            # rows of the right sign do not make the curve so: between [-1, -100] and [0.5, 10] the monotone
            # interpolant is still negative at +0.1 m/s, and below a first row at +0.2 m/s the line beyond is
            # positive at -0.05 m/s; a monotone curve through the origin takes the velocity's sign everywhere
            raise ParameterError(f"{where}: force_velocity_table has no row [0.0, 0.0]: the force must pass through "
                                 "the origin to take the velocity's sign between and beyond the rows (a damper only "
                                 "dissipates)", key="force_velocity_table", value=table["force_velocity_table"])
        law = TabulatedDamper(tuple(v), tuple(f))
    return TelescopicDamper(points["hull_point_m"], points["arm_point_m"], law)


def torsion_station_from_mapping(table, origin: str = "station", standalone: bool = True) -> TorsionBarStation:
    """Build a :class:`TorsionBarStation` from a ``[station]`` table with ``type = "torsion-bar"`` (file keys)."""
    unknown = [k for k in table if k not in TORSION_KEYS]
    if unknown:
        raise ParameterError(f"{origin}: unknown key {unknown[0]!r} in a torsion-bar [station]; allowed keys: "
                             f"{', '.join(TORSION_KEYS)}", key=unknown[0], value=table[unknown[0]])
    kwargs = {}
    for key, (field, conv, required) in _KEYS.items():
        if key not in table:
            if required:
                raise ParameterError(f"{origin}: missing key {key!r} in [station] (required for type = "
                                     "\"torsion-bar\")", key=key, value=None)
            continue
        kwargs[field] = conv(_number(origin, key, table[key]))
    if "torsion_moment_table" in table:
        rows = _pairs(origin, "torsion_moment_table", table["torsion_moment_table"], MAX_TABLE_KNOTS)
        kwargs["torsion_moment_table"] = tuple((math.radians(a), m) for a, m in rows)
    if "damper" in table:
        kwargs["damper"] = _damper_from_mapping(table["damper"], origin)
    for key in ("name", "source"):
        if key in table:
            if not isinstance(table[key], str):
                raise ParameterError(f"{origin}: {key} = {table[key]!r}: must be text", key=key, value=table[key])
            kwargs[key] = table[key]
    try:
        return TorsionBarStation(**kwargs, standalone=standalone)
    except ParameterError as exc:
        raise type(exc)(f"{origin}: {exc}", key=exc.key, value=exc.value) from None
