r"""Accuracy of rvd.transcription schemes against closed-form optimal-control solutions.

Truths used (none comes from rvd's own output):

* Minimum-energy transfer of a linear system :math:`\dot x = A x + B u`,
  :math:`\min \int_0^T u^\top u\,dt`, :math:`x(0) = x_0`, :math:`x(T) = x_T`:
  :math:`u^*(t) = B^\top e^{A^\top (T - t)} W(T)^{-1} d`, :math:`J^* = d^\top W(T)^{-1} d`,
  :math:`x^*(t) = e^{A t} x_0 + W(t)\, e^{A^\top (T-t)} W(T)^{-1} d`, with
  :math:`d = x_T - e^{A T} x_0` and the controllability Gramian :math:`W(t)` from Van Loan's
  block matrix exponential (scipy.linalg.expm). Kirk, *Optimal Control Theory* (1970) §5.2;
  Van Loan, *Computing integrals involving the matrix exponential*, IEEE TAC 23(3) 1978.
* The double integrator :math:`\ddot x = u`, :math:`x: 0 \to 1` at rest in :math:`T = 1`:
  :math:`u^* = 6 - 12 t`, :math:`J^* = 12`; with zero-order-hold controls on ``N`` intervals
  (derived below) :math:`u_k = (6 - 12 s_k)\,N^2/(N^2-1)`, :math:`J_N = 12 N^2/(N^2-1)`.
* Free final time :math:`\min \int u^2 dt + T`: :math:`J(T) = 12/T^3 + T`, so
  :math:`T^* = 36^{1/4}`.
* Exact zero-order-hold discretisation :math:`A_d = e^{Ah}`, :math:`B_d = \int_0^h e^{As}ds\,B`
  (Van Loan) for the shooting sub-step test.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

import rvd.transcription.collocation as collocation
from rvd.transcription import FreeTime, NLPBuilder, transcribe

# IPOPT on these convex QPs converges to round-off in a few iterations; tol 1e-14 keeps the
# solver error far below the smallest discretisation error that is fitted (~1e-9).
IPOPT_TIGHT = {
    "print_time": False,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-14,
    "ipopt.acceptable_tol": 1e-14,
}

# Test-problem numbers (not library constants): oscillator x'' = -OMEGA^2 x + u on [0, T_OSC].
OMEGA = 1.0  # [rad/s]
T_OSC = 2.0  # [s]
X0_OSC = np.array([1.0, 0.0])
XT_OSC = np.array([0.0, 0.5])


# --------------------------------------------------------------------------------------------
# Dynamics and truths
# --------------------------------------------------------------------------------------------


def _lti_function(a: np.ndarray, b: np.ndarray, name: str) -> ca.Function:
    """f(x, u, p) = A x + B u with an empty p, as a named Function."""
    nx, nu = b.shape
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    p = ca.SX.sym("p", 0)
    return ca.Function(name, [x, u, p], [ca.DM(a) @ x + ca.DM(b) @ u], ["x", "u", "p"], ["xdot"])


def _double_integrator() -> ca.Function:
    return _lti_function(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), "di")


def _oscillator_matrices() -> tuple[np.ndarray, np.ndarray]:
    return np.array([[0.0, 1.0], [-(OMEGA**2), 0.0]]), np.array([[0.0], [1.0]])


def _gramian(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    """W(t) = int_0^t e^{A s} B B^T e^{A^T s} ds by Van Loan's block exponential."""
    n = a.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n] = -a
    block[:n, n:] = b @ b.T
    block[n:, n:] = a.T
    e = scipy.linalg.expm(block * t)
    return e[n:, n:].T @ e[:n, n:]


