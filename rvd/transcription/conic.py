r"""An :class:`~rvd.transcription.nlp.NLPBuilder` NLP as a second-order cone program, and its
Clarabel back-end.

When the objective is a convex quadratic and every row is affine in the scaled decision
variables :math:`w`, except the rows declared by
:meth:`~rvd.transcription.nlp.NLPBuilder.second_order_cone` whose :math:`(t, v)` are affine, the
NLP is the conic program that Clarabel (Goulart & Chen 2024) solves in the form

.. math::

    \min_w\; \tfrac12 w^\top P w + q^\top w
    \quad\text{s.t.}\quad A w + s = b,\quad s \in \mathcal K
    = \{0\}^{m_0} \times \mathbb R_+^{m_1} \times \mathcal Q^{1+n_1} \times \cdots

with, for a row :math:`g_i(w) = J_i w + g_{0,i}` (scaled, as in :meth:`NLPBuilder.nlp`) and a
variable :math:`w_j` with scaled bounds:

* :math:`\underline g_i = \overline g_i`: zero-cone row :math:`A = J_i`,
  :math:`b = \underline g_i - g_{0,i}`; likewise a fixed variable, :math:`A = e_j^\top`,
  :math:`b = \underline w_j`;
* :math:`g_i \ge \underline g_i`: nonnegative row :math:`A = -J_i`,
  :math:`b = g_{0,i} - \underline g_i`; :math:`g_i \le \overline g_i`: :math:`A = J_i`,
  :math:`b = \overline g_i - g_{0,i}` (a two-sided row gives both); variable bounds
  :math:`A = \mp e_j^\top`, :math:`b = \mp \underline w_j, \overline w_j`;
* a cone :math:`\|v\| \le t` of scale :math:`s`: the second-order cone
  :math:`\mathcal Q^{1+n}` rows :math:`A = -[J_t; J_v] / s`, :math:`b = [t_0; v_0] / s`, so
  :math:`s_{\text{slack}} = (t, v) / s`;

infinite bounds give no row; :math:`P` is the objective's Hessian (upper triangle) and
:math:`q` its gradient at :math:`w = 0`.

**Built once, evaluated per solve.** :class:`ConicForm` makes one ``casadi.Function`` of the
parameters :math:`p` whose outputs are the Jacobians (fixed sparsity patterns, numeric values
depending on :math:`p`), the constant parts at :math:`w = 0` and :math:`P, q`. A solve
evaluates it at :meth:`NLPBuilder.parameter_values` (derived parameters such as exact-ZOH
transition matrices included), scatters the values into Clarabel's CSC arrays through index
maps made once per bound pattern, and calls Clarabel. :class:`ConicSolver` keeps one
``clarabel.DefaultSolver`` and, while the bound pattern (which rows are equalities, which
bounds are finite) is unchanged, only updates its numbers (``DefaultSolver.update``, which
needs Clarabel's presolve off and structural zeros kept; both are forced), so the KKT
structure and its symbolic factorization are reused. Clarabel does not warm-start from a
previous iterate: primal and dual starting points are ignored.

**Multipliers** follow CasADi's convention (:math:`\nabla f + J^\top\lambda_g + \lambda_x = 0`):
from Clarabel's :math:`P w + q + A^\top z = 0`, :math:`\lambda_{g,i} = z_{\text{upper}} -
z_{\text{lower}}` (or :math:`z` of the equality row), likewise :math:`\lambda_x`; a cone row's
:math:`\lambda_g` is zero (its NLP form has no fixed relation to the cone's dual vector).

Source: not in the seeds. Clarabel: P. J. Goulart and Y. Chen, *Clarabel: An interior-point
solver for conic programs with quadratic objectives*, arXiv:2405.12762 (2024); its Python API
``clarabel.DefaultSolver(P, q, A, b, cones, settings)`` (Clarabel 0.11).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import clarabel
import numpy as np
import scipy.sparse

from rvd.errors import InputError
from rvd.transcription.nlp import NLPSolution

__all__ = ["ConicForm", "ConicSolver", "clarabel_settings", "conic_issues"]

#: A quadratic objective is accepted as convex when its Hessian plus this multiple of its
#: largest diagonal entry is positive definite (round-off in P of an O(1)-scaled objective).
_PSD_TOL = 1e-10
#: Largest number of variables in the objective's Hessian whose convexity is checked by a
#: dense Cholesky factorization (a diagonal Hessian is checked at any size).
_PSD_DENSE_MAX = 3000


def _rows(asm) -> list[tuple[int, Any]]:
    """(first row, constraint) of every constraint block, in the order of ``g``."""
    out, start = [], 0
    for c in asm["constraints"]:
        out.append((start, c))
        start += c.scale.size
    return out


def _hessian_is_psd(hess: ca.DM) -> bool:
    """``hess`` (sparse, symmetric) positive semidefinite to :data:`_PSD_TOL` (unchecked,
    taken as True, above :data:`_PSD_DENSE_MAX` coupled variables)."""
    rows, cols = (np.asarray(a, dtype=np.int64) for a in hess.sparsity().get_triplet())
    values = np.asarray(hess.nonzeros(), float)
    keep = values != 0.0
    rows, cols, values = rows[keep], cols[keep], values[keep]
    if values.size == 0:
        return True
    diag = values[rows == cols]
    shift = _PSD_TOL * max(1.0, float(np.max(np.abs(diag), initial=0.0)))
    if np.all(rows == cols):
        return bool(np.all(diag >= -shift))
    used, local = np.unique(np.concatenate([rows, cols]), return_inverse=True)
    if used.size > _PSD_DENSE_MAX:
        return True
    sub = np.zeros((used.size, used.size))
    np.add.at(sub, (local[:rows.size], local[rows.size:]), values)
    try:
        np.linalg.cholesky(sub + shift * np.eye(used.size))
    except np.linalg.LinAlgError:
        return False
    return True


def conic_issues(builder, *, first_only: bool = False) -> list[str]:
    """Reasons ``builder``'s NLP is not a second-order cone program in its scaled ``w``.

    Checks, in the order of :meth:`NLPBuilder.nlp`'s rows: every row not declared by
    :meth:`NLPBuilder.second_order_cone` is affine in ``w``, and each cone's ``t`` and ``v``
    are; then that the objective is quadratic in ``w`` and, at the current parameter values,
    convex. Parameters may enter anywhere. Empty when the NLP is conic.
    """
    asm = builder._assembly()
    x = asm["x"]
    issues: list[str] = []
    blocks = _rows(asm)
    plain = [c.g for _, c in blocks if c.cone is None]
    cone = [ca.vertcat(c.cone[0], c.cone[1]) for _, c in blocks if c.cone is not None]
    quick = all(ca.is_linear(ca.vertcat(*e), x) for e in (plain, cone) if e)
    if not quick:
        for start, c in blocks:
            m = c.scale.size
            where = f"stage {c.stage}, rows {start}..{start + m - 1} of g"
            if c.cone is None and not ca.is_linear(c.g, x):
                issues.append(f"constraint group {c.group!r} ({where}) is not affine in the "
                              "decision variables")
            elif c.cone is not None and not ca.is_linear(ca.vertcat(c.cone[0], c.cone[1]), x):
                issues.append(f"second-order cone of group {c.group!r} ({where}): t or v is "
                              "not affine in the decision variables")
            if issues and first_only:
                return issues
    f = builder._objective
    if not ca.is_quadratic(f, x):
        issues.append("the objective is not quadratic in the decision variables")
    elif x.numel():
        hess = ca.Function("rvd_conic_objective_hessian", [x, asm["p"]],
                           [ca.hessian(f, x)[0]])
        value = hess(np.zeros(x.numel()), builder.parameter_values())
        if not _hessian_is_psd(value):
            issues.append("the objective is not convex (its Hessian is not positive "
                          "semidefinite at the current parameter values)")
    return issues[:1] if first_only else issues


def clarabel_settings(options: Mapping[str, Any]) -> clarabel.DefaultSettings:
    """``clarabel.DefaultSettings`` with ``options`` set (InputError for an unknown name)."""
    settings = clarabel.DefaultSettings()
    for key, value in options.items():
        if not hasattr(settings, key):
            raise InputError(f"Clarabel has no setting {key!r}")
        try:
            setattr(settings, key, value)
        except (TypeError, ValueError) as exc:
            raise InputError(f"Clarabel setting {key!r} = {value!r}: {exc}") from None
    # DefaultSolver.update (re-solves with new numbers) needs both; presolve would only drop
    # rows with infinite bounds, which ConicForm never emits
    settings.presolve_enable = False
    settings.input_sparse_dropzeros = False
    return settings


@dataclass(frozen=True)
class _Layout:
    """Index maps of one bound pattern: where each value of the coefficient Function and of
    the bounds goes in Clarabel's ``A`` (CSC) and ``b``."""

    key: bytes
    a_indptr: np.ndarray
    a_indices: np.ndarray
    a_source: np.ndarray  # index into [J_g nonzeros, J_cone nonzeros, 1.0]
    a_sign: np.ndarray
    cones: list
    m: int
    # row blocks (indices of g rows / variables), in the order of A's rows
    g_eq: np.ndarray
    x_fixed: np.ndarray
    g_lower: np.ndarray
    g_upper: np.ndarray
    x_lower: np.ndarray
    x_upper: np.ndarray


