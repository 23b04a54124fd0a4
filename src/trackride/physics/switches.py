"""The kinks of the force laws as switching functions, for the integrators' event location.

Every force law of a station is smooth except where its formula changes: the track's force
reaching zero at lift-off and touch-down (unilateral contact), a stop's contact and release,
a bilinear damper's change of rate at zero velocity and its blow-off knee, and the knots of a
tabulated damper or torsion bar. Across such a point the right-hand side is continuous but
its derivative jumps; an adaptive Runge-Kutta step that straddles one sees an error its
estimate does not measure, and a run with many of them (wheels lifting off on rough ground)
converges slowly and is not its own mirror image. The integrators therefore stop every step
at a kink (:mod:`trackride.solvers.dopri5`, :mod:`trackride.solvers.scipy_engine`).

Each kink is the zero of a switching function ``g``, positive on one side and negative on
the other, computed from the very quantities the laws are given in :mod:`.assembly`
(:func:`~.assembly.track_compression_at`, :func:`~.assembly.damper_coordinate`), so a located
event is where the law itself changes. Station ``i`` owns the functions
``i * N_SWITCH + k`` for the kinds ``k``:

* ``SW_TRACK``: total track compression ``s`` [m] (unilateral contact only: also an undamped lossy contact);
* ``SW_CONTACT_PULL``: a damped lossy contact's :func:`~.laws.contact_switch` [N] in place of ``SW_TRACK``: zero at
  touch-down and where the damper would pull and the force is held at zero instead. The wheel leaving the ground
  is no kink of a damped contact (the force is already held at zero, and is zero off the ground), so ``s`` alone
  would locate an event where the law does not change, and miss the pull-off where it does;
* ``SW_REBOUND``, ``SW_BUMP``: the arm's clearance to the rebound and bump stop [rad]
  (elastic stops only);
* ``SW_DAMPER_RATE``: the damper's compression rate ``v`` [m/s] (bilinear damper with
  different rates either way);
* ``SW_BLOWOFF``: ``F_blow - |c(v) v|`` [N], the margin to the blow-off knee (bilinear
  damper with a finite blow-off force);
* after the stations' functions, one per belt: the force whose sign is its tautness
  (:func:`~.belt.slack_margin`; a belt going slack behind a spring or damped tensioner, or behind a locked idler);
* ``SW_DAMPER_KNOT``, ``SW_SPRING_KNOT``: the distance of the damper's rate [m/s] or of the
  bar's angle from full rebound [rad] to the ends of its table's current interval
  (tabulated damper or bar). These depend on the interval the step started in, its
  *mode*, which the integrator holds fixed over a step and resets after it.

A function that a station's laws do not have is identically ``INACTIVE`` (+inf): it never
changes sign, and the integrators leave it out from the first evaluation on. Nothing here branches on a station's type: the laws' codes in the row decide.
"""

from __future__ import annotations

import math

from .._jit import kernel
from . import assembly as asm
from .laws import STOPS_ELASTIC, TRACK_BILATERAL, TRACK_LOSSY
from .parts import DAMPER_BILINEAR, DAMPER_TABLE, SPRING_TORSION_TABLE, table_interval

__all__ = ["N_SWITCH", "SW_TRACK", "SW_REBOUND", "SW_BUMP", "SW_DAMPER_RATE", "SW_BLOWOFF", "SW_DAMPER_KNOT",
           "SW_SPRING_KNOT", "SW_CONTACT_PULL", "SWITCH_NAMES", "N_MODE", "INACTIVE", "station_switches", "station_modes",
           "switch_count", "switches", "switch_modes", "switch_value"]

(SW_TRACK, SW_REBOUND, SW_BUMP, SW_DAMPER_RATE, SW_BLOWOFF, SW_DAMPER_KNOT, SW_SPRING_KNOT, SW_CONTACT_PULL,
 N_SWITCH) = range(9)
#: What each kind of switching function marks (for event logs and summaries).
SWITCH_NAMES = ("track lift-off/touch-down", "rebound stop", "bump stop", "damper rate change at zero velocity",
                "damper blow-off", "damper table knot", "torsion-bar table knot",
                "lossy contact touch-down or pull-off")
#: Modes per station: the current interval of the damper's table and of the bar's table.
N_MODE = 2
#: The value of a switching function the station's laws do not have (never a crossing: every crossing needs
#: finite values at both ends).
INACTIVE = math.inf


@kernel(inline=True)
def _inside(t, xs, n, k):
    """The distance of ``t`` to the nearer end of table interval ``k`` (:func:`~.parts.table_interval`); negative
    outside it."""
    if k < 0:
        return xs[0] - t
    if k >= n - 1:
        return t - xs[n - 1]
    return min(t - xs[k], xs[k + 1] - t)


@kernel(inline=True)
def _damper_rate(row, phi_l, rate):
    """The damper's compression rate v [m/s]: its coordinate's rate per arm rate times the arm rate."""
    x, f1, _, status = asm.spring_state(row, phi_l)
    _, rate_lever, _ = asm.damper_coordinate(row, phi_l, x, f1)
    return rate_lever * rate


