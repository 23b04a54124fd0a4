"""Tests of the belt reference itself (tests/belt_reference.py, issue 25); no trackride code is called.

Four kinds of check:
* the gradient (S3) against central finite differences of L, and the belt's internal equilibrium
  (L does not change when the whole loop is translated or rotated: sum F_k = 0, sum c_k x F_k = 0);
* L against another route: bounds on the perimeter of the convex hull of the circles from qhull;
* a 2-wheel belt by hand (trigonometry only, belt_reference.two_wheel_by_hand);
* energy: along smooth paths of the wheels, the belt's work on them equals minus the change of V.
"""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("hypothesis")
from hypothesis import assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import belt_reference as br  # noqa: E402
from belt_strategies import DEV, EXAMPLES, belts  # noqa: E402


# ----------------------------------------------------------------------------------------- gradient

@settings(max_examples=EXAMPLES)
@given(belts())
def test_gradient_matches_finite_differences(belt):
    """(S3) against central differences of L, step 1e-6 m. The differences' error is about
    eps L / h ~ 1e-9 (rounding) plus h^2 L''' / 6 ~ 1e-12 (truncation): 1e-7 is ample and still two
    orders below any real slip (a wrong sign or a missing term gives errors of order 1)."""
    centres, radii, convex, _, _ = br.loop_of(belt, belt.wheels_static, 0.0)
    _, grad = br.loop_length_ref(centres, radii, convex)
    fd = br.loop_length_fd(centres, radii, convex, h=1e-6)
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-7)


@settings(max_examples=EXAMPLES)
@given(belts())
def test_belt_is_in_internal_equilibrium(belt):
    """L depends on the circles' relative places only, so its gradient sums to zero and has no moment:
    the belt's forces on the circles (T (t_out - t_in)) balance as a set."""
    centres, radii, convex, _, _ = br.loop_of(belt, belt.wheels_static, 0.0)
    _, grad = br.loop_length_ref(centres, radii, convex)
    np.testing.assert_allclose(grad.sum(axis=0), 0.0, atol=1e-13)
    moment = np.sum(centres[:, 0] * grad[:, 1] - centres[:, 1] * grad[:, 0])
    assert abs(moment) < 1e-12


def test_unequal_circles_and_a_circle_inside():
    """The span's angle g: a larger circle before a smaller one tilts the tangent toward e_perp (left), and
    a circle inside its neighbour has no span."""
    t, length = br.span_ref((0.0, 0.0), 0.5, (2.0, 0.0), 0.3)
    assert t[1] == pytest.approx(0.2 / 2.0)  # sin g = (r_a - r_b) / D
    assert length == pytest.approx(math.sqrt(4.0 - 0.04))
    with pytest.raises(ValueError, match="no external tangent"):
        br.span_ref((0.0, 0.0), 0.5, (0.1, 0.0), 0.3)


def test_a_roller_inside_the_loop_is_refused():
    """A roller below the top run would be wrapped almost all round by the spec's [0, 2 pi) branch; the
    reference refuses the loop (its wraps add up to two turns)."""
    centres = np.array([[-2.0, 0.4], [0.0, 0.0], [2.0, 0.4], [0.0, 0.3]])
    radii = np.array([0.25, 0.3, 0.25, 0.1])
    convex = np.array([True, False, True, True])
    with pytest.raises(ValueError, match="one turn"):
        br.loop_length_ref(centres, radii, convex)
    L, _ = br.loop_length_ref(centres, radii, convex, check_turn=False)
    L_without, _ = br.loop_length_ref(centres[:3], radii[:3], convex[:3])
    assert L > L_without + 1.5 * math.pi * radii[3]  # the spurious near-full wrap


# ----------------------------------------------------------------------------------------- convex hull

@settings(max_examples=EXAMPLES)
@given(belts(n_wheels=(2, 7), n_rollers=(0, 2), convex=True))
def test_convex_loop_is_the_convex_hull(belt):
    """On a convex loop (every wrap > 0) L is the perimeter of the circles' convex hull. qhull's hulls of
    m points on each circle and of the circumscribed m-gons' vertices bracket that perimeter, the bracket
    about (pi / m)^2 / 2 of the wrapped length wide: m = 2^12 here (3e-7 of it; 2^14 under
    HYPOTHESIS_PROFILE=dev, 2e-8). 1e-12 m of slack covers rounding."""
    m = 1 << (14 if DEV else 12)
    centres, radii, convex, _, _ = br.loop_of(belt, belt.wheels_static, 0.0)
    L, _ = br.loop_length_ref(centres, radii, convex)
    lower, upper = br.hull_perimeter_bounds(centres, radii, m=m)
    assert lower - 1e-12 <= L <= upper + 1e-12, (lower, L, upper)
    assert upper - lower < 20.0 * (math.pi / m) ** 2 * L  # the bracket is as narrow as it should be