class ConicForm:
    """The conic data of one builder structure (see the module docstring); built once.

    Raises:
        InputError: the NLP is not a second-order cone program (:func:`conic_issues`; the
            message names the first offending row group).
    """

    def __init__(self, builder):
        issues = conic_issues(builder, first_only=True)
        if issues:
            raise InputError("the NLP is not a second-order cone program in its scaled "
                             f"variables: {issues[0]}")
        self.builder = builder
        self._version = builder._version
        asm = builder._assembly()
        x, p = asm["x"], asm["p"]
        self.n = int(x.numel())
        self.n_g = int(asm["g"].numel())
        cone_row = np.zeros(self.n_g, dtype=bool)
        for info in builder.cones():
            cone_row[info.row] = True
        self.cone_row = cone_row
        self.plain_rows = np.nonzero(~cone_row)[0]
        self.cone_dims = [1 + int(info.v.numel()) for info in builder.cones()]
        sym = builder.sym
        g_plain = ca.vertcat(*[c.g for _, c in _rows(asm) if c.cone is None]) \
            if self.plain_rows.size else sym(0, 1)
        cones = [ca.vertcat(t, v) / scale for (t, v, scale) in
                 (c.cone for c in asm["constraints"] if c.cone is not None)]
        cone_expr = ca.vertcat(*cones) if cones else sym(0, 1)
        f = builder._objective
        hess, grad = ca.hessian(f, x)
        hess_upper = ca.triu(hess)
        outputs = [ca.jacobian(g_plain, x), g_plain, ca.jacobian(cone_expr, x), cone_expr,
                   hess_upper, grad, f]
        self.coefficients = ca.Function(
            "rvd_conic_coefficients", [x, p], outputs, ["w", "p"],
            ["jac_g", "g", "jac_cone", "cone", "hess_upper", "grad_f", "f"])
        self._objective = ca.Function("rvd_conic_objective", [x, p], [f])
        jg, jc, hu = (self.coefficients.sparsity_out(i) for i in (0, 2, 4))
        self._jg_rows, self._jg_cols = (np.asarray(a, dtype=np.int64)
                                        for a in jg.get_triplet())
        self._jc_rows, self._jc_cols = (np.asarray(a, dtype=np.int64)
                                        for a in jc.get_triplet())
        self.nnz_g, self.nnz_cone = jg.nnz(), jc.nnz()
        # P: CasADi's column-major (CSC) pattern is Clarabel's
        self.p_indptr = np.asarray(hu.colind(), dtype=np.int64)
        self.p_indices = np.asarray(hu.row(), dtype=np.int64)
        self._layouts: dict[bytes, _Layout] = {}

    # ------------------------------------------------------------------ per solve

    def evaluate(self, p_values=None) -> dict[str, np.ndarray]:
        """Numeric coefficients at the parameter values (default the builder's current)."""
        if self.builder._version != self._version:
            raise InputError("the NLP changed after its conic form was built; build it again")
        p_val = self.builder.parameter_values() if p_values is None else p_values
        out = self.coefficients(np.zeros(self.n), np.asarray(p_val, float))
        nz = [np.asarray(o.nonzeros(), float) for o in out]
        return {"jac_g": nz[0], "g0": _dense(out[1]), "jac_cone": nz[2],
                "cone0": _dense(out[3]), "P": nz[4], "q": _dense(out[5]),
                "f0": float(out[6]) if out[6].numel() else 0.0}

    def layout(self, bounds) -> _Layout:
        """The index maps of ``bounds`` (a :class:`NLPBounds`), made once per bound pattern."""
        lbg = np.asarray(bounds.lbg, float)[self.plain_rows]
        ubg = np.asarray(bounds.ubg, float)[self.plain_rows]
        lbx, ubx = np.asarray(bounds.lbx, float), np.asarray(bounds.ubx, float)
        eq_g = np.isfinite(lbg) & (lbg == ubg)
        eq_x = np.isfinite(lbx) & (lbx == ubx)
        lo_g, up_g = np.isfinite(lbg) & ~eq_g, np.isfinite(ubg) & ~eq_g
        lo_x, up_x = np.isfinite(lbx) & ~eq_x, np.isfinite(ubx) & ~eq_x
        masks = (eq_g, eq_x, lo_g, up_g, lo_x, up_x)
        key = b"".join(np.packbits(mask).tobytes() + b"|" for mask in masks)
        hit = self._layouts.get(key)
        if hit is not None:
            return hit
        g_eq, x_fixed, g_lower, g_upper, x_lower, x_upper = (np.nonzero(m)[0] for m in masks)
        rows, cols, source, sign = [], [], [], []
        offset = 0
        one = self.nnz_g + self.nnz_cone  # index of the constant 1.0

        def g_block(index: np.ndarray, s: float) -> None:
            nonlocal offset
            where = np.full(self.plain_rows.size, -1, dtype=np.int64)
            where[index] = offset + np.arange(index.size)
            hit_nz = np.nonzero(where[self._jg_rows] >= 0)[0]
            rows.append(where[self._jg_rows[hit_nz]])
            cols.append(self._jg_cols[hit_nz])
            source.append(hit_nz)
            sign.append(np.full(hit_nz.size, s))
            offset += index.size

        def x_block(index: np.ndarray, s: float) -> None:
            nonlocal offset
            rows.append(offset + np.arange(index.size))
            cols.append(index)
            source.append(np.full(index.size, one))
            sign.append(np.full(index.size, s))
            offset += index.size

        g_block(g_eq, 1.0)
        x_block(x_fixed, 1.0)
        m_zero = offset
        g_block(g_lower, -1.0)
        g_block(g_upper, 1.0)
        x_block(x_lower, -1.0)
        x_block(x_upper, 1.0)
        m_nonneg = offset - m_zero
        rows.append(offset + self._jc_rows)
        cols.append(self._jc_cols)
        source.append(self.nnz_g + np.arange(self.nnz_cone))
        sign.append(np.full(self.nnz_cone, -1.0))
        m = offset + sum(self.cone_dims)
        rows_a, cols_a = np.concatenate(rows), np.concatenate(cols)
        order = np.lexsort((rows_a, cols_a))  # CSC: by column, then row
        indptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(np.bincount(cols_a, minlength=self.n), out=indptr[1:])
        cones = []
        if m_zero:
            cones.append(clarabel.ZeroConeT(m_zero))
        if m_nonneg:
            cones.append(clarabel.NonnegativeConeT(m_nonneg))
        cones += [clarabel.SecondOrderConeT(d) for d in self.cone_dims]
        lay = _Layout(key, indptr, rows_a[order], np.concatenate(source)[order],
                      np.concatenate(sign)[order], cones, m, g_eq, x_fixed, g_lower, g_upper,
                      x_lower, x_upper)
        self._layouts[key] = lay
        return lay

    def data(self, coef: dict, lay: _Layout, bounds) -> tuple:
        """Clarabel's ``(P data, q, A data, b)`` from :meth:`evaluate` and :meth:`layout`."""
        values = np.concatenate([coef["jac_g"], coef["jac_cone"], [1.0]])
        a_data = lay.a_sign * values[lay.a_source]
        g0 = coef["g0"]
        lbg = np.asarray(bounds.lbg, float)[self.plain_rows]
        ubg = np.asarray(bounds.ubg, float)[self.plain_rows]
        lbx, ubx = np.asarray(bounds.lbx, float), np.asarray(bounds.ubx, float)
        b = np.concatenate([
            lbg[lay.g_eq] - g0[lay.g_eq], lbx[lay.x_fixed],
            g0[lay.g_lower] - lbg[lay.g_lower], ubg[lay.g_upper] - g0[lay.g_upper],
            -lbx[lay.x_lower], ubx[lay.x_upper], coef["cone0"]])
        return coef["P"], coef["q"], a_data, b

    def multipliers(self, z: np.ndarray, lay: _Layout) -> tuple[np.ndarray, np.ndarray]:
        """CasADi-convention ``(lam_x, lam_g)`` from Clarabel's dual ``z``."""
        lam_plain = np.zeros(self.plain_rows.size)
        lam_x = np.zeros(self.n)
        start = 0
        for index, target, s in ((lay.g_eq, lam_plain, 1.0), (lay.x_fixed, lam_x, 1.0),
                                 (lay.g_lower, lam_plain, -1.0),
                                 (lay.g_upper, lam_plain, 1.0),
                                 (lay.x_lower, lam_x, -1.0), (lay.x_upper, lam_x, 1.0)):
            np.add.at(target, index, s * z[start:start + index.size])
            start += index.size
        lam_g = np.zeros(self.n_g)
        lam_g[self.plain_rows] = lam_plain
        return lam_x, lam_g

    def objective(self, w: np.ndarray, p_values: np.ndarray) -> float:
        """The builder's objective at the scaled point ``w``."""
        return float(self._objective(w, p_values))


