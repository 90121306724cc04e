"""The OCP core's speed-ups change how solvers are built, never what they return.

* IPOPT instances of one builder share the derivative Functions of the first (warm-start
  instance, retries): the warm solve equals one by a plain ``casadi.nlpsol`` that builds its
  own, and the Functions really are shared.
* The condensed exact-ZOH layout writes the end state as an explicit affine map (derived
  parameters): it equals a numerical integration of the dynamics with the solved controls
  held, and follows a parameter change.
* HiGHS without presolve on a small-row LP: the same optimum as with presolve.
* The parameter-value cache follows :meth:`NLPBuilder.set_parameter`.
"""

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rvd.approach import ApproachSolver
from rvd.config import load_problem
from rvd.transcription import NLPBuilder
from rvd.transcription.solvers import Highs, Ipopt

ROOT = Path(__file__).resolve().parent.parent


def _with_horizon(problem, **changes):
    return dataclasses.replace(problem,
                               horizon=dataclasses.replace(problem.horizon, **changes))


@pytest.fixture(scope="module")
def flyaround():
    """The keep-out fly-around (multiple shooting + IPOPT) on a coarser grid."""
    p = load_problem(ROOT / "ocp" / "flyaround_keepout.toml")
    return _with_horizon(p, intervals=30)


def test_warm_instance_shares_derivatives_and_equals_an_unshared_nlpsol(flyaround):
    solver = ApproachSolver(flyaround)
    neighbour = solver.solve(_with_horizon(flyaround, duration_s=flyaround.horizon.duration_s
                                           * 1.02), verify_solution=False)
    solver.ocp.update(solver.resolve(flyaround))
    built, b = solver.built, solver.ocp.builder
    warm = built.solve(x0=neighbour.w, lam_x0=neighbour.lam_x, lam_g0=neighbour.lam_g)
    assert warm.success
    cold_fn = built._instances["cold"].get_function("nlp_hess_l")
    warm_fn = built._instances["warm"].get_function("nlp_hess_l")
    assert hash(cold_fn) == hash(warm_fn)  # one Function object, not a rebuilt one
    assert not built._instances["warm"].has_function("nlp_grad")  # lam_p not asked for
    # the independent path: casadi builds everything itself from the same options
    plain = ca.nlpsol("plain", "ipopt", b.nlp(), built.spec.options(b, True))
    args = b.bounds()._asdict()
    args.update(p=b.parameter_values(), x0=neighbour.w, lam_x0=neighbour.lam_x,
                lam_g0=neighbour.lam_g)
    ref = plain(**args)
    assert plain.stats()["success"]
    assert hash(plain.get_function("nlp_hess_l")) != hash(cold_fn)
    assert warm.f == pytest.approx(float(ref["f"]), rel=1e-9)
    assert np.allclose(warm.w, np.asarray(ref["x"]).ravel(), rtol=0, atol=1e-9)
    assert np.allclose(warm.lam_g, np.asarray(ref["lam_g"]).ravel(), rtol=1e-9, atol=1e-9)


def test_options_asking_for_lam_p_still_get_it():
    r"""rvd skips nlpsol's ``lam_p`` unless asked: asked for, it is there and right.
    min (x - p)^2 s.t. x >= 2 p, p = 1.5: x* = 2p, f*(p) = p^2, so the sensitivity
    df*/dp = 2p = 3 (closed form); CasADi's ``lam_p`` is its negative."""
    b = NLPBuilder()
    x = b.variable("x", 1, stage=0)
    p = b.parameter("p", value=1.5)
    b.constraint(x - 2 * p, lb=0.0, ub=np.inf, group="g", stage=0)
    b.minimize((x - p) ** 2)
    spec = Ipopt(casadi_options={"calc_lam_p": True})
    solver = spec.construct(b, spec.options(b, False))
    res = solver(**b.bounds()._asdict(), p=b.parameter_values())
    assert float(res["x"]) == pytest.approx(3.0, abs=1e-7)
    assert float(res["lam_p"]) == pytest.approx(-3.0, abs=1e-6)


