r"""One entry point for every scheme: :func:`transcribe`.

.. math::

    \dot x = f(x, u, p),\quad t \in [t_0, t_0 + T]
    \ \longrightarrow\
    \text{variables } (x_k, u_k, \ldots),\ \text{defects } (\text{group "dynamics"}),\
    \int l\,dt \approx \sum_i w_i\, l(x_i, u_i)

The builder receives the variables and the defect rows, all tagged with their stage; the
returned :class:`~rvd.transcription.trajectory.Trajectory` carries the expressions the OCP layer
needs (node states and controls, every path-constraint point, the quadrature).

Orders of accuracy (error of the optimal cost as :math:`h \to 0`, smooth problem, ``"linear"``
controls): trapezoidal 2, Hermite-Simpson 4, Radau :math:`\min(2d - 1, 4)` (the piecewise-linear
control itself limits the cost error to :math:`O(h^4)`), multiple shooting with RK4/RKG 4. With
``"zoh"`` controls the piecewise-constant control limits every scheme to :math:`O(h)` in the
control and :math:`O(h^2)` in the cost (tests/test_transcription.py measures all of these).
"""

from __future__ import annotations

import casadi as ca

from rvd.errors import InputError
from rvd.transcription.grid import TranscriptionGrid
from rvd.transcription.methods import METHOD_TYPES, Method, method_from
from rvd.transcription.nlp import NLPBuilder
from rvd.transcription.trajectory import FreeTime, PathPoint, Trajectory

__all__ = ["METHODS", "FreeTime", "transcribe"]

#: the method names (see :data:`rvd.transcription.methods.METHOD_TYPES`)
METHODS = tuple(METHOD_TYPES)


