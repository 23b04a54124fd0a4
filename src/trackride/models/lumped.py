"""The lumped models: one station, or a hull with N stations, in the paper's series or exactly.

Both models step the one right-hand side of :mod:`trackride.physics.assembly` (compiled
where Numba is present); they differ in how each station evaluates X_phi (track
deflection), T_l - T_st and the gravity variation: the state-space model with the
paper's series (Eqs. 11, 13-14; :class:`~trackride.models.state_space.StateSpaceModel`),
the exact model with the exact functions (:class:`~trackride.models.exact.ExactModel`).

A model is built from a plant, a :class:`~trackride.station.Station` (the paper's single
station: the hull's bounce only, hull mass = the station's sprung mass) or a
:class:`~trackride.vehicle.Vehicle` (bounce, pitch and roll), and its options:

* ``contact``: "bilateral" (the paper's linear track) or "unilateral" (no tension: lift-off);
* ``stops``: whether the rebound and bump stops act (elastic, see :mod:`trackride.station`);
* ``lever``: "constant" (the paper's L_o) or "mechanism" (f1(phi), the true strut lever);
* ``gravity``: restore the gravity terms the paper drops (False = the paper's form);
* ``series_terms``: terms of the series K(phi_l) (state-space model only);
* ``geometry``: "notes" (the conventions of docs/vehicle.md, the paper-level form) or "as-built" (a vehicle's
  mechanism as built: the wheels placed by the arms' swing and the hull's finite rotation, their fore-aft and
  lateral inertia, the static attitude; docs/vehicle.md, "The vehicle as built"). As built needs the vehicle's
  ``cg_height_m`` and ``gravity=True`` (the static loads' turned levers are its terms); its wheel kinematics
  are exact in both variants (the series of Eqs. 13-14 is the notes' reading).

Its force laws (track, stops, damper) are objects of :mod:`trackride.physics.laws`, one
set per station in ``model.laws``; a model built with ``laws=`` takes them as given.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import GasVolumeExhaustedError, KinematicsError, ParameterError, SolverError
from ..physics import assembly as asm
from ..physics.belt import B_SIZE
from ..physics.laws import ElasticStops, NoStops, track_law
from .protocol import LinearModel

__all__ = ["LumpedModel", "LEVER_MODES", "SERIES_RANGE_RAD"]

from ..options import LEVER_MODES  # noqa: E402
from ..physics.series import SERIES_RANGE_RAD  # noqa: E402  (re-exported: the models' validity range)

_STATION_STATES = ("arm_rate_radps", "bounce_velocity_mps", "arm_angle_rad", "bounce_m")
_HULL_RATES = ("bounce_velocity_mps", "pitch_rate_radps", "roll_rate_radps")
_HULL_COORDS = ("bounce_m", "pitch_rad", "roll_rad")
_HULL_ACCELERATIONS = ("bounce_acceleration_mps2", "pitch_acceleration_radps2", "roll_acceleration_radps2")


def _option(name, value):
    """``value`` checked against the one definition of the option (:data:`trackride.options.MODEL_OPTIONS`)."""
    from ..options import MODEL_OPTIONS, check_option

    if value is None:
        raise ParameterError(f"{name} = None: give a value ({MODEL_OPTIONS[name].help})", key=name, value=value)
    return check_option(MODEL_OPTIONS[name], value)


def _geometry(value, plant, gravity, station_types):
    """The ``geometry`` option checked against the plant: as built is a vehicle's (its hull turns) with its
    ``cg_height_m`` and the gravity terms on."""
    from ..options import GEOMETRIES_LUMPED

    if value not in GEOMETRIES_LUMPED:
        raise ParameterError(f"geometry = {value!r}: allowed values for the lumped models are "
                             f"{', '.join(GEOMETRIES_LUMPED)}", key="geometry", value=value)
    if value == "as-built":
        if isinstance(plant, station_types):
            raise ParameterError("geometry = 'as-built': a single station has no hull rotation to build; allowed "
                                 "for a vehicle (a station runs the notes' geometry)", key="geometry", value=value)
        if getattr(plant, "cg_height_m", None) is None:
            raise ParameterError(f"vehicle {plant.name!r}: geometry = 'as-built' needs cg_height_m in [vehicle] (the "
                                 "CG's height above the wheel centres at static [m]; docs/formats.md)",
                                 key="cg_height_m", value=None)
        if gravity is not True:
            raise ParameterError(f"gravity = {gravity!r}: geometry = 'as-built' carries the static loads through the "
                                 "turned levers (allowed: gravity = True)", key="gravity", value=gravity)
    return value


def _station_laws(station, eq, contact, stops, track_contact=None):
    """The default laws of one station: the track of ``contact`` (or the track system's contact law
    ``track_contact``, unilateral), elastic stops (or none), the linear damper."""
    if stops:
        stop = ElasticStops(station.stop_stiffness, -eq.phi_st_rad, station.bump_stop_angle_rad - eq.phi_st_rad)
    else:
        stop = NoStops()
    track = track_law(contact, station.track_stiffness_n_per_m) if track_contact is None else track_contact
    return {"track": track, "stops": stop, "damper": station.damper_law()}


def _track_contact(plant, contact):
    """The vehicle's track-system contact law (docs/track.md), or None; refused with the paper's bilateral track."""
    system = getattr(plant, "track_system", None)
    if system is None or system.contact is None:
        return None
    if contact != "unilateral":
        raise ParameterError(f"contact = {contact!r}: vehicle {plant.name!r} has a [vehicle.track.contact] table, a "
                             "unilateral lossy contact (allowed: contact = 'unilateral')", key="contact", value=contact)
    return system.contact


class LumpedModel:
    """A hull with N stations on the compiled right-hand side (module docstring)."""

    name = "lumped"
    variant = None  # assembly.VARIANT_SERIES or VARIANT_EXACT, set by the subclasses

    def __init__(self, plant, *, contact="bilateral", stops=True, lever="constant", gravity=False, series_terms=5,
                 laws=None, geometry="notes"):
        from ..params.station import STATION_TYPES

        self.geometry = _geometry(geometry, plant, gravity, STATION_TYPES)
        self.contact = _option("contact", contact)
        self.stops = _option("stops", stops)
        self.lever_mode = _option("lever", lever)
        self.gravity = _option("gravity", gravity)
        self.series_terms = _option("series_terms", series_terms)
        self.plant = plant
        if isinstance(plant, STATION_TYPES):
            self.is_vehicle = False
            self.vehicle = None
            self.station = plant
            placed = [(plant, 0.0, 0.0)]
            eqs = [plant.equilibrium_for(self.lever_mode)]
            self.static = None
            nh, hull = 1, (plant.sprung_mass_kg, 0.0, 0.0)
            self.station_labels = ("",)
        else:
            self.is_vehicle = True
            self.vehicle = plant
            self.static = plant.equilibrium_for(self.lever_mode, self.geometry)
            placed = [(p.station, p.x_m, p.y_m) for p in plant.stations]
            eqs = list(self.static.stations)
            nh, hull = 3, (plant.riding_mass_kg, plant.riding_pitch_inertia_kgm2, plant.riding_roll_inertia_kgm2)
            self.station_labels = tuple(p.label for p in plant.stations)
            self.station = None
        self.stations = tuple(p[0] for p in placed)
        self.equilibria = tuple(eqs)
        self.n_stations = len(placed)
        self.nh = nh
        if laws is None:
            tc = _track_contact(plant, self.contact) if self.is_vehicle else None
            laws = [_station_laws(st, eq, self.contact, self.stops, tc) for st, eq in zip(self.stations, eqs)]
        if len(laws) != self.n_stations:
            raise ParameterError(f"laws: {len(laws)} sets for {self.n_stations} stations", key="laws", value=len(laws))
        self.laws = tuple(laws)
        # what the laws are, not what was asked for: injected laws decide the contact and stops reported
        modes = {getattr(lw["track"], "mode", "custom") for lw in self.laws}
        self.contact = modes.pop() if len(modes) == 1 else "mixed"
        self.stops = any(lw["stops"].code != 0 for lw in self.laws)
        loops = self.vehicle.belt_loops if self.is_vehicle else ()
        self.H = np.zeros(asm.N_HULL + len(loops) * B_SIZE)
        self.H[asm.H_NH], self.H[asm.H_MASS], self.H[asm.H_IY], self.H[asm.H_IX] = nh, *hull
        self.S = np.zeros((self.n_stations, asm.N_ROW))
        for i, ((st, x, y), eq, lw) in enumerate(zip(placed, eqs, self.laws)):
            self._fill_row(self.S[i], st, eq, x, y, lw)
        self.H[asm.H_RATES] = 1.0 if np.any(self.S[:, asm.R_CT] != 0.0) else 0.0
        if self.geometry == "as-built":
            self._fill_as_built()
        self.belt_sides = tuple(lp[0] for lp in loops)
        if loops:
            self._fill_belts(loops)
        self._work = np.empty(asm.work_size(self.n_stations) + 64)
        self._labels()
        if not self.is_vehicle:  # the single station's names, as in the paper's notation
            s, eq = self.station, self.eq
            self.phi_st, self.x_st, self.rho, self.lever_arm = eq.phi_st_rad, eq.x_st_m, eq.rho_l_rad, eq.lever_arm_m
            self.m_l, self.L, self.k_t = s.unsprung_mass_kg, s.arm_length_m, s.track_stiffness_n_per_m
            self.m_total = s.sprung_mass_kg + s.unsprung_mass_kg
            self.mgl = eq.arm_load_n * s.arm_length_m
            self.preload_m = eq.track_load_n / s.track_stiffness_n_per_m
            self.phi_rebound, self.phi_bump = -eq.phi_st_rad, s.bump_stop_angle_rad - eq.phi_st_rad
            self.track, self.stop, self.damper = self.laws[0]["track"], self.laws[0]["stops"], self.laws[0]["damper"]

    # ---- construction --------------------------------------------------------------------

    @property
    def eq(self):
        """The static equilibrium of the (first) station."""
        return self.equilibria[0]

    @property
    def options(self) -> dict:
        out = {"contact": self.contact, "stops": self.stops, "lever": self.lever_mode, "gravity": self.gravity}
        if self.geometry != "notes":
            out["geometry"] = self.geometry
        if self.variant == asm.VARIANT_SERIES:
            out["series_terms"] = self.series_terms
        return out

    def _fill_row(self, row, st, eq, x_m, y_m, laws):
        for key in ("track", "stops", "damper"):
            if not hasattr(laws.get(key), "code"):
                raise ParameterError(f"laws[{key!r}] = {laws.get(key)!r}: a law needs a compiled kernel code "
                                     "(see trackride.physics.laws)", key=key, value=laws.get(key))
        a = asm
        fields = st.row_fields(eq, self.series_terms)  # the station's own parts: its spring, its damper's mount
        fields.update(laws["damper"].row_fields())
        for name, value in fields.items():
            if name == "R_COEF":
                row[a.R_COEF:a.R_COEF + len(value)] = value
            elif name in ("R_TAB", "R_DTAB"):  # (knots, values, slopes), each in its block of the row
                width = a.MAX_KNOTS if name == "R_TAB" else a.MAX_DAMPER_KNOTS
                start = getattr(a, name)
                for k, column in enumerate(value):
                    row[start + k * width:start + k * width + len(column)] = column
            else:
                row[getattr(a, name)] = value
        row[a.R_L], row[a.R_RHO], row[a.R_PHIST], row[a.R_ML] = st.arm_length_m, eq.rho_l_rad, eq.phi_st_rad, st.unsprung_mass_kg
        row[a.R_COS_RHO], row[a.R_SIN_RHO] = math.cos(eq.rho_l_rad), math.sin(eq.rho_l_rad)
        track = laws["track"]
        row[a.R_KT] = track.stiffness_n_per_m
        for name, value in (track.row_fields().items() if hasattr(track, "row_fields") else ()):
            if name == "R_CTAB":
                for k, column in enumerate(value):
                    row[a.R_CTAB + k * a.MAX_KNOTS:a.R_CTAB + k * a.MAX_KNOTS + len(column)] = column
            else:
                row[getattr(a, name)] = value
        if hasattr(track, "static_compression"):
            row[a.R_S0] = track.static_compression(eq.track_load_n)
            row[a.R_FTST] = float(track(row[a.R_S0]))
        else:
            row[a.R_S0] = eq.track_load_n / st.track_stiffness_n_per_m
            row[a.R_FTST] = row[a.R_KT] * row[a.R_S0]
        stop = laws["stops"]
        row[a.R_KSTOP], row[a.R_PHI_REB], row[a.R_PHI_BUMP] = stop.stiffness_nm_per_rad, stop.rebound_rad, stop.bump_rad
        row[a.R_W], row[a.R_X], row[a.R_Y] = eq.arm_load_n, x_m, y_m
        row[a.R_VARIANT] = self.variant
        row[a.R_TRACK], row[a.R_STOPS] = laws["track"].code, stop.code
        row[a.R_LEVER] = a.LEVER_MECHANISM if self.lever_mode == "mechanism" else a.LEVER_CONSTANT
        row[a.R_GRAVITY] = 1.0 if self.gravity else 0.0
        row[a.R_NTERMS] = self.series_terms

    def _fill_as_built(self):
        """The hull's static attitude and each row's as-built fields (assembly R_BZ .. R_ZW0): the static wheel
        centre (x_i, y_i, -cg_height_m) in the hull frame and its height's levers at the static pose, from the
        right-hand side's own functions (so that the static balance it leaves out is exactly that of its terms)."""
        a = asm
        self.H[a.H_GEOM] = a.GEOMETRY_AS_BUILT
        self.H[a.H_TH0], self.H[a.H_PSI0] = self.static.pitch_rad, self.static.roll_rad
        z0 = np.zeros(self.n_states)
        for row in self.S:
            row[a.R_BZ] = -self.vehicle.cg_height_m
            row[a.R_ZW0] = 0.0
            row[a.R_ZW0] = a.as_built_wheel_rise(row, self.H, z0, self.n_stations + 3 + self.n_stations, 0.0)
            row[a.R_H0T], row[a.R_H0P], row[a.R_H0F] = a.as_built_levers(row, self.H, z0, 2 * self.n_stations + 3, 0.0)

    def _fill_belts(self, loops):
        """The belts' blocks of H (:mod:`trackride.physics.belt`'s layout) from the vehicle's loops at static
        (docs/track.md), and each row's static belt moment R_BM0 from the right-hand side's own kernel (so that
        the statics' balance of it is exactly what the right-hand side removes)."""
        from ..physics import belt as bl

        a = asm
        self.H[a.H_NBELT] = len(loops)
        ten = self.vehicle.belt.tensioner
        for k, (side, y, idx, loop, mass, statics) in enumerate(loops):
            B = self.H[a.N_HULL + k * bl.B_SIZE:a.N_HULL + (k + 1) * bl.B_SIZE]
            if len(statics.radii) > bl.MAX_CIRCLES:
                raise ParameterError(f"vehicle {self.vehicle.name!r}: {len(statics.radii)} circles in the {side} belt's "
                                     f"loop; allowed at most {bl.MAX_CIRCLES}", key="rollers_m", value=len(statics.radii))
            B[bl.B_KIND] = bl.TENSIONER_KINDS[ten.kind]
            B[bl.B_F0] = statics.force_at_static_n
            B[bl.B_K], B[bl.B_C] = ten.stiffness_n_per_m, ten.damping_ns_per_m
            B[bl.B_EA] = ten.axial_stiffness_n if math.isfinite(ten.axial_stiffness_n) else 0.0
            B[bl.B_T0], B[bl.B_L0] = statics.tension_n, statics.length_m
            B[bl.B_EX], B[bl.B_EZ] = ten.direction
            B[bl.B_NC], B[bl.B_IDLER] = len(statics.radii), statics.idler
            for j in range(len(statics.radii)):
                o = bl.B_CIRCLES + bl.C_SIZE * j
                B[o + bl.C_X], B[o + bl.C_Z] = statics.centres[j]
                B[o + bl.C_R], B[o + bl.C_CONVEX] = statics.radii[j], statics.convex[j]
                B[o + bl.C_STATION] = idx[statics.slots[j]] if statics.slots[j] >= 0 else -1
            bl.fixed_spans(B)
        self.S[:, a.R_BM0] = 0.0
        work = np.zeros(a.work_size(self.n_stations))
        z0 = np.zeros(self.n_states)
        a.belt_moments(z0, self.H, self.S, work, self.geometry == "as-built")
        base = a.WORK_FIXED + 5 * self.n_stations + 5 * self.n_stations
        self.S[:, a.R_BM0] = work[base:base + self.n_stations]

    @property
    def input_rates(self) -> bool:
        """Whether the right-hand side takes the ground's rates after its heights (a lossy contact's damper)."""
        return bool(self.H[asm.H_RATES] > 0)

    def _inputs(self, w):
        """The inputs as the right-hand side takes them: N heights [m], then N rates [m/s] where it takes rates (N
        heights alone are the ground at rest: rates zero)."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        if self.input_rates and w.size == self.n_stations:
            return np.concatenate([w, np.zeros(self.n_stations)])
        return w

    def _labels(self):
        n, nh = self.n_stations, self.nh
        if not self.is_vehicle:
            self.state_labels = _STATION_STATES
            self.input_labels = ("terrain_m",)
            self.command_labels = ("added_damping_ns_per_m", "actuator_force_n")
            self.coordinate_labels = ("arm_angle_rad", "bounce_m")
        else:
            lab = self.station_labels
            self.state_labels = (tuple(f"{s}_arm_rate_radps" for s in lab) + _HULL_RATES[:nh]
                                 + tuple(f"{s}_arm_angle_rad" for s in lab) + _HULL_COORDS[:nh])
            self.input_labels = tuple(f"{s}_terrain_m" for s in lab)
            self.command_labels = tuple(f"{s}_{c}" for s in lab for c in ("added_damping_ns_per_m", "actuator_force_n"))
            self.coordinate_labels = tuple(f"{s}_arm_angle_rad" for s in lab) + _HULL_COORDS[:nh]
        # typical magnitudes (atol = rtol * scale): arm rates 1 rad/s, hull rates 0.1, arm angles 0.1 rad, hull 0.01
        self.state_scale = np.concatenate([np.full(n, 1.0), np.full(nh, 0.1), np.full(n, 0.1), np.full(nh, 0.01)])

    # ---- the protocol -------------------------------------------------------------------------

    @property
    def n_states(self) -> int:
        return 2 * (self.n_stations + self.nh)

    def initial_state(self):
        """At rest at static equilibrium: zeros."""
        return np.zeros(self.n_states)

    def zero_commands(self):
        return np.zeros(2 * self.n_stations)

    def evaluate(self, z, w, u):
        """(dz/dt, status code) at one state; no exception (the integrators' call)."""
        out = np.empty(self.n_states)
        status = asm.rhs(np.asarray(z, dtype=float), self._inputs(w), np.asarray(u, dtype=float), self.H, self.S,
                         self._work, out)
        return out, status

    # ---- the kinks of its force laws (trackride.physics.switches) --------------------------------

    def switch_modes(self, z, mode=None):
        """The modes of the switching functions (the tables' intervals) at state ``z``: a new array, or
        ``mode`` updated in place; returns (mode, changed)."""
        from ..physics import switches as sw

        if mode is None:
            mode = np.full(self.n_stations * sw.N_MODE, -2.0)
        changed = sw.switch_modes(np.asarray(z, dtype=float), self.H, self.S, mode)
        return mode, bool(changed)

    def switching_functions(self, z, w, u, mode):
        """Every switching function at state ``z``, ground inputs ``w`` and commands ``u`` (module
        :mod:`trackride.physics.switches`: N_SWITCH per station, +1 where a law has no such kink)."""
        from ..physics import switches as sw

        g = np.empty(sw.switch_count(self.H, self.S))
        sw.switches(np.ascontiguousarray(z, dtype=float), self._inputs(w), np.asarray(u, dtype=float),
                    self.H, self.S, mode, g)
        return g

    def switch_label(self, k):
        """What switching function ``k`` marks, and where: e.g. ``'s3: track lift-off/touch-down'``."""
        from ..physics import switches as sw

        if k >= self.n_stations * sw.N_SWITCH:
            return f"{self.belt_sides[k - self.n_stations * sw.N_SWITCH]} belt: slack or taut"
        lab = self.station_labels[k // sw.N_SWITCH]
        return f"{lab + ': ' if lab else ''}{sw.SWITCH_NAMES[k % sw.N_SWITCH]}"

    def rhs(self, t, x, w, u=None):
        """dx/dt at one state [SI per second]; raises a typed error outside the mechanism's range."""
        u = self.zero_commands() if u is None else u
        out, status = self.evaluate(x, w, u)
        if status != asm.OK:
            raise self.failure(status, t, x)
        return out

    def failure(self, status, t, z):
        """The typed error of a status code at time ``t`` [s] and state ``z``."""
        return failure_error(self, status, t, z)

    def check_state(self, t, z):
        """Raise a typed error if the strut left its physical range at time ``t`` [s]."""
        self.rhs(t, z, np.zeros(self.n_stations))

    # ---- signals ------------------------------------------------------------------------------

    def station_signals(self, Z, W, U):
        """(n_samples, N, N_OUT) station signals (assembly.OUT_NAMES) at sampled states; ``W`` the ground's heights
        (n_samples, N) [m] and, where the model takes them (:attr:`input_rates`), their rates after them (N more
        columns [m/s]; without them the ground is taken at rest)."""
        W = np.asarray(W, dtype=float)
        if self.input_rates and W.shape[1] == self.n_stations:
            W = np.hstack([W, np.zeros_like(W)])
        out = np.empty((Z.shape[0], self.n_stations, asm.N_OUT))
        asm.outputs(np.ascontiguousarray(Z), np.ascontiguousarray(W), np.ascontiguousarray(U), self.H, self.S, out)
        return out

    def belt_signals(self, Z):
        """Per belt side, {name: (n_samples,)} of :data:`~trackride.physics.assembly.BELT_OUT_NAMES` at sampled
        states."""
        if not self.belt_sides:
            return {}
        out = np.empty((Z.shape[0], len(self.belt_sides), len(asm.BELT_OUT_NAMES)))
        asm.belt_outputs(np.ascontiguousarray(Z), self.H, self.S, out)
        return {f"{side}_{name}": out[:, k, j] for k, side in enumerate(self.belt_sides)
                for j, name in enumerate(asm.BELT_OUT_NAMES)}

    def signals(self, t, Z, D, W, U, with_commands=False):
        """Labelled time series of a run (SI units in the names), from sampled states, derivatives,
        ground inputs (n, N) and commands (n, 2N)."""
        n, nh = self.n_stations, self.nh
        nq = n + nh
        st = self.station_signals(Z, W, U)
        names = asm.OUT_NAMES if with_commands else tuple(k for k in asm.OUT_NAMES if not k.startswith("actuator"))
        idx = [asm.OUT_NAMES.index(k) for k in names]
        if not self.is_vehicle:
            sig = {"time_s": t, "terrain_m": W[:, 0], "bounce_m": Z[:, 3], "bounce_velocity_mps": Z[:, 1],
                   "bounce_acceleration_mps2": D[:, 1], "arm_angle_rad": Z[:, 2], "arm_rate_radps": Z[:, 0],
                   "arm_acceleration_radps2": D[:, 0]}
            for k, j in zip(names, idx):
                sig[k] = st[:, 0, j]
            if with_commands:
                sig["added_damping_ns_per_m"] = U[:, 0]
            return sig
        sig = {"time_s": t}
        for j, (c, r, a) in enumerate(zip(_HULL_COORDS, _HULL_RATES, _HULL_ACCELERATIONS)):
            sig[c], sig[r], sig[a] = Z[:, nq + n + j], Z[:, n + j], D[:, n + j]
        v = self.vehicle
        sig["driver_acceleration_mps2"] = v.point_motion(D[:, n], D[:, n + 1], D[:, n + 2])
        sig["driver_velocity_mps"] = v.point_motion(Z[:, n], Z[:, n + 1], Z[:, n + 2])
        sig.update(self.belt_signals(Z))
        for i, lab in enumerate(self.station_labels):
            sig[f"{lab}_terrain_m"] = W[:, i]
            sig[f"{lab}_arm_angle_rad"] = Z[:, nq + i]
            sig[f"{lab}_arm_rate_radps"] = Z[:, i]
            sig[f"{lab}_arm_acceleration_radps2"] = D[:, i]
            for k, j in zip(names, idx):
                sig[f"{lab}_{k}"] = st[:, i, j]
            if with_commands:
                sig[f"{lab}_added_damping_ns_per_m"] = U[:, 2 * i]
        return sig

    # ---- linearisation ------------------------------------------------------------------------

    def output_labels(self):
        """Outputs of the linear model: accelerations, then per station strut travel, strut velocity, dynamic track load."""
        acc = ("bounce_acceleration_mps2",) if not self.is_vehicle else _HULL_ACCELERATIONS + ("driver_acceleration_mps2",)
        per = ("strut_travel_m", "strut_velocity_mps", "dynamic_track_load_n")
        if not self.is_vehicle:
            return acc + per
        return acc + tuple(f"{s}_{p}" for s in self.station_labels for p in per)

    def _linear_outputs(self, z, w, u):
        d, _ = self.evaluate(z, w, u)  # about static equilibrium: inside the mechanism's range
        n = self.n_stations
        acc = [d[n]] if not self.is_vehicle else [d[n], d[n + 1], d[n + 2],
                                                  self.vehicle.point_motion(d[n], d[n + 1], d[n + 2])]
        st = self.station_signals(z[None, :], np.atleast_1d(w)[None, :], u[None, :])[0]
        per = []
        for i in range(n):
            per += [st[i, 2] - self.S[i, asm.R_XST], st[i, 3], st[i, 9] - self.S[i, asm.R_KT] * self.S[i, asm.R_S0]]
        return np.array(acc + per)

    def linearize(self, step=1e-6) -> LinearModel:
        """A, B_w, B_u, C, D about static equilibrium by central differences of the compiled right-hand side.

        Steps are ``step`` times each variable's typical magnitude (states), 1 mm (inputs),
        1e3 N s/m and 1 N (commands); the right-hand side is smooth about static
        equilibrium (stops clear, track in compression), so the error is O(step^2).
        """
        if self.input_rates:
            raise ParameterError(f"linearize: the lossy contact's damper (damping_ns_per_m = {self.S[0, asm.R_CT]:g}) takes "
                                 "the ground's rate, an input the linear model does not carry; allowed: a contact without "
                                 "damping", key="damping_ns_per_m", value=float(self.S[0, asm.R_CT]))
        z0 = self.initial_state()
        w0 = np.zeros(self.n_stations)
        u0 = self.zero_commands()
        cols = {"x": (z0, self.state_scale * step), "w": (w0, np.full(w0.size, 1e-3 * step * 1e3)),
                "u": (u0, np.tile([1e3, 1.0], self.n_stations) * step * 1e3)}

        def jac(fn, which):
            base, steps = cols[which]
            out = []
            for j in range(base.size):
                args = {"x": z0, "w": w0, "u": u0}
                hi, lo = dict(args), dict(args)
                e = np.zeros(base.size)
                e[j] = steps[j]
                hi[which], lo[which] = base + e, base - e
                out.append((fn(hi["x"], hi["w"], hi["u"]) - fn(lo["x"], lo["w"], lo["u"])) / (2 * steps[j]))
            return np.array(out).T.reshape(-1, base.size)

        def f(z, w, u):
            return self.rhs(0.0, z, w, u)

        A, B_w, B_u = self.state_matrix(step), jac(f, "w"), jac(f, "u")
        C, D_w, D_u = jac(self._linear_outputs, "x"), jac(self._linear_outputs, "w"), jac(self._linear_outputs, "u")
        lengths = [st.arm_length_m for st in self.stations] + [1.0]
        if self.is_vehicle:
            xs = [p.x_m for p in self.vehicle.stations]
            lengths += [max(abs(min(xs)), abs(max(xs))), self.vehicle.track_width_m / 2]
        # which part a mode moves: each arm by its wheel's absolute rise (hull rise at the station plus L_phi phi),
        # the hull by its rise at the CG, at the end stations (pitch) and at the tracks (roll). A hull mode on a soft
        # suspension turns every arm against the hull while the wheels stay on the ground: measured by the arm
        # angle alone it would look like wheel hop.
        n, nh = self.n_stations, self.nh
        disp = np.zeros((n + nh, n + nh))
        for i in range(n):
            row = self.S[i]
            disp[i, i] = row[asm.R_L] * math.sin(row[asm.R_RHO])
            disp[i, n] = 1.0
            if nh == 3:
                disp[i, n + 1], disp[i, n + 2] = -row[asm.R_X], row[asm.R_Y]
        for j in range(nh):
            disp[n + j, n + j] = lengths[n + j]
        return LinearModel(A=A, B_w=B_w, B_u=B_u, C=C, D=np.hstack([D_w, D_u]), state_labels=self.state_labels,
                           input_labels=self.input_labels, command_labels=self.command_labels,
                           output_labels=self.output_labels(), coordinate_labels=self.coordinate_labels,
                           coordinate_lengths_m=tuple(lengths), displacement_map=disp)

    def state_matrix(self, step=1e-6):
        """A = d(dx/dt)/dx about static equilibrium (central differences, as in :meth:`linearize`)."""
        z0, w0, u0 = self.initial_state(), np.zeros(self.n_stations), self.zero_commands()
        cols = []
        for j, h in enumerate(self.state_scale * step):
            e = np.zeros(z0.size)
            e[j] = h
            cols.append((self.rhs(0.0, z0 + e, w0, u0) - self.rhs(0.0, z0 - e, w0, u0)) / (2 * h))
        return np.array(cols).T

    def highest_mode_hz(self) -> float:
        """The highest oscillation frequency of the linear model [Hz], |Im lambda| / 2 pi (sets the minimum
        sample rate: a real, overdamped pole does not oscillate, so it needs no samples per period).

        Cached per plant and options (the linear model depends on nothing else).
        """
        key = (type(self).__name__, self.plant, tuple(sorted(self.options.items())))
        value = _HIGHEST_MODE.get(key)
        if value is None:
            value = float(np.max(np.abs(np.linalg.eigvals(self.state_matrix()).imag)) / (2 * np.pi))
            if len(_HIGHEST_MODE) > 256:
                _HIGHEST_MODE.clear()
            _HIGHEST_MODE[key] = value
        return value


_HIGHEST_MODE: dict = {}


def failure_error(model, status, t, z):
    """The typed error for an integrator status code at time ``t`` [s] with state ``z`` (of ``model``)."""
    z = np.asarray(z, dtype=float)
    n = model.n_stations
    nq = n + model.nh
    where = ""
    if status in (asm.FAIL_DEAD_POINT, asm.FAIL_VOLUME):
        for i in range(n):
            row = model.S[i]
            if row[asm.R_SPRING] != asm.SPRING_GAS:  # a torsion bar has no dead point and no gas volume
                continue
            x, f1, st = asm.strut_state(row, float(z[nq + i]))
            if st == status:
                phi = math.degrees(row[asm.R_PHIST] + z[nq + i])
                lab = model.station_labels[i]
                where = f"{'station ' + lab + ': ' if lab else ''}the arm at {phi:.2f} deg from full rebound"
                if status == asm.FAIL_VOLUME:
                    where += f", strut compression {x:.4g} m (gas_volume_m3 = {row[asm.R_V0]:g})"
                break
        where = where or "a trial step"
    if status == asm.FAIL_DEAD_POINT:
        return KinematicsError(f"t = {t:.6g} s: {where} reached the dead point of the slider-crank of Eq. (1) "
                               "(f1 <= 0 or not assembled): arm past its stops", time_s=t)
    if status == asm.FAIL_VOLUME:
        return GasVolumeExhaustedError(f"t = {t:.6g} s: {where}: the strut compression exhausts the gas volume", time_s=t)
    if status == asm.FAIL_NONFINITE:
        return SolverError(f"t = {t:.6g} s: non-finite derivative at state {np.array2string(z, precision=4)}", time_s=t)
    return SolverError(f"t = {t:.6g} s: the integrator's step size underflowed at state {np.array2string(z, precision=4)} "
                       "(not a physical event: tighten rtol, or the model is too stiff for an explicit method)", time_s=t)
