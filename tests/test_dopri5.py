"""The compiled Dormand-Prince integrator alone, on linear ODEs with closed-form solutions.

Every problem goes through ``systems.pack_linear`` and ``dopri5.integrate`` with
``SYSTEM_LINEAR``, so no physics is involved: exponential decay, a damped oscillator and a
forced oscillator whose ground input w is linear between knots and whose command u is held
from knot to knot. The closed forms come from the matrix exponential of the system
augmented with the input's value and slope (exact for inputs linear between knots), and
the reference integrator is ``scipy.integrate.RK45`` at the same rtol/atol and first step.
"""

import math

import numpy as np
import pytest
from scipy.integrate import RK45
from scipy.linalg import expm

import trackride as tr
from trackride.terrain import profile as trn
from trackride._jit import HAVE_NUMBA
from trackride.physics.assembly import FAIL_STEP, OK
from trackride.solvers import dopri5
from trackride.solvers.inputs import ground_inputs
from trackride.solvers.systems import SYSTEM_LINEAR, pack_linear

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (the integrator would run as Python)")

H_FIRST = 1e-3
H_MIN = 1e-14

# a 1.5 Hz oscillator with 5 % damping: x'' + 2 zeta omega x' + omega^2 x = omega^2 w + u
OMEGA, ZETA = 2 * math.pi * 1.5, 0.05
A_OSC = np.array([[0.0, 1.0], [-OMEGA**2, -2 * ZETA * OMEGA]])
B_W = np.array([[0.0], [OMEGA**2]])
B_U = np.array([[0.0], [1.0]])


