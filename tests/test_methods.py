"""Transcription methods and objective terms as typed objects: a method object gives the
same NLP as its name with options, bad options are refused, and a Mayer term reads the named
final-state block (the Greenwich angle grows at the Earth's rate: theta_G(T) = omega_E T)."""

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rvd import config
from rvd.approach import ocp as om
from rvd.approach.objectives import FuelL1, FuelL2, Mayer, terms_from_weights
from rvd.config import load_problem
from rvd.constants import OMEGA_EARTH
from rvd.errors import InputError
from rvd.transcription import (
    METHOD_TYPES,
    MultipleShooting,
    NLPBuilder,
    Radau,
    method_from,
    transcribe,
)

ROOT = Path(__file__).resolve().parent.parent


def _pendulum() -> ca.Function:
    # nonlinear, so that schemes and their options give different optima
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 0)
    return ca.Function("pendulum", [x, u, p], [ca.vertcat(x[1], -ca.sin(x[0]) + u)])


def _energy_optimum(method, **kw) -> float:
    b = NLPBuilder()
    traj = transcribe(b, _pendulum(), method=method, N=8, T=1.0, x_scale=1.0,
                      u_scale=1.0, x_initial=[0.0, 0.0], x_final=[1.0, 0.0], **kw)
    b.minimize(traj.quadrature(lambda x, u: u[0] ** 2))
    return b.solve("ipopt", {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                             "ipopt.tol": 1e-12}).f


def test_method_objects_equal_names_with_options():
    assert _energy_optimum(Radau(degree=5)) == pytest.approx(
        _energy_optimum("radau", degree=5), rel=1e-12)
    assert _energy_optimum(MultipleShooting("rkg", 3)) == pytest.approx(
        _energy_optimum("multiple-shooting", integrator="rkg", n_substeps=3), rel=1e-12)
    # the options matter (a discriminating check: degree 1 is another scheme)
    assert abs(_energy_optimum(Radau(degree=1)) - _energy_optimum(Radau(degree=5))) > 1e-6


def test_bad_method_options_are_refused():
    with pytest.raises(InputError):
        Radau(degree=0)
    with pytest.raises(InputError, match="integrator"):
        MultipleShooting(integrator="euler")
    with pytest.raises(InputError, match="substeps"):
        MultipleShooting(substeps=0)
    with pytest.raises(InputError, match="method must be one of"):
        method_from("simpson")


def test_one_enumeration_of_methods_and_solvers():
    assert config.METHODS == ("auto", *METHOD_TYPES)
    from rvd.transcription.solvers import SOLVER_TYPES
    assert config.SOLVERS == ("auto", *SOLVER_TYPES)


def test_mayer_term_reads_the_final_greenwich_angle():
    vbar = load_problem(ROOT / "ocp" / "vbar_approach.toml")
    hz = dataclasses.replace(vbar.horizon, duration_s=None, max_duration_s=2700.0,
                             min_duration_s=0.0, method="radau", intervals=20)
    p = dataclasses.replace(vbar, model="linear", objective_weights={"time": 1.0},
                            horizon=hz, max_accel_m_s2=0.002, solver="ipopt")
    ocp = om.build_ocp(p)
    sol = ocp.builder.solve("ipopt")
    expr, ref = Mayer(block="greenwich_angle").expression(ocp)
    T = ocp.builder.value(ocp.traj.T, sol.w)
    assert ocp.builder.value(expr, sol.w) == pytest.approx(OMEGA_EARTH * T, rel=1e-9)
    neg, _ = Mayer(block="greenwich_angle", sign=-1.0).expression(ocp)
    assert ocp.builder.value(neg, sol.w) == pytest.approx(-OMEGA_EARTH * T, rel=1e-9)
    with pytest.raises(InputError, match="no such state block"):
        Mayer(block="m").expression(ocp)


def test_objective_terms_check_the_control_model():
    terms = terms_from_weights({"fuel-l1": 2.0, "time": 0.5})
    assert [(t.kind, t.weight) for t in terms] == [("fuel-l1", 2.0), ("time", 0.5)]
    with pytest.raises(InputError):
        terms_from_weights({"fuel": 1.0})
    vbar = load_problem(ROOT / "ocp" / "vbar_approach.toml")
    ocp = om.build_ocp(vbar)
    FuelL1().expression(ocp)
    with pytest.raises(InputError, match="gimballed"):
        FuelL2().expression(ocp)
    assert np.isfinite(FuelL1().expression(ocp)[1])
