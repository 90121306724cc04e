"""Tests for rvd.integrators against independent truths.

Truths used: the Runge-Kutta order conditions (Butcher), the matrix exponential of linear systems
(scipy.linalg.expm), the Taylor polynomial of exp(hM) (what any s-stage order-s explicit RK method
gives on a linear autonomous system, s <= 4), the closed forms x(t) = x0 / (1 + x0 t) of
x' = -x^2 and of a circular Kepler orbit, and the RKG formulas of henderson.md §8 hand-coded here.

Source: henderson_1992_nasa_cr185676 Appendix A (Runge-Kutta-Gill; coefficients: Gill 1951, as in
../shared/equations/henderson.md §8).
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from rvd.integrators import (
    EULER,
    RK4,
    RKG,
    TABLEAUS,
    ButcherTableau,
    propagate,
    rk_step_expr,
    step_function,
    truth_step_function,
)

# Test-problem parameters (numbers of the test problems, not physical constants of the library).
MU_TEST = 3.986004418e14  # [m^3/s^2] Earth GM (EGM96 value); any positive value would do
R_TEST = 7.0e6  # [m] circular-orbit radius (LEO)
OMEGA_OSC = 2.0  # [rad/s] oscillator natural frequency
ZETA_OSC = 0.1  # [-] oscillator damping ratio


# --------------------------------------------------------------------------------------------
# Test dynamics (x, u, p) -> xdot
# --------------------------------------------------------------------------------------------


def _oscillator() -> ca.Function:
    """Damped oscillator x'' + 2 zeta omega x' + omega^2 x = u, p = (omega, zeta)."""
    x = ca.SX.sym("x_osc", 2)
    u = ca.SX.sym("u_osc", 1)
    p = ca.SX.sym("p_osc", 2)
    omega, zeta = p[0], p[1]
    xdot = ca.vertcat(x[1], -(omega**2) * x[0] - 2 * zeta * omega * x[1] + u[0])
    return ca.Function("rvd_test_osc_xdot", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])


def _osc_matrices(omega: float = OMEGA_OSC, zeta: float = ZETA_OSC):
    a = np.array([[0.0, 1.0], [-(omega**2), -2.0 * zeta * omega]])
    b = np.array([[0.0], [1.0]])
    return a, b


def _augmented(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    """M with d/dt (x, 1) = M (x, 1) for x' = A x + B u, u constant."""
    nx = a.shape[0]
    m = np.zeros((nx + 1, nx + 1))
    m[:nx, :nx] = a
    m[:nx, nx] = b @ u
    return m


def _expm_truth(x0, u, t: float) -> np.ndarray:
    a, b = _osc_matrices()
    z = scipy.linalg.expm(_augmented(a, b, np.atleast_1d(u)) * t) @ np.append(x0, 1.0)
    return z[:-1]


def _riccati() -> ca.Function:
    """x' = -x^2, x(t) = x0 / (1 + x0 t); u and p of size 0."""
    x = ca.SX.sym("x_ric", 1)
    u = ca.SX.sym("u_ric", 0)
    p = ca.SX.sym("p_ric", 0)
    return ca.Function("rvd_test_riccati_xdot", [x, u, p], [-(x**2)], ["x", "u", "p"], ["xdot"])


def _kepler() -> ca.Function:
    """Point-mass two-body motion, x = (r, v) [m, m/s], u = acceleration [m/s^2], p = (mu,)."""
    x = ca.SX.sym("x_eci", 6)
    u = ca.SX.sym("a_cmd_eci", 3)
    p = ca.SX.sym("mu", 1)
    r, v = x[:3], x[3:]
    xdot = ca.vertcat(v, -p[0] * r / ca.norm_2(r) ** 3 + u)
    return ca.Function("rvd_test_kepler_xdot", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])


def _kepler_np(x: np.ndarray, mu: float = MU_TEST) -> np.ndarray:
    r, v = x[:3], x[3:]
    return np.concatenate([v, -mu * r / np.linalg.norm(r) ** 3])