class MinEnergyTruth:
    """Closed-form minimum-energy transfer of x' = A x + B u (see module docstring)."""

    def __init__(self, a, b, x0, xT, horizon):
        self.a, self.b, self.horizon = a, b, horizon
        self.x0, self.xT = np.asarray(x0, dtype=float), np.asarray(xT, dtype=float)
        self.d = self.xT - scipy.linalg.expm(a * horizon) @ self.x0
        self.nu_vec = np.linalg.solve(_gramian(a, b, horizon), self.d)
        self.cost = float(self.d @ self.nu_vec)

    def u(self, t: float) -> np.ndarray:
        return self.b.T @ scipy.linalg.expm(self.a.T * (self.horizon - t)) @ self.nu_vec

    def x(self, t: float) -> np.ndarray:
        free = scipy.linalg.expm(self.a * t) @ self.x0
        forced = _gramian(self.a, self.b, t) @ scipy.linalg.expm(self.a.T * (self.horizon - t))
        return free + forced @ self.nu_vec


def _solve_min_energy(f, truth, method, n, **kw):
    """Transcribe and solve min int |u|^2 for the truth's boundary values; return (b, traj, w)."""
    b = NLPBuilder()
    nx = truth.a.shape[0]
    traj = transcribe(
        b,
        f,
        method=method,
        N=n,
        T=truth.horizon,
        x_scale=np.ones(nx),
        u_scale=1.0,
        x_initial=truth.x0,
        x_final=truth.xT,
        **kw,
    )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)))
    sol = b.solve("ipopt", IPOPT_TIGHT)
    return b, traj, sol


def _fitted_order(ns, errors) -> float:
    """Slope of -log(error) against log(N) (least squares)."""
    return -float(np.polyfit(np.log(ns), np.log(errors), 1)[0])


