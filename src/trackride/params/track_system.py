"""The track as a system: a vehicle file's ``[vehicle.track]`` table (docs/track.md, docs/formats.md).

Two parts, either or both:

* the **contact** under each road wheel (``[vehicle.track.contact]``): a spring and a damper in parallel between
  the wheel and the ground through the track, unilateral (:class:`~trackride.physics.laws.LossyContact`, or
  :class:`~trackride.physics.laws.TabulatedContact` for a force-deflection table). It replaces each station's
  linear track spring.
* the **belt** round sprocket, road wheels, idler and rollers (:mod:`trackride.physics.belt`), its tensioner
  (``[vehicle.track.tensioner]``) and its mass from its shoes.

Geometry is in the belt frame: x forward from the hull's CG, z up from the line of the road-wheel centres at static
[m]; both sides alike (the road wheels are each side's stations). With a belt that has mass the vehicle's
``hull_mass_kg`` and inertias are the hull's without its belts: the share of each belt that moves with the hull
(:func:`belt_mass_properties`) is added to them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError

__all__ = ["TrackSystem", "Belt", "Tensioner", "track_system_from_mapping", "belt_loop", "belt_mass_properties"]

_TENSIONER_KEYS = {"kind", "force_n", "stiffness_n_per_m", "damping_ns_per_m", "direction", "axial_stiffness_n",
                   "static_tension_n"}
_CONTACT_KEYS = {"stiffness_n_per_m", "damping_ns_per_m", "deflection_m", "force_n"}
_BELT_KEYS = {"road_wheel_radius_m", "sprocket_m", "sprocket_radius_m", "idler_m", "idler_radius_m", "rollers_m",
              "roller_radius_m", "shoe_mass_kg", "shoe_pitch_m", "shoes", "sprocket_spin_inertia_kgm2",
              "idler_spin_inertia_kgm2", "road_wheel_spin_inertia_kgm2", "source"}


@dataclass(frozen=True)
class Tensioner:
    """The belt's tensioner: ``kind`` "constant" (force ``force_n`` [N] along ``direction``, damping [N s/m]), "spring" (force
    ``force_n`` [N] with the idler at its file place, stiffness [N/m], damping [N s/m]) or "locked" (the idler
    fixed; the belt elastic of ``axial_stiffness_n`` EA [N] at ``static_tension_n`` [N] at rest, or at the
    tension its shoes' length gives). ``direction``: the unit vector (x, z) along which it pushes the idler to
    tension the belt."""

    kind: str
    direction: tuple
    force_n: float = 0.0
    stiffness_n_per_m: float = 0.0
    damping_ns_per_m: float = 0.0
    axial_stiffness_n: float = math.inf
    static_tension_n: float | None = None


@dataclass(frozen=True)
class Belt:
    """One belt per side round sprocket, road wheels, idler and rollers (belt frame [m]), its shoes and tensioner."""

    road_wheel_radius_m: float
    sprocket_m: tuple
    sprocket_radius_m: float
    idler_m: tuple
    idler_radius_m: float
    tensioner: Tensioner
    rollers_m: tuple = ()
    roller_radius_m: float = 0.0
    shoe_mass_kg: float = 0.0
    shoe_pitch_m: float | None = None
    #: shoes per belt, (left, right); None: the belt's length is its loop's at static (the idler where the file has it)
    shoes: tuple | None = None
    sprocket_spin_inertia_kgm2: float = 0.0
    idler_spin_inertia_kgm2: float = 0.0
    road_wheel_spin_inertia_kgm2: float = 0.0
    source: str = ""

    def length_m(self, side: int):
        """The belt's length [m] on side 0 (left) or 1 (right) from its shoes, or None."""
        return None if self.shoes is None else self.shoes[side] * self.shoe_pitch_m


@dataclass(frozen=True)
class TrackSystem:
    """A vehicle's ``[vehicle.track]``: its contact law (or None: the stations' track springs) and its belt (or None)."""

    contact: object = None
    belt: Belt | None = None
    mapping: dict = field(default_factory=dict, compare=False)
    #: each station's own track stiffness [N/m] before the contact's replaced it (``Vehicle.without_track_system``)
    station_track_stiffness: tuple = field(default=(), compare=False)


def _num(where, key, value, allowed="finite", positive=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or (
            positive and value <= 0) or (allowed == ">= 0" and value < 0):
        raise ParameterError(f"{where}: {key} = {value!r}: allowed {'> 0' if positive else allowed}", key=key,
                             value=value)
    return float(value)


def _point(where, key, value):
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ParameterError(f"{where}: {key} = {value!r}: allowed [x, z] in metres", key=key, value=value)
    return (_num(where, key, value[0]), _num(where, key, value[1]))


def _unknown(where, table, allowed):
    bad = [k for k in table if k not in allowed]
    if bad:
        raise ParameterError(f"{where}: unknown key {bad[0]!r}; allowed keys: {', '.join(sorted(allowed))}", key=bad[0],
                             value=table[bad[0]])


def _contact(where, table):
    from ..physics.laws import LossyContact, TabulatedContact

    _unknown(where, table, _CONTACT_KEYS)
    c = _num(where, "damping_ns_per_m", table.get("damping_ns_per_m", 0.0), ">= 0")
    if "deflection_m" in table or "force_n" in table:
        if "stiffness_n_per_m" in table:
            raise ParameterError(f"{where}: stiffness_n_per_m with a table (deflection_m, force_n): give one of the two",
                                 key="stiffness_n_per_m", value=table["stiffness_n_per_m"])
        x, f = table.get("deflection_m"), table.get("force_n")
        if not isinstance(x, list) or not isinstance(f, list) or len(x) != len(f) or not 2 <= len(x) <= 32:
            raise ParameterError(f"{where}: deflection_m and force_n must be lists of the same length, 2 to 32 knots",
                                 key="deflection_m", value=x)
        x = [_num(where, "deflection_m", v) for v in x]
        f = [_num(where, "force_n", v) for v in f]
        if x[0] != 0.0 or f[0] != 0.0 or any(b <= a for a, b in zip(x, x[1:])) or any(b <= a for a, b in zip(f, f[1:])):
            raise ParameterError(f"{where}: the contact table must start at (0, 0) and rise in both deflection_m and "
                                 f"force_n (got deflection_m = {x}, force_n = {f})", key="force_n", value=f)
        return TabulatedContact(tuple(x), tuple(f), c)
    if "stiffness_n_per_m" not in table:
        raise ParameterError(f"{where}: missing stiffness_n_per_m (or a table: deflection_m, force_n)",
                             key="stiffness_n_per_m", value=None)
    return LossyContact(_num(where, "stiffness_n_per_m", table["stiffness_n_per_m"], positive=True), c)


def _tensioner(where, table):
    from ..physics.belt import TENSIONER_KINDS

    _unknown(where, table, _TENSIONER_KEYS)
    kind = table.get("kind")
    if kind not in TENSIONER_KINDS:
        raise ParameterError(f"{where}: kind = {kind!r}: allowed {', '.join(TENSIONER_KINDS)}", key="kind", value=kind)
    if "direction" not in table:
        raise ParameterError(f"{where}: missing direction = [x, z] (the way the tensioner pushes the idler to tension "
                             "the belt)", key="direction", value=None)
    ex, ez = _point(where, "direction", table["direction"])
    norm = math.hypot(ex, ez)
    if norm == 0.0:
        raise ParameterError(f"{where}: direction = {table['direction']!r}: allowed a non-zero vector [x, z]",
                             key="direction", value=table["direction"])
    kw = {"kind": kind, "direction": (ex / norm, ez / norm)}
    need = {"constant": ("force_n",), "spring": ("force_n", "stiffness_n_per_m"), "locked": ("axial_stiffness_n",)}[kind]
    for key in need:
        if key not in table:
            raise ParameterError(f"{where}: kind = {kind!r} needs {key}", key=key, value=None)
    if "force_n" in table:
        kw["force_n"] = _num(where, "force_n", table["force_n"], ">= 0")
    for key, kinds in (("stiffness_n_per_m", ("spring",)), ("damping_ns_per_m", ("spring", "constant"))):
        if key in table:
            if kind not in kinds:
                raise ParameterError(f"{where}: {key} is a {' or '.join(kinds)} tensioner's (kind = {kind!r})", key=key,
                                     value=table[key])
            kw[key] = _num(where, key, table[key], ">= 0")
    if "axial_stiffness_n" in table:
        if kind != "locked":
            raise ParameterError(f"{where}: axial_stiffness_n is a locked tensioner's belt (kind = {kind!r}: the belt "
                                 "is inextensible behind a moving idler)", key="axial_stiffness_n",
                                 value=table["axial_stiffness_n"])
        kw["axial_stiffness_n"] = _num(where, "axial_stiffness_n", table["axial_stiffness_n"], positive=True)
    if "static_tension_n" in table:
        if kind != "locked":
            raise ParameterError(f"{where}: static_tension_n is a locked tensioner's (kind = {kind!r}: the tensioner's "
                                 "force sets the tension)", key="static_tension_n", value=table["static_tension_n"])
        kw["static_tension_n"] = _num(where, "static_tension_n", table["static_tension_n"], ">= 0")
    return Tensioner(**kw)


def track_system_from_mapping(table, origin="vehicle"):
    """A :class:`TrackSystem` from a ``[vehicle.track]`` table; ``origin`` names the file in errors."""
    where = f"{origin} [vehicle.track]"
    if not isinstance(table, dict):
        raise ParameterError(f"{where}: must be a table", key="vehicle.track", value=table)
    _unknown(where, table, _BELT_KEYS | {"contact", "tensioner"})
    contact = _contact(f"{where[:-1]}.contact]", table["contact"]) if "contact" in table else None
    belt = None
    belt_keys = [k for k in table if k not in ("contact", "source")]
    if belt_keys:
        for key in ("road_wheel_radius_m", "sprocket_m", "sprocket_radius_m", "idler_m", "idler_radius_m", "tensioner"):
            if key not in table:
                raise ParameterError(f"{where}: a belt needs {key} (has {', '.join(belt_keys)})", key=key, value=None)
        kw = {"tensioner": _tensioner(f"{where[:-1]}.tensioner]", table["tensioner"]),
              "sprocket_m": _point(where, "sprocket_m", table["sprocket_m"]),
              "idler_m": _point(where, "idler_m", table["idler_m"])}
        for key in ("road_wheel_radius_m", "sprocket_radius_m", "idler_radius_m"):
            kw[key] = _num(where, key, table[key], positive=True)
        rollers = table.get("rollers_m", [])
        if not isinstance(rollers, list):
            raise ParameterError(f"{where}: rollers_m = {rollers!r}: allowed a list of [x, z]", key="rollers_m", value=rollers)
        kw["rollers_m"] = tuple(_point(where, "rollers_m", p) for p in rollers)
        if kw["rollers_m"]:
            kw["roller_radius_m"] = _num(where, "roller_radius_m", table.get("roller_radius_m"), positive=True)
        for key in ("shoe_mass_kg", "sprocket_spin_inertia_kgm2", "idler_spin_inertia_kgm2", "road_wheel_spin_inertia_kgm2"):
            if key in table:
                kw[key] = _num(where, key, table[key], ">= 0")
        if "shoe_pitch_m" in table:
            kw["shoe_pitch_m"] = _num(where, "shoe_pitch_m", table["shoe_pitch_m"], positive=True)
        if "shoes" in table:
            shoes = table["shoes"]
            shoes = [shoes, shoes] if isinstance(shoes, int) and not isinstance(shoes, bool) else shoes
            if not isinstance(shoes, list) or len(shoes) != 2 or not all(
                    isinstance(s, int) and not isinstance(s, bool) and s > 0 for s in shoes):
                raise ParameterError(f"{where}: shoes = {table['shoes']!r}: allowed a whole number of shoes per belt, or "
                                     "[left, right]", key="shoes", value=table["shoes"])
            kw["shoes"] = tuple(shoes)
        if (kw.get("shoe_mass_kg", 0.0) > 0 or "shoes" in kw) and "shoe_pitch_m" not in kw:
            raise ParameterError(f"{where}: shoe_mass_kg and shoes need shoe_pitch_m (the shoes' spacing along the belt)",
                                 key="shoe_pitch_m", value=None)
        kw["source"] = str(table.get("source", ""))
        belt = Belt(**kw)
    if contact is None and belt is None:
        raise ParameterError(f"{where}: empty: give a [vehicle.track.contact] table, a belt, or both", key="vehicle.track",
                             value=table)
    return TrackSystem(contact=contact, belt=belt, mapping=dict(table))


def belt_loop(belt: Belt, wheels_x):
    """One side's loop in loop order (docs/track.md): (centres (n, 2) [m], radii (n,) [m], convex (n,) 1.0 / 0.0,
    station slots (n,): the index into ``wheels_x`` of a road wheel, -1 for a hull-fixed circle, index of the
    idler). ``wheels_x``: that side's static wheel centres' x [m] in the order of its stations."""
    order = np.argsort(wheels_x)  # rear to front
    ends = [("sprocket", belt.sprocket_m, belt.sprocket_radius_m), ("idler", belt.idler_m, belt.idler_radius_m)]
    rear, front = sorted(ends, key=lambda e: e[1][0])
    if not rear[1][0] < min(wheels_x) or not front[1][0] > max(wheels_x):
        raise ParameterError(f"[vehicle.track]: sprocket_m and idler_m at x = {belt.sprocket_m[0]:g} and {belt.idler_m[0]:g} m "
                             f"must lie beyond the road wheels (x {min(wheels_x):g} to {max(wheels_x):g} m), one at each end",
                             key="sprocket_m", value=belt.sprocket_m)
    circles = [(rear[1], rear[2], 1.0, -1, rear[0])]
    circles += [((float(wheels_x[k]), 0.0), belt.road_wheel_radius_m, 0.0, int(k), "wheel") for k in order]
    circles.append((front[1], front[2], 1.0, -1, front[0]))
    for p in sorted(belt.rollers_m, key=lambda p: -p[0]):  # front to rear along the top
        circles.append((p, belt.roller_radius_m, 1.0, -1, "roller"))
    centres = np.array([c[0] for c in circles], dtype=float)
    radii = np.array([c[1] for c in circles], dtype=float)
    convex = np.array([c[2] for c in circles], dtype=float)
    slots = np.array([c[3] for c in circles], dtype=int)
    idler = [c[4] for c in circles].index("idler")
    return centres, radii, convex, slots, idler


def belt_mass_properties(belt: Belt, centres, radii, convex, cg_height_m, n_wheels, side_y_m):
    """The share of one belt that moves with the hull: (riding mass [kg], pitch inertia about the CG [kg m^2],
    roll inertia [kg m^2], the riding shoes' centre x [m], the loop's length [m]).

    The shoes (``shoe_mass_kg`` every ``shoe_pitch_m`` along the loop at static) on the lower run, below the road
    wheels, lie still on the ground. As the hull pitches at theta' about its CG, the loop circulates round the
    lower run at h theta' (h = cg_height_m + road_wheel_radius_m, the lower run's depth below the CG), and every
    shoe off the ground moves at the hull's omega x r plus that circulation along the belt; their kinetic energy
    (cross terms included), with the sprocket, idler and road wheels spinning at theta' (1 - h / r), gives the
    pitch inertia. In bounce the shoes above the sprocket's and idler's centres rise with the hull and those on
    the inclines in proportion to their height above the lower run. Neglected: the top run's sag and the shoes'
    own rotation.
    """
    from scipy.spatial import ConvexHull

    if belt.shoe_mass_kg == 0.0:
        return 0.0, 0.0, 0.0, 0.0, math.nan
    if cg_height_m is None:
        raise ParameterError("[vehicle.track]: shoe_mass_kg > 0 needs cg_height_m in [vehicle] (the belt's share of the "
                             "hull's pitch inertia depends on its height below the CG)", key="cg_height_m", value=None)
    ang = np.linspace(0.0, 2.0 * np.pi, 2000, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    pts = np.vstack([c + r * ring for c, r in zip(centres, radii)])
    loop = pts[ConvexHull(pts).vertices]  # counter-clockwise in (x, z)
    seg = np.diff(np.vstack([loop, loop[:1]]), axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    s_cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    length = float(s_cum[-1])
    n_shoes = int(round(length / belt.shoe_pitch_m))
    s_shoe = (np.arange(n_shoes) + 0.5) * length / n_shoes
    idx = np.searchsorted(s_cum, s_shoe, side="right") - 1
    pos = loop[idx] + ((s_shoe - s_cum[idx]) / seg_len[idx])[:, None] * seg[idx]
    tangent = seg[idx] / seg_len[idx][:, None]
    z_line = -belt.road_wheel_radius_m
    h = cg_height_m + belt.road_wheel_radius_m
    r = pos - np.array([0.0, cg_height_m])
    on_ground = pos[:, 1] < z_line + 1e-6
    v = np.column_stack([r[:, 1], -r[:, 0]]) + h * tangent  # pitch rate 1 rad/s, nose down, plus circulation
    inertia = belt.shoe_mass_kg * float(np.sum(v[~on_ground] ** 2))
    inertia += belt.sprocket_spin_inertia_kgm2 * (1 - h / belt.sprocket_radius_m) ** 2
    inertia += belt.idler_spin_inertia_kgm2 * (1 - h / belt.idler_radius_m) ** 2
    inertia += n_wheels * belt.road_wheel_spin_inertia_kgm2 * (1 - h / belt.road_wheel_radius_m) ** 2
    # rising with the hull in bounce: above the sprocket's and idler's centres all, on the inclines by height
    rear = centres[0]
    front = centres[int(np.argmax(np.where(convex > 0.5, centres[:, 0], -np.inf)))]
    z_top = np.where(np.abs(pos[:, 0] - front[0]) < np.abs(pos[:, 0] - rear[0]), front[1], rear[1])
    share = np.clip((pos[:, 1] - z_line) / np.maximum(z_top - z_line, 1e-9), 0.0, 1.0)
    riding = float(np.sum(share)) * belt.shoe_mass_kg
    x_c = float(np.sum(share * pos[:, 0]) / np.sum(share)) if np.sum(share) > 0 else 0.0
    return riding, inertia, riding * side_y_m ** 2, x_c, length


@dataclass(frozen=True)
class BeltStatics:
    """One side's belt at static (the wheels at their static centres (x_i, 0)): the loop with the idler where it
    rests (centres, radii, convex, slots, idler index), its length L_0 [m], dL/ds g [-], the tension T_st [N], the
    tensioner's force at static F_0 [N] (constant, spring) or the belt's static tension T_0 [N] (locked), and each
    road wheel's belt force (by slot: (n_wheels, 2) [N], T (t_out - t_in))."""

    centres: np.ndarray
    radii: np.ndarray
    convex: np.ndarray
    slots: np.ndarray
    idler: int
    length_m: float
    g: float
    tension_n: float
    force_at_static_n: float
    wheel_forces_n: np.ndarray


def _loop(centres, radii, convex):
    from ..physics.belt import loop_length

    gx, gz = np.empty(len(radii)), np.empty(len(radii))
    length = loop_length(np.ascontiguousarray(centres[:, 0]), np.ascontiguousarray(centres[:, 1]), radii, convex, gx, gz)
    return float(length), gx, gz


def _check_wraps(centres, radii, convex, where):
    """Refuse a sprocket, idler or roller the belt would not wrap from outside at static (one inside the loop: it
    would not touch the belt; one on a straight run, turning it by nothing, is allowed)."""
    from ..physics.belt import belt_span

    n = len(radii)
    t = [belt_span(*centres[j], radii[j], *centres[(j + 1) % n], radii[(j + 1) % n])[:2] for j in range(n)]
    for k in range(n):
        ti, to = t[k - 1], t[k]
        if convex[k] > 0.5 and not ti[0] * to[1] - ti[1] * to[0] > -1e-9:
            raise ParameterError(f"{where}: the circle at ({centres[k][0]:g}, {centres[k][1]:g}) m (r {radii[k]:g} m) lies "
                                 "inside the belt's loop at static: a sprocket, idler or roller must be wrapped from "
                                 "outside", key="rollers_m", value=tuple(centres[k]))


def belt_statics(belt: Belt, loop, side: int, where="[vehicle.track]") -> BeltStatics:
    """The belt of side ``side`` (0 left, 1 right) at static (docs/track.md, "Statics"): the idler placed where its
    shoes' length puts it (constant and spring tensioners; Brent's root of the travel) and the static tension."""
    from .._roots import brent_root  # not scipy.optimize: its import would cost a cold run (trackride._roots)

    centres, radii, convex, slots, idler = loop
    centres = centres.copy()
    e = np.array(belt.tensioner.direction)
    t = belt.tensioner
    target = belt.length_m(side)
    kind = t.kind

    def at(s):
        c = centres.copy()
        c[idler] = centres[idler] + s * e
        return c, _loop(c, radii, convex)

    travel = 0.0
    if target is not None and kind != "locked":
        miss = lambda s: at(s)[1][0] - target  # noqa: E731
        lo, hi = -0.02, 0.02
        while not miss(lo) < 0.0 < miss(hi) and hi < 0.5:  # a bracket of the travel (NaN: circles overlap)
            lo, hi = 2.0 * lo, 2.0 * hi
        if not miss(lo) < 0.0 < miss(hi):
            raise ParameterError(f"{where}: {belt.shoes[side]} shoes of {belt.shoe_pitch_m:g} m ({target:.4f} m) do not close "
                                 f"the loop with the idler within {hi:g} m of idler_m (its length there: "
                                 f"{at(0.0)[1][0]:.4f} m)", key="shoes", value=belt.shoes)
        travel = brent_root(miss, lo, hi, xtol=1e-14, rtol=1e-15)
    centres, (length, gx, gz) = at(travel)
    _check_wraps(centres, radii, convex, where)
    g = float(gx[idler] * e[0] + gz[idler] * e[1])
    if not g > 0.0:
        raise ParameterError(f"{where}: tensioner direction {tuple(e)} does not tension the belt (dL/ds = {g:.3g}): it must "
                             "push the idler away from the loop", key="direction", value=tuple(e))
    if kind == "constant":
        force = t.force_n
        tension = force / g
    elif kind == "spring":
        force = t.force_n - t.stiffness_n_per_m * travel
        if not force > 0.0:
            raise ParameterError(f"{where}: the spring tensioner's force at rest is {force:.4g} N (force_n {t.force_n:g} N at "
                                 f"idler_m, the idler {travel * 1e3:.2f} mm out): the belt would be slack", key="force_n",
                                 value=t.force_n)
        tension = force / g
    else:
        if t.static_tension_n is not None:
            force = t.static_tension_n
        elif target is not None:
            force = t.axial_stiffness_n * (length - target) / target
        else:
            raise ParameterError(f"{where}: a locked tensioner needs static_tension_n or the belt's shoes (its length)",
                                 key="static_tension_n", value=None)
        if force < 0.0:
            raise ParameterError(f"{where}: the belt of {target:.4f} m is longer than its loop ({length:.4f} m): slack at rest "
                                 "behind a locked idler", key="shoes", value=belt.shoes)
        tension = force
    forces = np.zeros((int(np.sum(slots >= 0)), 2))
    for j, st in enumerate(slots):
        if st >= 0:
            forces[st] = (-tension * gx[j], -tension * gz[j])
    return BeltStatics(centres=centres, radii=radii, convex=convex, slots=slots, idler=idler, length_m=length, g=g,
                       tension_n=tension, force_at_static_n=force, wheel_forces_n=forces)
