"""The systems the compiled integrator steps, by code: a lumped hull with stations, or a linear system.

``evaluate(kind, z, w, u, H, S, work, out)`` writes dz/dt into ``out`` and returns a
status code of :mod:`trackride.physics.assembly` (``OK`` = 0); ``switches``, ``switch_modes``
and ``switch_value`` give the kinks of its right-hand side as switching functions
(:mod:`trackride.physics.switches`) for event location. The integrator knows only these
signatures: which physics it steps is data (``kind``, ``H``, ``S``).

* ``SYSTEM_LUMPED``: :func:`trackride.physics.assembly.rhs` (``H`` the hull vector, ``S``
  the station rows);
* ``SYSTEM_LINEAR``: ``dz/dt = A z + B_w w + B_u u`` with ``H = [n, n_w, n_u, A.ravel(),
  B_w.ravel(), B_u.ravel()]`` (row-major) and ``S`` unused: linearised models, and the
  analytic problems the integrator is tested on.
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from ..physics import assembly, switches as sw

__all__ = ["SYSTEM_LUMPED", "SYSTEM_LINEAR", "evaluate", "pack_linear", "switch_count", "switches", "switch_modes",
           "switch_value"]

SYSTEM_LUMPED, SYSTEM_LINEAR = 0, 1


@kernel
def linear_rhs(z, w, u, H, out):
    """dz/dt = A z + B_w w + B_u u with the matrices packed in ``H`` (module docstring)."""
    n, nw, nu = int(H[0]), int(H[1]), int(H[2])
    oa = 3
    ow = oa + n * n
    ou = ow + n * nw
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += H[oa + i * n + j] * z[j]
        for j in range(nw):
            acc += H[ow + i * nw + j] * w[j]
        for j in range(nu):
            acc += H[ou + i * nu + j] * u[j]
        out[i] = acc
    return assembly.OK


@kernel(inline=True)
def evaluate(kind, z, w, u, H, S, work, out):
    """dz/dt of system ``kind`` (module docstring); returns a status code."""
    if kind == SYSTEM_LINEAR:
        return linear_rhs(z, w, u, H, out)
    return assembly.rhs(z, w, u, H, S, work, out)


@kernel
def input_rates(kind, H):
    """Whether system ``kind`` takes the ground inputs' rates after their heights (a lumped system with a lossy
    contact, :data:`~trackride.physics.assembly.H_RATES`)."""
    if kind == SYSTEM_LINEAR:
        return False
    return H[assembly.H_RATES] > 0


@kernel
def switch_count(kind, H, S):
    """The number of switching functions of system ``kind`` (:mod:`trackride.physics.switches`; a linear
    system has none)."""
    if kind == SYSTEM_LINEAR:
        return 0
    return sw.switch_count(H, S)


@kernel
def switches(kind, z, w, u, H, S, mode, g):
    """The switching functions of system ``kind`` at state ``z`` into ``g``."""
    if kind != SYSTEM_LINEAR:
        sw.switches(z, w, u, H, S, mode, g)


@kernel
def switch_modes(kind, z, H, S, mode):
    """The modes (tables' intervals) of system ``kind``'s switching functions at ``z``; True if any changed."""
    if kind == SYSTEM_LINEAR:
        return False
    return sw.switch_modes(z, H, S, mode)


@kernel
def switch_value(kind, z, w, u, H, S, mode, k, scratch):
    """Switching function ``k`` of system ``kind`` at state ``z``."""
    if kind == SYSTEM_LINEAR:
        return 1.0
    return sw.switch_value(z, w, u, H, S, mode, k, scratch)


def pack_linear(A, B_w=None, B_u=None):
    """The ``H`` vector of a linear system dz/dt = A z + B_w w + B_u u."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    B_w = np.zeros((n, 0)) if B_w is None else np.asarray(B_w, dtype=float).reshape(n, -1)
    B_u = np.zeros((n, 0)) if B_u is None else np.asarray(B_u, dtype=float).reshape(n, -1)
    return np.concatenate([[n, B_w.shape[1], B_u.shape[1]], A.ravel(), B_w.ravel(), B_u.ravel()])
