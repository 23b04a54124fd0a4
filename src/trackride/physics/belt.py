"""The track's belt: its length round sprocket, road wheels, idler and rollers, and the tensioner that sets its tension.

docs/track.md, "The belt", derives what is here. Per side, in the **belt frame** (the hull's side plane: x forward
from the CG, z up from the road-wheel centres' line at static) the belt is a closed loop round circles taken in
loop order, counter-clockwise in (x, z): forward along the bottom from the rear element through the road wheels,
round the front one, back along the top over the rollers. Every circle lies on the left of the belt's direction of
travel. Between circles A and B (centres a, b, radii r_a, r_b) the belt runs on their common tangent,

    t = e cos g + e_perp sin g,   sin g = (r_a - r_b) / D,   length D cos g = sqrt(D^2 - (r_a - r_b)^2),

e the unit vector from a to b, D = |b - a|, e_perp = e turned +90 deg; it wraps circle k by beta_k, the signed
turn from its incoming to its outgoing span. The length is

    L = sum of the spans' lengths + sum_k r_k beta_k,        dL / dc_k = t_in,k - t_out,k

(the tangent points slide on the circles: the gradient is exact, and the belt of tension T pushes circle k with
T (t_out - t_in)). The sprocket, idler and rollers are wrapped from outside (beta in [-pi/2, 3 pi/2): a roller on a
straight top run turns the belt by about nothing, either way as the idler moves, continuously); the
road wheels' beta is signed, in (-pi, pi]: the lower run follows every road wheel, also one above its
neighbours' common tangent (Dhir and Sankar's reading of a track pressed between wheel and ground; the
belt's pull on such a wheel is its share of holding the belt down on the ground under it).

The tensioner (``TENSIONER_*``) moves the idler along the unit vector e (outward: tensioning) by s [m] from its
static place:

* constant force F (and damping c): the belt inextensible at its static length L_0; s solves L(s) = L_0 and
  T = (F - c s') / g, g = dL/ds = (t_in - t_out)_idler . e;
* spring: F = F_0 - k s - c s', the same closure, s' = -(sum_i dL/dphi_i phi_i') / g (the wheels' motion);
* locked: s = 0, the belt elastic of axial stiffness EA: T = max(0, T_0 + EA (L - L_0) / L_0).

A slack belt carries nothing: T is held at zero where the spring's force would go below it.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel

__all__ = ["loop_length", "belt_span", "side_tension", "slack_margin", "fixed_spans", "TENSIONER_NONE", "TENSIONER_CONSTANT",
           "TENSIONER_SPRING", "TENSIONER_LOCKED", "TENSIONER_KINDS", "MAX_CIRCLES", "B_SIZE", "B_KIND", "B_F0", "B_K", "B_C",
           "B_EA", "B_T0", "B_L0", "B_EX", "B_EZ", "B_NC", "B_IDLER", "B_CIRCLES", "C_X", "C_Z", "C_R", "C_CONVEX",
           "C_STATION", "C_FIXED", "C_TX", "C_TZ", "C_LN", "C_TH", "C_SIZE", "SCRATCH_SIZE"]

TENSIONER_NONE, TENSIONER_CONSTANT, TENSIONER_SPRING, TENSIONER_LOCKED = 0, 1, 2, 3
#: The tensioner kinds of a vehicle file's ``[vehicle.track.tensioner]`` ``kind`` and their codes.
TENSIONER_KINDS = {"constant": TENSIONER_CONSTANT, "spring": TENSIONER_SPRING, "locked": TENSIONER_LOCKED}

#: Most circles of one side's loop (road wheels, sprocket, idler, rollers).
MAX_CIRCLES = 24
# one side's block of the hull vector: the tensioner's code and data (force [N] at static, stiffness [N/m],
# damping [N s/m], the belt's axial stiffness EA [N], its static tension [N] and length [m], the direction e), the
# number of circles, the idler's place in the loop, then per circle its centre [m], radius [m], whether it is
# always wrapped (1.0) and the station whose wheel it is (-1: fixed to the hull); then the span from it to the
# next circle where both are fixed to the hull (C_FIXED 1.0, :func:`fixed_spans`; with the idler at its static
# place): that span's direction, length [m] and angle [rad], which no wheel moves
B_KIND, B_F0, B_K, B_C, B_EA, B_T0, B_L0, B_EX, B_EZ, B_NC, B_IDLER, B_CIRCLES = range(12)
C_X, C_Z, C_R, C_CONVEX, C_STATION, C_FIXED, C_TX, C_TZ, C_LN, C_TH, C_SIZE = range(11)
B_SIZE = B_CIRCLES + C_SIZE * MAX_CIRCLES
# the scratch of :func:`side_tension`, MAX_CIRCLES each: the circles' centres, radii and convex flags; the spans'
# (span k from circle k to k + 1) directions, lengths and angles; the gradient dL/dc
_S_CX, _S_CZ, _S_R, _S_CONVEX, _S_TX, _S_TZ, _S_LN, _S_TH, _S_GX, _S_GZ, _N_SCRATCH = range(11)
#: The scratch :func:`side_tension` takes (floats).
SCRATCH_SIZE = _N_SCRATCH * MAX_CIRCLES

#: Iterations allowed for the idler's travel, and the length mismatch [m] that ends them.
_NEWTON_ITER, _NEWTON_TOL_M = 20, 1e-12


@kernel(inline=True)
def belt_span(ax, az, ra, bx, bz, rb):
    """The belt's span from circle A to circle B (both on its left): its unit direction (t_x, t_z) and length [m];
    NaN where one circle holds the other (D <= |r_a - r_b|). With D e = (dx, dz), the length D cos g =
    sqrt(D^2 - (r_a - r_b)^2) and t = (D e cos g + D e_perp sin g) / D (one square root, one division)."""
    dx, dz = bx - ax, bz - az
    d2 = dx * dx + dz * dz
    dr = ra - rb
    l2 = d2 - dr * dr
    ln = math.sqrt(l2) if l2 > 0.0 else math.nan
    inv = 1.0 / d2
    return (dx * ln - dz * dr) * inv, (dz * ln + dx * dr) * inv, ln


@kernel(inline=True)
def _turns(th_in, th_out, convex):
    """The whole turns m of a circle's wrap beta = th_out - th_in + 2 pi m, from its incoming and outgoing spans'
    angles [rad] (atan2 of their directions): beta the signed turn from one to the other, in (-pi, pi], and where
    ``convex`` in [-pi/2, 3 pi/2) (a sprocket or idler may be wrapped beyond half a turn; a roller on a straight top
    run turns the belt by nothing, and a little either way as the idler moves: continuously)."""
    d = th_out - th_in
    m = 0.0
    if d > math.pi:
        m = -1.0
    elif d <= -math.pi:
        m = 1.0
    if convex > 0.5 and d + 2.0 * math.pi * m < -0.5 * math.pi:
        m += 1.0
    return m


@kernel(inline=True)
def _span_term(r, k, j, ln, th):
    """Span k's share of the loop's length [m] (module docstring, summed by spans): its length and th_k (r_k - r_j),
    the wraps' sum r_k beta_k regrouped by the spans' angles (j = k + 1; th_k unused, 0, where r_k = r_j)."""
    return ln[k] + th[k] * (r[k] - r[j])


@kernel(inline=True)
def _circle_term(r, convex, k, p, th, forward):
    """Circle k's whole turns in the loop's length, 2 pi r_k m_k [m] (:func:`_turns`; p the span into it): none on a
    road wheel where every span touching a road wheel runs forward (both its spans' angles in (-pi/2, pi/2))."""
    if forward and convex[k] < 0.5:
        return 0.0
    return 2.0 * math.pi * r[k] * _turns(th[p], th[k], convex[k])


@kernel(inline=True)
def _spans(cx, cz, r, convex, n, tx, tz, ln, th):
    """Every span's direction and length into (tx, tz, ln) where ``th`` is NaN (the others given, and their angle
    in ``th``); whether every span touching a road wheel runs forward (t_x > 0)."""
    forward = True
    for k in range(n):
        j = k + 1 if k + 1 < n else 0
        if math.isnan(th[k]):
            tx[k], tz[k], ln[k] = belt_span(cx[k], cz[k], r[k], cx[j], cz[j], r[j])
        if (convex[k] < 0.5 or convex[j] < 0.5) and not tx[k] > 0.0:
            forward = False
    return forward


@kernel(inline=True)
def _angles(r, convex, n, tx, tz, th, forward, a, b):
    """Each span's angle atan2(t_z, t_x) [rad] into ``th`` where the length needs it (an end convex, unequal radii,
    or not ``forward``) or it is span ``a`` or ``b``, and not given; 0 elsewhere (its coefficient is zero)."""
    for k in range(n):
        if math.isnan(th[k]):
            j = k + 1 if k + 1 < n else 0
            if not forward or convex[k] > 0.5 or convex[j] > 0.5 or r[k] != r[j] or k == a or k == b:
                th[k] = math.atan2(tz[k], tx[k])
            else:
                th[k] = 0.0


@kernel(inline=True)
def _gradient(n, tx, tz, gx, gz):
    """dL/dc_k = t_in,k - t_out,k [m/m] into (gx, gz) (module docstring)."""
    p = n - 1
    for k in range(n):
        gx[k] = tx[p] - tx[k]
        gz[k] = tz[p] - tz[k]
        p = k


@kernel(nrt=True)  # its scratch (the statics' and tests' call: the right-hand side's is side_tension's)
def loop_length(cx, cz, r, convex, gx, gz):
    """The belt's length L [m] round the circles in loop order (centres ``cx``, ``cz`` [m], radii ``r`` [m],
    ``convex`` 1.0 where always wrapped from outside), and its gradient dL/dc [m/m] into ``gx``, ``gz``
    (module docstring).

    Summed by spans: sum_k r_k beta_k = sum_k r_k (th_out,k - th_in,k + 2 pi m_k) = sum_j th_j (r_j - r_j+1) +
    2 pi sum_k r_k m_k, th_j = atan2(t_z, t_x) of span j from circle j to j + 1 and m_k the wrap's whole turns
    (:func:`_turns`). Where every span touching a road wheel runs forward (t_x > 0, th in (-pi/2, pi/2)), a road
    wheel's m is 0, and a span between two road wheels of one radius adds its length alone and needs no angle."""
    n = cx.shape[0]
    tx, tz, ln = np.empty(n), np.empty(n), np.empty(n)
    th = np.full(n, np.nan)
    forward = _spans(cx, cz, r, convex, n, tx, tz, ln, th)
    _angles(r, convex, n, tx, tz, th, forward, -1, -1)
    total = 0.0
    p = n - 1
    for k in range(n):
        total += _span_term(r, k, k + 1 if k + 1 < n else 0, ln, th) + _circle_term(r, convex, k, p, th, forward)
        p = k
    _gradient(n, tx, tz, gx, gz)
    return total


@kernel(inline=True)
def _place_circles(B, bx, bz, cx, cz, r, convex, tx, tz, ln, th):
    """The loop's circles into (cx, cz, r, convex): fixed ones from the block ``B``, road wheels at (bx, bz) of
    their station, the idler at its static place; the spans :func:`fixed_spans` gave into (tx, tz, ln, th), NaN
    angles for the others; returns the circles' number."""
    nc = int(B[B_NC])
    for j in range(nc):
        o = B_CIRCLES + C_SIZE * j
        st = int(B[o + C_STATION])
        if st >= 0:
            cx[j], cz[j] = bx[st], bz[st]
        else:
            cx[j], cz[j] = B[o + C_X], B[o + C_Z]
        r[j] = B[o + C_R]
        convex[j] = B[o + C_CONVEX]
        if B[o + C_FIXED] > 0.5:
            tx[j], tz[j], ln[j], th[j] = B[o + C_TX], B[o + C_TZ], B[o + C_LN], B[o + C_TH]
        else:
            th[j] = math.nan
    return nc


@kernel
def fixed_spans(B):
    """The spans of the block ``B`` that no wheel moves (both ends fixed to the hull, the idler at its static
    place) into its C_FIXED, C_TX .. C_TH: what :func:`side_tension` need not compute each call."""
    nc = int(B[B_NC])
    for k in range(nc):
        j = k + 1 if k + 1 < nc else 0
        o, q = B_CIRCLES + C_SIZE * k, B_CIRCLES + C_SIZE * j
        B[o + C_FIXED] = 0.0
        if B[o + C_STATION] < 0.0 and B[q + C_STATION] < 0.0:
            tx, tz, ln = belt_span(B[o + C_X], B[o + C_Z], B[o + C_R], B[q + C_X], B[q + C_Z], B[q + C_R])
            B[o + C_TX], B[o + C_TZ], B[o + C_LN], B[o + C_TH] = tx, tz, ln, math.atan2(tz, tx)
            B[o + C_FIXED] = 1.0


@kernel(inline=True)
def _idler_part(r, convex, p, k, q, pp, ln, th):
    """The part of the loop's length [m] that moves with the idler (circle ``k``, between ``p`` and ``q``): its two
    spans' terms and its and its neighbours' whole turns (:func:`loop_length`'s sum restricted to what the idler's
    place changes; ``pp`` the span into ``p``). The turns from the four spans' angles, on a road wheel too: a span
    to the idler that stopped running forward as it moved is still summed right."""
    return (_span_term(r, p, k, ln, th) + _span_term(r, k, q, ln, th) + _circle_term(r, convex, p, pp, th, False)
            + _circle_term(r, convex, k, p, th, False) + _circle_term(r, convex, q, k, th, False))


@kernel(inline=True)
def _turned(th, tx0, tz0, tx1, tz1):
    """The angle atan2(t_z1, t_x1) [rad] of the unit direction t_1 that is close to t_0 of angle ``th``: th +
    asin(t_0 x t_1) by the arcsine's series to its c^9 term where |c| = |t_0 x t_1| < 0.05 and t_0 . t_1 > 0 (the
    first term left out, 63 c^11 / 2816, is under 1.1e-16 rad there: atan2's own rounding), wrapped into (-pi,
    pi] as atan2's; atan2 itself elsewhere. Halley's iterates turn the idler's spans by 1e-2 rad or less: this
    spares the two atan2 of each iteration (the length needs the angles, :func:`_span_term`)."""
    c = tx0 * tz1 - tz0 * tx1
    if abs(c) < 0.05 and tx0 * tx1 + tz0 * tz1 > 0.0:
        c2 = c * c
        a = th + c * (1.0 + c2 * (1.0 / 6.0 + c2 * (3.0 / 40.0 + c2 * (5.0 / 112.0 + c2 * (35.0 / 1152.0)))))
        if a > math.pi:
            a -= 2.0 * math.pi
        elif a <= -math.pi:
            a += 2.0 * math.pi
        return a
    return math.atan2(tz1, tx1)


@kernel(inline=True)
def _idler_slopes(p, k, tx, tz, ln, ex, ez):
    """dL/ds [m/m] and d^2L/ds^2 [1/m] of the idler moved by s along e: (t_in - t_out) . e, and, as a span's
    direction turns by n n^T / l per move of its end (n its normal, l its length: the tangent line pivots on the
    other circle), the sum over the idler's two spans of (e . n)^2 / l."""
    np_, nk = ex * -tz[p] + ez * tx[p], ex * -tz[k] + ez * tx[k]
    return (tx[p] - tx[k]) * ex + (tz[p] - tz[k]) * ez, np_ * np_ / ln[p] + nk * nk / ln[k]


@kernel
def slack_margin(B, s, s_rate, length):
    """The force whose sign is the belt's tautness [N] (its switching function: a slack belt carries nothing): the
    tensioner's force F_0 - k s - c s' behind a moving idler, the tension T_0 + EA (L - L_0) / L_0 behind a locked
    one (``s``, ``s_rate``, ``length`` of :func:`side_tension`)."""
    if int(B[B_KIND]) == TENSIONER_LOCKED:
        return B[B_T0] + B[B_EA] * (length - B[B_L0]) / B[B_L0]
    return B[B_F0] - B[B_K] * s - B[B_C] * s_rate


@kernel
def side_tension(B, bx, bz, dbx, dbz, rates, scratch, moments):
    """One side's belt: (tension T [N], the idler's travel s [m], its rate s' [m/s], the length L [m]), and each
    of its road wheels' belt moment about its pivot, -T dL/dphi_i [N m] (positive towards bump), added into
    ``moments`` (by station). ``bx``, ``bz`` the wheel centres in the belt frame by station [m], ``dbx``, ``dbz``
    their rates per arm rotation [m/rad], ``rates`` the arm rates [rad/s]; ``scratch`` of SCRATCH_SIZE. NaN
    tension where the loop cannot close (a circle inside another, or the idler's travel with no solution).

    The idler's travel solves L(s) = L_0 by Halley's method from s = 0 on the idler's part of the length alone
    (the rest does not move with it), with the exact slope and curvature (:func:`_idler_slopes`): cubic
    convergence, two or three evaluations of two spans from a miss of centimetres, their angles turned from the last
    iterate's by :func:`_turned` (no atan2); the same iterations from the same start at every call (the
    right-hand side keeps no state)."""
    m = MAX_CIRCLES
    cx, cz, r, convex = scratch[_S_CX * m:], scratch[_S_CZ * m:], scratch[_S_R * m:], scratch[_S_CONVEX * m:]
    tx, tz, ln, th = scratch[_S_TX * m:], scratch[_S_TZ * m:], scratch[_S_LN * m:], scratch[_S_TH * m:]
    gx, gz = scratch[_S_GX * m:], scratch[_S_GZ * m:]
    kind = int(B[B_KIND])
    k = int(B[B_IDLER])
    nc = _place_circles(B, bx, bz, cx, cz, r, convex, tx, tz, ln, th)
    p = k - 1 if k > 0 else nc - 1
    q = k + 1 if k + 1 < nc else 0
    pp = p - 1 if p > 0 else nc - 1
    forward = _spans(cx, cz, r, convex, nc, tx, tz, ln, th)
    _angles(r, convex, nc, tx, tz, th, forward, pp, q)
    rest = 0.0  # the length less the idler's part
    prev = nc - 1
    for j in range(nc):
        if j != p and j != k:
            rest += _span_term(r, j, j + 1 if j + 1 < nc else 0, ln, th)
        if j != p and j != k and j != q:
            rest += _circle_term(r, convex, j, prev, th, forward)
        prev = j
    length = rest + _idler_part(r, convex, p, k, q, pp, ln, th)
    ex, ez = B[B_EX], B[B_EZ]
    s = 0.0
    g, curv = _idler_slopes(p, k, tx, tz, ln, ex, ez)
    if kind != TENSIONER_LOCKED:  # the idler moves to hold the belt's length
        x0, z0 = cx[k], cz[k]
        for _ in range(_NEWTON_ITER):
            miss = length - B[B_L0]
            if abs(miss) <= _NEWTON_TOL_M:
                break
            den = 2.0 * g * g - miss * curv
            s -= 2.0 * miss * g / den if den > 0.0 else miss / g  # Halley's step; Newton's where it would not hold
            x, z = x0 + s * ex, z0 + s * ez
            px, pz = tx[p], tz[p]
            kx, kz = tx[k], tz[k]
            tx[p], tz[p], ln[p] = belt_span(cx[p], cz[p], r[p], x, z, r[k])
            tx[k], tz[k], ln[k] = belt_span(x, z, r[k], cx[q], cz[q], r[q])
            th[p], th[k] = _turned(th[p], px, pz, tx[p], tz[p]), _turned(th[k], kx, kz, tx[k], tz[k])
            length = rest + _idler_part(r, convex, p, k, q, pp, ln, th)
            g, curv = _idler_slopes(p, k, tx, tz, ln, ex, ez)
        if not abs(length - B[B_L0]) <= 1e3 * _NEWTON_TOL_M:
            return math.nan, s, 0.0, length
    _gradient(nc, tx, tz, gx, gz)
    dl_dt = 0.0  # the wheels' part of dL/dt
    for j in range(nc):
        o = B_CIRCLES + C_SIZE * j
        st = int(B[o + C_STATION])
        if st >= 0:
            dl_dt += (gx[j] * dbx[st] + gz[j] * dbz[st]) * rates[st]
    s_rate = 0.0
    if kind != TENSIONER_LOCKED:  # a constant force has k = 0
        s_rate = -dl_dt / g
        tension = max((B[B_F0] - B[B_K] * s - B[B_C] * s_rate) / g, 0.0)
    else:
        tension = max(B[B_T0] + B[B_EA] * (length - B[B_L0]) / B[B_L0], 0.0)
    for j in range(nc):
        o = B_CIRCLES + C_SIZE * j
        st = int(B[o + C_STATION])
        if st >= 0:
            moments[st] += -tension * (gx[j] * dbx[st] + gz[j] * dbz[st])
    return tension, s, s_rate, length
