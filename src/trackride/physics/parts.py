"""The parts of a torsion-bar station: the bar, the telescopic damper's geometry and the damper laws.

Pure compiled functions of their arguments (no station objects), called by the one right-hand side
(:mod:`trackride.physics.assembly`) and, through :mod:`trackride.physics.laws`, by the statics and the
law objects, so every path evaluates a part by the same code.

Conventions (the station's, :mod:`trackride.physics.kinematics`): ``phi`` [rad] is the arm rotation from
full rebound, growing in bump. A spring's moment T(phi) [N m] resists bump. Points of a station are in
its plane, relative to the arm's pivot O, in hull axes: ``x`` forward, ``z`` up [m]; a point on the arm
given at full rebound turns with the arm, the way the wheel centre does (its angle from the downward
vertical grows with phi): A(phi) = [[cos phi, sin phi], [-sin phi, cos phi]] A(0).

A damper's force law is written on its own compression coordinate: ``v`` [m/s] the rate at which it
shortens (positive in compression), the force [N] positive where it resists compression, so the law is
dissipative when ``F(v) v >= 0``.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel, vectorized

__all__ = ["pchip_slopes", "pchip_eval", "table_interval", "pchip_integral", "torsion_bar_moment", "telescopic_geometry",
           "damper_law_force", "DAMPER_LINEAR", "DAMPER_BILINEAR", "DAMPER_TABLE", "SPRING_GAS", "SPRING_TORSION",
           "SPRING_TORSION_TABLE"]

#: Spring part codes in a station row.
SPRING_GAS, SPRING_TORSION, SPRING_TORSION_TABLE = 0, 1, 2
#: Damper law codes in a station row.
DAMPER_LINEAR, DAMPER_BILINEAR, DAMPER_TABLE = 0, 1, 2


def pchip_slopes(x, y):
    """The knot slopes of the monotone piecewise-cubic Hermite interpolant of (x, y) (Fritsch & Carlson 1980,
    with the end conditions of SciPy's ``PchipInterpolator``): the curve keeps the data's monotony."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    h = np.diff(x)
    delta = np.diff(y) / h
    n = x.size
    d = np.zeros(n)
    if n == 2:
        d[:] = delta[0]
        return d
    for k in range(1, n - 1):
        if delta[k - 1] * delta[k] > 0.0:
            w1, w2 = 2 * h[k] + h[k - 1], h[k] + 2 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k])
    for end, (h0, h1, d0, d1) in ((0, (h[0], h[1], delta[0], delta[1])), (n - 1, (h[-1], h[-2], delta[-1], delta[-2]))):
        s = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
        if np.sign(s) != np.sign(d0):
            s = 0.0
        elif np.sign(d0) != np.sign(d1) and abs(s) > abs(3 * d0):
            s = 3 * d0
        d[end] = s
    return d


@kernel(inline=True)
def table_interval(t, xs, n):
    """The table interval holding ``t``: k with xs[k] <= t < xs[k + 1] among the first ``n`` knots, -1 below
    the first knot, n - 1 from the last one on (a table's pieces, and the modes of its kinks' switching
    functions, :mod:`trackride.physics.switches`)."""
    if t < xs[0]:
        return -1
    if t >= xs[n - 1]:
        return n - 1
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


@kernel
def pchip_eval(t, xs, ys, ds, n):
    """The piecewise-cubic Hermite interpolant of the first ``n`` knots (xs, ys, slopes ds) at ``t``; straight
    lines with the end slopes beyond the knots."""
    if t <= xs[0]:
        return ys[0] + ds[0] * (t - xs[0])
    if t >= xs[n - 1]:
        return ys[n - 1] + ds[n - 1] * (t - xs[n - 1])
    lo = table_interval(t, xs, n)
    hi = lo + 1
    h = xs[hi] - xs[lo]
    s = (t - xs[lo]) / h
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * ys[lo] + (s3 - 2 * s2 + s) * h * ds[lo] + (-2 * s3 + 3 * s2) * ys[hi]
            + (s3 - s2) * h * ds[hi])