def _oscillator_errors(method, ns, **kw):
    """Errors of J, of x(T/2) and sup-norm control errors at the node times, per N."""
    a, bm = _oscillator_matrices()
    truth = MinEnergyTruth(a, bm, X0_OSC, XT_OSC, T_OSC)
    f = _lti_function(a, bm, "osc")
    cost_err, mid_err, u_err = [], [], []
    for n in ns:
        b, traj, sol = _solve_min_energy(f, truth, method, n, **kw)
        cost_err.append(abs(sol.f - truth.cost))
        x_mid = b.value(traj.X[n // 2], sol.w)
        mid_err.append(float(np.max(np.abs(x_mid - truth.x(T_OSC / 2)))))
        u_true = [truth.u(t)[0] for t in np.linspace(0.0, T_OSC, n + 1)]
        u_num = [b.value(u, sol.w) for u in traj.U]
        if traj.control == "zoh":  # u_k holds on [t_k, t_k+1]: compare with both ends
            err = max(max(abs(u - u_true[k]), abs(u - u_true[k + 1])) for k, u in enumerate(u_num))
        else:
            err = max(abs(u - ut) for u, ut in zip(u_num, u_true, strict=True))
        u_err.append(err)
    return np.array(cost_err), np.array(mid_err), np.array(u_err)


# --------------------------------------------------------------------------------------------
# Double integrator: exact answers
# --------------------------------------------------------------------------------------------


def _zoh_optimum(n: int) -> tuple[np.ndarray, float]:
    r"""Closed-form ZOH optimum of the double integrator on ``n`` intervals of h = 1/n.

    With u constant on each interval, v(1) = h sum u_k and x(1) = h sum u_k (1 - s_k), s_k the
    interval midpoints, exactly. min h sum u_k^2 s.t. sum u_k = 0, h sum u_k (s_k - 1/2) = -1
    is a least-norm problem: u_k = c (s_k - 1/2), sum (s_k - 1/2)^2 = h^2 n (n^2 - 1) / 12, so
    u_k = (6 - 12 s_k) n^2/(n^2-1) and J = 12 n^2/(n^2-1).
    """
    s = (np.arange(n) + 0.5) / n
    factor = n**2 / (n**2 - 1.0)
    return (6.0 - 12.0 * s) * factor, 12.0 * factor


def test_zoh_closed_form_is_the_least_norm_solution():
    """The hand-derived ZOH optimum agrees with numpy's least-norm solver (guards the algebra)."""
    n = 7
    h = 1.0 / n
    s = (np.arange(n) + 0.5) * h
    constraints = np.vstack([h * np.ones(n), h * (1.0 - s)])  # v(1), x(1)
    u_ls = np.linalg.lstsq(constraints, np.array([0.0, 1.0]), rcond=None)[0]
    u_cf, cost_cf = _zoh_optimum(n)
    np.testing.assert_allclose(u_cf, u_ls, atol=1e-12)  # both are round-off accurate (O(1) u)
    assert h * np.sum(u_ls**2) == pytest.approx(cost_cf, rel=1e-12)


ALL_METHODS = [
    pytest.param("trapezoidal", {}, id="trapezoidal"),
    pytest.param("hermite-simpson", {}, id="hermite-simpson"),
    pytest.param("radau", {"degree": 2}, id="radau-2"),
    pytest.param("radau", {"degree": 3}, id="radau-3"),
    pytest.param("multiple-shooting", {"integrator": "rk4"}, id="shooting-rk4"),
    pytest.param("multiple-shooting", {"integrator": "rkg"}, id="shooting-rkg"),
]


@pytest.mark.parametrize("layout", ["stagewise", "compact"])
@pytest.mark.parametrize("method, kw", ALL_METHODS)
def test_double_integrator_zoh_matches_discrete_optimum(method, kw, layout):
    """Every scheme integrates x'' = const exactly, so its ZOH optimum is the discrete one.

    Also the ZOH limit: J_N - 12 = 12/(N^2-1) is O(h^2) and the control error O(h).
    """
    f = _double_integrator()
    ns = [4, 8, 16]
    cost_err, u_err = [], []
    for n in ns:
        b = NLPBuilder()
        traj = transcribe(
            b,
            f,
            method=method,
            N=n,
            T=1.0,
            x_scale=[1.0, 1.0],
            u_scale=1.0,
            layout=layout,
            x_initial=[0.0, 0.0],
            x_final=[1.0, 0.0],
            **kw,
        )
        b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)))
        sol = b.solve("ipopt", IPOPT_TIGHT)
        u_num = np.array([b.value(u, sol.w) for u in traj.U])
        u_zoh, cost_zoh = _zoh_optimum(n)
        # exact problem: only IPOPT's round-off (~1e-12 relative on O(10) numbers) remains
        np.testing.assert_allclose(u_num, u_zoh, atol=1e-8)
        assert sol.f == pytest.approx(cost_zoh, abs=1e-8)
        cost_err.append(sol.f - 12.0)
        t_nodes = np.arange(n + 1) / n
        u_true = 6.0 - 12.0 * t_nodes
        u_err.append(max(np.max(np.abs(u_num - u_true[:-1])), np.max(np.abs(u_num - u_true[1:]))))
    assert _fitted_order(ns, cost_err) == pytest.approx(2.0, abs=0.1)  # 12/(N^2-1) ~ 12 h^2
    assert _fitted_order(ns, u_err) == pytest.approx(1.0, abs=0.1)  # |u_k - u*(t_k)| ~ 6 h


@pytest.mark.parametrize(
    "method, kw",
    [
        pytest.param("hermite-simpson", {}, id="hermite-simpson"),
        pytest.param("radau", {"degree": 3}, id="radau-3"),
        pytest.param("radau", {"degree": 4}, id="radau-4"),
        pytest.param("multiple-shooting", {"integrator": "rk4"}, id="shooting-rk4"),
        pytest.param("multiple-shooting", {"integrator": "rkg"}, id="shooting-rkg"),
    ],
)
def test_double_integrator_linear_control_exact(method, kw):
    """u* = 6 - 12 t is piecewise linear and x* cubic: schemes exact for cubics give J = 12."""
    f = _double_integrator()
    n = 5
    b = NLPBuilder()
    traj = transcribe(
        b,
        f,
        method=method,
        N=n,
        T=1.0,
        x_scale=[1.0, 1.0],
        u_scale=1.0,
        control="linear",
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        **kw,
    )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)))
    sol = b.solve("ipopt", IPOPT_TIGHT)
    assert sol.f == pytest.approx(12.0, abs=1e-9)  # exact up to IPOPT round-off
    u_num = np.array([b.value(u, sol.w) for u in traj.U])
    np.testing.assert_allclose(u_num, 6.0 - 12.0 * np.arange(n + 1) / n, atol=1e-8)
    t_mid = traj.t[2]
    x_true = [3 * t_mid**2 - 2 * t_mid**3, 6 * t_mid - 6 * t_mid**2]
    np.testing.assert_allclose(b.value(traj.X[2], sol.w), x_true, atol=1e-9)


