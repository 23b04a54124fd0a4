"""Force laws: small interchangeable objects with one call signature and one compiled kernel.

Every law is called as ``law(q, qdot)`` and returns the force (or moment) it exerts
along its own coordinate ``q``, positive where it pushes back against compression,
i.e. positive = compressive load carried:

* track contact: ``q`` = total track compression under the wheel [m] (static
  compression plus the dynamic part); returns the upward force on the wheel [N];
* stops: ``q`` = arm rotation from static phi_l [rad]; returns the moment of the rebound
  and bump stops on the arm [N m], positive towards bump (the rebound stop pushes up);
* damper: ``q`` = strut compression [m], ``qdot`` its rate [m/s]; returns the force
  opposing compression [N].

Each law is a small frozen dataclass carrying a law ``code`` and its parameters; the
models write both into the station's parameter row and the compiled right-hand side
calls :func:`track_force`, :func:`stop_moment` or :func:`damper_force` with them. The
objects' ``__call__`` runs the very same kernels, so the reference path and the
compiled path cannot disagree on a law. A new law is a new class plus a new code in its
kernel; a law object without a code is refused by the models, never silently replaced.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import math

from .._jit import kernel, vectorized
from ..errors import ParameterError
from ..options import CONTACT_MODES
from .parts import DAMPER_BILINEAR, DAMPER_TABLE, damper_law_force, pchip_eval, pchip_slopes

__all__ = [
    "TRACK_BILATERAL",
    "TRACK_UNILATERAL",
    "TRACK_LOSSY",
    "TRACK_LOSSY_TABLE",
    "contact_force",
    "contact_switch",
    "LossyContact",
    "TabulatedContact",
    "STOPS_NONE",
    "STOPS_ELASTIC",
    "DAMPER_LINEAR",
    "track_force",
    "stop_moment",
    "damper_force",
    "BilateralTrack",
    "UnilateralTrack",
    "ElasticStops",
    "NoStops",
    "LinearDamper",
    "BilinearDamper",
    "TabulatedDamper",
    "track_law",
    "CONTACT_MODES",
]

TRACK_BILATERAL, TRACK_UNILATERAL, TRACK_LOSSY, TRACK_LOSSY_TABLE = 0, 1, 2, 3
STOPS_NONE, STOPS_ELASTIC = 0, 1
DAMPER_LINEAR = 0


@kernel(inline=True)
def track_force(code, s, k_t):
    """Track force on the wheel [N] at total compression ``s`` [m]: the paper's linear spring
    (``code`` 0, pulls in tension) or a unilateral one (``code`` 1, zero on lift-off)."""
    if code == TRACK_UNILATERAL:
        return k_t * max(s, 0.0)
    return k_t * s


@kernel(inline=True)
def contact_force(code, s, s_rate, k_t, c_t, xs, fs, ds, n):
    """The force of a wheel's contact with its track and the ground [N] at total compression ``s`` [m] and
    compression rate ``s_rate`` [m/s]: the track laws of :func:`track_force` (codes 0, 1), or a lossy contact
    (the track system's, docs/track.md): a spring, linear k_t [N/m] (``TRACK_LOSSY``) or the tabulated
    force-deflection (``TRACK_LOSSY_TABLE``: deflections ``xs`` [m], forces ``fs`` [N], PCHIP slopes ``ds``, the
    first ``n`` knots), in parallel with a damper c_t [N s/m]. The lossy contact is unilateral twice over: no
    force off the ground (s <= 0), and no pull from the damper (the sum is held at zero where a fast rebound
    would make it negative; Kelvin-Voigt's known defect, which a unilateral contact must not inherit)."""
    if code == TRACK_BILATERAL or code == TRACK_UNILATERAL:
        return track_force(code, s, k_t)
    if not s > 0.0:
        return 0.0
    if code == TRACK_LOSSY:
        spring = k_t * s
    else:
        spring = pchip_eval(s, xs, fs, ds, n)
    return max(spring + c_t * s_rate, 0.0)


@kernel(inline=True)
def contact_switch(code, s, s_rate, k_t, c_t, xs, fs, ds, n):
    """A damped lossy contact's switching function [N] (:func:`contact_force`'s kinks, for event location): zero
    exactly where its force changes formula, positive where the spring and damper push, negative where the force
    is zero,

        g = k_t s + min(0, c s')            for s <= 0,
        g = min(k_t s, f(s) + c s')          for s > 0,

    f the spring's force (k_t s, or the table's; ``k_t`` then its secant stiffness, a scale). Its zeros are the
    touch-down (s = 0 with s' >= 0: the force jumps from 0 to c s') and the damper's pull-off and return (f(s) +
    c s' = 0 on the ground: the force reaches zero and is held there). The wheel leaving the ground (s = 0 with
    s' < 0) is none: the damper has already held the force at zero (f(0) + c s' < 0), and it is zero on both
    sides. Continuous in s and s' (f(0) = 0)."""
    if not s > 0.0:
        return k_t * s + min(0.0, c_t * s_rate)
    if code == TRACK_LOSSY:
        spring = k_t * s
    else:
        spring = pchip_eval(s, xs, fs, ds, n)
    return min(k_t * s, spring + c_t * s_rate)


@kernel(inline=True)
def stop_moment(code, phi_l, k_stop, phi_rebound_l, phi_bump_l):
    """Moment of the elastic rebound and bump stops on the arm [N m], positive towards bump.

    ``phi_rebound_l`` and ``phi_bump_l`` are the stops' positions from static [rad];
    each stop is a rotational spring of stiffness ``k_stop`` [N m/rad] acting on penetration.
    """
    if code == STOPS_NONE:
        return 0.0
    return k_stop * max(phi_rebound_l - phi_l, 0.0) - k_stop * max(phi_l - phi_bump_l, 0.0)


@kernel
def damper_force(code, c, xdot):
    """Damper force [N] opposing compression at strut velocity ``xdot`` [m/s]: the paper's c x'."""
    return c * xdot


def _each(fn, *args):
    """Evaluate a scalar law kernel over broadcast arrays (the laws branch, so no NumPy source path): ``fn(code, *scalars)``."""
    arrays = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in args[1:]])
    out = np.empty(arrays[0].shape)
    flat = [a.ravel() for a in arrays]
    res = out.ravel()
    for i in range(res.size):
        res[i] = fn(args[0], *[a[i] for a in flat])
    return out if out.ndim else float(out)