def run(A, T, z0, t, rtol, atol, W=None, U=None, B_w=None, B_u=None, max_steps=10**7):
    """dopri5.integrate on dz/dt = A z + B_w w + B_u u; returns (Z, D, info)."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    T = np.ascontiguousarray(T, dtype=float)
    W = np.zeros((T.size, 0)) if W is None else np.ascontiguousarray(np.asarray(W, dtype=float).reshape(T.size, -1))
    U = np.zeros((T.size, 0)) if U is None else np.ascontiguousarray(np.asarray(U, dtype=float).reshape(T.size, -1))
    H = pack_linear(A, B_w, B_u)
    Z = np.full((t.size, n), np.nan)
    D = np.full((t.size, n), np.nan)
    info = np.zeros(dopri5.INFO_SIZE)
    status = dopri5.integrate(SYSTEM_LINEAR, H, np.zeros((1, 1)), T, W, U, np.asarray(z0, dtype=float),
                              np.ascontiguousarray(t, dtype=float), float(rtol), np.full(n, float(atol)), H_FIRST,
                              H_MIN, max_steps, 1, Z, D, np.zeros((0, 2)), info)
    assert status == info[dopri5.I_STATUS]
    return Z, D, info


def closed_form(A, T, W, U, z0, t, B_w=B_W, B_u=B_U):
    """Exact z(t) of dz/dt = A z + B_w w + B_u u, w linear between knots, u held (one w, one u)."""
    n = A.shape[0]
    M = np.zeros((n + 3, n + 3))  # augmented state [z, w, dw/dt, u]
    M[:n, :n], M[:n, n], M[:n, n + 2] = A, B_w[:, 0], B_u[:, 0]
    M[n, n + 1] = 1.0
    z_knot = [np.asarray(z0, dtype=float)]
    for k in range(T.size - 1):
        slope = (W[k + 1] - W[k]) / (T[k + 1] - T[k])
        aug = np.concatenate([z_knot[-1], [W[k], slope, U[k]]])
        z_knot.append((expm(M * (T[k + 1] - T[k])) @ aug)[:n])
    out = np.empty((t.size, n))
    for j, tj in enumerate(t):
        k = min(max(int(np.searchsorted(T, tj, side="right")) - 1, 0), T.size - 2)
        slope = (W[k + 1] - W[k]) / (T[k + 1] - T[k])
        out[j] = (expm(M * (tj - T[k])) @ np.concatenate([z_knot[k], [W[k], slope, U[k]]]))[:n]
    return out


def scipy_rk45(fun, T, z0, rtol, atol):
    """RK45 stepped knot interval by knot interval (first step H_FIRST, then the last step size)."""
    z, h, steps = np.asarray(z0, dtype=float), H_FIRST, 0
    ends = [z]
    for k in range(T.size - 1):
        s = RK45(lambda tt, zz, k=k: fun(tt, zz, k), T[k], z, T[k + 1], rtol=rtol, atol=atol,
                 first_step=min(h, T[k + 1] - T[k]))
        while s.status == "running":
            s.step()
            steps += 1
            h = s.step_size or h
        assert s.status == "finished"
        z = s.y
        ends.append(z)
    return np.array(ends), steps


def test_tableau_is_scipys_rk45():
    from scipy.integrate._ivp.rk import RK45 as SciPyRK45

    for mine, theirs in zip(dopri5.TABLEAU, (SciPyRK45.A, SciPyRK45.B, SciPyRK45.C, SciPyRK45.E, SciPyRK45.P)):
        np.testing.assert_array_equal(mine, theirs)
    assert SciPyRK45.order == 5


def test_exponential_decay():
    lam, rtol, atol = 3.0, 1e-8, 1e-12
    t = np.linspace(0.0, 2.0, 201)
    Z, D, info = run([[-lam]], [0.0, 2.0], [1.0], t, rtol, atol)
    exact = np.exp(-lam * t)
    assert info[dopri5.I_STATUS] == OK and info[dopri5.I_FILLED] == t.size
    # the dense output (4th order) at every sample and the step end points within a few rtol
    assert np.max(np.abs(Z[:, 0] - exact) / exact) < 10 * rtol
    np.testing.assert_allclose(D[:, 0], -lam * Z[:, 0], rtol=1e-14)  # D is the rhs at the sample
    s, n = RK45(lambda tt, z: -lam * z, 0.0, [1.0], 2.0, rtol=rtol, atol=atol, first_step=H_FIRST), 0
    while s.status == "running":
        s.step()
        n += 1
    assert abs(info[dopri5.I_NSTEPS] - n) <= max(2, 0.02 * n)
    assert Z[-1, 0] == pytest.approx(s.y[0], rel=1e-9)


@pytest.mark.parametrize("rtol", [1e-5, 1e-7, 1e-9])
def test_damped_oscillator_against_closed_form_and_rk45(rtol):
    atol = 1e-2 * rtol
    T = np.array([0.0, 10.0])
    t = np.linspace(0.0, 10.0, 1001)
    z0 = np.array([1.0, 0.0])
    Z, D, info = run(A_OSC, T, z0, t, rtol, atol)
    exact = np.array([expm(A_OSC * tj) @ z0 for tj in t])
    assert info[dopri5.I_STATUS] == OK
    scale = np.max(np.abs(exact), axis=0)
    err = np.max(np.abs(Z - exact) / scale)
    ends, n = scipy_rk45(lambda tt, z, k: A_OSC @ z, T, z0, rtol, atol)
    err_scipy = np.max(np.abs(ends[-1] - exact[-1]) / scale)
    err_end = np.max(np.abs(Z[-1] - exact[-1]) / scale)
    # the same method, tableau and step control: the same steps, the same end point
    assert abs(info[dopri5.I_NSTEPS] - n) <= max(2, 0.02 * n)
    assert err_end <= 2 * err_scipy + 1e-13
    assert err_end < 5 * rtol
    assert err < 20 * rtol  # the dense output between step ends is one order lower


def test_convergence_with_rtol():
    # global error against rtol: with local extrapolation (the 5th-order solution is kept, the
    # 4th-order one only estimates the error) the exponent is about 1; 4/5 without it
    T = np.array([0.0, 10.0])
    t = np.array([0.0, 2.5, 5.0, 7.5, 10.0])
    z0 = np.array([1.0, 0.0])
    exact = np.array([expm(A_OSC * tj) @ z0 for tj in t])
    rtols = np.array([1e-4, 1e-6, 1e-8, 1e-10])
    errs = []
    for rtol in rtols:
        Z, _, info = run(A_OSC, T, z0, t, rtol, 1e-2 * rtol)
        errs.append(np.max(np.abs(Z - exact)))
    errs = np.array(errs)
    assert np.all(np.diff(errs) < 0)
    slope = np.polyfit(np.log(rtols), np.log(errs), 1)[0]
    assert 0.7 < slope < 1.3, (slope, errs)


def _forced_case():
    rng = np.random.default_rng(3)
    T = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 4.0, 12)), [4.0]])
    W = rng.normal(scale=0.05, size=T.size)
    U = rng.normal(scale=20.0, size=T.size)
    return T, W, U


def test_forced_oscillator_piecewise_linear_input():
    rtol, atol = 1e-8, 1e-10
    T, W, U = _forced_case()
    t = np.linspace(0.0, 4.0, 801)
    z0 = np.array([0.01, -0.2])
    Z, D, info = run(A_OSC, T, z0, t, rtol, atol, W=W, U=U, B_w=B_W, B_u=B_U)
    assert info[dopri5.I_STATUS] == OK and info[dopri5.I_FILLED] == t.size
    exact = closed_form(A_OSC, T, W, U, z0, t)
    scale = np.max(np.abs(exact), axis=0)
    assert np.max(np.abs(Z - exact) / scale) < 20 * rtol

    def fun(tt, z, k):
        w = W[k] + (W[k + 1] - W[k]) / (T[k + 1] - T[k]) * (tt - T[k])
        return A_OSC @ z + B_W[:, 0] * w + B_U[:, 0] * U[k]

    ends, n = scipy_rk45(fun, T, z0, rtol, atol)
    exact_knots = closed_form(A_OSC, T, W, U, z0, T)
    err_scipy = np.max(np.abs(ends - exact_knots) / scale)
    Zk, _, info_k = run(A_OSC, T, z0, T, rtol, atol, W=W, U=U, B_w=B_W, B_u=B_U)
    err_knots = np.max(np.abs(Zk - exact_knots) / scale)
    assert err_knots < 5 * rtol and err_knots <= 3 * err_scipy + 1e-12
    assert abs(info_k[dopri5.I_NSTEPS] - n) <= max(3, 0.2 * n)


def test_sample_exactly_at_a_knot():
    rtol, atol = 1e-9, 1e-12
    T, W, U = _forced_case()
    z0 = np.array([0.0, 0.0])
    t = np.sort(np.concatenate([T, np.linspace(0.0, 4.0, 41)]))  # every knot, twice where a grid point is one
    Z, D, info = run(A_OSC, T, z0, t, rtol, atol, W=W, U=U, B_w=B_W, B_u=B_U)
    assert info[dopri5.I_FILLED] == t.size
    exact = closed_form(A_OSC, T, W, U, z0, t)
    scale = np.max(np.abs(exact), axis=0)
    assert np.max(np.abs(Z - exact) / scale) < 20 * rtol
    at_knot = np.isin(t, T)
    # the state at a knot is continuous; a sample there is the step's end point, not an extrapolation
    np.testing.assert_allclose(Z[at_knot], closed_form(A_OSC, T, W, U, z0, t[at_knot]), rtol=0, atol=5 * rtol * scale.max())
    # between knots D is the rhs with the segment's input and command
    inner = ~at_knot
    k = np.searchsorted(T, t[inner], side="right") - 1
    w = np.interp(t[inner], T, W)
    expected = Z[inner] @ A_OSC.T + np.outer(w, B_W[:, 0]) + np.outer(U[k], B_U[:, 0])
    np.testing.assert_allclose(D[inner], expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_derivative_at_a_knot_uses_the_held_command():
    rtol, atol = 1e-9, 1e-12
    T, W, U = _forced_case()
    z0 = np.array([0.0, 0.0])
    t = T.copy()
    Z, D, info = run(A_OSC, T, z0, t, rtol, atol, W=W, U=U, B_w=B_W, B_u=B_U)
    # make_result's command row: the one held from each knot; the end sample keeps the last interval's
    k = np.clip(np.searchsorted(T, t, side="right") - 1, 0, T.size - 2)
    expected = Z @ A_OSC.T + np.outer(W, B_W[:, 0]) + np.outer(U[k], B_U[:, 0])
    np.testing.assert_allclose(D, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_knots_closer_than_rounding():
    # a knot one ulp after another, and knot times made as the terrain makes them ((s - start) / v
    # for profile points s every 0.01 m from 100 m at 10 m/s): each step that ends a rounding
    # error short of a knot must end on it, never leave a ~1e-19 s step (issue 8)
    rtol, atol = 1e-8, 1e-10
    T = np.array([0.0, 1.0, np.nextafter(1.0, 2.0), 2.0])
    W = np.array([0.0, 0.02, 0.02, -0.01])
    U = np.zeros(T.size)
    t = np.linspace(0.0, 2.0, 201)
    z0 = np.array([0.0, 0.0])
    Z, _, info = run(A_OSC, T, z0, t, rtol, atol, W=W, U=U, B_w=B_W, B_u=B_U)
    assert info[dopri5.I_STATUS] == OK and info[dopri5.I_FILLED] == t.size
    keep = [0, 1, 3]  # the one-ulp interval carries no input change worth a closed form
    exact = closed_form(A_OSC, T[keep], W[keep], U[keep], z0, t)
    assert np.max(np.abs(Z - exact)) < 20 * rtol * np.max(np.abs(exact))

    prof = trn.sinusoid(0.05, 1.0, 400.0, spacing_m=0.01)
    T, Wg = ground_inputs([prof], [0.0], 10.0, 2.0, 100.0)
    assert T.size > 1000 and np.any(np.diff(T) != np.diff(T)[0])  # rounding makes the intervals unequal
    t = np.arange(2001) / 1000.0
    Z, _, info = run(A_OSC, T, z0, t, rtol, atol, W=Wg[:, 0], U=np.zeros(T.size), B_w=B_W, B_u=B_U)
    assert info[dopri5.I_STATUS] == OK and info[dopri5.I_FILLED] == t.size
    exact = closed_form(A_OSC, T, Wg[:, 0], np.zeros(T.size), z0, t[::50])
    assert np.max(np.abs(Z[::50] - exact)) < 20 * rtol * np.max(np.abs(exact))


def test_issue8_sinusoid_at_36kmh_from_100m(station):
    # the defect of issue 8: a 1 m sinusoid sampled every 0.01 m, at 36 km/h from 100 m, stopped
    # the compiled path at t = 0.001 s with a ~1e-19 s step; the SciPy path ran it
    prof = trn.sinusoid(0.05, 1.0, 400.0, spacing_m=0.01)
    args = dict(speed_kmh=36.0, duration_s=5.0, start_m=100.0, contact="unilateral")
    fast = tr.simulate(station, prof, engine="fast", **args)
    ref = tr.simulate(station, prof, engine="scipy", **args)
    assert fast.success and fast.time_s[-1] == pytest.approx(5.0)
    assert fast.summary["peak_acceleration_mps2"] == pytest.approx(ref.summary["peak_acceleration_mps2"], rel=1e-4)


def test_step_bound_gives_fail_step():
    T = np.array([0.0, 10.0])
    t = np.linspace(0.0, 10.0, 101)
    Z, D, info = run(A_OSC, T, [1.0, 0.0], t, 1e-8, 1e-10, max_steps=50)
    assert info[dopri5.I_STATUS] == FAIL_STEP
    assert info[dopri5.I_NSTEPS] + info[dopri5.I_NREJECT] == 50
    filled = int(info[dopri5.I_FILLED])
    assert 0 < filled < t.size and 0.0 < info[dopri5.I_TFAIL] < 10.0
    assert np.all(np.isnan(Z[filled:])) and np.all(np.isfinite(Z[:filled]))
    assert t[filled - 1] <= info[dopri5.I_TFAIL]
    exact = np.array([expm(A_OSC * tj) @ np.array([1.0, 0.0]) for tj in t[:filled]])
    assert np.max(np.abs(Z[:filled] - exact)) < 1e-6  # what was done before the bound is right


def test_integrate_many_equals_integrate():
    rng = np.random.default_rng(11)
    cases = []
    for c in range(3):
        omega, zeta = 2 * math.pi * (1.0 + c), 0.02 + 0.1 * c
        A = np.array([[0.0, 1.0], [-omega**2, -2 * zeta * omega]])
        T = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 3.0, 5 + 4 * c)), [3.0]])
        W = rng.normal(scale=0.05, size=(T.size, 1))
        U = rng.normal(scale=10.0, size=(T.size, 1))
        t = np.linspace(0.0, 3.0, 101 + 50 * c)
        z0 = rng.normal(size=2)
        cases.append((A, T, W, U, t, z0))
    H_all = np.stack([pack_linear(A, B_W, B_U) for A, *_ in cases])
    S_all = np.zeros((3, 1, 1))
    k_off = np.concatenate([[0], np.cumsum([c[1].size for c in cases])]).astype(np.int64)
    s_off = np.concatenate([[0], np.cumsum([c[4].size for c in cases])]).astype(np.int64)
    T_all = np.concatenate([c[1] for c in cases])
    W_all = np.ascontiguousarray(np.concatenate([c[2] for c in cases]))
    U_all = np.ascontiguousarray(np.concatenate([c[3] for c in cases]))
    t_all = np.concatenate([c[4] for c in cases])
    z0_all = np.stack([c[5] for c in cases])
    Z_all = np.full((t_all.size, 2), np.nan)
    D_all = np.full((t_all.size, 2), np.nan)
    info_all = np.zeros((3, dopri5.INFO_SIZE))
    rtol, atol = 1e-8, 1e-10
    dopri5.integrate_many(SYSTEM_LINEAR, H_all, S_all, T_all, W_all, U_all, k_off, z0_all, t_all, s_off, rtol,
                          np.full(2, atol), H_FIRST, H_MIN, 10**7, 1, Z_all, D_all, info_all)
    for i, (A, T, W, U, t, z0) in enumerate(cases):
        Z, D, info = run(A, T, z0, t, rtol, atol, W=W, U=U, B_w=B_W, B_u=B_U)
        sl = slice(s_off[i], s_off[i + 1])
        np.testing.assert_array_equal(Z_all[sl], Z)
        np.testing.assert_array_equal(D_all[sl], D)
        np.testing.assert_array_equal(info_all[i], info)
        assert info[dopri5.I_STATUS] == OK