# --------------------------------------------------------------------------------------------
# Orders of accuracy (harmonic oscillator)
# --------------------------------------------------------------------------------------------
# The oscillator's optimum u* = B^T e^{A^T (T-t)} nu is a sinusoid and x* is not a polynomial,
# so no scheme is exact and every order is visible (the double integrator above makes
# Hermite-Simpson, Radau d >= 3 and RK4 exact). With "linear" controls the control space
# itself costs O(h^2) in u, i.e. O(h^4) in J (first-order optimality), so Radau's 2d - 1 is
# seen for d = 2 (3) while d = 3 shows min(5, 4) = 4.

LINEAR_ORDERS = [
    pytest.param("trapezoidal", {}, 2.0, id="trapezoidal"),
    pytest.param("hermite-simpson", {}, 4.0, id="hermite-simpson"),
    pytest.param("radau", {"degree": 2}, 3.0, id="radau-2"),
    pytest.param("radau", {"degree": 3}, 4.0, id="radau-3"),
    pytest.param("multiple-shooting", {"integrator": "rk4"}, 4.0, id="shooting-rk4"),
    pytest.param("multiple-shooting", {"integrator": "rkg"}, 4.0, id="shooting-rkg"),
]


@pytest.mark.parametrize("method, kw, order", LINEAR_ORDERS)
def test_order_of_accuracy_linear_controls(method, kw, order):
    """Cost and mid-horizon state errors fall at the scheme's order (N = 16..64)."""
    ns = [16, 32, 64]
    cost_err, mid_err, u_err = _oscillator_errors(method, ns, control="linear", **kw)
    # 0.25: the fit over N = 16..64 still carries the next-order term (radau-2 shows 2.9)
    assert _fitted_order(ns, cost_err) == pytest.approx(order, abs=0.25)
    assert _fitted_order(ns, mid_err) >= order - 0.25
    if order > 2:  # the piecewise-linear control space: O(h^2) at the nodes, as claimed above
        assert _fitted_order(ns, u_err) == pytest.approx(2.0, abs=0.15)


def test_radau_degree_one_is_first_order():
    """Radau d = 1 (backward Euler): the slow, O(h) end of the family (N = 64..256)."""
    ns = [64, 128, 256]
    cost_err, _, _ = _oscillator_errors("radau", ns, control="zoh", degree=1)
    assert _fitted_order(ns, cost_err) == pytest.approx(1.0, abs=0.15)  # 2d - 1 = 1


@pytest.mark.parametrize("method, kw", ALL_METHODS)
def test_order_drops_to_zoh_limit(method, kw):
    """With piecewise-constant controls every scheme converges at O(h^2) in J, O(h) in u."""
    ns = [8, 16, 32]
    cost_err, _, u_err = _oscillator_errors(method, ns, control="zoh", **kw)
    assert _fitted_order(ns, cost_err) == pytest.approx(2.0, abs=0.2)  # ZOH limit, not 2..4
    assert _fitted_order(ns, u_err) == pytest.approx(1.0, abs=0.15)  # sup |u_k - u*(t)| ~ h