@dataclass(frozen=True)
class _Track:
    """A track contact law of stiffness k_t [N/m]; the subclass names its kernel code and mode."""

    stiffness_n_per_m: float

    def __call__(self, q, qdot=0.0):
        return _each(track_force, self.code, q, self.stiffness_n_per_m)


class BilateralTrack(_Track):
    """The paper's linear track: k_t [N/m] in compression and, unphysically, in tension."""

    code = TRACK_BILATERAL
    mode = "bilateral"


class UnilateralTrack(_Track):
    """A track that pushes and never pulls: k_t [N/m] in compression, zero force on lift-off."""

    code = TRACK_UNILATERAL
    mode = "unilateral"


@dataclass(frozen=True)
class LossyContact:
    """The track system's contact under a wheel (docs/track.md): a linear spring k [N/m] and a damper c [N s/m]
    in parallel, unilateral (no force off the ground, no pull from the damper)."""

    stiffness_n_per_m: float
    damping_ns_per_m: float
    code = TRACK_LOSSY
    mode = "unilateral"

    def force(self, s, s_rate=0.0):
        """The contact's force [N] at one compression ``s`` [m] and its rate ``s_rate`` [m/s] (scalars: the
        multibody models' spring laws call this at every residual, without :meth:`__call__`'s broadcasting)."""
        return contact_force(self.code, s, s_rate, self.stiffness_n_per_m, self.damping_ns_per_m, _EMPTY, _EMPTY,
                             _EMPTY, 0)

    def __call__(self, q, qdot=0.0):
        return _each(lambda code, s, v: self.force(s, v), self.code, q, qdot)

    def static_compression(self, force_n):
        """The compression [m] at which the spring carries ``force_n`` [N] at rest."""
        return force_n / self.stiffness_n_per_m

    def row_fields(self) -> dict:
        return {"R_TRACK": self.code, "R_KT": self.stiffness_n_per_m, "R_CT": self.damping_ns_per_m}


@dataclass(frozen=True)
class TabulatedContact:
    """The track system's contact under a wheel with a tabulated force [N] against deflection [m] (from (0, 0),
    rising; PCHIP, straight beyond the last knot with its slope) and a damper c [N s/m] in parallel, unilateral
    as :class:`LossyContact`. ``stiffness_n_per_m`` is its secant stiffness at the last knot (a scale only)."""

    deflections_m: tuple
    forces_n: tuple
    damping_ns_per_m: float
    code = TRACK_LOSSY_TABLE
    mode = "unilateral"

    @property
    def stiffness_n_per_m(self) -> float:
        return self.forces_n[-1] / self.deflections_m[-1]

    def slopes(self):
        return pchip_slopes(self.deflections_m, self.forces_n)

    def __call__(self, q, qdot=0.0):
        x, f, d = (np.asarray(a, dtype=float) for a in (self.deflections_m, self.forces_n, self.slopes()))
        return _each(lambda code, s, v: contact_force(code, s, v, 0.0, self.damping_ns_per_m, x, f, d, x.size),
                     self.code, q, qdot)

    def static_compression(self, force_n):
        """The deflection [m] at which the table carries ``force_n`` [N] at rest (Brent's method on the PCHIP)."""
        from .._roots import brent_root

        hi = self.deflections_m[-1]
        while float(self(hi)) < force_n:
            hi *= 2.0
        return brent_root(lambda s: float(self(s)) - force_n, 0.0, hi, xtol=1e-15, rtol=4e-16, maxiter=200)

    def row_fields(self) -> dict:
        return {"R_TRACK": self.code, "R_KT": self.stiffness_n_per_m, "R_CT": self.damping_ns_per_m,
                "R_NCTAB": len(self.deflections_m), "R_CTAB": (self.deflections_m, self.forces_n, tuple(self.slopes()))}