def _circular(t) -> np.ndarray:
    """Closed-form circular orbit of radius R_TEST in the x-y plane, rows = times."""
    n = math.sqrt(MU_TEST / R_TEST**3)
    th = n * np.atleast_1d(t)
    z = np.zeros_like(th)
    return np.column_stack(
        [
            R_TEST * np.cos(th),
            R_TEST * np.sin(th),
            z,
            -R_TEST * n * np.sin(th),
            R_TEST * n * np.cos(th),
            z,
        ]
    )


def _period() -> float:
    return 2.0 * math.pi * math.sqrt(R_TEST**3 / MU_TEST)


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def _fixed_step_solution(step: ca.Function, x0, u, p, t_end: float, n: int) -> np.ndarray:
    """State after n equal steps of `step` over [0, t_end] (mapaccum: one call)."""
    run = step.mapaccum(n)
    xs = run(
        ca.DM(x0),
        ca.repmat(ca.DM(u), 1, n),
        ca.repmat(ca.DM(p), 1, n),
        ca.DM.ones(1, n) * (t_end / n),
    )
    return np.asarray(xs[:, -1]).ravel()


def _fitted_order(step, x0, u, p, t_end, ns, truth) -> tuple[float, np.ndarray]:
    hs = np.array([t_end / n for n in ns])
    errs = np.array(
        [np.linalg.norm(_fixed_step_solution(step, x0, u, p, t_end, n) - truth) for n in ns]
    )
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    return float(slope), errs


def _order_residuals(tab: ButcherTableau) -> dict[str, float]:
    """Residuals of the eight order conditions up to order 4 (Butcher trees)."""
    a, b, c = np.array(tab.a), np.array(tab.b), np.array(tab.c)
    return {
        "sum b = 1": b.sum() - 1.0,
        "b.c = 1/2": b @ c - 1.0 / 2.0,
        "b.c^2 = 1/3": b @ c**2 - 1.0 / 3.0,
        "b.A.c = 1/6": b @ a @ c - 1.0 / 6.0,
        "b.c^3 = 1/4": b @ c**3 - 1.0 / 4.0,
        "b.(c*A.c) = 1/8": b @ (c * (a @ c)) - 1.0 / 8.0,
        "b.A.c^2 = 1/12": b @ a @ c**2 - 1.0 / 12.0,
        "b.A.A.c = 1/24": b @ a @ a @ c - 1.0 / 24.0,
    }


def _rkg_variant(name: str) -> ButcherTableau:
    """Deliberately wrong RKG variants (plausible transcription errors)."""
    s2 = math.sqrt(2.0)
    a = [list(row) for row in RKG.a]
    b = list(RKG.b)
    if name == "b2_b3_swapped":  # (2 - sqrt2)/6 and (2 + sqrt2)/6 exchanged
        b[1], b[2] = b[2], b[1]
    elif name == "a42_sign_flipped":  # -sqrt2/2 printed as +sqrt2/2
        a[3][1] = s2 / 2.0
    else:
        raise AssertionError(name)
    return ButcherTableau(name, tuple(map(tuple, a)), tuple(b), RKG.c, order=4)


# --------------------------------------------------------------------------------------------
# Tableaus
# --------------------------------------------------------------------------------------------


def test_tableau_registry():
    assert TABLEAUS == {"euler": EULER, "rk4": RK4, "rkg": RKG}
    assert [t.order for t in (EULER, RK4, RKG)] == [1, 4, 4]


@pytest.mark.parametrize("tab", [RKG, RK4], ids=["rkg", "rk4"])
def test_fourth_order_conditions_hold(tab):
    # 1e-15: each residual is a handful of roundings of O(1) coefficients (~1.1e-16 each).
    for label, res in _order_residuals(tab).items():
        assert abs(res) < 1e-15, f"{tab.name}: {label} off by {res:.3e}"
    # Row sums of A equal c (consistency), same round-off bound.
    np.testing.assert_allclose(np.sum(tab.a, axis=1), tab.c, rtol=0, atol=1e-15)