def test_wrong_hermite_midpoint_sign_loses_order(monkeypatch):
    """Discrimination: flipping the sign of the h/8 term drops Hermite-Simpson from 4 to 2."""
    ns = [16, 32, 64]
    right, _, _ = _oscillator_errors("hermite-simpson", ns, control="linear")

    def flipped(x0, xe, f0, fe, h):
        return (x0 + xe) / 2 - h / 8 * (f0 - fe)

    monkeypatch.setattr(collocation, "hermite_midpoint", flipped)
    wrong, _, _ = _oscillator_errors("hermite-simpson", ns, control="linear")
    assert _fitted_order(ns, right) == pytest.approx(4.0, abs=0.25)
    assert _fitted_order(ns, wrong) < 2.5  # the order-4 assertion above would fail on it
    assert wrong[-1] > 1e3 * right[-1]


# --------------------------------------------------------------------------------------------
# Multiple shooting against the exact ZOH discretisation
# --------------------------------------------------------------------------------------------


def _exact_zoh_optimum(a, b, x0, xT, horizon, n):
    """min h sum |u_k|^2 s.t. x_N = A_d^N x0 + sum A_d^{N-1-k} B_d u_k = xT (exact ZOH)."""
    nx, nu = b.shape
    h = horizon / n
    block = np.zeros((nx + nu, nx + nu))
    block[:nx, :nx] = a
    block[:nx, nx:] = b
    e = scipy.linalg.expm(block * h)
    ad, bd = e[:nx, :nx], e[:nx, nx:]
    reach = np.hstack([np.linalg.matrix_power(ad, n - 1 - k) @ bd for k in range(n)])
    d = np.asarray(xT) - np.linalg.matrix_power(ad, n) @ x0
    u = reach.T @ np.linalg.solve(reach @ reach.T, d)
    return u.reshape(n, nu), h * float(u @ u)


@pytest.mark.parametrize("integrator", ["rk4", "rkg"])
def test_multiple_shooting_substeps_converge_to_exact_zoh_optimum(integrator):
    """Fixed N = 6 ZOH intervals: RK sub-steps converge to the expm optimum at order 4."""
    a, bm = _oscillator_matrices()
    truth = MinEnergyTruth(a, bm, X0_OSC, XT_OSC, T_OSC)
    f = _lti_function(a, bm, "osc")
    n = 6
    u_exact, cost_exact = _exact_zoh_optimum(a, bm, X0_OSC, XT_OSC, T_OSC, n)
    substeps = [1, 2, 4]
    cost_err, u_err = [], []
    for n_s in substeps:
        b, traj, sol = _solve_min_energy(
            f, truth, "multiple-shooting", n, integrator=integrator, n_substeps=n_s
        )
        cost_err.append(abs(sol.f - cost_exact))
        u_num = np.array([b.value(u, sol.w) for u in traj.U]).reshape(n, 1)
        u_err.append(np.max(np.abs(u_num - u_exact)))
    # 0.3: n_s = 1 at h = 1/3 s is not yet asymptotic
    assert _fitted_order(substeps, cost_err) == pytest.approx(4.0, abs=0.3)
    assert _fitted_order(substeps, u_err) == pytest.approx(4.0, abs=0.3)


# --------------------------------------------------------------------------------------------
# Free final time
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("layout", ["stagewise", "compact"])
@pytest.mark.parametrize(
    "method, kw",
    [
        pytest.param("hermite-simpson", {}, id="hermite-simpson"),
        pytest.param("radau", {"degree": 3}, id="radau-3"),
        pytest.param("multiple-shooting", {"integrator": "rk4"}, id="shooting-rk4"),
    ],
)
def test_free_final_time_matches_closed_form(method, kw, layout):
    """min int u^2 dt + T for the double integrator: T* = 36^(1/4), J* = 12/T*^3 + T*."""
    b = NLPBuilder()
    traj = transcribe(
        b,
        _double_integrator(),
        method=method,
        N=6,
        T=FreeTime(lb=0.5, ub=5.0, init=1.0),
        x_scale=[1.0, 1.0],
        u_scale=1.0,
        control="linear",
        layout=layout,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        **kw,
    )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)) + traj.T)
    sol = b.solve("ipopt", IPOPT_TIGHT)
    t_star = 36.0**0.25
    # these schemes are exact for any T here; 1e-7 covers IPOPT's stopping on a nonconvex T
    assert b.value(traj.T, sol.w) == pytest.approx(t_star, abs=1e-7)
    assert sol.f == pytest.approx(12.0 / t_star**3 + t_star, abs=1e-9)
    assert b.value(traj.t[-1], sol.w) == pytest.approx(t_star, abs=1e-7)


