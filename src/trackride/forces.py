"""Force laws: small interchangeable objects with one call signature.

Every law is called as ``law(q, qdot)`` and returns the force (or moment) it exerts
along its own coordinate ``q``, positive where it pushes ``q`` back towards zero
compression, i.e. positive = compressive load carried:

* track contact: ``q`` = total track compression under the wheel [m] (static
  compression ``(M + m_l) g / k_t`` plus the dynamic part); returns the upward force on
  the wheel [N];
* stops: ``q`` = penetration into the stop [rad] (zero or negative when clear);
  returns the moment pushing the arm out of the stop [N m];
* damper: ``q`` = strut compression [m], ``qdot`` its rate [m/s]; returns the force
  opposing compression [N].

A new law is a new class with the same ``__call__``; the models take them as data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BilateralTrack",
    "UnilateralTrack",
    "ElasticStop",
    "LinearDamper",
    "track_law",
    "CONTACT_MODES",
]

CONTACT_MODES = ("bilateral", "unilateral")


@dataclass(frozen=True)
class BilateralTrack:
    """The paper's linear track: k_t [N/m] in compression and, unphysically, in tension."""

    stiffness_n_per_m: float

    def __call__(self, q, qdot=0.0):
        return self.stiffness_n_per_m * np.asarray(q, dtype=float)

    mode = "bilateral"


@dataclass(frozen=True)
class UnilateralTrack:
    """A track that pushes and never pulls: k_t [N/m] in compression, zero force on lift-off."""

    stiffness_n_per_m: float

    def __call__(self, q, qdot=0.0):
        return self.stiffness_n_per_m * np.maximum(np.asarray(q, dtype=float), 0.0)

    mode = "unilateral"


@dataclass(frozen=True)
class ElasticStop:
    """A stiff elastic travel stop of rotational stiffness k [N m/rad], active for penetration > 0."""

    stiffness_nm_per_rad: float

    def __call__(self, q, qdot=0.0):
        return self.stiffness_nm_per_rad * np.maximum(np.asarray(q, dtype=float), 0.0)


@dataclass(frozen=True)
class LinearDamper:
    """The paper's linear strut damper c [N s/m] on piston velocity."""

    damping_ns_per_m: float

    def __call__(self, q, qdot):
        return self.damping_ns_per_m * np.asarray(qdot, dtype=float)


def track_law(contact: str, stiffness_n_per_m: float):
    """The track law for ``contact`` = "bilateral" or "unilateral"."""
    if contact == "bilateral":
        return BilateralTrack(stiffness_n_per_m)
    if contact == "unilateral":
        return UnilateralTrack(stiffness_n_per_m)
    raise ValueError(f"contact = {contact!r}: allowed values are {', '.join(CONTACT_MODES)}")