def test_rkg_coefficients_are_gill_1951_values_correctly_rounded():
    # Gill (1951) as transcribed in henderson.md §8, evaluated here in 50-digit arithmetic.
    with localcontext() as ctx:
        ctx.prec = 50
        s2 = Decimal(2).sqrt()
        exact = {
            (2, 0): -Decimal("0.5") + 1 / s2,
            (2, 1): 1 - 1 / s2,
            (3, 1): -1 / s2,
            (3, 2): 1 + 1 / s2,
        }
        exact_b = {1: (2 - s2) / 6, 2: (2 + s2) / 6}
        got = {ij: RKG.a[ij[0]][ij[1]] for ij in exact} | {("b", i): RKG.b[i] for i in exact_b}
        want = exact | {("b", i): v for i, v in exact_b.items()}
        for key, value in want.items():
            # Half an ulp: "sqrt(2) exact in floating point" = each coefficient is the double
            # nearest to its exact value (a truncated literal or a cancelling formula misses).
            err = abs(Decimal(got[key]) - value)
            assert err <= Decimal(math.ulp(float(value))) / 2, (key, err)
    assert RKG.a[1] == (0.5, 0.0, 0.0, 0.0) and RKG.a[3][0] == 0.0
    assert RKG.b[0] == RKG.b[3] == 1.0 / 6.0 and RKG.c == (0.0, 0.5, 0.5, 1.0)


@pytest.mark.parametrize("variant", ["b2_b3_swapped", "a42_sign_flipped"])
def test_wrong_rkg_variants_fail_an_order_condition(variant):
    # The condition check above is able to fail: both variants miss b.A.c = 1/6 (by 0.07 and
    # 0.12), more than 1e13 times the 1e-15 bound used for the correct tableau.
    residuals = _order_residuals(_rkg_variant(variant))
    assert abs(residuals["b.A.c = 1/6"]) > 1e-2


def test_tableau_validation():
    with pytest.raises(ValueError, match="strictly lower triangular"):
        ButcherTableau("implicit", ((0.5,),), (1.0,), (0.5,), 1)
    with pytest.raises(ValueError, match="must be 2x2"):
        ButcherTableau("ragged", ((0.0,),), (0.5, 0.5), (0.0, 1.0), 1)


# --------------------------------------------------------------------------------------------
# One step against exact formulas
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("method", "degree"), [("euler", 1), ("rk4", 4), ("rkg", 4)])
def test_one_step_on_linear_system_is_taylor_polynomial_of_expm(method, degree):
    # On z' = M z every explicit RK method of s <= 4 stages and order s returns
    # sum_{k<=s} (hM)^k / k! z exactly (Butcher); this checks the stage wiring, not just order.
    a, b = _osc_matrices()
    u = np.array([0.7])
    m = _augmented(a, b, u)
    h = 0.3
    z0 = np.array([1.2, -0.4, 1.0])
    taylor = sum(np.linalg.matrix_power(h * m, k) / math.factorial(k) for k in range(degree + 1))
    expected = (taylor @ z0)[:2]
    step = step_function(_oscillator(), method)
    got = np.asarray(step(z0[:2], u, [OMEGA_OSC, ZETA_OSC], h)).ravel()
    # 1e-14 relative: a few dozen floating-point operations on O(1) numbers.
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=1e-15)


def test_rkg_step_matches_henderson_appendix_a_formulas():
    # The k1..k4 form of henderson.md §8, hand-coded in numpy, on the nonlinear Kepler problem.
    s2 = math.sqrt(2.0)
    x = _circular(0.0)[0] * np.array([1.0, 1.0, 1.0, 1.0, 0.97, 1.0])  # slightly elliptic
    x[2] = 1.0e5  # out of plane, so every component is exercised
    h = 60.0
    k1 = h * _kepler_np(x)
    k2 = h * _kepler_np(x + 0.5 * k1)
    k3 = h * _kepler_np(x + (-0.5 + 1 / s2) * k1 + (1 - 1 / s2) * k2)
    k4 = h * _kepler_np(x - (1 / s2) * k2 + (1 + 1 / s2) * k3)
    expected = x + (k1 + (2 - s2) * k2 + (2 + s2) * k3 + k4) / 6.0
    got = np.asarray(step_function(_kepler(), "rkg")(x, np.zeros(3), MU_TEST, h)).ravel()
    # 1e-14 relative: same arithmetic in a different association order.
    np.testing.assert_allclose(got, expected, rtol=1e-14)
    # RK4 is a different method: it differs from this at O(h^5), far above the tolerance.
    rk4 = np.asarray(step_function(_kepler(), "rk4")(x, np.zeros(3), MU_TEST, h)).ravel()
    assert np.max(np.abs(rk4 - expected) / np.abs(expected).clip(1.0)) > 1e-12