@settings(max_examples=EXAMPLES)
@given(belts(n_wheels=(3, 7), n_rollers=(0, 0)))
def test_equal_circles_loop_is_never_shorter_than_the_hull(belt):
    """Road wheels, sprocket and idler of one radius: L is the centres' polygon plus 2 pi r (the wraps add
    up to one turn, signed), the hull's perimeter the centres' hull plus 2 pi r, and a closed polygon through
    all the centres is never shorter than their hull. So L >= the hull's lower bound whatever the wheels'
    heights, with equality on convex layouts only."""
    r = belt.wheel_r
    belt = br.BeltRef(sprocket_c=belt.sprocket_c, sprocket_r=r, idler_c0=belt.idler_c0, idler_r=r,
                      idler_e=belt.idler_e, wheel_r=r, wheels_static=belt.wheels_static)
    centres, radii, convex, _, _ = br.loop_of(belt, belt.wheels_static, 0.0)
    L, _ = br.loop_length_ref(centres, radii, convex)
    polygon = np.sum(np.hypot(*(np.roll(centres, -1, axis=0) - centres).T))
    assert L == pytest.approx(polygon + 2 * math.pi * r, rel=1e-14)
    lower, _ = br.hull_perimeter_bounds(centres, radii, m=1 << 10)
    assert L >= lower


# ----------------------------------------------------------------------------------------- by hand

A, H, B = 1.0, 0.4, 2.0  # road wheels at x = +-A, z = 0; sprocket and idler at x = +-B, z = H [m]
R_W, R_S = 0.30, 0.25    # road wheels', sprocket's and idler's radii [m]
F = 1.0e4                # the constant tensioner's force [N], horizontal, pushing the rear idler rearward


def _two_wheel_belt():
    return br.BeltRef(sprocket_c=np.array([B, H]), sprocket_r=R_S, idler_c0=np.array([-B, H]), idler_r=R_S,
                      idler_e=np.array([-1.0, 0.0]), wheel_r=R_W, wheels_static=np.array([[A, 0.0], [-A, 0.0]]))


def test_two_wheel_belt_by_hand():
    """The reference against belt_reference.two_wheel_by_hand (its docstring derives it by trigonometry).

    The figures (A = 1, H = 0.4, B = 2, R_W = 0.3, R_S = 0.25 m, F = 1e4 N):
        theta = 0.4269469 rad (24.46 deg), g = 1 + cos theta = 1.9102343,
        T = 5234.960 N, vertical force on each road wheel T sin theta = 2167.764 N,
        horizontal T (1 - cos theta) = 469.920 N (toward the other wheel), L = 9.765234 m.
    """
    hand = br.two_wheel_by_hand(A, H, B, R_W, R_S, F)
    # the figures quoted above, so the docstring cannot drift from the formulas
    assert (hand["theta"], hand["g"], hand["T"], hand["front"][1], hand["rear"][0], hand["L"]) == pytest.approx(
        (0.4269469, 1.9102343, 5234.960, 2167.764, 469.920, 9.765234), abs=5e-4)

    belt = _two_wheel_belt()
    assert belt.L0 == pytest.approx(hand["L"], rel=1e-14)
    centres, radii, convex, _, _ = br.loop_of(belt, belt.wheels_static, 0.0)
    np.testing.assert_allclose(br.loop_wraps_ref(centres, radii, convex), hand["wraps"], rtol=1e-14)

    st_ = br.tensioner_solve_ref(belt, br.TensionerRef("constant", F=F), belt.wheels_static)
    assert abs(st_.s) < 1e-12
    assert st_.g == pytest.approx(hand["g"], rel=1e-14)
    assert st_.T == pytest.approx(hand["T"], rel=1e-13)
    np.testing.assert_allclose(st_.wheel_forces, [hand["front"], hand["rear"]], rtol=1e-13)
    np.testing.assert_allclose(st_.idler_force, hand["idler"], rtol=1e-13)
    assert hand["idler"][0] == pytest.approx(F, rel=1e-15)

    # the spring's static tension is F_0 / g as well; the locked tensioner's is T_0
    st_ = br.tensioner_solve_ref(belt, br.TensionerRef("spring", F0=F, k=2e5, c=3e3), belt.wheels_static)
    assert st_.T == pytest.approx(hand["T"], rel=1e-13)
    st_ = br.tensioner_solve_ref(belt, br.TensionerRef("locked", T0=hand["T"], EA=1e7), belt.wheels_static)
    assert st_.T == pytest.approx(hand["T"], rel=1e-13)