def pchip_integral(t, xs, ys, ds):
    """The integral of :func:`pchip_eval` from xs[0] to ``t`` (each cubic integrated exactly; for energies)."""
    xs, ys, ds = (np.asarray(a, dtype=float) for a in (xs, ys, ds))
    t = float(t)
    total, n = 0.0, xs.size
    if t < xs[0]:
        return -(ys[0] * (xs[0] - t) - 0.5 * ds[0] * (xs[0] - t) ** 2)
    for k in range(n - 1):
        a, b = xs[k], xs[k + 1]
        if t <= a:
            break
        h = b - a
        s = min((t - a) / h, 1.0)
        # integral over [0, s] of the Hermite basis, times h
        i00 = s**4 / 2 - s**3 + s
        i10 = s**4 / 4 - 2 * s**3 / 3 + s**2 / 2
        i01 = -s**4 / 2 + s**3
        i11 = s**4 / 4 - s**3 / 3
        total += h * (i00 * ys[k] + i10 * h * ds[k] + i01 * ys[k + 1] + i11 * h * ds[k + 1])
    if t > xs[-1]:
        e = t - xs[-1]
        total += ys[-1] * e + 0.5 * ds[-1] * e * e
    return total


@kernel
def torsion_bar_moment(phi, k_theta, t0):
    """A linear torsion bar's moment resisting bump [N m]: T(phi) = T_0 + k_theta phi, with ``T_0`` [N m] the
    moment at full rebound (the preload) and ``k_theta`` [N m/rad] its rate."""
    return t0 + k_theta * phi


@kernel
def telescopic_geometry(phi, ax, az, hx, hz):
    """A telescopic damper between hull point (hx, hz) and arm point (ax, az) at full rebound [m] (pivot O,
    x forward, z up): (compression [m] from its length at full rebound, compression lever -dl/dphi [m/rad])."""
    c, s = math.cos(phi), math.sin(phi)
    px, pz = c * ax + s * az, -s * ax + c * az  # the arm point turned with the arm
    dx, dz = px - hx, pz - hz
    length = math.sqrt(dx * dx + dz * dz)
    length0 = math.sqrt((ax - hx) ** 2 + (az - hz) ** 2)
    dpx, dpz = -s * ax + c * az, -c * ax - s * az
    return length0 - length, -(dx * dpx + dz * dpz) / length


@kernel(inline=True)
def damper_law_force(code, c, c_ext, f_blow, c_blow, v, tab_v, tab_f, tab_d, n_tab):
    """A damper's force [N] resisting compression at compression rate ``v`` [m/s].

    ``code`` DAMPER_LINEAR: ``c v`` (the paper's strut damper). DAMPER_BILINEAR: rate ``c`` in compression
    (v > 0) and ``c_ext`` in extension, and beyond the blow-off force ``f_blow`` [N] (either way) the rate
    ``c_blow``. DAMPER_TABLE: the monotone force-velocity table (tab_v [m/s], tab_f [N], PCHIP slopes
    tab_d), with the linear ``c`` added (semi-active commands add damping this way on any law).
    """
    if code == DAMPER_LINEAR:
        return c * v
    if code == DAMPER_BILINEAR:
        rate = c if v > 0.0 else c_ext
        f = rate * v
        if abs(f) > f_blow:
            knee = f_blow / rate
            return math.copysign(f_blow, v) + c_blow * (v - math.copysign(knee, v))
        return f
    return pchip_eval(v, tab_v, tab_f, tab_d, n_tab) + c * v


# ---- the parts as objects: each writes its own fields of a station row -------------------------------
# (field names of trackride.physics.assembly; the row filler of trackride.models.lumped writes them, so
# the engine never branches on what kind of station it carries)