@kernel(inline=True)
def station_switches(row, phi_l, rate, s_track, s_rate, u_c, mode, out):
    """Station ``row``'s switching functions (module docstring) into ``out[0:N_SWITCH]``.

    ``phi_l`` arm rotation from static [rad], ``rate`` its rate [rad/s], ``s_track`` the track's total
    compression [m] and ``s_rate`` its rate [m/s] (:func:`~.assembly.track_compression_at`, the track law's own
    arguments), ``u_c`` the commanded added damping [N s/m], ``mode`` the station's N_MODE table intervals.
    """
    for k in range(N_SWITCH):
        out[k] = INACTIVE
    code = int(row[asm.R_TRACK])
    if code >= TRACK_LOSSY and row[asm.R_CT] > 0.0:
        # a damped contact's kinks in one function: touch-down and the damper's pull-off; its lift-off is none
        out[SW_CONTACT_PULL] = asm.contact_switch_of(row, s_track, s_rate)
    elif code != TRACK_BILATERAL:
        out[SW_TRACK] = s_track
    if int(row[asm.R_STOPS]) == STOPS_ELASTIC:
        out[SW_REBOUND] = phi_l - row[asm.R_PHI_REB]
        out[SW_BUMP] = row[asm.R_PHI_BUMP] - phi_l
    code = int(row[asm.R_DAMPER])
    if code == DAMPER_BILINEAR:
        v = _damper_rate(row, phi_l, rate)
        c = row[asm.R_C] + u_c
        if c != row[asm.R_CEXT]:
            out[SW_DAMPER_RATE] = v
        if math.isfinite(row[asm.R_FBLOW]):
            out[SW_BLOWOFF] = row[asm.R_FBLOW] - abs((c if v > 0.0 else row[asm.R_CEXT]) * v)
    elif code == DAMPER_TABLE:
        v = _damper_rate(row, phi_l, rate)
        n = int(row[asm.R_NDTAB])
        out[SW_DAMPER_KNOT] = _inside(v, row[asm.R_DTAB:asm.R_DTAB + n], n, int(mode[0]))
    if int(row[asm.R_SPRING]) == SPRING_TORSION_TABLE:
        n = int(row[asm.R_NTAB])
        out[SW_SPRING_KNOT] = _inside(row[asm.R_PHIST] + phi_l, row[asm.R_TAB:asm.R_TAB + n], n, int(mode[1]))


@kernel(inline=True)
def station_modes(row, phi_l, rate, mode):
    """Set the station's table intervals (``mode``) from its state; returns True if any changed."""
    changed = False
    if int(row[asm.R_DAMPER]) == DAMPER_TABLE:
        n = int(row[asm.R_NDTAB])
        k = table_interval(_damper_rate(row, phi_l, rate), row[asm.R_DTAB:asm.R_DTAB + n], n)
        if k != int(mode[0]):
            mode[0] = k
            changed = True
    if int(row[asm.R_SPRING]) == SPRING_TORSION_TABLE:
        n = int(row[asm.R_NTAB])
        k = table_interval(row[asm.R_PHIST] + phi_l, row[asm.R_TAB:asm.R_TAB + n], n)
        if k != int(mode[1]):
            mode[1] = k
            changed = True
    return changed


@kernel(inline=True)
def _contact_arguments(z, w, H, S, i):
    """Station ``i``'s track compression [m] and its rate [m/s] (:func:`~.assembly.track_compression_at`) where its
    contact has a kink; (0, 0) for a bilateral track, whose functions :func:`station_switches` leaves inactive
    without reading them (the wheel's rise and lever cost a sine at every step)."""
    if int(S[i, asm.R_TRACK]) == TRACK_BILATERAL:
        return 0.0, 0.0
    return asm.track_compression_at(z, w, H, S, i)


@kernel
def switch_count(H, S):
    """The number of switching functions of a lumped system (N_SWITCH per station, inactive ones included; then
    one per belt: its :func:`~.assembly.belt_slack_margins`)."""
    return S.shape[0] * N_SWITCH + int(H[asm.H_NBELT])


@kernel  # without the runtime (its row views uncounted); the belts' function that allocates has its own
def switches(z, w, u, H, S, mode, g):
    """Every station's switching functions at state ``z`` (the layout of :func:`~.assembly.rhs`) into ``g``."""
    n = S.shape[0]
    nq = n + int(H[asm.H_NH])
    for i in range(n):
        s, s_rate = _contact_arguments(z, w, H, S, i)
        station_switches(S[i], z[nq + i], z[i], s, s_rate, u[2 * i], mode[N_MODE * i:N_MODE * (i + 1)],
                         g[N_SWITCH * i:N_SWITCH * (i + 1)])
    if H[asm.H_NBELT] > 0:
        asm.belt_slack_margins(z, H, S, g[N_SWITCH * n:])


@kernel
def switch_modes(z, H, S, mode):
    """Every station's table intervals from state ``z``; returns True if any changed."""
    n = S.shape[0]
    nq = n + int(H[asm.H_NH])
    changed = False
    for i in range(n):
        if station_modes(S[i], z[nq + i], z[i], mode[N_MODE * i:N_MODE * (i + 1)]):
            changed = True
    return changed


@kernel  # without the runtime, as switches
def switch_value(z, w, u, H, S, mode, k, scratch):
    """Switching function ``k`` alone (one station's, or the belts' (at most 2), are computed into ``scratch`` of
    N_SWITCH)."""
    n = S.shape[0]
    nq = n + int(H[asm.H_NH])
    i = k // N_SWITCH
    if i >= n:  # a belt's
        asm.belt_slack_margins(z, H, S, scratch)
        return scratch[k - N_SWITCH * n]
    s, s_rate = _contact_arguments(z, w, H, S, i)
    station_switches(S[i], z[nq + i], z[i], s, s_rate, u[2 * i], mode[N_MODE * i:N_MODE * (i + 1)], scratch)
    return scratch[k - N_SWITCH * i]
