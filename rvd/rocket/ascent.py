r"""Optimal ascent of a rocket stage (``ocp/rocket_*.toml``), on the build-once OCP core.

The problem: from rest on the pad (flat Earth, vacuum, homogeneous gravity, constant thrust and
mass flow: the vehicle's vacuum thrust :math:`F = \dot m V_e + p_eA_e`), steer the pitch
:math:`\theta(t)` to reach a given altitude, horizontal and vertical speed (downrange free) with
the most mass left (a Mayer objective, :math:`\max M(T)`, with a free final time :math:`T` no
longer than the burn). The dynamics are the translational equations (Cornelisse (4.2-52),
(4.2-58a-c)) reduced to a point mass in the vertical plane with the thrust along the body axis
at pitch :math:`\theta` (model ``rocket_ascent_flat``):

.. math::
    \dot x = v_x,\quad \dot y = v_y,\quad \dot v_x = \frac{F}{M}\cos\theta,\quad
    \dot v_y = \frac{F}{M}\sin\theta - g_0,\quad \dot M = -\dot m

This module builds on :mod:`rvd.transcription` directly (:func:`rvd.transcription.transcribe`
with :class:`~rvd.transcription.Radau` collocation, piecewise-linear controls, a
:class:`~rvd.transcription.FreeTime` horizon, :class:`~rvd.transcription.NLPBuilder` and IPOPT
through its solver objects): the typed problem classes of :mod:`rvd.approach` are specific to
rendezvous (LVLH states, a target orbit, thrust-acceleration controls).

Known optimum (Pontryagin, e.g. Bryson & Ho 1975 §2.7): with the downrange free its costate
is zero, the horizontal-velocity costate is constant and the vertical one linear in time, so
:math:`\tan\theta = a + b\,t` (the linear-tangent law). tests/test_rocket_ascent.py checks the
collocation result against an independent shooting solution of that law.

Verification (:func:`solve_ascent`): (1) the optimal controls re-integrated on the same
point-mass model by CVODES; (2) the optimal pitch flown as a pitch programme by the 19-state
rigid rocket (:mod:`rvd.rocket.simulate`, the gimbal and attitude loop included, the engine cut
at :math:`T`). Both terminal errors against the target are reported.

Problem file:

.. code-block:: toml

    [rocket]
    vehicle = "rocket_stage"
    description = "..."
    [ascent]
    objective = "max-final-mass"          # or "min-time" (the same optimum here)
    [target]
    altitude_m = 100000.0
    horizontal_velocity_m_s = 3000.0
    vertical_velocity_m_s = 0.0
    [horizon]
    intervals = 30
    degree = 3
    final_time_guess_s = 120.0
    [verify]
    step_s = 0.01                         # RK4 step of the rigid-rocket flight
    natural_frequency_rad_s = 3.0         # its attitude loop
    damping_ratio = 0.9
    [solver]
    tol = 1e-9
    max_iter = 500
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from rvd.datafile import read_toml
from rvd.errors import InputError, SolveError
from rvd.modeling import Block, ModelDescription
from rvd.rocket.files import Reader
from rvd.rocket.scenario import read_rocket_table
from rvd.rocket.vehicle import RocketVehicle

__all__ = ["AscentProblem", "AscentResult", "ascent_flat_model", "json_text",
           "load_ascent_problem", "plot", "solve_ascent", "summary"]

#: standard gravity [m/s^2] (3rd CGPM, 1901)
G0 = 9.80665

STATE_BLOCKS = (
    Block("downrange", 1, "m", 1e5, "horizontal distance from the pad"),
    Block("altitude", 1, "m", 1e5, "height above the pad"),
    Block("v_horizontal", 1, "m/s", 1e3, "horizontal velocity"),
    Block("v_vertical", 1, "m/s", 1e3, "vertical velocity"),
    Block("mass", 1, "kg", 1e4, "rocket mass"),
)
CONTROL_BLOCKS = (Block("pitch", 1, "rad", 1.0, "thrust (body axis) angle above the horizon"),)
PARAMETER_BLOCKS = (
    Block("thrust", 1, "N", 1e5, "constant (vacuum) thrust"),
    Block("mass_flow", 1, "kg/s", 10.0, "constant mass flow"),
    Block("g0", 1, "m/s^2", 10.0, "homogeneous gravity"),
)


def ascent_flat_xdot(x, u, p):
    r"""Point-mass ascent over a flat Earth in vacuum (module text): Cornelisse Eqs. (4.2-52),
    (4.2-58a-c) in the vertical plane, thrust along the body axis at pitch ``u``."""
    mass = x[4]
    acc = p[0] / mass
    return ca.vertcat(x[2], x[3], acc * ca.cos(u[0]), acc * ca.sin(u[0]) - p[2], -p[1])


def ascent_flat_model() -> ModelDescription:
    """``rocket_ascent_flat``: :func:`ascent_flat_xdot` as a model description."""
    x, u, p = ca.SX.sym("x", 5), ca.SX.sym("u", 1), ca.SX.sym("p", 3)
    f = ca.Function("rvd_rocket_ascent_flat_xdot", [x, u, p], [ascent_flat_xdot(x, u, p)],
                    ["x", "u", "p"], ["xdot"])
    return ModelDescription(
        name="rocket_ascent_flat", f=f, states=STATE_BLOCKS, controls=CONTROL_BLOCKS,
        parameters=PARAMETER_BLOCKS,
        source="cornelisse_rigid_rocket_eom_ch4 Eqs. (4.2-52), (4.2-58a-c): point mass in the "
               "vertical plane, flat Earth, vacuum, homogeneous gravity")


@dataclass(frozen=True)
class AscentProblem:
    path: str
    vehicle: RocketVehicle
    description: str
    objective: str
    altitude_m: float
    v_horizontal_m_s: float
    v_vertical_m_s: float
    intervals: int
    degree: int
    final_time_guess_s: float
    verify_step_s: float
    natural_frequency: float
    damping_ratio: float
    tol: float
    max_iter: int

    @property
    def thrust_n(self) -> float:
        v = self.vehicle
        return v.mass_flow_table[0, 1] * v.exhaust_velocity_m_s + v.exit_pressure_pa * \
            v.exit_area_m2

    @property
    def mass_flow(self) -> float:
        return float(self.vehicle.mass_flow_table[0, 1])

    def with_intervals(self, n: int) -> AscentProblem:
        return dataclasses.replace(self, intervals=int(n))


def load_ascent_problem(path) -> AscentProblem:
    data = read_toml(path, "rocket ascent problem")
    path = str(path)
    top = Reader(data, path)
    vehicle, description = read_rocket_table(top, path)
    tab = vehicle.mass_flow_table
    if not np.allclose(tab[:, 1], tab[0, 1], rtol=1e-12, atol=0):
        raise top.fail("rocket.vehicle", f"{vehicle.name!r} has a varying thrust curve; the ascent "
                                 "problem needs constant thrust (mass_flow_kg_s, burn_time_s)")
    asc = top.table("ascent")
    objective = asc.text("objective", "max-final-mass", ("max-final-mass", "min-time"))
    earth = asc.text("earth", "flat", ("flat",))
    del earth
    asc.done()
    tg = top.table("target")
    alt = tg.number("altitude_m", lo=0, lo_open=True, hi=1e6, unit="m")
    vh = tg.number("horizontal_velocity_m_s", lo=0, hi=2e4, unit="m/s")
    vv = tg.number("vertical_velocity_m_s", 0.0, lo=-2e4, hi=2e4, unit="m/s")
    tg.done()
    hz = top.table("horizon", required=False) or Reader({}, path, "horizon")
    n = hz.number("intervals", 30, lo=2, hi=400)
    if n != int(n):
        raise hz.fail("intervals", f"must be an integer, got {n:g}")
    deg = hz.number("degree", 3, lo=1, hi=9)
    if deg != int(deg):
        raise hz.fail("degree", f"must be an integer, got {deg:g}")
    tguess = hz.number("final_time_guess_s", 0.8 * vehicle.burn_time_s, lo=0, lo_open=True,
                       hi=vehicle.burn_time_s, unit="s")
    hz.done()
    vf = top.table("verify", required=False) or Reader({}, path, "verify")
    vstep = vf.number("step_s", 0.01, lo=1e-4, hi=1.0, unit="s")
    wn = vf.number("natural_frequency_rad_s", 3.0, lo=0, lo_open=True, hi=50)
    zeta = vf.number("damping_ratio", 0.9, lo=0, lo_open=True, hi=5)
    vf.done()
    sv = top.table("solver", required=False) or Reader({}, path, "solver")
    tol = sv.number("tol", 1e-9, lo=1e-14, hi=1e-2)
    max_iter = sv.number("max_iter", 500, lo=1, hi=1e5)
    sv.done()
    top.done()
    problem = AscentProblem(path, vehicle, description, objective, alt, vh, vv, int(n),
                            int(deg), tguess, vstep, wn, zeta, tol, int(max_iter))
    m0 = vehicle.total_mass_kg
    if problem.thrust_n <= m0 * G0:
        raise InputError(f"{path}: rocket.vehicle: vacuum thrust {problem.thrust_n:g} N does "
                         f"not lift the {m0:g} kg vehicle in g0 = {G0} m/s^2")
    return problem


@dataclass
class AscentResult:
    problem: AscentProblem
    status: str
    iterations: int
    final_time_s: float
    t_s: np.ndarray
    states: np.ndarray  # (N+1, 5)
    pitch_rad: np.ndarray  # (N+1,) node values (piecewise linear)
    objective: float
    verification: dict
    linear_tangent: dict
    build_time_s: float = 0.0


def _guess(problem: AscentProblem, T: float):
    m0 = problem.vehicle.total_mass_kg

    def x_guess(t):
        s = min(max(t / T, 0.0), 1.0)
        return np.array([0.5 * s * s * problem.v_horizontal_m_s * T,
                         problem.altitude_m * s * (2 - s) if problem.v_vertical_m_s == 0
                         else problem.altitude_m * s,
                         s * problem.v_horizontal_m_s, (1 - s) * 2 * problem.altitude_m / T,
                         m0 - problem.mass_flow * t])

    def u_guess(t):
        return np.array([1.2 - 1.0 * min(max(t / T, 0.0), 1.0)])

    return x_guess, u_guess


#: The keys of an :class:`AscentProblem` that :class:`AscentSolver` re-solves without a new
#: build (NLP parameters): the target state.
TARGET_PARAMETERS = {"altitude_m": "target.altitude_m",
                     "v_horizontal_m_s": "target.horizontal_velocity_m_s",
                     "v_vertical_m_s": "target.vertical_velocity_m_s"}


def _structure(problem: AscentProblem) -> tuple:
    """What an ascent's NLP is built from: every field but the target state (parameters) and
    the path; the vehicle by its data."""
    fields = dataclasses.asdict(problem)
    for key in ("path", "description", "vehicle", *TARGET_PARAMETERS):
        fields.pop(key)
    veh = problem.vehicle
    return (tuple(sorted(fields.items())), veh.total_mass_kg, veh.propellant_mass_kg,
            problem.thrust_n, problem.mass_flow, veh.burn_time_s)


class AscentSolver:
    """The ascent NLP built once (Radau collocation, free final time, IPOPT through
    :class:`rvd.transcription.NLPBuilder`), the target state (altitude, horizontal and vertical
    velocity) as NLP parameters: :meth:`solve` takes any problem of the same structure
    (vehicle, objective, mesh, solver settings) and re-solves it without a new build,
    warm-started from the previous solution."""

    def __init__(self, problem: AscentProblem):
        from rvd.transcription import FreeTime, NLPBuilder, Radau, transcribe
        from rvd.transcription.solvers import Ipopt

        self.problem = problem
        self.model = ascent_flat_model()
        veh = problem.vehicle
        m0 = veh.total_mass_kg
        p = np.array([problem.thrust_n, problem.mass_flow, G0])
        tb = veh.burn_time_s
        T = FreeTime(lb=1e-3 * tb, ub=tb, init=problem.final_time_guess_s,
                     scale=problem.final_time_guess_s)
        x_guess, u_guess = _guess(problem, problem.final_time_guess_s)
        b = NLPBuilder()
        nan = math.nan
        target = {key: b.parameter(name, value=getattr(problem, key))
                  for key, name in TARGET_PARAMETERS.items()}
        traj = transcribe(
            b, self.model.f, method=Radau(degree=problem.degree), N=problem.intervals, T=T,
            x_scale=[1e5, max(problem.altitude_m, 1.0), 1e3, 1e3, m0], u_scale=[1.0], p=p,
            control="linear", x_guess=x_guess, u_guess=u_guess,
            x_lb=[-1e7, -1e3, -2e4, -2e4, m0 - veh.propellant_mass_kg],
            x_ub=[1e8, 1e7, 2e4, 2e4, m0],
            u_lb=[-math.pi / 2], u_ub=[math.pi / 2],
            x_initial=[0.0, 0.0, 0.0, 0.0, m0],
            x_final=[nan] * 5)
        N = problem.intervals
        for index, key, scale in ((1, "altitude_m", max(problem.altitude_m, 1.0)),
                                  (2, "v_horizontal_m_s", 1e3), (3, "v_vertical_m_s", 1e3)):
            b.constraint(traj.X[-1][index] - target[key], group=f"target.{key}", stage=N,
                         scale=scale)
        if problem.objective == "max-final-mass":
            b.minimize(-traj.X[-1][4], scale=m0)  # Mayer: the mass left at T
        else:
            b.minimize(traj.T, scale=problem.final_time_guess_s)
        self.builder, self.trajectory = b, traj
        spec = dataclasses.replace(Ipopt(), tol=problem.tol, max_iter=problem.max_iter)
        self.solver = b.solver(spec)
        self.builds = 1
        self._structure = _structure(problem)
        self._last = None

    @property
    def build_time_s(self) -> float:
        return self.solver.build_time_s

    def solve(self, problem: AscentProblem | None = None) -> AscentResult:
        """Solve ``problem`` (default: the one built from) on the built NLP; warm-started from
        the previous solution of this solver. Raises :class:`InputError` for a problem of
        another structure, :class:`SolveError` when IPOPT does not converge."""
        from rvd.transcription.solvers import iterations

        problem = self.problem if problem is None else problem
        if _structure(problem) != self._structure:
            raise InputError(f"{problem.path}: not the structure this ascent solver was built "
                             f"for (only the target state may differ: "
                             f"{', '.join(TARGET_PARAMETERS.values())})")
        b, traj = self.builder, self.trajectory
        for key, name in TARGET_PARAMETERS.items():
            b.set_parameter(name, getattr(problem, key))
        sol = self.solver.solve() if self._last is None else self.solver.solve(x0=self._last)
        if not sol.success:
            raise SolveError(f"{problem.path}: IPOPT did not converge ({sol.return_status}); "
                             f"worst rows: "
                             f"{b.format_worst(sol.w).splitlines()[0] if b.n_g else ''}")
        self._last = sol.w
        t_nodes = np.array(b.value(list(traj.t), sol.w), float).ravel()
        X = np.array([b.value(xk, sol.w) for xk in traj.X])
        U = np.array([b.value(uk, sol.w) for uk in traj.U]).reshape(-1)
        result = AscentResult(problem, "optimal", iterations(sol.stats), float(t_nodes[-1]),
                              t_nodes, X, U, float(X[-1, 4]), {}, {}, self.build_time_s)
        result.linear_tangent = linear_tangent_fit(t_nodes, U)
        result.verification = verify(result, self.model)
        return result


def solve_ascent(problem: AscentProblem) -> AscentResult:
    """Transcribe (Radau, free final time), solve (IPOPT), verify (module text): one
    :class:`AscentSolver` built and solved once.

    Raises :class:`SolveError` when IPOPT does not converge."""
    return AscentSolver(problem).solve()


def linear_tangent_fit(t, pitch) -> dict:
    r"""Least-squares :math:`\tan\theta = a + b t` of the node values, and the largest pitch
    residual of the fit [rad]."""
    A = np.column_stack([np.ones_like(t), t])
    coef, *_ = np.linalg.lstsq(A, np.tan(pitch), rcond=None)
    fitted = np.arctan(A @ coef)
    return {"a": float(coef[0]), "b_per_s": float(coef[1]),
            "max_pitch_residual_rad": float(np.max(np.abs(fitted - pitch)))}


def _reintegrate(result: AscentResult, model: ModelDescription) -> np.ndarray:
    """CVODES on the point-mass model with the piecewise-linear optimal pitch."""
    x = ca.SX.sym("x", 5)
    tt = ca.SX.sym("t")
    p = np.array([result.problem.thrust_n, result.problem.mass_flow, G0])
    u = ca.pw_lin(tt, ca.DM(result.t_s), ca.DM(result.pitch_rad))
    z = ca.vertcat(x, tt)
    ode = ca.vertcat(model.f(x, u, ca.DM(p)), 1)
    integ = ca.integrator("rvd_rocket_ascent_check", "cvodes", {"x": z, "ode": ode}, 0.0,
                          result.t_s[1:].tolist(), {"reltol": 1e-11, "abstol": 1e-9})
    z0 = np.r_[result.states[0], 0.0]
    xf = np.asarray(integ(x0=z0)["xf"])
    return np.vstack([result.states[0], xf[:5].T])


def rigid_flight(result: AscentResult):
    """The optimal pitch flown by the 19-state rigid rocket (flat Earth, vacuum), the engine
    cut at the optimal final time: a :class:`rvd.rocket.simulate.RocketRun`."""
    from rvd.rocket.scenario import RocketScenario
    from rvd.rocket.simulate import simulate_rocket

    pr = result.problem
    veh = pr.vehicle
    T = result.final_time_s
    vehicle = dataclasses.replace(veh, mass_flow_table=np.array([[0.0, pr.mass_flow],
                                                                 [T, pr.mass_flow]]))
    scen = RocketScenario(
        path=pr.path, vehicle=vehicle, description="optimal pitch on the rigid rocket",
        latitude=0.0, longitude=0.0, altitude_m=0.0, azimuth=math.pi / 2,
        elevation=float(result.pitch_rad[0]), earth="flat", gravity="central", rotation=False,
        atmosphere=False, mode="pitch_programme", programme_t=result.t_s,
        programme_pitch=result.pitch_rad, kick_time_s=0.0, kick_duration_s=0.0,
        kick_pitch=0.0, natural_frequency=pr.natural_frequency, damping_ratio=pr.damping_ratio,
        stop="burnout", max_time_s=T, step_s=pr.verify_step_s, output_step_s=max(T / 200, 0.05))
    return simulate_rocket(scen)


def verify(result: AscentResult, model: ModelDescription) -> dict:
    pr = result.problem
    target = np.array([pr.altitude_m, pr.v_horizontal_m_s, pr.v_vertical_m_s])
    xs = _reintegrate(result, model)
    point = xs[-1, [1, 2, 3]] - target
    run = rigid_flight(result)
    C = run.states[-1, 6:15].reshape(3, 3, order="F")
    v_eci = C.T @ run.states[-1, 0:3]
    east, up = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])  # launch at lat = lon = 0
    rigid = np.array([run.series["altitude_m"][-1], float(v_eci @ east), float(v_eci @ up)])
    return {
        "point_mass_cvodes": {"altitude_error_m": float(point[0]),
                              "horizontal_velocity_error_m_s": float(point[1]),
                              "vertical_velocity_error_m_s": float(point[2]),
                              "final_mass_error_kg": float(xs[-1, 4] - result.states[-1, 4])},
        "rigid_rocket": {"altitude_error_m": float(rigid[0] - target[0]),
                         "horizontal_velocity_error_m_s": float(rigid[1] - target[1]),
                         "vertical_velocity_error_m_s": float(rigid[2] - target[2]),
                         "final_mass_kg": float(run.series["mass_kg"][-1]),
                         "orthogonality_error_max": run.orthogonality_error_max,
                         "status": run.status},
    }


def as_dict(result: AscentResult) -> dict:
    pr = result.problem
    return {
        "status": result.status, "problem": pr.path, "vehicle": pr.vehicle.name,
        "model": "rocket_ascent_flat", "method": f"radau (degree {pr.degree}, "
        f"{pr.intervals} intervals, linear controls)", "solver": "ipopt",
        "iterations": result.iterations, "objective": pr.objective,
        "final_time_s": result.final_time_s, "final_mass_kg": float(result.states[-1, 4]),
        "propellant_used_kg": float(pr.vehicle.total_mass_kg - result.states[-1, 4]),
        "t_s": result.t_s.tolist(),
        "downrange_m": result.states[:, 0].tolist(), "altitude_m": result.states[:, 1].tolist(),
        "v_horizontal_m_s": result.states[:, 2].tolist(),
        "v_vertical_m_s": result.states[:, 3].tolist(), "mass_kg": result.states[:, 4].tolist(),
        "pitch_deg": np.degrees(result.pitch_rad).tolist(),
        "linear_tangent": result.linear_tangent, "verification": result.verification,
    }


def json_text(result: AscentResult) -> str:
    return json.dumps(as_dict(result), indent=1, allow_nan=False) + "\n"


def summary(result: AscentResult) -> str:
    pr, v = result.problem, result.verification
    lt = result.linear_tangent
    pm, rr = v["point_mass_cvodes"], v["rigid_rocket"]
    return "\n".join([
        f"rocket ascent {pr.vehicle.name}: {result.status} ({result.iterations} IPOPT "
        f"iterations)",
        f"  final time {result.final_time_s:.3f} s, final mass {result.states[-1, 4]:.2f} kg "
        f"(propellant {pr.vehicle.total_mass_kg - result.states[-1, 4]:.2f} kg)",
        f"  pitch {np.degrees(result.pitch_rad[0]):.2f} -> "
        f"{np.degrees(result.pitch_rad[-1]):.2f} deg; linear tangent tan(pitch) = "
        f"{lt['a']:.5f} + {lt['b_per_s']:.6f} t, max residual "
        f"{np.degrees(lt['max_pitch_residual_rad']):.2e} deg",
        f"  re-integrated (CVODES, point mass): altitude {pm['altitude_error_m']:+.3f} m, "
        f"v_h {pm['horizontal_velocity_error_m_s']:+.4f} m/s, "
        f"v_v {pm['vertical_velocity_error_m_s']:+.4f} m/s",
        f"  flown by the rigid rocket (19 states, gimbal loop): altitude "
        f"{rr['altitude_error_m']:+.1f} m, v_h {rr['horizontal_velocity_error_m_s']:+.2f} m/s,"
        f" v_v {rr['vertical_velocity_error_m_s']:+.2f} m/s",
    ])


def plot(result: AscentResult, path, fmt: str = "png") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, X = result.t_s, result.states
    lt = result.linear_tangent
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    axes[0].plot(t, X[:, 1] / 1e3)
    axes[0].set_ylabel("altitude [km]")
    axes[1].plot(t, X[:, 2], label="horizontal")
    axes[1].plot(t, X[:, 3], label="vertical")
    axes[1].set_ylabel("velocity [m/s]")
    axes[1].legend()
    axes[2].plot(t, np.degrees(result.pitch_rad), "o", ms=3, label="optimal (collocation)")
    axes[2].plot(t, np.degrees(np.arctan(lt["a"] + lt["b_per_s"] * t)), label="linear tangent")
    axes[2].set_ylabel("pitch [deg]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend()
    fig.tight_layout()
    fig.savefig(path, format=fmt)
    plt.close(fig)