@dataclass(frozen=True)
class ElasticStops:
    """Elastic rebound and bump stops of rotational stiffness k [N m/rad] at phi_l = rebound, bump [rad]."""

    stiffness_nm_per_rad: float
    rebound_rad: float
    bump_rad: float
    code = STOPS_ELASTIC

    def __call__(self, q, qdot=0.0):
        return _each(stop_moment, self.code, q, self.stiffness_nm_per_rad, self.rebound_rad, self.bump_rad)


@dataclass(frozen=True)
class NoStops:
    """No travel stops (the arm's range is then limited only by the mechanism)."""

    stiffness_nm_per_rad: float = 0.0
    rebound_rad: float = -np.inf
    bump_rad: float = np.inf
    code = STOPS_NONE

    def __call__(self, q, qdot=0.0):
        return 0.0 * np.asarray(q, dtype=float)


@dataclass(frozen=True)
class LinearDamper:
    """The paper's linear strut damper c [N s/m] on piston velocity (or on any damper's compression rate)."""

    damping_ns_per_m: float
    code = DAMPER_LINEAR

    def __call__(self, q, qdot):
        return vectorized(damper_force)(self.code, self.damping_ns_per_m, np.asarray(qdot, dtype=float))

    def row_fields(self) -> dict:
        """The station-row fields of this law (names of :mod:`trackride.physics.assembly`)."""
        return {"R_DAMPER": self.code, "R_C": self.damping_ns_per_m}


@dataclass(frozen=True)
class BilinearDamper:
    """A damper with rate ``compression_ns_per_m`` [N s/m] in compression and ``extension_ns_per_m`` in extension,
    and, beyond the blow-off force ``blowoff_force_n`` [N] either way, the rate ``blowoff_ns_per_m`` [N s/m]."""

    compression_ns_per_m: float
    extension_ns_per_m: float
    blowoff_force_n: float = math.inf
    blowoff_ns_per_m: float = 0.0
    code = DAMPER_BILINEAR

    @property
    def damping_ns_per_m(self) -> float:
        """The compression rate: the rate a semi-active command adds to, and a controller's reference."""
        return self.compression_ns_per_m

    def __call__(self, q, qdot):
        return _each(lambda code, v: damper_law_force(code, self.compression_ns_per_m, self.extension_ns_per_m,
                                                      self.blowoff_force_n, self.blowoff_ns_per_m, v, _EMPTY, _EMPTY,
                                                      _EMPTY, 0), self.code, qdot)

    def row_fields(self) -> dict:
        return {"R_DAMPER": self.code, "R_C": self.compression_ns_per_m, "R_CEXT": self.extension_ns_per_m,
                "R_FBLOW": self.blowoff_force_n, "R_CBLOW": self.blowoff_ns_per_m}


@dataclass(frozen=True)
class TabulatedDamper:
    """A damper's tabulated force [N] against compression rate [m/s] (negative rates: extension), monotone and
    through the origin, interpolated by PCHIP (linear beyond the table with its end slopes)."""

    velocities_mps: tuple
    forces_n: tuple
    code = DAMPER_TABLE
    damping_ns_per_m = 0.0  # no linear part of its own; semi-active commands add to it

    def slopes(self):
        return pchip_slopes(self.velocities_mps, self.forces_n)

    def __call__(self, q, qdot):
        v, f, d = (np.asarray(a, dtype=float) for a in (self.velocities_mps, self.forces_n, self.slopes()))
        return _each(lambda code, vv: damper_law_force(code, 0.0, 0.0, 0.0, 0.0, vv, v, f, d, v.size), self.code, qdot)

    def row_fields(self) -> dict:
        return {"R_DAMPER": self.code, "R_C": 0.0, "R_NDTAB": len(self.velocities_mps),
                "R_DTAB": (self.velocities_mps, self.forces_n, tuple(self.slopes()))}


_EMPTY = np.zeros(1)


def track_law(contact: str, stiffness_n_per_m: float):
    """The track law for ``contact`` = "bilateral" or "unilateral"."""
    if contact == "bilateral":
        return BilateralTrack(stiffness_n_per_m)
    if contact == "unilateral":
        return UnilateralTrack(stiffness_n_per_m)
    raise ParameterError(f"contact = {contact!r}: allowed values are {', '.join(CONTACT_MODES)}", key="contact", value=contact)