class TorsionBar:
    """A linear torsion bar on the arm: T(phi) = T_0 + k_theta phi [N m], ``phi`` from full rebound."""

    code = SPRING_TORSION

    def __init__(self, stiffness_nm_per_rad, preload_nm):
        self.stiffness_nm_per_rad, self.preload_nm = float(stiffness_nm_per_rad), float(preload_nm)

    def moment(self, phi):
        """T(phi) [N m] at ``phi`` [rad] (arrays too): the kernel the right-hand side calls."""
        return vectorized(torsion_bar_moment)(np.asarray(phi, dtype=float), self.stiffness_nm_per_rad, self.preload_nm)

    def energy(self, phi):
        """The bar's potential from full rebound, int_0^phi T [J]."""
        phi = np.asarray(phi, dtype=float)
        return self.preload_nm * phi + 0.5 * self.stiffness_nm_per_rad * phi**2

    def row_fields(self) -> dict:
        return {"R_SPRING": self.code, "R_KTH": self.stiffness_nm_per_rad, "R_T0": self.preload_nm}


class TabulatedTorsionBar:
    """A torsion bar's tabulated moment T(phi) [N m] against arm rotation from full rebound [rad], monotone,
    interpolated smoothly by PCHIP (monotone too), linear beyond the table with its end slopes."""

    code = SPRING_TORSION_TABLE

    def __init__(self, angles_rad, moments_nm):
        self.angles_rad = tuple(float(a) for a in angles_rad)
        self.moments_nm = tuple(float(m) for m in moments_nm)
        self.slopes = tuple(pchip_slopes(self.angles_rad, self.moments_nm))

    def moment(self, phi):
        xs, ys, ds = (np.asarray(a) for a in (self.angles_rad, self.moments_nm, self.slopes))
        out = np.array([pchip_eval(float(p), xs, ys, ds, xs.size) for p in np.atleast_1d(np.asarray(phi, dtype=float))])
        return out if np.ndim(phi) else float(out[0])

    def energy(self, phi):
        e = np.array([pchip_integral(p, self.angles_rad, self.moments_nm, self.slopes) - pchip_integral(
            0.0, self.angles_rad, self.moments_nm, self.slopes) for p in np.atleast_1d(np.asarray(phi, dtype=float))])
        return e if np.ndim(phi) else float(e[0])

    def row_fields(self) -> dict:
        return {"R_SPRING": self.code, "R_NTAB": len(self.angles_rad),
                "R_TAB": (self.angles_rad, self.moments_nm, self.slopes)}


class TelescopicMount:
    """A telescopic damper between a hull point and an arm point, (x forward, z up) from the pivot [m], the arm
    point at full rebound; its compression and lever are :func:`telescopic_geometry`."""

    code = 1  # assembly.DGEOM_TELESCOPIC

    def __init__(self, hull_point_m, arm_point_m):
        self.hull_point_m = (float(hull_point_m[0]), float(hull_point_m[1]))
        self.arm_point_m = (float(arm_point_m[0]), float(arm_point_m[1]))

    def geometry(self, phi):
        """(compression [m], lever [m/rad]) at ``phi`` [rad] from full rebound."""
        (hx, hz), (ax, az) = self.hull_point_m, self.arm_point_m
        return telescopic_geometry(float(phi), ax, az, hx, hz)

    def row_fields(self) -> dict:
        (hx, hz), (ax, az) = self.hull_point_m, self.arm_point_m
        return {"R_DGEOM": self.code, "R_DAX": ax, "R_DAZ": az, "R_DHX": hx, "R_DHZ": hz}


class WheelMount:
    """A rotary damper on the arm, carried as its equivalent at the wheel centre: travel L phi, lever L [m]."""

    code = 2  # assembly.DGEOM_WHEEL

    def __init__(self, arm_length_m):
        self.arm_length_m = float(arm_length_m)

    def geometry(self, phi):
        return self.arm_length_m * float(phi), self.arm_length_m

    def row_fields(self) -> dict:
        return {"R_DGEOM": self.code}