# --------------------------------------------------------------------------------------------
# Path-constraint points and quadrature
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("layout", ["stagewise", "compact"])
@pytest.mark.parametrize("control", ["zoh", "linear"])
@pytest.mark.parametrize(
    "method, kw, interior",
    [
        pytest.param("trapezoidal", {}, [], id="trapezoidal"),
        pytest.param("hermite-simpson", {}, [0.5], id="hermite-simpson"),
        pytest.param(
            "radau", {"degree": 3}, list(ca.collocation_points(3, "radau"))[:-1], id="radau-3"
        ),
        pytest.param("multiple-shooting", {"n_substeps": 3}, [1 / 3, 2 / 3], id="shooting-3"),
    ],
)
def test_points_cover_every_collocation_point_once(method, kw, interior, control, layout):
    """points = nodes + interior points of the scheme, each once, in time order."""
    n, horizon = 4, 2.0
    b = NLPBuilder()
    traj = transcribe(
        b,
        _double_integrator(),
        method=method,
        N=n,
        T=horizon,
        x_scale=[1.0, 1.0],
        u_scale=1.0,
        control=control,
        layout=layout,
        **kw,
    )
    h = horizon / n
    expected = sorted(
        [k * h for k in range(n + 1)] + [(k + c) * h for k in range(n) for c in interior]
    )
    times = [float(p.time) for p in traj.points]
    np.testing.assert_allclose(times, expected, atol=1e-12)  # same floats up to round-off
    assert all(p.x.shape == (2, 1) for p in traj.points)
    if layout == "stagewise":
        for p in traj.points:  # a constraint at each point keeps every row stage-local
            b.constraint(
                ca.vertcat(p.x, p.u),
                ub=np.inf,
                lb=-np.inf,
                group="probe",
                stage=p.stage,
                time=p.time,
            )
        assert b.stage_structure_issues() == []


@pytest.mark.parametrize(
    "method, kw, exact_degree",
    [
        pytest.param("trapezoidal", {}, 1, id="trapezoidal"),
        pytest.param("hermite-simpson", {}, 3, id="hermite-simpson"),
        pytest.param("radau", {"degree": 2}, 2, id="radau-2"),
        pytest.param("radau", {"degree": 3}, 4, id="radau-3"),
        pytest.param("multiple-shooting", {"integrator": "rk4"}, 3, id="shooting-rk4"),
        pytest.param("multiple-shooting", {"integrator": "rkg"}, 3, id="shooting-rkg"),
    ],
)
def test_quadrature_is_exact_to_its_polynomial_degree(method, kw, exact_degree):
    """With x' = 1, x(0) = 0 (so x = t), the quadrature of x^m is T^(m+1)/(m+1) exactly for
    m <= the rule's degree (trapezoid 1, Simpson 3, Radau 2d-2, RK4/RKG 3) and not beyond."""
    x = ca.SX.sym("x", 1)
    u = ca.SX.sym("u", 0)
    p = ca.SX.sym("p", 0)
    f = ca.Function("clock", [x, u, p], [ca.DM(1.0)], ["x", "u", "p"], ["xdot"])
    n, horizon = 3, 1.7
    b = NLPBuilder()
    traj = transcribe(
        b, f, method=method, N=n, T=horizon, x_scale=1.0, u_scale=1.0, x_initial=[0.0], **kw
    )
    sol = b.solve("ipopt", IPOPT_TIGHT)
    for m in range(exact_degree + 2):
        approx = b.value(traj.quadrature(lambda x, u, m=m: x[0] ** m), sol.w)
        exact = horizon ** (m + 1) / (m + 1)
        if m <= exact_degree:
            assert approx == pytest.approx(exact, rel=1e-12)  # exact rule, round-off only
        else:
            assert abs(approx - exact) > 1e-6 * exact  # the first degree it misses