def test_two_wheel_belt_front_wheel_raised_by_hand():
    """Raising W_1 by dz shortens the belt by sin theta dz (dL/dz_1 = (t_in - t_out)_z = -sin theta), so the
    inextensible belt's idler travels out by s = sin theta dz / (1 + cos theta) = tan(theta / 2) dz to first
    order; at the rate s' = tan(theta / 2) z_1'."""
    theta = br.two_wheel_by_hand(A, H, B, R_W, R_S, F)["theta"]
    belt = _two_wheel_belt()
    dz = 1e-5
    st_ = br.tensioner_solve_ref(belt, br.TensionerRef("constant", F=F), [[A, dz], [-A, 0.0]], [[0.0, 1.0], [0, 0]])
    assert st_.s == pytest.approx(math.tan(theta / 2) * dz, rel=1e-4)
    assert st_.s_dot == pytest.approx(math.tan(theta / 2), rel=1e-4)


# ----------------------------------------------------------------------------------------- energy

_GL_X, _GL_W = np.polynomial.legendre.leggauss(40)


def _path(belt, amp, phase):
    """Smooth wheel paths c_i(tau), tau in [0, 1]: two Fourier modes per coordinate from static.
    amp, phase (N, 2, 2): [wheel, coordinate, mode]."""
    N = len(belt.wheels_static)
    amp = np.asarray(amp).reshape(N, 2, 2)
    phase = np.asarray(phase).reshape(N, 2, 2)
    w = np.pi * np.array([1.0, 2.0])

    def at(tau):
        arg = w * tau + phase
        c = belt.wheels_static + np.sum(amp * (np.sin(arg) - np.sin(phase)), axis=2)
        v = np.sum(amp * w * np.cos(arg), axis=2)
        return c, v
    return at


def _off_the_belt(exc):
    """Discard a drawn path on which the loop stops being one (the reference's "not one turn"); re-raise others."""
    if "not one turn" not in str(exc):
        raise exc
    assume(False)


def _solved(belt, tensioner, c, v=None):
    """The reference's tensioner solve at wheel centres ``c`` (rates ``v``), or the draw discarded off the belt."""
    try:
        return br.tensioner_solve_ref(belt, tensioner, c, v) if v is not None else br.tensioner_solve_ref(belt, tensioner, c)
    except ValueError as exc:
        _off_the_belt(exc)


def _work_and_dV(belt, tensioner, at):
    """The belt's work on the wheels over tau in [0, 1] (Gauss-Legendre, 40 nodes), the change of V, and the
    tensioner damper's dissipation int c s'^2 dtau. A drawn path on which the loop stops being one (a roller or the
    idler falls inside it as the wheels and idler move: the reference refuses it) is not a belt: discarded."""
    try:
        return _work_and_dV_on(belt, tensioner, at)
    except ValueError as exc:
        _off_the_belt(exc)


def _work_and_dV_on(belt, tensioner, at):
    tau = 0.5 * (_GL_X + 1.0)
    work = dissipated = 0.0
    for t, w in zip(tau, 0.5 * _GL_W):
        c, v = at(t)
        st_ = br.tensioner_solve_ref(belt, tensioner, c, v)
        work += w * float(np.sum(st_.wheel_forces * v))
        dissipated += w * tensioner.c * st_.s_dot ** 2
    V = [br.potential_ref(belt, tensioner, br.tensioner_solve_ref(belt, tensioner, at(t)[0])) for t in (0.0, 1.0)]
    return work, V[1] - V[0], dissipated


_amps = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=28, max_size=28)
_phases = st.lists(st.floats(0.0, 2 * math.pi, allow_nan=False), min_size=28, max_size=28)


def _scaled(belt, amps, phases):
    N = len(belt.wheels_static)
    a = np.asarray(amps[:4 * N]).reshape(N, 2, 2) * np.array([0.01, 0.05])[None, :, None]  # x 1 cm, z 5 cm
    return _path(belt, a, phases[:4 * N])


