r"""Exact zero-order-hold discretization of linear time-invariant dynamics.

For :math:`\dot x = A x + B u + c` with constant :math:`A, B, c` (Clohessy-Wiltshire, Henderson
(2.20), is one) and a control held over each interval, the transition over a step :math:`h` is
exact:

.. math::

    x_{k+1} = \Phi x_k + \Gamma u_k + \Psi c,\qquad
    \Phi = e^{Ah},\quad \Gamma = \int_0^h e^{As}\,ds\,B,\quad \Psi = \int_0^h e^{As}\,ds,

all three from one matrix exponential of the augmented matrix
:math:`\begin{pmatrix}A & B & c\\ 0 & 0 & 0\end{pmatrix} h` (Van Loan 1978). No
discretization error at all, and the smallest NLP (one state per node): with an L1 fuel
objective the problem is an LP, with energy a QP. The matrices come from the Jacobians of the
same ``casadi.Function`` the other schemes use, evaluated once.

Path constraints hold at the nodes (the only points of this scheme); the running cost of a
control-only integrand is exact, :math:`\int_{t_k}^{t_{k+1}} l(u_k)\,dt = h\,l(u_k)`.

Source: not in the seeds; C. F. Van Loan, *Computing integrals involving the matrix
exponential*, IEEE TAC 23(3), 1978.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rvd.errors import InputError
from rvd.transcription.collocation import Interval
from rvd.transcription.grid import TranscriptionGrid
from rvd.transcription.trajectory import QuadratureNode

__all__ = ["exact_zoh_interval", "lti_function", "zoh_transition"]


def lti_function(f: ca.Function) -> ca.Function:
    """``rvd_lti_matrices(p) -> (A, B, c)`` of ``f(x, u, p) = A(p) x + B(p) u + c(p)``;
    InputError if ``f`` is not affine in (x, u) for every p."""
    nx, nu = f.size1_in(0), f.size1_in(1)
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    p = ca.SX.sym("p", f.sparsity_in(2))
    xdot = f(x, u, p)
    jac_x, jac_u = ca.jacobian(xdot, x), ca.jacobian(xdot, u)
    z = ca.vertcat(x, u)
    if ca.depends_on(jac_x, z) or (nu and ca.depends_on(jac_u, z)):
        raise InputError(f"method 'exact-zoh' needs dynamics linear in the state and control; "
                         f"{f.name()!r} is not")
    c = ca.substitute(xdot, z, ca.DM.zeros(nx + nu))
    return ca.Function("rvd_lti_matrices", [p], [jac_x, jac_u, c], ["p"], ["A", "B", "c"])


def zoh_transition(A: np.ndarray, B: np.ndarray, c: np.ndarray | None, h: float):
    """``(Phi, Gamma, Psi c)`` of one exact ZOH step of length ``h`` (Van Loan: one matrix
    exponential of the augmented matrix); ``c = None`` means no affine term."""
    from scipy.linalg import expm

    A, B = np.asarray(A, float), np.asarray(B, float)
    nx, nu = B.shape
    if A.shape != (nx, nx):
        raise InputError(f"A must be {nx}x{nx} (B is {nx}x{nu}), got {A.shape}")
    if not (np.isfinite(h) and h > 0):
        raise InputError(f"step h must be finite and positive, got {h}")
    M = np.zeros((nx + nu + 1, nx + nu + 1))
    M[:nx, :nx], M[:nx, nx:nx + nu] = A, B
    if c is not None:
        M[:nx, -1] = c
    E = expm(M * h)
    return E[:nx, :nx], E[:nx, nx:nx + nu], E[:nx, -1]


def _is_numeric(value) -> bool:
    if isinstance(value, float | int):
        return True
    if isinstance(value, ca.DM) or isinstance(value, np.ndarray):
        return True
    return bool(value.is_constant()) if hasattr(value, "is_constant") else False


def exact_zoh_interval(grid: TranscriptionGrid, k: int) -> Interval:
    r"""Interval ``k`` by the exact ZOH transition; its end state is tied to :math:`x_{k+1}`.

    With a numeric step and parameters the transition matrices are constants; when the step
    (a horizon-length parameter) or the dynamics' parameters (the mean motion) are NLP
    parameters, :math:`\Phi, \Gamma, \Psi c` are *derived* NLP parameters, recomputed from
    them before every solve (one matrix exponential per solve, not a rebuild)."""
    if grid.control_kind != "zoh":
        raise InputError("method 'exact-zoh' needs control = 'zoh'")
    if callable(grid.p):
        raise InputError("method 'exact-zoh' needs time-invariant dynamics (constant "
                         "parameters); this model's parameters vary with time")
    cache = grid.__dict__.setdefault("_exact_zoh_cache", {})
    if "fixed_T" not in cache:
        cache["fixed_T"] = grid._T_stage is None and (
            _is_numeric(grid.T) or grid.builder_is_parameter(grid.T))
    if not cache["fixed_T"]:
        raise InputError("method 'exact-zoh' needs a fixed final time")
    h = grid.h(k)
    if "lti" not in cache:
        cache["lti"] = lti_function(grid.f)
    nx, nu = grid.nx, grid.nu
    numeric = _is_numeric(h) and _is_numeric(grid.p)
    key = round(float(h), 12) if numeric else "parametric"
    if key not in cache:
        lti = cache["lti"]

        memo: dict = {}

        def transition(p_value, h_value):
            key = (tuple(np.asarray(p_value, float).ravel()), float(h_value))
            if key not in memo:
                A, B, c = (np.asarray(v, float) for v in lti(ca.DM(np.asarray(p_value,
                                                                                float))))
                memo.clear()
                memo[key] = zoh_transition(A, B.reshape(nx, nu), c.reshape(nx), key[1])
            return memo[key]

        cache["transition"] = transition
        if numeric:
            cache[key] = tuple(ca.DM(m) for m in transition(grid.p, h))
        else:
            def derive(value_of, part):
                Phi, Gamma, psi = transition(value_of(grid.p), value_of(h)[0])
                return (Phi, Gamma, psi)[part].ravel(order="F")

            b = grid.builder
            name = grid._name("zoh")
            Phi = b.parameter(f"{name}.Phi", nx * nx, derive=lambda v: derive(v, 0))
            Gamma = b.parameter(f"{name}.Gamma", max(nx * nu, 1),
                                derive=lambda v: derive(v, 1) if nu else np.zeros(1))
            psi = b.parameter(f"{name}.psi", nx, derive=lambda v: derive(v, 2))
            cache[key] = (ca.reshape(Phi, nx, nx),
                          ca.reshape(Gamma[: nx * nu], nx, nu) if nu else None, psi)
    Phi, Gamma, offset = cache[key]
    x0, u0 = grid.X[k], grid.control(k, 0.0)
    x_end = Phi @ x0 + (Gamma @ u0 if grid.nu else 0) + offset
    cache.setdefault("keys", set()).add(key)
    if grid.layout == "condensed" and k == grid.N - 1 and len(cache["keys"]) == 1:
        x_end = _condensed_end(grid, cache, key, numeric, h)
    quad = [QuadratureNode(k, grid.time(k, 0.0), h, x0, u0)]
    return Interval(x_end, x_end, [], quad)


def _terminal_map(Phi: np.ndarray, Gamma: np.ndarray, psi: np.ndarray, N: int):
    r"""``(Phi^N, [Phi^{N-1} Gamma, ..., Phi Gamma, Gamma], sum_k Phi^k psi)``: the end state
    of ``N`` equal exact-ZOH steps as an explicit affine map of :math:`x_0` and the controls,
    :math:`x_N = \Phi^N x_0 + \sum_{k<N} \Phi^{N-1-k} (\Gamma u_k + \psi)`."""
    nx, nu = Gamma.shape
    blocks = np.zeros((N, nx, nu))
    power = np.eye(nx)
    c = np.zeros(nx)
    for j in range(N):  # power = Phi^j multiplies u_{N-1-j}
        blocks[N - 1 - j] = power @ Gamma
        c += power @ psi
        power = Phi @ power
    return power, np.concatenate(blocks, axis=1), c


def _condensed_end(grid: TranscriptionGrid, cache: dict, key, numeric: bool, h):
    r"""The condensed layout's end state :math:`x_N` in explicit form (:func:`_terminal_map`)
    rather than the chain of ``N`` steps: the same affine function of :math:`x_0` and the
    controls (equal to rounding), whose graph is one matrix-vector product, so the solver's
    Jacobian is a copy of the map's entries instead of the derivative of an ``N``-deep
    chain (the LP's construction and every evaluation of its constraint matrix).
    The map's matrices are constants for a numeric step, else derived NLP parameters of the
    same transition matrices (one pass of ``N`` small products per parameter change)."""
    nx, nu, N = grid.nx, grid.nu, grid.N
    transition = cache["transition"]
    memo: dict = {}

    def terminal(p_value, h_value):
        mkey = (tuple(np.asarray(p_value, float).ravel()), float(h_value))
        if mkey not in memo:
            Phi, Gamma, psi = transition(p_value, h_value)
            memo.clear()
            memo[mkey] = _terminal_map(Phi, Gamma if nu else np.zeros((nx, 1)), psi, N)
        return memo[mkey]

    if numeric:
        P_N, M, c = (ca.DM(m) for m in terminal(grid.p, h))
    else:
        b = grid.builder
        name = grid._name("zoh")

        def derive(value_of, part):
            return terminal(value_of(grid.p), value_of(h)[0])[part].ravel(order="F")

        P_N = ca.reshape(b.parameter(f"{name}.Phi_N", nx * nx,
                                     derive=lambda v: derive(v, 0)), nx, nx)
        M = ca.reshape(b.parameter(f"{name}.terminal_map", nx * max(nu, 1) * N,
                                   derive=lambda v: derive(v, 1)), nx, max(nu, 1) * N)
        c = b.parameter(f"{name}.terminal_offset", nx, derive=lambda v: derive(v, 2))
    x_end = P_N @ grid.X[0] + c
    if nu:
        x_end = x_end + M @ ca.vertcat(*[grid.control(j, 0.0) for j in range(N)])
    return x_end