# --------------------------------------------------------------------------------------------
# Convergence order
# --------------------------------------------------------------------------------------------

T_OSC = 2.0  # [s] horizon of the oscillator convergence study
X0_OSC = np.array([1.0, 0.0])
U_OSC = np.array([0.5])
P_OSC = np.array([OMEGA_OSC, ZETA_OSC])


@pytest.mark.parametrize(
    ("method", "ns", "order"),
    [
        ("rkg", (16, 32, 64, 128), 4.0),
        ("rk4", (16, 32, 64, 128), 4.0),
        ("euler", (256, 512, 1024, 2048), 1.0),
    ],
)
def test_convergence_order_linear_oscillator(method, ns, order):
    truth = _expm_truth(X0_OSC, U_OSC, T_OSC)
    step = step_function(_oscillator(), method)
    slope, errs = _fitted_order(step, X0_OSC, U_OSC, P_OSC, T_OSC, ns, truth)
    # 0.15 (RK) / 0.1 (Euler): pre-asymptotic curvature over a factor 8 in h; errors stay in
    # 3e-2..2e-8, well above round-off (1e-15), so the fit is not polluted by it.
    assert abs(slope - order) < (0.15 if order == 4.0 else 0.1), (slope, errs)


@pytest.mark.parametrize("method", ["rkg", "rk4"])
def test_convergence_order_nonlinear_riccati(method):
    t_end = 2.0
    truth = np.array([1.0 / (1.0 + t_end)])  # x(t) = x0 / (1 + x0 t), x0 = 1
    slope, errs = _fitted_order(
        step_function(_riccati(), method), [1.0], [], [], t_end, (8, 16, 32, 64), truth
    )
    # 0.15: as for the linear study; errors 1e-5..1e-9.
    assert abs(slope - 4.0) < 0.15, (slope, errs)


def test_convergence_order_rkg_kepler_quarter_orbit():
    t_end = _period() / 4.0
    truth = _circular(t_end)[0]
    step = step_function(_kepler(), "rkg")
    slope, errs = _fitted_order(
        step, _circular(0.0)[0], np.zeros(3), [MU_TEST], t_end, (8, 16, 32, 64), truth
    )
    # 0.15: as above; the position error falls from ~250 m to ~0.07 m, far above round-off.
    assert abs(slope - 4.0) < 0.15, (slope, errs)


@pytest.mark.parametrize("variant", ["b2_b3_swapped", "a42_sign_flipped"])
def test_convergence_study_detects_wrong_rkg_variant(variant):
    # The order fit is able to fail: a plausible mis-transcription of Gill's coefficients loses
    # two or more orders (b2<->b3 breaks b.A.c = 1/6 -> order 2; the a42 sign makes row 4 of A
    # sum to 1 + sqrt2 instead of c4 = 1 -> order 1).
    truth = _expm_truth(X0_OSC, U_OSC, T_OSC)
    step = step_function(_oscillator(), _rkg_variant(variant))
    slope, errs = _fitted_order(step, X0_OSC, U_OSC, P_OSC, T_OSC, (16, 32, 64, 128), truth)
    # 2.5: halfway between the variant's order (<= 2) and the correct order 4.
    assert slope < 2.5, (slope, errs)


# --------------------------------------------------------------------------------------------
# step_function: names, call types, sub-steps, errors
# --------------------------------------------------------------------------------------------


