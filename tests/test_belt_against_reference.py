"""trackride's belt (trackride.physics.belt, issue 25) held against the independent reference
(tests/belt_reference.py), on hypothesis-generated belts: 1-7 road wheels, 0-3 rollers, the sprocket at
either end, road wheels above and below their neighbours' tangents (wraps beta < 0 as well as > 0).

Skipped, with the reason, while trackride.physics.belt does not exist; once it exists, an import error fails.

The adapters (``_trackride_loop``, ``_trackride_tension``) are the only places that know trackride's calling
convention; they were written after the reference was committed, from the kernels' signatures and docstrings and
the block layout that side_tension reads (B_*, C_*, _place_circles).
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

if importlib.util.find_spec("trackride.physics.belt") is None:
    pytest.skip("trackride.physics.belt does not exist yet (issue 25): nothing to hold against the reference",
                allow_module_level=True)

pytest.importorskip("hypothesis")
from hypothesis import assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from trackride.physics import belt as tb  # noqa: E402
from trackride.physics.belt import loop_length  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import belt_reference as br  # noqa: E402
from belt_strategies import EXAMPLES, belts  # noqa: E402

# Both sides add the same few terms in (nearly) the same way: the differences are rounding, ~1e-15.
RTOL = 1e-12


def _trackride_loop(centres, radii, convex):
    """trackride's loop_length(cx, cz, r, convex, gx, gz) -> L, filling gx, gz with dL/dc."""
    centres = np.asarray(centres, float)
    gx, gz = np.full(len(radii), np.nan), np.full(len(radii), np.nan)
    L = loop_length(np.ascontiguousarray(centres[:, 0]), np.ascontiguousarray(centres[:, 1]),
                    np.asarray(radii, float), np.asarray(convex, float), gx, gz)
    return float(L), np.column_stack([gx, gz])


def _moved(belt, data):
    """The road wheels' centres moved off static by data (2N values in [-1, 1]): +-2 cm along x, +-8 cm in z."""
    N = len(belt.wheels_static)
    return belt.wheels_static + np.column_stack([data[:N] * 0.02, data[N:2 * N] * 0.08])


@settings(max_examples=EXAMPLES, deadline=None)  # deadline: the first example compiles the kernel
@given(belts())
def test_loop_length_and_gradient(belt):
    """L and dL/dc at the static loop and with the idler moved in and out, to 1e-12 (relative for L; the
    gradient's components are differences of unit vectors, O(1), so 1e-12 absolute)."""
    for s in (0.0, -0.01, 0.02):
        centres, radii, convex, _, _ = br.loop_of(belt, belt.wheels_static, s)
        try:
            L_ref, g_ref = br.loop_length_ref(centres, radii, convex)
        except ValueError:  # the moved idler made the loop invalid (a roller inside): not a comparison
            continue
        L, g = _trackride_loop(centres, radii, convex)
        assert L == pytest.approx(L_ref, rel=RTOL, abs=0), (s, L, L_ref)
        np.testing.assert_allclose(g, g_ref, rtol=0, atol=RTOL)


_offsets = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=14, max_size=14)


@settings(max_examples=EXAMPLES, deadline=None)  # deadline: the first example compiles the kernel
@given(belts(), _offsets)
def test_loop_with_wheels_off_static(belt, offsets):
    """The same with every road wheel moved off its static place (up to +-8 cm up or down, +-2 cm along x),
    some wheels above, some below their neighbours' tangents."""
    wheels = _moved(belt, np.asarray(offsets))
    centres, radii, convex, _, _ = br.loop_of(belt, wheels, 0.0)
    try:
        L_ref, g_ref = br.loop_length_ref(centres, radii, convex)
    except ValueError:
        assume(False)
    L, g = _trackride_loop(centres, radii, convex)
    assert L == pytest.approx(L_ref, rel=RTOL, abs=0), (L, L_ref, br.loop_wraps_ref(centres, radii, convex))
    np.testing.assert_allclose(g, g_ref, rtol=0, atol=RTOL)


# ----------------------------------------------------------------------------------------- tensioners

_KIND_CODE = {"constant": "TENSIONER_CONSTANT", "spring": "TENSIONER_SPRING", "locked": "TENSIONER_LOCKED"}


def _trackride_tension(belt, tensioner, wheels, db, phi_dot):
    """trackride's side_tension for the reference's belt: (T [N], s [m], s' [m/s], L [m], moments (N,) [N m]).

    Station i is road wheel W_{i+1} (front to rear); its centre's rate per arm rotation is db[i] [m/rad] and
    the arm's rate phi_dot[i] [rad/s]. The static length L_0 is the reference's (both sides take it as data).
    """
    centres, radii, convex, i_idler, i_wheel = br.loop_of(belt, belt.wheels_static, 0.0)
    station = np.full(len(radii), -1.0)
    station[i_wheel] = np.arange(len(i_wheel))
    B = np.zeros(tb.B_SIZE)
    B[tb.B_KIND] = getattr(tb, _KIND_CODE[tensioner.kind])
    B[tb.B_F0] = tensioner.F if tensioner.kind == "constant" else tensioner.F0
    B[tb.B_K], B[tb.B_C], B[tb.B_EA], B[tb.B_T0] = tensioner.k, tensioner.c, tensioner.EA, tensioner.T0
    B[tb.B_L0] = belt.L0
    B[tb.B_EX], B[tb.B_EZ] = belt.idler_e
    B[tb.B_NC], B[tb.B_IDLER] = len(radii), i_idler
    for j in range(len(radii)):
        o = tb.B_CIRCLES + tb.C_SIZE * j
        B[o + tb.C_X], B[o + tb.C_Z] = centres[j]
        B[o + tb.C_R], B[o + tb.C_CONVEX], B[o + tb.C_STATION] = radii[j], float(convex[j]), station[j]
    wheels, db = np.asarray(wheels, float), np.asarray(db, float)
    scratch = np.zeros(tb.SCRATCH_SIZE)
    moments = np.zeros(len(wheels))
    T, s, s_dot, L = tb.side_tension(B, np.ascontiguousarray(wheels[:, 0]), np.ascontiguousarray(wheels[:, 1]),
                                     np.ascontiguousarray(db[:, 0]), np.ascontiguousarray(db[:, 1]),
                                     np.asarray(phi_dot, float), scratch, moments)
    return float(T), float(s), float(s_dot), float(L), moments