@pytest.fixture(scope="module")
def vbar_condensed():
    p = load_problem(ROOT / "ocp" / "vbar_approach.toml")
    return _with_horizon(p, intervals=20)


def _integrate_held(f, x0, controls, horizon, p_value):
    """x(T) of xdot = f(x, u, p) with u_k held on N equal intervals (scipy RK45, 1e-12)."""
    x = np.asarray(x0, float)
    h = horizon / len(controls)
    for u in controls:
        def rhs(_t, s, u=u):
            return np.asarray(f(s, u, p_value), float).ravel()
        x = solve_ivp(rhs, (0.0, h), x, rtol=1e-12, atol=1e-12, method="DOP853").y[:, -1]
    return x


def test_condensed_end_state_equals_integrated_dynamics(vbar_condensed):
    solver = ApproachSolver(vbar_condensed)
    ocp, traj = solver.ocp, solver.ocp.traj
    assert traj.layout == "condensed"
    b = ocp.builder
    assert b.has_parameter("zoh.terminal_map")  # the explicit form is in use
    rng = np.random.default_rng(6)
    for duration in (vbar_condensed.horizon.duration_s, 1.37 * vbar_condensed.horizon.duration_s):
        b.set_parameter("horizon.duration_s", duration)
        w = rng.uniform(0.0, 1.0, b.n_w)
        controls = [np.asarray(b.value(u, w), float).ravel() for u in traj.U]
        x_end = np.asarray(b.value(traj.X[-1], w), float).ravel()
        n = float(b.parameter_value("target.mean_motion_rad_s")[0])
        f = traj.grid.f
        x0 = np.asarray(b.parameter_value("x_initial"), float)
        truth = _integrate_held(f, x0, controls, duration, n)
        scale = np.r_[np.full(3, np.abs(truth[:3]).max()), np.full(3, np.abs(truth[3:]).max())]
        assert np.all(np.abs(x_end - truth) <= 1e-9 * scale)
        # and the chain of steps (the trajectory's other nodes) reaches the same end state
        x_prev = np.asarray(b.value(traj.X[-2], w), float).ravel()
        step = _integrate_held(f, x_prev, controls[-1:], duration / len(controls), n)
        assert np.all(np.abs(x_end - step) <= 1e-9 * scale)


def test_small_lp_without_presolve_has_the_same_optimum(vbar_condensed):
    default = ApproachSolver(vbar_condensed)
    b = default.ocp.builder
    assert b.n_g <= Highs.SMALL_ROWS
    assert Highs().options(b, False)["highs"]["presolve"] == "off"
    assert "presolve" not in Highs(defaults=False).options(b, False).get("highs", {})
    with_presolve = b.solver(Highs(presolve="on"))
    r_off = default.built.solve()
    r_on = with_presolve.solve()
    assert r_off.success and r_on.success
    assert r_off.f == pytest.approx(r_on.f, rel=1e-9)
    assert np.allclose(r_off.w, r_on.w, rtol=0, atol=1e-7)


def test_parameter_value_cache_follows_set_parameter():
    b = NLPBuilder()
    b.variable("x", 1, stage=0)
    a = b.parameter("a", 2, value=[1.0, 2.0])
    b.parameter("twice", 2, derive=lambda value_of: 2.0 * value_of(a))
    first = b.parameter_values()
    assert not first.flags.writeable
    assert np.array_equal(first, [1.0, 2.0, 2.0, 4.0])
    assert b.parameter_values() is first  # cached while nothing changes
    b.set_parameter("a", [3.0, -1.0])
    assert np.array_equal(b.parameter_values(), [3.0, -1.0, 6.0, -2.0])
    assert np.array_equal(first, [1.0, 2.0, 2.0, 4.0])  # the earlier array is not changed
    assert np.array_equal(np.asarray(b._parameter_dm()).ravel(), [3.0, -1.0, 6.0, -2.0])