def test_step_function_names_and_type():
    step = step_function(_oscillator(), "rkg")
    assert step.name() == "rvd_test_osc_xdot_rkg_step"
    assert step.name_in() == ["x0", "u", "p", "h"]
    assert step.name_out() == ["xf"]
    assert step.is_a("SXFunction")
    assert step.size_in(0) == (2, 1) and step.size_in(1) == (1, 1) and step.size_in(2) == (2, 1)
    assert step.size_in(3) == (1, 1) and step.size_out(0) == (2, 1)
    custom = step_function(_oscillator(), "euler", name="my model-1")
    assert custom.name() == "my_model_1_euler_step"


def test_step_function_numeric_and_symbolic_calls_agree():
    step = step_function(_kepler(), "rk4")
    x0 = _circular(0.0)[0]
    args = (x0, [1e-3, 0.0, -2e-3], [MU_TEST], 30.0)
    numeric = np.asarray(step(*args)).ravel()
    # The DM call is right: 30 s of coasting RK4 on a LEO orbit matches the closed form.
    coast = np.asarray(step(x0, np.zeros(3), [MU_TEST], 30.0)).ravel()
    # 1e-2 m: RK4 local error at h = 30 s is ~ (n h)^5 R / 120 ~ 2e-3 m (n h = 0.032 rad).
    np.testing.assert_allclose(coast[:3], _circular(30.0)[0][:3], rtol=0, atol=1e-2)
    for sym in (ca.SX, ca.MX):
        syms = [sym.sym("x", 6), sym.sym("u", 3), sym.sym("p", 1), sym.sym("h")]
        out = step(*syms)
        assert isinstance(out, sym)
        wrapped = ca.Function("wrapped", syms, [out])
        # 1e-13 relative: SX/MX evaluation may reorder operations (a few ulp of 7e6).
        np.testing.assert_allclose(np.asarray(wrapped(*args)).ravel(), numeric, rtol=1e-13)


def test_rk_step_expr_inlines_the_same_step():
    f = _oscillator()
    x, u, p, h = ca.MX.sym("x", 2), ca.MX.sym("u", 1), ca.MX.sym("p", 2), ca.MX.sym("h")
    inline = ca.Function("inline", [x, u, p, h], [rk_step_expr(f, x, u, p, h, "rkg")])
    args = ([0.3, -1.0], [0.2], P_OSC, 0.25)
    a, b = _osc_matrices()
    hm = 0.25 * _augmented(a, b, np.array([0.2]))
    taylor4 = sum(np.linalg.matrix_power(hm, k) / math.factorial(k) for k in range(5))
    expected = (taylor4 @ np.array([0.3, -1.0, 1.0]))[:2]
    # 1e-14 relative: exact on a linear system up to round-off (see the Taylor test above).
    np.testing.assert_allclose(np.asarray(inline(*args)).ravel(), expected, rtol=1e-14)
    # And it is the same expression as the frozen step (1e-15: same operations).
    frozen = np.asarray(step_function(f, "rkg")(*args)).ravel()
    np.testing.assert_allclose(np.asarray(inline(*args)).ravel(), frozen, rtol=1e-15, atol=0)


@pytest.mark.parametrize("method", sorted(TABLEAUS))
def test_n_substeps_equals_repeated_half_steps(method):
    f = _kepler()
    one = step_function(f, method)
    two = step_function(f, method, n_substeps=2)
    x0 = _circular(0.0)[0]
    u, p, h = [0.0, 1e-2, 0.0], [MU_TEST], 120.0
    halves = one(one(x0, u, p, h / 2), u, p, h / 2)
    # 1e-14 relative: identical arithmetic up to SX common-subexpression ordering.
    np.testing.assert_allclose(np.asarray(two(x0, u, p, h)), np.asarray(halves), rtol=1e-14)
    # ...and it is not the single full step (which would make the check vacuous).
    assert np.max(np.abs(np.asarray(one(x0, u, p, h) - halves))) > 1e-6