def _dense(value) -> np.ndarray:
    return np.asarray(ca.densify(value), float).ravel()


class ConicSolver:
    """Clarabel on one :class:`ConicForm`; :meth:`solve` many times with new parameter values
    and bounds (one ``DefaultSolver`` whose data are updated while the bound pattern holds)."""

    def __init__(self, form: ConicForm, settings: Mapping[str, Any] | None = None):
        self.form = form
        self.options = dict(settings or {})
        clarabel_settings(self.options)  # unknown settings fail now, not at the first solve
        self._solver = None
        self._solver_key: bytes | None = None
        self.rebuilds = 0  # DefaultSolver constructions (1 + bound-pattern changes)

    def solve(self) -> NLPSolution:
        """Solve at the builder's current bounds and parameter values (never raises on a
        failed solve: ``success`` False and Clarabel's status in ``return_status``)."""
        t0 = time.perf_counter()
        form, b = self.form, self.form.builder
        p_val = b.parameter_values()
        bounds = b.bounds()
        coef = form.evaluate(p_val)
        lay = form.layout(bounds)
        p_data, q, a_data, rhs = form.data(coef, lay, bounds)
        t1 = time.perf_counter()
        # DefaultSolver.update (in Clarabel 0.11; an older Clarabel without it rebuilds):
        # new values in the same patterns, the KKT structure is reused
        updated = (self._solver is not None and self._solver_key == lay.key
                   and hasattr(self._solver, "update")
                   and self._solver.is_data_update_allowed())
        if updated:
            update: dict[str, Any] = {"q": q, "A": a_data, "b": rhs}
            if p_data.size:
                update["P"] = p_data
            self._solver.update(**update)

        def construct():
            P = scipy.sparse.csc_matrix((p_data, form.p_indices, form.p_indptr),
                                        shape=(form.n, form.n))
            A = scipy.sparse.csc_matrix((a_data, lay.a_indices, lay.a_indptr),
                                        shape=(lay.m, form.n))
            self._solver = clarabel.DefaultSolver(P, q, A, rhs, lay.cones,
                                                  clarabel_settings(self.options))
            self._solver_key = lay.key
            self.rebuilds += 1

        if not updated:
            construct()
        t2 = time.perf_counter()
        res = self._solver.solve()
        iters = int(res.iterations)
        if updated and str(res.status) != "Solved":
            # an updated solver keeps the first data's equilibration, which can leave a
            # re-solve with quite different numbers "AlmostSolved": construct it afresh
            construct()
            res = self._solver.solve()
            iters += int(res.iterations)
            updated = False
        t3 = time.perf_counter()
        status = str(res.status)  # "Solved", "PrimalInfeasible", "AlmostSolved", ...
        w = np.asarray(res.x, float)
        z = np.asarray(res.z, float)
        success = status == "Solved" and bool(np.all(np.isfinite(w)))
        lam_x, lam_g = form.multipliers(z, lay)
        f = form.objective(w, p_val) if np.all(np.isfinite(w)) else math.nan
        stats = {
            "success": success,
            "return_status": status,
            "iter_count": iters,
            "solve_time": float(res.solve_time),  # Clarabel's own
            "t_wall_assemble": t1 - t0,
            "t_wall_setup": t2 - t1,
            "t_wall_solve": t3 - t2,
            "t_wall_total": t3 - t0,
            "infeasible": "infeasible" in status.lower(),
            "data_updated": updated,  # False: a new DefaultSolver was constructed
        }
        return NLPSolution(w=w, f=f, success=success, return_status=status, stats=stats,
                           lam_x=lam_x, lam_g=lam_g, p=np.asarray(p_val, float).copy())
