"""The full vehicle as an Exudyn multibody system: one rigid hull with finite rotations and
every station's mechanism on it, built by the station builder of
:mod:`trackride.models.multibody` (the independent check of the lumped vehicle models).

Frame and hull coordinates (ISO 8855, as the lumped vehicle models): x forward, y left,
z up, gravity -g in z on every body. The hull is one rigid body (Euler-parameter node)
of mass M_h with principal inertias I_x (roll) and I_y (pitch) about its CG. Its bounce Z,
pitch theta (nose down positive, right-hand about y) and roll psi (left side up
positive, right-hand about x) are free; its x, y and yaw are held *exactly* by a generic
joint to ground at the CG. The ride model does not excite them: every force on the
vehicle is vertical, so these constraints carry no load at rest, and in motion only the
small horizontal inertia forces of the swinging arms. The yaw inertia is therefore a
stand-in, I_z = I_x + I_y (the perpendicular-axis value of a flat body); being held, it
has no effect on the results.

Stations: station i has its wheel centre, at static, at (x_i, y_i) from the CG in the hull
frame; its pivot is fixed in the hull: with the physical geometry (below) all pivots at
one height ``pivot_z_m`` above the CG (default 0), with the notes geometry each where its
static wheel centre is level with the CG (the switches below). Pivots at the CG's height
put the wheel centres L cos(alpha + phi_st) below it: about level with it for arms resting
near horizontal (the presets), 0.2 m below for arms resting 65 deg from the downward
vertical. That height, not the pivot's, sets the pitch and roll moments of the wheels'
fore-aft and lateral inertia forces and the lever changes of their loads when the hull
turns (the error budget, docs/vehicle.md); the vehicle file does not give the CG's height.
Pivot placement: the wheel centre sits L sin(alpha_l + phi) behind the pivot, so the pivot
is at x_i + L sin(alpha_l + phi_st,i) with phi_st,i the arm's static rotation *from the
whole-vehicle static solve*. That angle depends (weakly) on where the pivots are, so the
placement is a fixed-point iteration: build at a guess (the lumped whole-vehicle statics),
solve the statics with Exudyn, move the pivots to the solved angles (with ``level_hull``,
incline the ground by the hull's remaining attitude), and repeat until every static wheel
centre is within 1e-9 m of its x_i and the hull within 1e-9 m of level at its farthest
wheel (one solve on the MBT preset; steep arms, whose wheels swing fore-aft more per
degree, contract more slowly with the physical geometry: 6-12 solves on the uneven
vehicles of tests/data). Each station is the single-station mechanism (arm + wheel on a
revolute joint, massless rod link, piston on a prismatic joint, gas + damper along the
cylinder axis, stops, vertical track spring whose ground follows the wheel's own input
Y_i(t)).

Geometry. docs/vehicle.md fixes the conventions that the lumped models, this model and
every check share: the track force under a wheel acts at the wheel's static point, the
lever arms of the wheel loads on the hull are the static x_i, y_i, the hull's small
rotations move the wheels only vertically (no term in the wheels' height below the CG,
which a vehicle file does not give), and the equations are written about the static pose
in the hull's frame, as if it were level. ``geometry = "notes"`` (the default) builds the
vehicle to those conventions; for the last, the ground plane is inclined by the hull's
static pitch and roll (found by the placement below), so that the hull of an uneven
vehicle rests level in space with its arms at the angles it takes on flat ground, and the
static attitude reported is the hull's relative to that plane. What it still carries
beyond the lumped equations is the independent part of the check: rigid bodies with finite
rotations, the slider-crank strut as a mechanism with its own rod and piston, the arms'
joints and Exudyn's own mass matrix, statics and integrator. ``geometry = "physical"``
builds the mechanism as it is: the track force acts vertically at the wheel centre
wherever the arm has swung it (with all arms trailing, a common compression moves every
contact point rearward by about L cos(rho) phi_l, a pitch moment of about N M g L cos(rho)
phi_l even when every wheel gets the same input), the loads' levers about the CG and the
pivots turn with the hull, the pivots sit at ``pivot_z_m`` above the CG, and the ground is
level, so an uneven vehicle's hull rests pitched and every arm is turned by that attitude
against the vertical. The error budget (docs/vehicle.md, "Error budget of the multibody
vehicle") measures what each of those adds.

Switches for the error budget, whose defaults the geometry sets (notes: "lumped", True,
True; physical: "swung", False, False): ``level_hull`` inclines the ground as above;
``load_levers`` = "hull" puts the track force and the wheel's weight on the hull at the
wheel's static point in the hull frame (the arm's swing no longer moves it; an added
torque on the hull carries the difference), "lumped" at the lumped models' lever arms, the
static x_i, y_i with small rotations, and on the arm with the lever L sin(alpha + phi) in
the hull frame (a torque pair between hull and arm), and takes the track's compression at
the lumped models' wheel height: the hull point at the wheel's static place, turning with
the hull, plus the arm's drop relative to the hull since static (a correction force on
each wheel carries the difference from the spring on the wheel's own height), so that the
hull's rotation moves a wheel's height by its static x_i, y_i, not by where the arm has
swung it; ``wheels_at_cg_height`` puts each pivot L cos(alpha + phi_st,i) above the CG, so
that every static wheel centre is at the CG's height and the wheels' fore-aft and lateral
inertia make no first-order pitch or roll moment (the lumped models leave that inertia out
of the hull's equations), and raises the ground under each wheel by as much as its pivot
from the one height all pivots share in the lumped models (the mean of those heights), so
that the vehicle rests as with that one height. No switch changes the lumped models'
equations; together they take away every first-order term the lumped models do not carry.

Force laws: the track (bilateral) is Exudyn's built-in linear coordinate spring, its
offset carrying Y_i(t) (set once per step by a pre-step function); the lever torques of
``load_levers`` "hull" and "lumped" and the wheel forces of "lumped" are Python load
functions, called at every residual (the notes geometry takes 1.5-1.9 times the physical
one's time on the 14-station preset: benchmarks/run.py); the gas + damper law, the stops
and the unilateral track are Exudyn symbolic user functions (expression trees evaluated in
C++).

The track as a system (docs/track.md): a vehicle's [vehicle.track.contact] puts its lossy contact under every wheel
(contact = "unilateral", as the lumped models ask): a Python spring law that calls the lumped models' kernel
:func:`~trackride.physics.laws.contact_force`, its damper on the compression's rate, the ground's (``run``'s
``rates_of_t``, from the same knots as the heights) less the wheel's; with ``load_levers`` "lumped" the lever
torques and wheel forces carry it at the lumped models' wheel height and its rate. A tabulated contact is refused.
A belt (:meth:`MultibodyVehicle._add_belt_loads`) is the lumped models' belt kernel
(:func:`~trackride.physics.belt.side_tension`, its blocks and station rows from the lumped exact model of the same
vehicle) evaluated at the multibody wheels' places, its moments applied as torque pairs between each arm and the hull
(Python load functions: about twice the run time of the contact alone on a 3 x 2 vehicle); the hull carries the
belts' riding mass and inertias (``Vehicle.riding_mass_kg`` ...). With a belt the geometry is "notes" or "as-built"
(the belt frame is the lumped geometries')."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import EquilibriumError, ParameterError
from ..physics.laws import ElasticStops, track_law
from ..statics import equilibrium
from .multibody import (
    DEFAULT_LINK_MASS_KG,
    DEFAULT_STEP_S,
    StationPlacement,
    add_hull,
    add_sensors,
    add_station,
    check_positive,
    exudyn_available,
    plane_to_hull,
    rotation_angle_y,
    run_dynamic,
    sensor_samples,
    set_track_input,
    STATIC_FALLBACK_RELATIVE_TOLERANCE,
    solve_static,
    solver_failure,
    solver_settings,
    station_failure,
    wheel_position,
    station_kinematics,
    station_sensors,
    static_output,
    static_station,
)

__all__ = ["MultibodyVehicle", "VehicleStatic", "hull_attitude"]

#: Largest distance [m] of a static wheel centre from its x_i at which pivot placement stops.
PLACEMENT_TOLERANCE_M = 1e-9
#: The same where the static solve met only its fallback residual (multibody.STATIC_FALLBACK_RELATIVE_TOLERANCE): a
#: placement is no finer than the statics it rests on (0.1 N of residual over track stiffnesses of 1e6 N/m)
PLACEMENT_FALLBACK_TOLERANCE_M = 1e-6
#: The relative residual of the static solves up to which the placement holds PLACEMENT_TOLERANCE_M
STATIC_TIGHT_RELATIVE_RESIDUAL = 1e-12
#: Where the track force and the wheel's weight act on the hull (module docstring).
LOAD_LEVERS = ("swung", "hull", "lumped")
#: The vehicle's geometry (module docstring): the lumped models' conventions, or the mechanism as built. Each gives
#: the budget switches' defaults ``(load_levers, wheels_at_cg_height, level_hull)``.
GEOMETRIES = {"notes": ("lumped", True, True), "physical": ("swung", False, False), "as-built": ("swung", False, False)}
_PLACEMENT_ITERATIONS = 30


@dataclass(frozen=True)
class VehicleStatic:
    """The vehicle at rest on flat ground, from Exudyn's static solve.

    cg_height_m: height of the hull CG above the plane in which the wheel centres sit
    with unloaded tracks [m]; pitch_rad (nose down positive), roll_rad (left up
    positive): the hull's attitude relative to the ground plane; hull_pitch_rad,
    hull_roll_rad: its attitude in space (the ground plane is inclined with ``level_hull``,
    level otherwise); phi_st_rad: each arm's rotation from full rebound [rad]; track_load_n:
    each track's force on its wheel [N]; wheel_x_m: each static wheel centre's x in the
    hull frame [m] (the placement puts it at x_i); pivot_x_m: each pivot's x in the hull
    frame [m].
    """

    cg_height_m: float
    pitch_rad: float
    roll_rad: float
    phi_st_rad: np.ndarray
    track_load_n: np.ndarray
    wheel_x_m: np.ndarray
    pivot_x_m: np.ndarray
    wheel_z_m: np.ndarray
    hull_pitch_rad: float = 0.0
    hull_roll_rad: float = 0.0


def hull_attitude(R):
    """Pitch (nose down +) and roll (left up +) [rad] of hull rotation matrices ``R`` (..., 3, 3).

    Yaw-pitch-roll (z-y-x) angles: the hull's x axis dips by pitch, its y axis rises by roll.
    """
    pitch = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    return pitch, roll


def lumped_wheel_height(R, r_h, place, rise):
    """A wheel centre's height [m] with the lumped models' kinematics (the notes' geometry): the hull point at the
    wheel's static place ``place`` (hull frame, from the CG [m]), carried by the hull's rotation ``R`` and CG
    position ``r_h`` [m], plus ``rise``, the wheel's rise relative to the hull since static [m] (the arm's own
    motion). The hull's rotation thus moves the wheel by its static x_i, y_i (a_i . q_h), not by where the arm has
    swung it. Broadcasts over leading axes."""
    return r_h[..., 2] + (R[..., 2, :] * place).sum(axis=-1) + rise


def _number(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{name} = {value!r}: must be a finite number")
    return float(value)


class MultibodyVehicle:
    """The Exudyn model of a whole vehicle; :meth:`run` integrates it over the wheels' inputs.

    Parameters
    ----------
    vehicle : object with ``hull_mass_kg``, ``pitch_inertia_kgm2``, ``roll_inertia_kgm2``,
        ``gravity_mps2`` and ``stations``, a sequence of entries with ``.station`` (a
        trackride Station; its ``sprung_mass_kg`` plays no part), ``.x_m`` (static wheel
        centre forward of the CG [m]) and ``.y_m`` (left of the centre line [m])
    contact, stops : as for the other models
    step_s : generalized-alpha time step [s]
    link_mass_kg : mass of each piston [kg] (the rods are massless links)
    pivot_z_m : height of every pivot above the hull CG, in the hull frame [m] (with ``geometry = "as-built"``
        each pivot sits instead where its arm puts the static wheel centre the vehicle's ``cg_height_m`` below the
        CG: the vehicle file's geometry, as the lumped models' as-built geometry has it)
    spectral_radius, newton_tolerance : generalized-alpha settings
    geometry : "notes" (default), "physical" or "as-built" (the physical mechanism with the vehicle's
        ``cg_height_m``, the reference of the lumped models' as-built geometry): the lumped models' conventions of
        docs/vehicle.md (contact under the static wheel point, the static lever arms, the
        wheels at the CG's height, the hull resting level on a ground inclined by its static
        attitude), or the mechanism as built (contact under the swung wheel, levers turning
        with the hull, pivots at ``pivot_z_m``, level ground); module docstring
    load_levers : "swung" (the physical contact), "hull" or "lumped": where the track
        force and the wheel's weight act on the hull (a budget switch; default from ``geometry``)
    wheels_at_cg_height : each pivot placed at the height that puts its static wheel centre
        at the CG's height, the ground under it raised with it (replaces ``pivot_z_m``; a
        budget switch; default from ``geometry``)
    level_hull : the ground plane inclined by the hull's static attitude, so that the hull
        rests level in space (a budget switch; default from ``geometry``)
    """

    name = "multibody"
    #: Hull coordinates held exactly by the joint to ground (x, y, z, rot x, rot y, rot z; 1 = held).
    hull_held_axes = (1, 1, 0, 0, 0, 1)

    def __init__(self, vehicle, *, contact="bilateral", stops=True, step_s=DEFAULT_STEP_S, link_mass_kg=DEFAULT_LINK_MASS_KG,
                 pivot_z_m=0.0, spectral_radius=0.9, newton_tolerance=1e-10, geometry="notes", load_levers=None,
                 wheels_at_cg_height=None, level_hull=None):
        if not exudyn_available():
            raise ParameterError("model = 'multibody': needs the exudyn package (pip install 'trackride[multibody]')")
        check_positive(step_s=step_s, link_mass_kg=link_mass_kg)
        if contact not in ("bilateral", "unilateral"):
            raise ParameterError(f"contact = {contact!r}: allowed values are bilateral, unilateral")
        if not 0.0 <= spectral_radius <= 1.0:
            raise ParameterError(f"spectral_radius = {spectral_radius!r}: allowed 0 to 1")
        if geometry not in GEOMETRIES:
            raise ParameterError(f"geometry = {geometry!r}: allowed values are {', '.join(GEOMETRIES)}")
        self.geometry = geometry
        load_levers = GEOMETRIES[geometry][0] if load_levers is None else load_levers
        wheels_at_cg_height = GEOMETRIES[geometry][1] if wheels_at_cg_height is None else wheels_at_cg_height
        level_hull = GEOMETRIES[geometry][2] if level_hull is None else level_hull
        if load_levers not in LOAD_LEVERS:
            raise ParameterError(f"load_levers = {load_levers!r}: allowed values are {', '.join(LOAD_LEVERS)}")
        if not isinstance(wheels_at_cg_height, bool):
            raise ParameterError(f"wheels_at_cg_height = {wheels_at_cg_height!r}: allowed True or False")
        if not isinstance(level_hull, bool):
            raise ParameterError(f"level_hull = {level_hull!r}: allowed True or False")
        self.load_levers, self.wheels_at_cg_height, self.level_hull = load_levers, wheels_at_cg_height, level_hull
        #: pitch and roll of the ground plane [rad] (nose down / left up of the hull relative to it when level)
        self.ground_slope_rad = np.zeros(2)
        self.track_free_z_m = 0.0  # the ground plane's unloaded-track height under the CG [m] (set by the placement)
        for key in ("hull_mass_kg", "pitch_inertia_kgm2", "roll_inertia_kgm2", "gravity_mps2"):
            check_positive(**{f"vehicle.{key}": getattr(vehicle, key, None)})
        #: the track system's contact under every wheel (docs/track.md): the lumped models' LossyContact, or None
        self.contact_law = self._contact_law(vehicle, contact)
        if getattr(vehicle, "belt", None) is not None and geometry == "physical":
            raise ParameterError(f"vehicle {getattr(vehicle, 'name', '')!r}: geometry = 'physical' with a belt "
                                 "([vehicle.track]): its frame sits on the static wheel centres of the lumped models' "
                                 "geometries; allowed: geometry = 'notes' or 'as-built'", key="geometry", value=geometry)
        entries = list(getattr(vehicle, "stations", []) or [])
        if not entries:
            raise ParameterError("vehicle.stations: empty (allowed: one or more stations)")
        self.vehicle = vehicle
        self.stations = [getattr(e, "station", None) for e in entries]
        for i, st in enumerate(self.stations):
            if not hasattr(st, "arm_length_m"):
                raise ParameterError(f"vehicle.stations[{i}].station = {st!r}: allowed a trackride Station")
            if st.gravity_mps2 != vehicle.gravity_mps2:
                raise ParameterError(f"vehicle.stations[{i}].station.gravity_mps2 = {st.gravity_mps2!r}: must equal "
                                     f"vehicle.gravity_mps2 = {vehicle.gravity_mps2!r} (one gravity on every body)")
        self.x_m = np.array([_number(e.x_m, f"vehicle.stations[{i}].x_m") for i, e in enumerate(entries)])
        self.y_m = np.array([_number(e.y_m, f"vehicle.stations[{i}].y_m") for i, e in enumerate(entries)])
        self.n = len(entries)
        # the hull with the belts' shares that ride with it (docs/track.md, "The belt's mass"), as the lumped models
        # carry it: the file's hull without a belt
        riding = [getattr(vehicle, k, getattr(vehicle, b)) for k, b in (
            ("riding_mass_kg", "hull_mass_kg"), ("riding_roll_inertia_kgm2", "roll_inertia_kgm2"),
            ("riding_pitch_inertia_kgm2", "pitch_inertia_kgm2"))]
        self.hull_mass_kg = float(riding[0])
        self.inertia_kgm2 = (float(riding[1]), float(riding[2]), float(riding[1]) + float(riding[2]))
        self.gravity_mps2 = float(vehicle.gravity_mps2)
        self.contact, self.stops = contact, stops
        self.step_s, self.link_mass = float(step_s), float(link_mass_kg)
        self.pivot_z_m = _number(pivot_z_m, "pivot_z_m")
        #: the vehicle's CG height above its static wheel centres [m] with geometry = "as-built" (the physical
        #: mechanism with every static wheel centre at (x_i, y_i, -cg_height_m) in the hull frame, each pivot where
        #: its arm puts it there: the vehicle file's geometry); None: the pivots at pivot_z_m
        self.cg_height_m = None
        if geometry == "as-built":
            h = getattr(vehicle, "cg_height_m", None)
            if h is None:
                raise ParameterError(f"vehicle {getattr(vehicle, 'name', '')!r}: geometry = 'as-built' needs cg_height_m "
                                     "in [vehicle] (the CG's height above the wheel centres at static [m]; "
                                     "docs/formats.md)")
            self.cg_height_m = _number(h, "vehicle.cg_height_m")
        self.spectral_radius, self.newton_tolerance = float(spectral_radius), float(newton_tolerance)
        self.tracks = [self.contact_law or track_law(contact, s.track_stiffness_n_per_m) for s in self.stations]
        self.stop_laws = [ElasticStops(s.stop_stiffness, 0.0, s.bump_stop_angle_rad) for s in self.stations]
        #: the relative residual of the static solve the rest comes from: Newton's tolerance, or the fallback's
        #: (multibody.STATIC_FALLBACK_RELATIVE_TOLERANCE) where Exudyn's Newton could not reach it
        self.static_relative_residual = 0.0
        #: the belts as the lumped models carry them (hull vector with their blocks, station rows), or None
        self.belt_model = self._belt_model(vehicle) if getattr(vehicle, "belt", None) is not None else None
        self.placements, self.static = self._place()

    @staticmethod
    def _contact_law(vehicle, contact):
        """The vehicle's lossy contact (its [vehicle.track.contact]) or None: the lumped models' own law object,
        refused with the bilateral track as they refuse it; a tabulated contact is refused here."""
        from ..physics.laws import LossyContact
        from .lumped import _track_contact

        law = _track_contact(vehicle, contact)
        if law is not None and not isinstance(law, LossyContact):
            raise ParameterError(f"vehicle {getattr(vehicle, 'name', '')!r}: its [vehicle.track.contact] is a "
                                 f"{type(law).__name__} (a force-deflection table); allowed in the multibody vehicle: "
                                 "the linear lossy contact (stiffness_n_per_m, damping_ns_per_m)",
                                 key="vehicle.track.contact", value=type(law).__name__)
        return law

    def _belt_model(self, vehicle):
        """The lumped exact model of the vehicle (lever f1, gravity, the geometry's lumped counterpart): its hull
        vector holds the belts' blocks (:mod:`trackride.physics.belt`'s layout) and its station rows the arms'
        geometry that :func:`~trackride.physics.assembly.belt_place` reads; the belt's loads call the same
        kernels with the multibody wheels' places (:meth:`_add_belt_loads`)."""
        from .exact import ExactModel

        return ExactModel(vehicle, contact="unilateral" if self.contact_law is not None else self.contact, lever="mechanism",
                          gravity=True, geometry="as-built" if self.geometry == "as-built" else "notes")

    def _station_contact(self, contact):
        """What a station's track is built with for the solve's ``contact``: the lossy law in place of the
        unilateral spring where the vehicle has one (the bilateral placement solves keep the linear spring: at rest
        the two agree)."""
        return self.contact_law if contact == "unilateral" and self.contact_law is not None else contact

    # ---- build and statics ----------------------------------------------------------------

    def _arm_drop(self, phi):
        """L cos(alpha + phi) of every station: how far its wheel centre sits below its pivot [m]."""
        return np.array([s.arm_length_m * math.cos(s.arm_angle_rebound_rad + p) for s, p in zip(self.stations, phi)])

    def _pivot_z(self, phi):
        """Pivot heights above the CG [m]: ``pivot_z_m`` for all, or with the wheels at CG height each pivot
        L cos(alpha + phi) above it, which puts its static wheel centre there (see :meth:`_ground_z`)."""
        if self.wheels_at_cg_height:
            return self._arm_drop(phi)
        if self.cg_height_m is not None:  # the static wheel centres cg_height_m below the CG
            return self._arm_drop(phi) - self.cg_height_m
        return np.full(self.n, self.pivot_z_m)

    def _ground_z(self, z_free, phi):
        """Unloaded-track height of the ground under each static wheel [m]: a plane, level or inclined by
        ``ground_slope_rad`` (rising forward with the pitch, falling to the left with the roll). With the wheels at
        CG height each station's ground moves with its pivot from the one height all pivots share in the lumped
        models (the mean of L cos(alpha + phi)), so that the vehicle rests as with that one height: the one-height
        convention sets an uneven vehicle's static pose, and the lumped equations carry no wheel height."""
        z = z_free + self.x_m * self.ground_slope_rad[0] - self.y_m * self.ground_slope_rad[1]
        if self.wheels_at_cg_height:
            drop = self._arm_drop(phi)
            z = z + drop - np.mean(drop)
        return z

    def _placements(self, phi, z_free):
        # the wheel centre sits L sin(alpha_l + phi) behind its pivot: the pivot is that far ahead of x_i
        return [StationPlacement(pivot_m=(float(x + s.arm_length_m * math.sin(s.arm_angle_rebound_rad + p)), float(y),
                                          float(z)), phi_rad=float(p), track_free_z_m=float(zg))
                for s, x, y, p, z, zg in zip(self.stations, self.x_m, self.y_m, phi, self._pivot_z(phi),
                                             self._ground_z(z_free, phi))]

    def _build(self, placements, contact):
        import exudyn as exu

        sc = exu.SystemContainer()
        mbs = sc.AddSystem()
        hull = add_hull(mbs, self.hull_mass_kg, self.inertia_kgm2, np.zeros(3), self.gravity_mps2, self.hull_held_axes)
        handles = [add_station(mbs, hull, s, p, contact=self._station_contact(contact), stops=self.stops,
                               link_mass_kg=self.link_mass)
                   for s, p in zip(self.stations, placements)]
        if self.load_levers != "swung":
            self._add_lever_torques(mbs, hull, handles, contact)
        if self.belt_model is not None:
            self._add_belt_loads(mbs, hull, handles)
        return sc, mbs, hull, handles

    def belt_state(self, R, r_h, w_h, arms):
        """Every station's belt moment on its arm [N m] (positive towards bump) and each side's (tension [N], the
        idler's travel [m], its rate [m/s], the belt's length [m]), at the hull's rotation ``R``, CG ``r_h`` [m] and
        angular velocity ``w_h`` [rad/s] and the arms' ``(h, R_a, r_w, w_a, o)`` (handles, rotation, wheel centre [m],
        angular velocity, in space; the pivot in the hull frame [m]). The belt's kernel :func:`~trackride.physics.belt.side_tension` (the lumped models' own) at the
        multibody wheels' places in the belt frame: as built, their centres in the hull frame where the arms have
        swung them; in the notes' geometry :func:`~trackride.physics.assembly.belt_place` at the arm's rotation
        (x_i, risen by X_phi). A tensioner's damping reads the idler's rate, which the inextensible belt ties to the
        wheels' (s' = -sum dL/dphi_i phi_i' / g): the arms' rates relative to the hull, as in the lumped models."""
        from ..physics import assembly as asm
        from ..physics import belt as bl

        H, S = self.belt_model.H, self.belt_model.S
        n = self.n
        b = np.zeros((6, n))  # bx, bz, dbx, dbz, arm rates, moments
        for i, (h, R_a, r_w, w_a, o) in enumerate(arms):
            b[4, i] = float((w_a - w_h) @ R[:, 1])
            if self.geometry == "as-built":
                c = R.T @ (r_w - r_h)
                d = c - o
                b[0, i], b[1, i], b[2, i], b[3, i] = c[0], c[2] - S[i, asm.R_BZ], d[2], -d[0]
            else:
                phi = h.placement.phi_rad + float(rotation_angle_y(R.T @ R_a))
                b[0, i], b[1, i], b[2, i], b[3, i] = asm.belt_place(S[i], phi - S[i, asm.R_PHIST], False)
        scratch = np.zeros(bl.SCRATCH_SIZE)
        sides = []
        for k in range(int(H[asm.H_NBELT])):
            B = H[asm.N_HULL + k * bl.B_SIZE:asm.N_HULL + (k + 1) * bl.B_SIZE]
            sides.append(bl.side_tension(B, b[0], b[1], b[2], b[3], b[4], scratch, b[5]))
        return b[5].copy(), sides

    def _add_belt_loads(self, mbs, hull, handles):
        """The belts' loads (docs/track.md, "On the arms"): on each arm its belt moment M_i about the pivot axis, the
        opposite on the hull. The belt of tension T pushes wheel i with T (t_out - t_in) and the sprocket, idler and
        rollers with theirs, a set of forces in balance (a closed loop of one tension), whose virtual work is -T dL:
        with the sprocket, idler and rollers fixed in the hull and the wheels moving relative to it by their arms
        alone, that is sum_i M_i dphi_i exactly, the work of these torque pairs (the pivots carry the rest of the
        wheel forces into the hull, which the pulleys' reactions would balance). Python load functions; one belt
        evaluation per configuration, shared by the loads of one residual."""
        import exudyn as exu

        pos, rot = exu.OutputVariableType.Position, exu.OutputVariableType.RotationMatrix
        ang = exu.OutputVariableType.AngularVelocity
        pivots = [np.asarray(h.placement.pivot_m, dtype=float) - hull.position_m for h in handles]  # built unrotated
        cache = {"key": None}

        def moments(mbs_, t):
            key = (t, mbs_.systemData.GetODE2Coordinates().tobytes(), mbs_.systemData.GetODE2Coordinates_t().tobytes())
            if cache["key"] != key:
                R = np.asarray(mbs_.GetNodeOutput(hull.node, rot)).reshape(3, 3)
                r_h = np.asarray(mbs_.GetNodeOutput(hull.node, pos))
                w_h = np.asarray(mbs_.GetNodeOutput(hull.node, ang))
                arms = [(h, np.asarray(mbs_.GetNodeOutput(h.arm_node, rot)).reshape(3, 3),
                         np.asarray(mbs_.GetNodeOutput(h.arm_node, pos)), np.asarray(mbs_.GetNodeOutput(h.arm_node, ang)),
                         o) for h, o in zip(handles, pivots)]
                cache["key"], cache["R"], cache["m"] = key, R, self.belt_state(R, r_h, w_h, arms)[0]
            return cache["R"], cache["m"]

        def on_hull(mbs_, t, load):
            R, m = moments(mbs_, t)
            return list(-float(np.sum(m)) * R[:, 1])

        keep = [on_hull]
        mbs.CreateTorque(itemNumber=hull.body, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=on_hull, show=False)
        for i, h in enumerate(handles):
            def on_arm(mbs_, t, load, i=i):
                R, m = moments(mbs_, t)
                return list(float(m[i]) * R[:, 1])

            mbs.CreateTorque(itemNumber=h.arm_body, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=on_arm, show=False)
            keep.append(on_arm)
        handles[0].keep.extend(keep)

    def _add_lever_torques(self, mbs, hull, handles, contact):
        """Torques that move the track force and the wheel's weight from the wheel centre to the levers of
        ``load_levers``, and with "lumped" the forces that put the track's compression at the lumped models' wheel
        height (module docstring). Python load functions, evaluated at every residual of the solvers."""
        import exudyn as exu

        pos, rot = exu.OutputVariableType.Position, exu.OutputVariableType.RotationMatrix
        vel, ang = exu.OutputVariableType.Velocity, exu.OutputVariableType.AngularVelocity
        lumped = self.load_levers == "lumped"
        rows = []
        for h, s in zip(handles, self.stations):
            pivot = np.asarray(h.placement.pivot_m, dtype=float) - hull.position_m  # hull frame (built unrotated)
            rows.append((h, s.track_stiffness_n_per_m, s.unsprung_mass_kg * self.gravity_mps2, pivot,
                         h.wheel_m - hull.position_m, float(h.wheel_m[2])))
        x_i, y_i = self.x_m, self.y_m
        unilateral = contact == "unilateral"
        law = self._station_contact(contact)
        lossy = not isinstance(law, str)

        def state(mbs_):
            R = np.asarray(mbs_.GetNodeOutput(hull.node, rot)).reshape(3, 3)
            r_h = np.asarray(mbs_.GetNodeOutput(hull.node, pos))
            return R, r_h

        def track_force(mbs_, row, z_w, z_rate=0.0):
            # the station's track law at the wheel height z_w [m] rising at z_rate [m/s] (the lossy contact's damper
            # reads the compression's rate, the ground's less the wheel's)
            compression = mbs_.GetObjectParameter(row[0].track, "offset") - (z_w - row[5])
            if lossy:
                return float(law.force(compression, row[0].ground_rate[0] - z_rate))
            return max(row[1] * compression, 0.0) if unilateral else row[1] * compression

        def lumped_height(R, r_h, r_w, row):
            # the arm's own rise: the wheel's height above its pivot in the hull frame, less that at static
            rise = (R.T @ (r_w - (r_h + R @ row[3])))[2] - (row[4][2] - row[3][2])
            return lumped_wheel_height(R, r_h, row[4], rise)

        def lumped_rate(mbs_, R, r_h, r_w, row):
            # the rate of lumped_height: the hull point's, plus the arm's rise rate relative to the hull, L sin(rho)
            # times the arm's rate, L sin(rho) being minus the wheel's x from its pivot in the hull frame
            if not lossy:
                return 0.0
            v_h, w_h = (np.asarray(mbs_.GetNodeOutput(hull.node, v)) for v in (vel, ang))
            w_a = np.asarray(mbs_.GetNodeOutput(row[0].arm_node, ang))
            d = R.T @ (r_w - (r_h + R @ row[3]))
            return v_h[2] + np.cross(w_h, R @ row[4])[2] - d[0] * float((w_a - w_h) @ R[:, 1])

        def own_rate(mbs_, row):
            return float(mbs_.GetNodeOutput(row[0].arm_node, vel)[2]) if lossy else 0.0

        def net_force(mbs_, row, r_w, R=None, r_h=None):
            if lumped:
                return track_force(mbs_, row, lumped_height(R, r_h, r_w, row), lumped_rate(mbs_, R, r_h, r_w, row)) - row[2]
            return track_force(mbs_, row, r_w[2], own_rate(mbs_, row)) - row[2]

        def arm_torque(R, r_h, r_w, row, f):
            # lumped arm lever L sin(alpha + phi), the wheel's distance behind the pivot in the hull frame, less the
            # true lever of the vertical force about the pivot axis
            r_o = r_h + R @ row[3]
            d = r_w - r_o
            e_y = R[:, 1]
            return f * (-(R.T @ d)[0]) - f * (d[1] * e_y[0] - d[0] * e_y[1])

        def hull_torque(mbs_, t, load):
            R, r_h = state(mbs_)
            total = np.zeros(3)
            for i, row in enumerate(rows):
                r_w = np.asarray(mbs_.GetNodeOutput(row[0].arm_node, pos))
                f = net_force(mbs_, row, r_w, R, r_h)
                target = np.array([x_i[i], y_i[i], 0.0]) if lumped else R @ row[4]
                r = r_w - r_h
                # a vertical force f at the target point instead of at the wheel: (target - r) x (0, 0, f)
                total += np.array([(target[1] - r[1]) * f, -(target[0] - r[0]) * f, 0.0])
                if lumped:
                    total -= arm_torque(R, r_h, r_w, row, f) * R[:, 1]
            return list(total)

        keep = [hull_torque]
        mbs.CreateTorque(itemNumber=hull.body, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=hull_torque, show=False)
        if lumped:
            for row in rows:
                def on_arm(mbs_, t, load, row=row):
                    R, r_h = state(mbs_)
                    r_w = np.asarray(mbs_.GetNodeOutput(row[0].arm_node, pos))
                    return list(arm_torque(R, r_h, r_w, row, net_force(mbs_, row, r_w, R, r_h)) * R[:, 1])

                def on_wheel(mbs_, t, load, row=row):
                    # the track spring acts on the wheel's own height; this force makes its net the track force at
                    # the lumped models' height (the hull's rotation moves the wheel by its static x_i, y_i)
                    R, r_h = state(mbs_)
                    r_w = np.asarray(mbs_.GetNodeOutput(row[0].arm_node, pos))
                    return [0.0, 0.0, track_force(mbs_, row, lumped_height(R, r_h, r_w, row),
                                                  lumped_rate(mbs_, R, r_h, r_w, row))
                            - track_force(mbs_, row, r_w[2], own_rate(mbs_, row))]

                mbs.CreateTorque(itemNumber=row[0].arm_body, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=on_arm,
                                 show=False)
                mbs.CreateForce(bodyNumber=row[0].arm_body, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=on_wheel,
                                show=False)
                keep.extend([on_arm, on_wheel])
        handles[0].keep.extend(keep)

    def _solve_static(self, placements, sensors_too=False, duration_s=0.0, sample_hz=1000.0, contact="bilateral",
                      start=None):
        sc, mbs, hull, handles = self._build(placements, contact)
        sensors = None
        if sensors_too:
            sensors = {"hull": add_sensors(mbs, hull.node),
                       "stations": {i: station_sensors(mbs, h) for i, h in enumerate(handles)}}
        mbs.Assemble()
        if start is not None:  # Newton starts from a solved configuration of the same system (same coordinates)
            import exudyn as exu

            mbs.systemData.SetODE2Coordinates(start[0], configuration=exu.ConfigurationType.Initial)
            mbs.systemData.SetAECoordinates(start[1], configuration=exu.ConfigurationType.Initial)
        ss = solver_settings(max(duration_s, self.step_s), sample_hz, self.step_s, self.spectral_radius, self.newton_tolerance,
                             sparse=self.n > 2)
        if self.contact_law is not None and self.contact_law.damping_ns_per_m > 0.0:
            # a damped contact's force jumps by c s' where a wheel touches down (s = 0): in a step whose end falls in
            # that jump Newton has no root (tests/data/belt-3x2 as built on rms-course-2in at 5e-4 s: the rear wheels'
            # touch-down at 0.216 s), so Exudyn halves such a step and grows it back to step_s (the samples stay on
            # the step grid: 4e-16 s off there)
            ss.timeIntegration.adaptiveStep = True
        if self.static_relative_residual > STATIC_TIGHT_RELATIVE_RESIDUAL:  # once Newton needed its fallback here,
            # the vehicle's later solves ask it no more (each failed attempt at the tight one costs its 200 iterations)
            ss.staticSolver.newton.relativeTolerance = STATIC_FALLBACK_RELATIVE_TOLERANCE
        met = solve_static(mbs, ss, f"multibody vehicle ({self.n} stations)", at_rest_already=start is not None)
        if start is None:
            self.static_relative_residual = met
        return sc, mbs, hull, handles, sensors, ss, self._read_static(mbs, hull, handles)

    def _solve_run_static(self, duration_s, sample_hz):
        """The static solve of the run's system. A unilateral track has no stiffness where it would pull, which
        leaves Newton without a direction from a guessed pose; at rest every track is in compression, where the
        two laws are one, so the unilateral system starts from the bilateral solution (item 4 of trackride issue 15)."""
        if self.contact == "bilateral":
            return self._solve_static(self.placements, True, duration_s, sample_hz)
        import exudyn as exu

        _, mbs, _, _, _, _, static = self._solve_static(self.placements)
        lifted = np.flatnonzero(static.track_load_n <= 0.0)
        if lifted.size:
            i = int(lifted[0])
            raise EquilibriumError(f"vehicle.stations[{i}]: its track would pull at rest (allowed with contact = "
                                   "'unilateral': every track in compression at rest)")
        start = (mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial),
                 mbs.systemData.GetAECoordinates(configuration=exu.ConfigurationType.Initial))
        return self._solve_static(self.placements, True, duration_s, sample_hz, contact=self.contact, start=start)

    def _read_static(self, mbs, hull, handles):
        R_h, r_h = static_output(mbs, hull.node, "RotationMatrix"), static_output(mbs, hull.node, "Position")
        pitch, roll = hull_attitude(R_h)
        phi, load, wheel_x, wheel_z = [], [], [], []
        for h, law in zip(handles, self.tracks):
            angle, wheel, compression = static_station(mbs, hull, h)
            phi.append(angle)
            load.append(float(law(compression)))
            local = R_h.T @ (wheel - r_h)
            wheel_x.append(float(local[0]))
            wheel_z.append(float(local[2]))
        return VehicleStatic(cg_height_m=float(r_h[2] - self.track_free_z_m),
                             pitch_rad=float(pitch + self.ground_slope_rad[0]),
                             roll_rad=float(roll + self.ground_slope_rad[1]), phi_st_rad=np.array(phi),
                             track_load_n=np.array(load), wheel_x_m=np.array(wheel_x),
                             pivot_x_m=np.array([h.placement.pivot_m[0] for h in handles]), wheel_z_m=np.array(wheel_z),
                             hull_pitch_rad=float(pitch), hull_roll_rad=float(roll))

    def _place(self):
        """Pivot placement by fixed-point iteration on the whole-vehicle static solve (module docstring).

        The placement uses the bilateral track whatever the run's contact: at rest every track is in
        compression, where the two laws agree."""
        g = self.gravity_mps2
        share = self.hull_mass_kg / self.n
        lumped = getattr(self.vehicle, "equilibrium_for", None)
        try:
            if lumped is not None:  # start from the lumped whole-vehicle statics: the resting pose of an uneven vehicle
                eq = lumped("mechanism", "as-built") if self.cg_height_m is not None else lumped("mechanism")
                phi = np.array([e.phi_st_rad for e in eq.stations])
                if self.level_hull:  # and the ground inclined by its attitude (a start: the placement corrects it)
                    self.ground_slope_rad = np.array([eq.pitch_rad, eq.roll_rad], dtype=float)
            else:
                phi = np.array([equilibrium(s.replace(sprung_mass_kg=share), "mechanism").phi_st_rad
                                for s in self.stations])
        except EquilibriumError as exc:
            raise ParameterError(f"vehicle.hull_mass_kg = {self.hull_mass_kg:g}: no static equilibrium of the stations "
                                 f"to start the placement from ({exc}); allowed: a load the springs carry") from exc
        # the ground's unloaded-track height under the CG, from the guess (mean over stations)
        z_w = np.array([z + plane_to_hull(wheel_position(s, p))[2]
                        for s, p, z in zip(self.stations, phi, self._pivot_z(phi))])
        loads = np.array([(share + s.unsprung_mass_kg + self.link_mass) * g / s.track_stiffness_n_per_m for s in self.stations])
        z_free = self.track_free_z_m = float(np.mean(z_w + loads))
        if self.cg_height_m is not None:  # as built: the ground of the lumped as-built statics, the CG resting at 0
            from ..statics import as_built_vertical

            b = np.column_stack([self.x_m, self.y_m, np.full(self.n, -self.cg_height_m)])
            F = np.array([e.track_load_n for e in eq.stations])
            k_t = np.array([s.track_stiffness_n_per_m for s in self.stations])
            z_free = self.track_free_z_m = float(np.mean(b @ as_built_vertical(eq.pitch_rad, eq.roll_rad) + F / k_t))
        reach = float(np.max(np.hypot(self.x_m, self.y_m)))
        relax, last_off = 0.5, math.inf
        for _ in range(_PLACEMENT_ITERATIONS):
            placements = self._placements(phi, z_free)
            static = self._solve_static(placements)[-1]
            off = np.abs(static.wheel_x_m - self.x_m)
            if self.wheels_at_cg_height:
                off = np.append(off, np.abs(static.wheel_z_m))
            elif self.cg_height_m is not None:
                off = np.append(off, np.abs(static.wheel_z_m + self.cg_height_m))
            if self.level_hull:  # the hull's attitude in space, as the height it gives the farthest wheel
                off = np.append(off, reach * np.abs([static.hull_pitch_rad, static.hull_roll_rad]))
            if np.max(off) <= (PLACEMENT_TOLERANCE_M if self.static_relative_residual <= STATIC_TIGHT_RELATIVE_RESIDUAL
                               else PLACEMENT_FALLBACK_TOLERANCE_M):
                return placements, static
            if self.cg_height_m is None:
                phi = static.phi_st_rad
            else:  # the wheels at the file's height: moving every pivot to its solved angle overshoots (the loads
                # follow the wheels' heights), so part of the way: half, less where the overshoot does not shrink
                if np.max(off) > 0.9 * last_off:
                    relax = max(0.5 * relax, 0.05)
                last_off = float(np.max(off))
                phi = phi + relax * (static.phi_st_rad - phi)
            if self.level_hull:  # incline the ground by what the hull still pitches and rolls on it
                self.ground_slope_rad = self.ground_slope_rad + [static.hull_pitch_rad, static.hull_roll_rad]
        raise ParameterError(
            f"vehicle.stations: pivot placement did not converge in {_PLACEMENT_ITERATIONS} static solves (wheel centres "
            f"{np.max(off):.3g} m from their static places; allowed: {PLACEMENT_TOLERANCE_M:g} m)")

    # ---- the run -----------------------------------------------------------------------------

    def run(self, inputs_of_t, duration_s, sample_hz=1000.0, rates_of_t=None):
        """Integrate over the wheels' ground inputs; return ``(t, out, failure)`` at ``sample_hz``.

        ``inputs_of_t(t)`` returns the array (N,) of the inputs Y_i(t) [m], ``rates_of_t(t)`` their rates dY_i/dt
        [m/s] over the step that ends at t (a lossy contact's damper reads them; None: zero, allowed only without
        one, since the ground's rate is no coordinate of the Exudyn system). ``out`` holds,
        from static equilibrium: ``bounce_m`` (hull CG, up +), ``pitch_rad`` (nose down +),
        ``roll_rad`` (left up +), their ``*_velocity_mps`` / ``*_rate_radps`` and
        ``*_acceleration_mps2`` / ``*_acceleration_radps2`` (from the solver's accelerations),
        and per station (n_samples, N): ``arm_angle_from_rebound_rad``, ``arm_rate_radps``,
        ``arm_acceleration_radps2`` (relative to the hull), ``strut_compression_m`` (along the
        cylinder axis), ``wheel_rise_m`` (absolute, from static), ``track_force_n`` (up +),
        ``stop_moment_nm`` and ``terrain_m`` (the inputs). ``failure`` is None or a
        :class:`~trackride.errors.SimulationError` subclass with ``time_s``; the samples
        stop there.
        """
        check_positive(duration_s=duration_s, sample_hz=sample_hz)
        ratio = 1.0 / (sample_hz * self.step_s)
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ParameterError(f"sample_hz = {sample_hz:g}: 1/sample_hz must be a whole multiple of step_s = {self.step_s:g} s")
        y0 = np.asarray(inputs_of_t(0.0), dtype=float)
        if y0.shape != (self.n,):
            raise ParameterError(f"inputs_of_t(0) has shape {y0.shape}: allowed ({self.n},), one input per station")
        if rates_of_t is None and self.contact_law is not None and self.contact_law.damping_ns_per_m > 0.0:
            raise ParameterError("rates_of_t = None: the vehicle's lossy contact damps the compression's rate, which "
                                 "needs the ground's (allowed: a function of t returning dY_i/dt [m/s], (N,))",
                                 key="rates_of_t", value=None)
        sc, mbs, hull, handles, sensors, ss, static = self._solve_run_static(duration_s, sample_hz)
        ok = run_dynamic(mbs, ss, lambda mbs_, t: set_track_input(mbs_, handles, inputs_of_t(t),
                                                                   None if rates_of_t is None else rates_of_t(t)))
        t, data = sensor_samples(mbs, sensors, duration_s, sample_hz)
        failure = None if ok else solver_failure(t, self.step_s)
        per = [station_kinematics(h, data["stations"][i]["arm"], data["stations"][i].get("piston"), data["hull"])
               for i, h in enumerate(handles)]
        n_keep = len(t)
        for i, (phi, _, _, x, _) in enumerate(per):
            found = station_failure(t, phi, x, self.stations[i], f"station {i}: ")
            if found is not None and found[0] < n_keep and (failure is None or t[found[0]] <= failure.time_s):
                n_keep, failure = found[0], found[1]
        return t[:n_keep], self._outputs(t, data, per, static, inputs_of_t, n_keep, rates_of_t), failure

    def _outputs(self, t, data, per, static, inputs_of_t, n, rates_of_t=None):
        hull = {k: v[:n] for k, v in data["hull"].items()}
        pitch, roll = hull_attitude(hull["RotationMatrix"])
        w, a = hull["AngularVelocity"], hull["AngularAcceleration"]
        # z-y-x angles with yaw held: omega = (roll' cos(pitch), pitch', -roll' sin(pitch))
        cos_p, sin_p = np.cos(pitch), np.sin(pitch)
        roll_rate = w[:, 0] / cos_p
        Y = np.array([np.asarray(inputs_of_t(tt), dtype=float) for tt in t[:n]]).reshape(n, self.n)
        cols = [np.column_stack([p[k][:n] for p in per]) if per else np.zeros((n, 0)) for k in range(5)]
        phi, rate, acc, x, z_w = cols
        z_free = np.array([p.track_free_z_m for p in self.placements])
        k_t = np.array([s.track_stiffness_n_per_m for s in self.stations])
        z_rate = np.column_stack([data["stations"][i]["arm"]["Velocity"][:n, 2] for i in range(self.n)])
        if self.load_levers == "lumped":  # the lumped models' wheel height (see _add_lever_torques)
            place = np.column_stack([static.wheel_x_m, self.y_m, static.wheel_z_m])  # hull frame, at static
            L, alpha = (np.array([getattr(s, k) for s in self.stations]) for k in ("arm_length_m", "arm_angle_rebound_rad"))
            rise = self._arm_drop(static.phi_st_rad) - L * np.cos(alpha + phi)  # L cos(rho_st) - L cos(rho)
            R_n = hull["RotationMatrix"].reshape(n, 1, 3, 3)
            z_w = lumped_wheel_height(R_n, hull["Position"][:, None, :], place, rise)
            turned = np.einsum("nsij,sj->nsi", R_n, place)  # the static places turned with the hull
            z_rate = (hull["Velocity"][:, 2:3] + w[:, None, 0] * turned[..., 1] - w[:, None, 1] * turned[..., 0]
                      + L * np.sin(alpha + phi) * rate)
        compression = z_free + Y - z_w
        Y_rate = (np.zeros_like(Y) if rates_of_t is None
                  else np.array([np.asarray(rates_of_t(tt), dtype=float) for tt in t[:n]]).reshape(n, self.n))
        rise = z_w - (z_free - static.track_load_n / k_t)  # from the static wheel-centre height
        track = np.column_stack([law(compression[:, i], Y_rate[:, i] - z_rate[:, i])
                                 for i, law in enumerate(self.tracks)])
        stop = np.column_stack([law(phi[:, i]) for i, law in enumerate(self.stop_laws)]) \
            if self.stops else np.zeros_like(phi)
        return {
            "time_s": t[:n],
            "bounce_m": hull["Position"][:, 2] - (static.cg_height_m + self.track_free_z_m),
            "bounce_velocity_mps": hull["Velocity"][:, 2],
            "bounce_acceleration_mps2": hull["Acceleration"][:, 2],
            "pitch_rad": pitch - static.hull_pitch_rad,
            "pitch_rate_radps": w[:, 1],
            "pitch_acceleration_radps2": a[:, 1],
            "roll_rad": roll - static.hull_roll_rad,
            "roll_rate_radps": roll_rate,
            "roll_acceleration_radps2": a[:, 0] / cos_p + roll_rate * sin_p * w[:, 1] / cos_p,
            "arm_angle_from_rebound_rad": phi,
            "arm_rate_radps": rate,
            "arm_acceleration_radps2": acc,
            "strut_compression_m": x,
            "wheel_rise_m": rise,
            "track_force_n": track,
            "stop_moment_nm": stop,
            "terrain_m": Y,
        }