def test_step_function_rejects_bad_arguments():
    with pytest.raises(ValueError, match=r"allowed: \['euler', 'rk4', 'rkg'\]"):
        step_function(_oscillator(), "rk45")
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="n_substeps"):
            step_function(_oscillator(), "rk4", n_substeps=bad)
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    two_inputs = ca.Function("two_in", [x, u], [x])
    with pytest.raises(ValueError, match=r"exactly 3 inputs \(x, u, p\)"):
        step_function(two_inputs)
    wrong_size = ca.Function("wrong_out", [x, u, ca.SX.sym("p", 0)], [x[0]])
    with pytest.raises(ValueError, match="expected"):
        step_function(wrong_size)
    with pytest.raises(ValueError, match="casadi.Function"):
        step_function(lambda x, u, p: x)


class _MXOnlyFunction(ca.Function):
    """A dynamics Function that refuses SX arguments (stands in for e.g. an external MX model)."""

    def __call__(self, *args):
        if any(isinstance(arg, ca.SX) for arg in args):
            raise NotImplementedError("this model cannot be evaluated on SX")
        return super().__call__(*args)


def test_step_function_falls_back_to_mx():
    x, u, p = ca.MX.sym("x", 1), ca.MX.sym("u", 0), ca.MX.sym("p", 0)
    f = _MXOnlyFunction("mx_only_xdot", [x, u, p], [-(x**2)])
    step = step_function(f, "rkg", n_substeps=4)
    assert step.is_a("MXFunction")
    got = float(step(1.0, [], [], 1.0))
    # 1e-4: RKG with 4 steps of 0.25 on x' = -x^2 from x0 = 1 has global error ~3e-5
    # (h^4 scaling of the Riccati convergence study); the truth x(1) = 1/2.
    assert got == pytest.approx(0.5, abs=1e-4)
    # Same arithmetic as the SX-built step of the same equation: equal to round-off (1e-15).
    sx_step = step_function(_riccati(), "rkg", n_substeps=4)
    assert got == pytest.approx(float(sx_step(1.0, [], [], 1.0)), rel=1e-15)
    truth = truth_step_function(f)
    # 1e-11: CVODES at rtol = atol = 1e-12 over one interval.
    assert float(truth(1.0, [], [], 1.0)) == pytest.approx(0.5, abs=1e-11)


# --------------------------------------------------------------------------------------------
# CVODES truth propagation
# --------------------------------------------------------------------------------------------


def test_propagate_matches_expm_with_piecewise_constant_u():
    t_grid = np.array([0.0, 0.3, 0.35, 1.1, 2.0, 3.7, 5.0])  # uneven, one short interval
    u = np.array([[1.0], [-2.0], [0.5], [0.0], [3.0], [-1.0]])
    x0 = np.array([0.4, -0.2])
    got = propagate(_oscillator(), x0, t_grid, u=u, p=P_OSC)
    expected = [x0]
    for k in range(len(t_grid) - 1):
        expected.append(_expm_truth(expected[-1], u[k], t_grid[k + 1] - t_grid[k]))
    expected = np.array(expected)
    assert got.shape == (len(t_grid), 2)
    scale = np.max(np.abs(expected))
    # 1e-10 relative to the state scale: CVODES at rtol = atol = 1e-12 over ~5 s of a
    # 2 rad/s oscillator; global error a few hundred times the local tolerance at most.
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10 * scale)
    # The comparison can fail: u applied one interval late (row k on [t_{k+1}, t_{k+2})).
    late = [x0]
    u_late = np.vstack([[0.0], u[:-1]])
    for k in range(len(t_grid) - 1):
        late.append(_expm_truth(late[-1], u_late[k], t_grid[k + 1] - t_grid[k]))
    assert np.max(np.abs(np.array(late) - got)) > 1e3 * 1e-10 * scale


def test_propagate_u_forms_are_equivalent():
    f = _oscillator()
    t_grid = np.linspace(0.0, 1.0, 4)
    x0 = [1.0, 0.0]
    tiled = propagate(f, x0, t_grid, u=np.full((3, 1), 0.25), p=P_OSC)
    single = propagate(f, x0, t_grid, u=[0.25], p=P_OSC)
    # Same calls with the same numbers: equal to the last bit.
    np.testing.assert_array_equal(single, tiled)
    free = propagate(f, x0, t_grid, p=P_OSC)
    expected = np.array([_expm_truth(np.array(x0), 0.0, t) for t in t_grid])
    # 1e-10: as in the expm test above.
    np.testing.assert_allclose(free, expected, rtol=0, atol=1e-10)