# --------------------------------------------------------------------------------------------
# Scaling
# --------------------------------------------------------------------------------------------

N_ORBIT = 1.0e-3  # [rad/s] orbital rate of the test problem (~1.7 h orbit)
RANGE = 1.0e3  # [m] initial range


def _hill_matrices(n: float) -> tuple[np.ndarray, np.ndarray]:
    """Hill-Clohessy-Wiltshire equations in radial / along-track / cross-track axes.

    x'' = 3 n^2 x + 2 n y' + a_x, y'' = -2 n x' + a_y, z'' = -n^2 z + a_z. Used here only as a
    6-state LTI test system with orbital scales (not rvd's LVLH convention).
    """
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    a[3, 0] = 3 * n**2
    a[3, 4] = 2 * n
    a[4, 3] = -2 * n
    a[5, 2] = -(n**2)
    return a, np.vstack([np.zeros((3, 3)), np.eye(3)])


@pytest.mark.parametrize("method", ["hermite-simpson", "radau"])
def test_scaled_variables_are_order_one_for_orbital_scales(method):
    """1 km, 1e-3 rad/s: with x_scale = [R]*3 + [R n]*3, u_scale = R n^2 the solver's variables
    are O(1) (|w| in [0.05, 10] at the extremes), and the physics matches the Gramian optimum."""
    a, bm = _hill_matrices(N_ORBIT)
    horizon = 1500.0  # [s], a quarter orbit
    x0 = np.array([RANGE, -0.5 * RANGE, 0.2 * RANGE, 0.0, 0.0, 0.0])
    truth = MinEnergyTruth(a, bm, x0, np.zeros(6), horizon)
    b = NLPBuilder()
    u_scale = RANGE * N_ORBIT**2
    traj = transcribe(
        b,
        _lti_function(a, bm, "hill"),
        method=method,
        N=20,
        T=horizon,
        x_scale=[RANGE] * 3 + [RANGE * N_ORBIT] * 3,
        u_scale=u_scale,
        control="linear",
        x_initial=x0,
        x_final=np.zeros(6),
    )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)), scale=u_scale**2 * horizon)
    sol = b.solve("ipopt", IPOPT_TIGHT)
    assert np.max(np.abs(sol.w)) < 10.0  # nothing the solver sees is large ...
    x_seen = np.array([b.value(x, sol.w) for x in traj.X]) / traj.x_scale
    u_seen = np.array([b.value(u, sol.w) for u in traj.U]) / traj.u_scale
    # ... and no component is tiny either: each reaches at least 0.05 somewhere on the path
    assert np.all(np.max(np.abs(x_seen), axis=0) > 0.05)
    assert np.all(np.max(np.abs(u_seen), axis=0) > 0.05)
    cost = sol.f * u_scale**2 * horizon
    # HS / Radau-3 with linear controls: O((n h)^4) with n h = 0.075; 1e-5 is ~10x the error
    assert cost == pytest.approx(truth.cost, rel=1e-5)
    np.testing.assert_allclose(
        b.value(traj.X[10], sol.w), truth.x(horizon / 2), atol=1e-4 * RANGE
    )  # 0.1 m on a 1 km transfer: the same O((n h)^4) budget


def test_mx_builder_reproduces_sx_optimum():
    """The MX builder reproduces the SX NLP's optimum (same expressions, other graph type)."""
    results = []
    for sym in (ca.SX, ca.MX):
        b = NLPBuilder(sym)
        traj = transcribe(
            b,
            _double_integrator(),
            method="radau",
            N=4,
            T=1.0,
            x_scale=[1.0, 1.0],
            u_scale=1.0,
            control="linear",
            x_initial=[0.0, 0.0],
            x_final=[1.0, 0.0],
        )
        b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)))
        results.append(b.solve("ipopt", IPOPT_TIGHT))
    assert results[0].f == pytest.approx(12.0, abs=1e-9)  # radau-3 is exact here
    np.testing.assert_allclose(results[1].w, results[0].w, atol=1e-9)