def transcribe(
    builder: NLPBuilder,
    f: ca.Function,
    *,
    method: Method | str,
    N: int,
    T,
    x_scale,
    u_scale,
    p=None,
    degree: int = 3,
    control: str = "zoh",
    integrator: str = "rk4",
    n_substeps: int = 1,
    layout: str = "stagewise",
    t0: float = 0.0,
    T_guess: float | None = None,
    x_guess=None,
    u_guess=None,
    x_lb=None,
    x_ub=None,
    u_lb=None,
    u_ub=None,
    x_initial=None,
    x_final=None,
    prefix: str = "",
) -> Trajectory:
    r"""Transcribe :math:`\dot x = f(x, u, p)` on ``N`` uniform intervals into ``builder``.

    Args:
        builder: the NLP to add variables and defect rows to.
        f: dynamics ``casadi.Function`` ``f(x, u, p) -> xdot`` (x a column of ``nx``; u of
            ``nu``, p of ``np`` values, either possibly empty); only its first output is used.
        method: a method object (``Radau(degree=3)``, ``MultipleShooting("rk4", 4)``,
            ``ExactZOH()``, ... from :mod:`rvd.transcription.methods`) or its name, whose
            options then come from ``degree``, ``integrator`` and ``n_substeps``.
        N: number of intervals.
        T: horizon length [s]: a float (fixed), a :class:`FreeTime` (free; per-stage copies
            in the ``"stagewise"`` layout) or a physical expression (e.g. a builder variable;
            shared by all stages, so not fatrop-structured).
        x_scale, u_scale: physical size of one solver unit of each state / control component
            (e.g. ``[range]*3 + [range*n]*3`` and ``range*n**2``).
        p: value of f's parameter input (number, array or expression); ``None`` if empty;
            or a callable ``p(t) -> array`` of physical time for known time-varying
            parameters (fixed ``T`` only), evaluated at every point where f is.
        degree: Radau collocation degree :math:`d` (``method="radau"`` given by name).
        control: ``"zoh"`` (one value per interval) or ``"linear"`` (node values, linear in
            between; f is evaluated at the interpolated control).
        integrator: ``"rk4"`` or ``"rkg"`` (``method="multiple-shooting"``).
        n_substeps: RK steps per interval (``method="multiple-shooting"``).
        layout: ``"stagewise"`` (every row stage-local; what fatrop needs), ``"compact"``
            (collocation uses :math:`x_{k+1}` directly; fewer variables, IPOPT only) or
            ``"condensed"`` (``"exact-zoh"`` only: the states are eliminated, expressions of
            :math:`x_0` and the controls; the final state becomes rows of group
            ``"final-state"``: the smallest problem when no path constraint needs the states).
        t0: initial time [s].
        T_guess: numeric horizon used to evaluate guess/bound callables when ``T`` is an
            expression.
        x_guess, u_guess: initial guesses: arrays, or callables of physical time [s].
        x_lb, x_ub, u_lb, u_ub: bounds on every state / control *variable* (nodes and
            collocation states; shooting sub-step states are expressions and need path
            constraints on ``points`` instead): arrays, or callables of time.
        x_initial, x_final: values fixing :math:`x_0` / :math:`x_N` by equal bounds (``nan``
            leaves a component free).
        prefix: prepended to every variable name (several phases in one builder).

    Returns:
        The :class:`Trajectory`.
    """
    scheme = method_from(method, degree=degree, integrator=integrator, substeps=n_substeps)
    if layout == "condensed" and not scheme.condensable:
        raise InputError("layout 'condensed' applies to method 'exact-zoh' only")
    grid = TranscriptionGrid(
        builder,
        f,
        N=N,
        T=T,
        x_scale=x_scale,
        u_scale=u_scale,
        p=p,
        control=control,
        layout=layout,
        t0=t0,
        T_guess=T_guess,
        x_guess=x_guess,
        u_guess=u_guess,
        x_lb=x_lb,
        x_ub=x_ub,
        u_lb=u_lb,
        u_ub=u_ub,
        x_initial=x_initial,
        x_final=x_final,
        prefix=prefix,
    )

    points: list[PathPoint] = []
    quadrature = []
    last_end = None
    for k in range(grid.N):
        interval = scheme.interval(grid, k)
        grid.close_interval(k, interval.x_end)
        points.append(PathPoint(k, grid.time(k, 0.0), grid.X[k], grid.control(k, 0.0)))
        points.extend(interval.interior)
        quadrature.extend(interval.quadrature)
        last_end = interval.x_end_point

    # The final node: with "linear" controls (x_N, u_N) are both stage-N quantities; with
    # "zoh" the control on [t_{N-1}, t_N] is u_{N-1}, so in the stagewise layout the point is
    # the stage-(N-1) end state (equal to x_N by continuity) to keep every row stage-local.
    n = grid.N
    if control == "linear" or not grid.nu:
        u_final = grid.U_node[n] if grid.U_node is not None else grid.control(n - 1, 1.0)
        points.append(PathPoint(n, grid.time(n, 0.0), grid.X[n], u_final))
    elif grid.layout == "stagewise":
        points.append(PathPoint(n - 1, grid.time(n - 1, 1.0), last_end, grid.control(n - 1, 1.0)))
    else:
        points.append(PathPoint(n, grid.time(n, 0.0), grid.X[n], grid.control(n - 1, 1.0)))

    if grid.U_node is not None:
        controls = tuple(grid.U_node)
    elif grid.U_zoh is not None:
        controls = tuple(grid.U_zoh)
    else:
        controls = ()
    return Trajectory(
        method=scheme.name,
        control=control,
        layout=layout,
        N=grid.N,
        T=grid.T,
        t=tuple(grid.time(k, 0.0) for k in range(grid.N + 1)),
        h=tuple(grid.h(k) for k in range(grid.N)),
        X=tuple(grid.X),
        U=controls,
        points=tuple(points),
        quadrature_nodes=tuple(quadrature),
        x_scale=grid.x_scale.copy(),
        u_scale=grid.u_scale.copy(),
        degree=getattr(scheme, "degree", None),
        integrator=getattr(scheme, "integrator", None),
        n_substeps=int(getattr(scheme, "substeps", 1)),
        grid=grid,
    )