@settings(max_examples=max(3, EXAMPLES // 3))
@given(belts(n_rollers=(0, 2)), _amps, _phases, st.floats(1e3, 5e4), st.floats(0.0, 4e5))
def test_energy_inextensible_tensioners(belt, amps, phases, force, k):
    """Constant and spring tensioners, damping off: the belt's work on the wheels, int sum_i F_i . c_i' dtau,
    equals -dV (the belt is inextensible; the idler is massless). The integrand is analytic in tau, so 40
    Gauss nodes integrate it to rounding; s is solved to 1e-14 m. Tolerance 1e-9 of F times the idler's
    largest travel over the path (the energy scale), with 1e-9 J of floor."""
    at = _scaled(belt, amps, phases)
    for tensioner in (br.TensionerRef("constant", F=force), br.TensionerRef("spring", F0=force, k=k)):
        work, dV, _ = _work_and_dV(belt, tensioner, at)
        scale = force * max(abs(_solved(belt, tensioner, at(t)[0]).s) for t in (0.25, 0.5, 0.75, 1.0))
        assert work == pytest.approx(-dV, abs=1e-9 * scale + 1e-9), (tensioner.kind, work, dV)


@settings(max_examples=max(3, EXAMPLES // 3))
@given(belts(n_rollers=(0, 1)), _amps, _phases, st.floats(1e3, 3e4), st.floats(1e5, 1e6), st.floats(1e2, 1e4))
def test_spring_damper_only_dissipates(belt, amps, phases, F0, k, c):
    """With the tensioner's damper on, the work balance gains exactly the damper's loss:
    work + dV = -int c s'^2 dtau <= 0."""
    at = _scaled(belt, amps, phases)
    tensioner = br.TensionerRef("spring", F0=F0, k=k, c=c)
    work, dV, dissipated = _work_and_dV(belt, tensioner, at)
    assert work + dV == pytest.approx(-dissipated, rel=1e-8, abs=1e-9)
    assert dissipated >= 0.0


@settings(max_examples=max(3, EXAMPLES // 3))
@given(belts(n_rollers=(0, 2)), _amps, _phases, st.floats(1e3, 3e4), st.floats(1e5, 1e7))
def test_energy_locked_tensioner(belt, amps, phases, T0, EA):
    """Locked idler, elastic belt: work = -dV with V = T_0 (L - L_0) + EA (L - L_0)^2 / (2 L_0) while taut and
    constant where slack. T may reach zero on the path (a kink in the integrand), so the work is integrated
    by scipy's adaptive quad; tolerance 1e-8 of the path's largest T times its largest |L - L_0|, ten times
    quad's error estimate, and 1e-9 J of floor."""
    from scipy.integrate import IntegrationWarning, quad

    at = _scaled(belt, amps, phases)
    tensioner = br.TensionerRef("locked", T0=T0, EA=EA)

    seen = []  # (T, |L - L_0|) at quad's nodes: the path's energy scale

    def power(t):
        c, v = at(t)
        st_ = br.tensioner_solve_ref(belt, tensioner, c, v)
        seen.append((st_.T, abs(st_.L - belt.L0)))
        return float(np.sum(st_.wheel_forces * v))

    with warnings.catch_warnings():  # roundoff near a slack kink: the assertion's floor and 10 err cover it
        warnings.simplefilter("ignore", IntegrationWarning)
        work, err = quad(power, 0.0, 1.0, epsabs=1e-10, epsrel=1e-10, limit=200)
    states = [br.tensioner_solve_ref(belt, tensioner, at(t)[0]) for t in (0.0, 1.0)]
    dV = br.potential_ref(belt, tensioner, states[1]) - br.potential_ref(belt, tensioner, states[0])
    T_max, dL_max = np.max(seen, axis=0)
    assert work == pytest.approx(-dV, abs=1e-8 * T_max * dL_max + 10 * err + 1e-9), (work, dV, err)


@settings(max_examples=max(3, EXAMPLES // 3))
@given(belts(n_rollers=(0, 2)), _amps, _phases)
def test_idler_rate_is_the_derivative_of_its_travel(belt, amps, phases):
    """s' = -(sum_i dL/dc_i . c_i') / g against a central difference of the solved s(tau)."""
    at = _scaled(belt, amps, phases)
    tensioner = br.TensionerRef("constant", F=1e4)
    h = 1e-5
    for t in (0.3, 0.7):
        c, v = at(t)
        s_dot = _solved(belt, tensioner, c, v).s_dot  # a path off the belt is discarded, as in _work_and_dV
        ds = (_solved(belt, tensioner, at(t + h)[0]).s - _solved(belt, tensioner, at(t - h)[0]).s) / (2 * h)
        assert s_dot == pytest.approx(ds, rel=1e-6, abs=1e-8)