def test_bad_arguments_raise_clear_errors():
    b = NLPBuilder()
    f = _double_integrator()
    with pytest.raises(ValueError, match="method must be one of"):
        transcribe(b, f, method="euler", N=3, T=1.0, x_scale=1.0, u_scale=1.0)
    with pytest.raises(ValueError, match="x_scale"):
        transcribe(b, f, method="radau", N=3, T=1.0, x_scale=[1.0, -1.0], u_scale=1.0)
    with pytest.raises(ValueError, match="radau degree"):
        transcribe(NLPBuilder(), f, method="radau", N=3, T=1.0, x_scale=1.0, u_scale=1.0, degree=0)
    with pytest.raises(ValueError, match="integrator"):
        transcribe(
            NLPBuilder(),
            f,
            method="multiple-shooting",
            N=3,
            T=1.0,
            x_scale=1.0,
            u_scale=1.0,
            integrator="rk45",
        )


def test_guesses_and_bounds_are_evaluated_at_each_variable_time():
    """Callables of time feed every state variable (nodes, collocation, end copies) at its own
    time t_k + tau_j h; x_initial fixes x_0 by equal bounds with nan left free."""
    b = NLPBuilder()
    tau = ca.collocation_points(2, "radau")
    transcribe(
        b,
        _double_integrator(),
        method="radau",
        degree=2,
        N=2,
        T=2.0,
        x_scale=[2.0, 1.0],
        u_scale=1.0,
        x_guess=lambda t: [t, 2.0 * t],
        x_ub=lambda t: [10.0 + t, math.inf],
        u_guess=0.5,
        x_initial=[0.0, math.nan],
    )
    bounds = b.bounds()
    guess = b.variable_values(bounds.x0)
    upper = b.variable_values(bounds.ubx)
    lower = b.variable_values(bounds.lbx)
    np.testing.assert_allclose(guess["x[1]"], [1.0, 2.0])  # t_1 = 1 s
    np.testing.assert_allclose(guess["x_colloc[1,1]"], [1.0 + tau[0], 2.0 * (1.0 + tau[0])])
    np.testing.assert_allclose(guess["x_end[1]"], [2.0, 4.0])
    np.testing.assert_allclose(upper["x_colloc[0,1]"], [10.0 + tau[0], math.inf])
    np.testing.assert_allclose(guess["u[1]"], [0.5])
    np.testing.assert_allclose(lower["x[0]"], [0.0, -math.inf])  # position fixed, speed free
    np.testing.assert_allclose(upper["x[0]"], [0.0, math.inf])
    np.testing.assert_allclose(guess["x[0]"], [0.0, 0.0])
    # the solver sees guess / scale
    assert bounds.x0[2] == pytest.approx(1.0 / 2.0)


def test_horizon_as_a_builder_expression():
    """T may be any physical expression (here a shared variable): same optimum as FreeTime."""
    b = NLPBuilder()
    horizon = b.variable("T_shared", 1, lb=0.5, ub=5.0, init=1.0, stage=0)
    traj = transcribe(
        b,
        _double_integrator(),
        method="hermite-simpson",
        N=4,
        T=horizon,
        T_guess=1.0,
        x_scale=[1.0, 1.0],
        u_scale=1.0,
        control="linear",
        x_guess=lambda t: [t, 1.0],
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
    )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)) + horizon)
    sol = b.solve("ipopt", IPOPT_TIGHT)
    assert b.value(horizon, sol.w) == pytest.approx(36.0**0.25, abs=1e-7)  # IPOPT stopping
    assert b.stage_structure_issues()  # a shared T couples all stages (IPOPT only)
    with pytest.raises(ValueError, match="T_guess"):
        transcribe(
            NLPBuilder(),
            _double_integrator(),
            method="trapezoidal",
            N=2,
            T=ca.SX.sym("T_free"),
            x_scale=1.0,
            u_scale=1.0,
            x_lb=lambda t: [0, 0],
        )