_unit = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=7, max_size=7)


@settings(max_examples=EXAMPLES, deadline=None)  # deadline: the first example compiles the kernel
@given(belts(n_rollers=(0, 3)), _offsets, _unit, _unit, st.sampled_from(["constant", "spring", "locked"]),
       st.floats(5e3, 5e4), st.floats(0.0, 3e5), st.floats(0.0, 2e4), st.floats(1e6, 1e8))
def test_tension_idler_and_moments(belt, offsets, swing, phi_dot, kind, force, k, c, EA):
    """T, s, s', L and each arm's belt moment -T dL/dphi_i = F_i . db_i/dphi_i against the reference, with the
    wheels off static and moving. db_i/dphi_i is a vector of 0.3-0.5 m mostly upward (a trailing arm's wheel
    rising, swung a little), phi_i' up to 1 rad/s.

    Tolerances from the solvers: trackride's Halley iteration ends at |L - L_0| <= 1e-12 m and the reference's brentq
    at 1e-14 m in s, so s agrees to ~1e-12 m / g; T = F / g then to ~ (dg/ds / g) 1e-12 ~ 1e-11 relative.
    Checked: s to 1e-11 m, L to 1e-12, T and the moments to 1e-10 relative, the spring's s' to 1e-9.

    Draws where the spring's force F_0 - k s - c s' is negative are not compared: the spec gives T = F / g
    unclamped and the reference follows it, while trackride holds T at 0 there (a slack belt carries nothing);
    the spec does not yet say what the idler does then.
    """
    N = len(belt.wheels_static)
    wheels = _moved(belt, np.asarray(offsets))
    ang = 0.3 * np.asarray(swing[:N])  # up to 0.3 rad off vertical
    db = (0.4 + 0.1 * np.asarray(phi_dot[:N]))[:, None] * np.column_stack([np.sin(ang), np.cos(ang)])
    rates = np.asarray(phi_dot[:N])
    tensioner = {"constant": br.TensionerRef("constant", F=force),
                 "spring": br.TensionerRef("spring", F0=force, k=k, c=c),
                 "locked": br.TensionerRef("locked", T0=force, EA=EA)}[kind]
    try:
        ref = br.tensioner_solve_ref(belt, tensioner, wheels, db * rates[:, None])
    except ValueError:
        assume(False)
    if kind == "spring":
        assume(ref.T > 0.0)
    T, s, s_dot, L, moments = _trackride_tension(belt, tensioner, wheels, db, rates)
    M_ref = np.sum(ref.wheel_forces * db, axis=1)  # -T dL/dphi_i = T (t_out - t_in) . db_i
    assert s == pytest.approx(ref.s, abs=1e-11)
    assert L == pytest.approx(ref.L, rel=1e-12)
    assert T == pytest.approx(ref.T, rel=1e-10, abs=1e-9)
    if kind == "spring":  # the spec defines s' for the spring, where it enters T; 'constant' leaves it open
        assert s_dot == pytest.approx(ref.s_dot, rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(moments, M_ref, rtol=1e-10, atol=1e-10 * max(ref.T, 1.0))


def test_two_wheel_belt_by_hand():
    """trackride's static tension and belt moments on the 2-wheel belt of belt_reference.two_wheel_by_hand
    (trigonometry only): T = F / (1 + cos theta) for the constant force F and the spring's F_0, T_0 for the
    locked idler, and each arm's moment T sin theta l for a wheel rising vertically, db/dphi = (0, l)."""
    A, H, B, R_W, R_S, F, l_arm = 1.0, 0.4, 2.0, 0.30, 0.25, 1.0e4, 0.45
    hand = br.two_wheel_by_hand(A, H, B, R_W, R_S, F)
    belt = br.BeltRef(sprocket_c=np.array([B, H]), sprocket_r=R_S, idler_c0=np.array([-B, H]), idler_r=R_S,
                      idler_e=np.array([-1.0, 0.0]), wheel_r=R_W, wheels_static=np.array([[A, 0.0], [-A, 0.0]]))
    db = np.array([[0.0, l_arm], [0.0, l_arm]])
    for tensioner in (br.TensionerRef("constant", F=F), br.TensionerRef("spring", F0=F, k=2e5, c=3e3),
                      br.TensionerRef("locked", T0=hand["T"], EA=1e7)):
        T, s, s_dot, L, moments = _trackride_tension(belt, tensioner, belt.wheels_static, db, np.zeros(2))
        assert T == pytest.approx(hand["T"], rel=1e-12), tensioner.kind
        assert abs(s) < 1e-12 and s_dot == 0.0
        assert L == pytest.approx(hand["L"], rel=1e-13)
        np.testing.assert_allclose(moments, hand["T"] * math.sin(hand["theta"]) * l_arm, rtol=1e-12)