def test_propagate_circular_kepler_orbit():
    t_grid = np.linspace(0.0, _period(), 9)
    got = propagate(_kepler(), _circular(0.0)[0], t_grid, p=[MU_TEST])
    expected = _circular(t_grid)
    pos_err = np.linalg.norm(got[:, :3] - expected[:, :3], axis=1) / R_TEST
    # 1e-8 relative (7 cm at 7000 km): Adams at rtol = 1e-12 restarted at 8 grid points ends
    # ~1.2e-9 off (along-track phase); rtol = 1e-10 already exceeds 1e-8, so the bound is tight.
    assert np.max(pos_err) < 1e-8, pos_err
    r = np.linalg.norm(got[:, :3], axis=1)
    energy = 0.5 * np.sum(got[:, 3:] ** 2, axis=1) - MU_TEST / r
    energy0 = -MU_TEST / (2.0 * R_TEST)
    # 2e-9 relative: energy drift of Adams at rtol = 1e-12 is ~2e-10 here; rtol = 1e-10 gives 6e-9.
    np.testing.assert_allclose(energy, energy0, rtol=2e-9)
    # The 1e-8 bound can fail: loose tolerances exceed it.
    loose = propagate(_kepler(), _circular(0.0)[0], t_grid, p=[MU_TEST], rtol=1e-7, atol=1e-7)
    loose_err = np.linalg.norm(loose[:, :3] - expected[:, :3], axis=1) / R_TEST
    assert np.max(loose_err) > 1e-8


def test_truth_step_function_names_cache_and_map():
    f = _kepler()
    truth = truth_step_function(f)
    assert truth.name() == "rvd_test_kepler_xdot_cvodes_step"
    assert truth.name_in() == ["x0", "u", "p", "h"]
    assert truth.name_out() == ["xf"]
    assert truth_step_function(f) is truth  # cached: no rebuild
    assert truth_step_function(f, rtol=1e-10) is not truth  # different key
    t_grid = np.linspace(0.0, 600.0, 5)
    states = propagate(f, _circular(0.0)[0], t_grid, p=[MU_TEST])
    n = len(t_grid) - 1
    mapped = truth.map(n)(states[:-1].T, np.zeros((3, n)), MU_TEST, np.diff(t_grid)[None, :])
    # 1e-14 relative: the same integrator on the same inputs, evaluated through map.
    np.testing.assert_allclose(np.asarray(mapped).T, states[1:], rtol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"x0": [np.nan, 0.0]}, "x0 must be finite"),
        ({"x0": [1.0, 0.0, 0.0]}, "x0 must be a vector of length 2"),
        ({"t_grid": [0.0, 1.0, 1.0]}, "t_grid must be strictly increasing"),
        ({"t_grid": [0.0, 2.0, 1.0]}, "t_grid must be strictly increasing"),
        ({"t_grid": [0.0, np.inf]}, "t_grid must be finite"),
        ({"t_grid": []}, "t_grid must be a non-empty"),
        ({"u": np.zeros((3, 1))}, r"u must have shape \(2, 1\)"),
        ({"u": [np.nan]}, "u must be finite"),
        ({"p": None}, "p is required"),
        ({"p": [1.0]}, "p must be a vector of length 2"),
        ({"rtol": 0.0}, "rtol"),
        ({"atol": -1.0}, "atol"),
        ({"max_num_steps": 0}, "max_num_steps"),
    ],
)
def test_propagate_rejects_bad_input(kwargs, match):
    args = {"x0": [1.0, 0.0], "t_grid": [0.0, 1.0, 2.0], "u": None, "p": P_OSC} | kwargs
    with pytest.raises(ValueError, match=match):
        propagate(_oscillator(), **args)


def test_propagate_reports_cvodes_failure():
    with pytest.raises(RuntimeError, match="CV_TOO_MUCH_WORK") as info:
        propagate(_kepler(), _circular(0.0)[0], [0.0, _period()], p=[MU_TEST], max_num_steps=5)
    assert "interval 0" in str(info.value)
