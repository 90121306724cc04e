r"""A scaled, stage-ordered NLP builder with per-row constraint metadata.

:class:`NLPBuilder` collects decision variables, constraints and objective terms of a direct
transcription and assembles the CasADi NLP

.. math::

    \min_{w}\; f(w) \quad \text{s.t.}\quad
    \underline{w} \le w \le \overline{w},\qquad
    \underline{g} \le g(w) \le \overline{g}

in which every decision variable is the *scaled* value :math:`w = z / s` of a physical quantity
:math:`z` (so a variable declared with ``scale=s`` is handed back as the expression
:math:`z = s\,w`), and every constraint row is the physical expression divided by its own scale,
:math:`g_i = c_i(z) / \sigma_i`. With ``s`` and :math:`\sigma` chosen as the problem's natural
units (range, range times orbital rate ...) the solver sees O(1) numbers.

**Stage order.** Every variable and constraint carries a stage index; :meth:`NLPBuilder.nlp`
emits them sorted by stage (stable within a stage). Structure-exploiting solvers need this:
fatrop, through ``casadi.nlpsol(..., "fatrop", ..., {"structure_detection": "auto"})``, reads the
optimal-control structure from the sparsity of :math:`\partial g / \partial w` and requires

.. math::

    w = [\,x_0, u_0,\; x_1, u_1,\; \ldots,\; x_N, u_N\,], \qquad
    g = [\,x_1 - F_0(x_0, u_0),\; c_0(x_0, u_0),\;
          x_2 - F_1(x_1, u_1),\; c_1(x_1, u_1),\; \ldots,\; c_N(x_N, u_N)\,]

where the "gap-closing" rows :math:`x_{k+1} - F_k` come first in their stage, in the order of
the components of :math:`x_{k+1}`, with a coefficient of exactly ``1.0`` on :math:`x_{k+1}`, and
:math:`x_{k+1}` are the first variables of stage ``k+1``. :meth:`NLPBuilder.continuity` adds
such rows (in the scaled variable, so the coefficient is exactly one) and the builder places
their target variables first in the target stage. Everything else a stage owns (controls,
collocation states, slacks) is fatrop's :math:`u_k`, and every other row is fatrop's
:math:`c_k`; a row that touches two stages is legal for IPOPT but breaks fatrop, which
:meth:`NLPBuilder.stage_structure_issues` reports.

**Second-order cones.** :meth:`NLPBuilder.second_order_cone` declares
:math:`\|v\|_2 \le t` (``t``, ``v`` affine in ``w``). NLP solvers see one smooth row in its
place (the ``nlp_form`` the caller gives, e.g. :math:`t^2 - v\cdot v \ge 0`); the builder keeps
``(t, v)`` with that row, so that a conic back-end (:mod:`rvd.transcription.conic`, the
``Clarabel`` solver object) replaces the row by the exact cone. :meth:`NLPBuilder.conic_issues`
says why an NLP is not a second-order cone program (empty when it is).

**Diagnosis.** Each constraint row keeps its group name (``"dynamics"``, ``"approach-cone"``),
stage, time and scale, so that after a solve :meth:`NLPBuilder.violations` and
:meth:`NLPBuilder.worst_by_group` answer "which group, at what time, by how much" in physical
units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from rvd.errors import InputError, SolveError

__all__ = [
    "ConeInfo",
    "NLPBounds",
    "NLPBuilder",
    "NLPSolution",
    "NLPSolveError",
    "RowInfo",
    "Violation",
]


class NLPBounds(NamedTuple):
    """Numeric solver inputs, scaled; ``solver(**bounds._asdict())`` calls an nlpsol."""

    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    x0: np.ndarray


class Violation(NamedTuple):
    """One constraint row's violation, in the physical units of the row.

    ``violation = max(lb - c, c - ub, 0)`` with ``c`` the unscaled row value; ``time`` is the
    physical time [s] of the row (``nan`` when the constraint was given none); ``row`` is the
    index of the row inside the expression passed to :meth:`NLPBuilder.constraint`.
    """

    group: str
    stage: int
    time: float
    row: int
    violation: float


class RowInfo(NamedTuple):
    """Metadata of one row of ``g``, in the order of :meth:`NLPBuilder.nlp`.

    ``time`` is what was given to :meth:`NLPBuilder.constraint` (float, expression or
    ``None``); ``scale`` the row's physical scale; ``continuity`` marks gap-closing rows.
    """

    group: str
    stage: int
    time: Any
    row: int
    scale: float
    continuity: bool


class ConeInfo(NamedTuple):
    r"""One second-order cone :math:`\|v\|_2 \le t` of :meth:`NLPBuilder.second_order_cone`.

    ``row`` is the index, in :meth:`NLPBuilder.nlp`'s ``g``, of the smooth row NLP solvers see
    in its place; ``t`` (scalar) and ``v`` (column) are the physical expressions given;
    ``scale`` is their physical size (a conic back-end divides both by it).
    """

    row: int
    group: str
    stage: int
    time: Any
    t: Any
    v: Any
    scale: float


@dataclass(frozen=True)
class NLPSolution:
    """What a solve returns: scaled optimum ``w``, multipliers and solver facts."""

    w: np.ndarray
    f: float
    success: bool
    return_status: str
    stats: dict
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    p: np.ndarray | None = None


class NLPSolveError(SolveError):
    """The solver did not succeed; ``solution`` holds its last iterate for diagnosis."""

    def __init__(self, message: str, solution: NLPSolution):
        super().__init__(message)
        self.solution = solution


@dataclass
class _Variable:
    name: str
    stage: int
    order: int
    w: Any  # scaled decision symbol (n x 1)
    z: Any  # physical expression s * w
    scale: np.ndarray
    lb: np.ndarray  # physical
    ub: np.ndarray
    init: np.ndarray
    continuity_rank: int | None = None  # set when a continuity row targets this variable


@dataclass
class _Constraint:
    g: Any  # scaled rows (m x 1)
    lb: np.ndarray  # scaled
    ub: np.ndarray
    scale: np.ndarray  # per row, physical = scale * scaled
    group: str
    stage: int
    time: Any  # scalar float, expression, or None
    order: int
    continuity: bool
    target: str | None = None  # continuity rows: the variable of stage + 1 they close into
    cone: tuple | None = None  # second-order cone rows: (t, v, scale) of ||v|| <= t


@dataclass
class _Parameter:
    name: str
    sym: Any
    value: np.ndarray
    derive: Any = None


_VALUE_CACHE_SIZE = 1024


def _as_numpy(value):
    """DM -> float (1x1), 1-D array (column) or 2-D array."""
    out = np.asarray(ca.DM(value).full())
    if out.shape == (1, 1):
        return float(out[0, 0])
    return out.ravel() if out.shape[1] == 1 else out


def _column(values, n: int, label: str) -> np.ndarray:
    """Broadcast a scalar or length-``n`` array-like to a float vector of length ``n``."""
    arr = np.asarray(values, dtype=float).ravel()
    if arr.size == 1:
        return np.full(n, float(arr[0]))
    if arr.size != n:
        raise InputError(f"{label}: expected a scalar or {n} values, got {arr.size}")
    return arr.copy()


class NLPBuilder:
    r"""Collect scaled variables, stage-tagged constraints and objective terms into an NLP.

    Args:
        sym: ``ca.SX`` (default: one expression graph, fastest for small OCPs) or ``ca.MX``
            (calls of ``casadi.Function`` objects stay as call nodes).

    Example::

        b = NLPBuilder()
        r = b.variable("r", 3, scale=1e3, stage=0)          # physical [m], solver sees r/1e3
        b.constraint(r[0] - 10.0, ub=0.0, group="keep-out", stage=0, time=0.0, scale=1e3)
        b.minimize(ca.sumsqr(r) / 1e6)
        sol = b.solve("ipopt", {"ipopt.print_level": 0, "print_time": False})
        b.value(r, sol.w)                                   # physical numbers
    """

    def __init__(self, sym=ca.SX):
        if sym not in (ca.SX, ca.MX):
            raise InputError(f"sym must be casadi.SX or casadi.MX, got {sym!r}")
        self.sym = sym
        self._variables: list[_Variable] = []
        self._by_name: dict[str, _Variable] = {}
        self._constraints: list[_Constraint] = []
        self._objective = sym(0)
        self._parameters: dict[str, _Parameter] = {}
        self._p_version = 0  # bumped when a plain parameter value changes
        self._derived_at = -1
        self._n_continuity = 0
        self._version = 0  # bumped on every structural change; invalidates caches
        self._assembled: tuple[int, dict] | None = None
        self._value_cache: dict[int, tuple[Any, ca.Function, int]] = {}
        self._shared: tuple[int, dict] = (-1, {})
        self._p_cache: tuple[Any, Any, Any] = (None, None, None)

    # ------------------------------------------------------------------ declaration

    def variable(
        self,
        name: str,
        n: int = 1,
        *,
        lb=-math.inf,
        ub=math.inf,
        init=0.0,
        scale=1.0,
        stage: int,
    ):
        r"""Declare ``n`` decision variables; return their *physical* expression :math:`s\,w`.

        Args:
            name: unique, human-readable name (``"x[3]"``); used in messages and symbols.
            n: size of the column.
            lb, ub, init: bounds and initial guess in physical units (scalars or ``n`` values).
            scale: physical size of one unit of ``w`` (scalar or ``n`` positive values).
            stage: stage index used to order the NLP (see module docstring).
        """
        if name in self._by_name:
            raise InputError(f"variable name {name!r} is already declared")
        if int(n) != n or n < 1:
            raise InputError(f"variable {name!r}: n must be a positive integer, got {n!r}")
        n = int(n)
        scale_v = _column(scale, n, f"variable {name!r} scale")
        if not np.all(np.isfinite(scale_v) & (scale_v > 0.0)):
            raise InputError(f"variable {name!r}: scale must be finite and positive")
        lb_v = _column(lb, n, f"variable {name!r} lb")
        ub_v = _column(ub, n, f"variable {name!r} ub")
        init_v = _column(init, n, f"variable {name!r} init")
        if np.any(lb_v > ub_v):
            raise InputError(f"variable {name!r}: lb > ub for components {np.nonzero(lb_v > ub_v)}")
        w = self.sym.sym(name, n)
        z = ca.DM(scale_v) * w
        var = _Variable(name, int(stage), len(self._variables), w, z, scale_v, lb_v, ub_v, init_v)
        self._variables.append(var)
        self._by_name[name] = var
        self._version += 1
        return z

    def parameter(self, name: str, n: int = 1, *, value=0.0, derive=None):
        r"""Declare an NLP parameter (physical units, not scaled); return its symbol.

        Parameters are what changes between solves of one built structure (boundary states,
        horizon length, thrust limit, reference-orbit data, corridor geometry): the solver is
        built once and called with new values (:meth:`set_parameter`).

        Args:
            name: unique, human-readable name (``"duration_s"``, ``"constraint[0].apex_m"``).
            n: number of components.
            value: initial value (scalar or ``n`` values).
            derive: optional ``derive(value_of) -> array`` computing this parameter from the
                others at every :meth:`parameter_values` call (``value_of(expr)`` evaluates an
                expression of the plain parameters), e.g. the exact-ZOH transition matrices of
                the horizon length and the mean motion. A derived parameter is not set by hand.
        """
        if name in self._parameters:
            raise InputError(f"parameter name {name!r} is already declared")
        if int(n) != n or n < 1:
            raise InputError(f"parameter {name!r}: n must be a positive integer, got {n!r}")
        sym = self.sym.sym(name, int(n))
        self._parameters[name] = _Parameter(name, sym, _column(value, int(n), f"parameter "
                                                                                f"{name!r}"),
                                            derive)
        self._version += 1
        return sym

    def set_parameter(self, name: str, value) -> None:
        """Set the value of parameter ``name`` (physical units)."""
        prm = self._parameters.get(name)
        if prm is None:
            raise InputError(f"no parameter named {name!r}")
        if prm.derive is not None:
            raise InputError(f"parameter {name!r} is derived from others; set those instead")
        value = _column(value, prm.value.size, f"parameter {name!r}")
        if not np.all(np.isfinite(value)):
            raise InputError(f"parameter {name!r} must be finite, got {value}")
        prm.value = value
        self._p_version += 1

    def has_parameter(self, name: str) -> bool:
        return name in self._parameters

    def parameter_value(self, name: str) -> np.ndarray:
        """Current value of parameter ``name`` (derived ones computed now)."""
        values = self._parameter_dict()
        if name not in values:
            raise InputError(f"no parameter named {name!r}")
        return values[name].copy()

    def parameter_values(self) -> np.ndarray:
        """All parameter values in the order of :meth:`nlp`'s ``p`` (derived ones computed)."""
        key = (self._p_version, self._version)
        if self._p_cache[0] == key:
            return self._p_cache[1]
        values = self._parameter_dict()
        out = (np.concatenate([values[name] for name in self._parameters]) if values
               else np.zeros(0))
        out.setflags(write=False)  # cached until a value or the structure changes
        self._p_cache = (key, out, None)
        return out

    def _parameter_dm(self) -> ca.DM:
        """:meth:`parameter_values` as a ``casadi.DM`` (cached with it)."""
        values = self.parameter_values()
        if self._p_cache[2] is None:
            self._p_cache = (self._p_cache[0], values, ca.DM(values))
        return self._p_cache[2]

    @property
    def n_p(self) -> int:
        """Number of scalar parameters."""
        return sum(prm.value.size for prm in self._parameters.values())

    def set_bounds(self, name: str, *, lb=None, ub=None) -> None:
        """Replace the physical bounds of variable ``name`` (``None`` keeps the current one)."""
        var = self._var(name)
        n = var.scale.size
        if lb is not None:
            var.lb = _column(lb, n, f"variable {name!r} lb")
        if ub is not None:
            var.ub = _column(ub, n, f"variable {name!r} ub")
        if np.any(var.lb > var.ub):
            raise InputError(f"variable {name!r}: lb > ub after set_bounds")

    def set_init(self, name: str, init) -> None:
        """Replace the physical initial guess of variable ``name``."""
        var = self._var(name)
        var.init = _column(init, var.scale.size, f"variable {name!r} init")

    def constraint(
        self,
        expr,
        *,
        lb=0.0,
        ub=0.0,
        group: str,
        stage: int,
        time=None,
        scale=1.0,
    ) -> None:
        r"""Add rows :math:`lb \le c(z) \le ub`; the solver sees :math:`c / \sigma`.

        Args:
            expr: physical expression :math:`c` (column; a matrix is taken column-major).
            lb, ub: physical bounds (scalars or one value per row; ``±inf`` for one-sided).
            group: human name reported by :meth:`violations` (``"dynamics"``,
                ``"approach-cone"``, ...).
            stage: stage index of the rows.
            time: physical time [s] of the rows (float or scalar expression), or ``None``.
            scale: :math:`\sigma`, the physical size of an O(1) residual (scalar or per row).
        """
        if isinstance(expr, (int, float)):
            g = self.sym(expr)
        elif isinstance(expr, (ca.SX, ca.MX)) and expr.size2() == 1:
            g = expr  # already a column (ca.vec is a ~10 us call per row group)
        else:
            g = ca.vec(expr)
        m = g.numel()
        if m == 0:
            return
        scale_v = self._row_scale(scale, m, group)
        lb_v = _column(lb, m, f"constraint group {group!r} lb")
        ub_v = _column(ub, m, f"constraint group {group!r} ub")
        if np.any(lb_v > ub_v):
            raise InputError(f"constraint group {group!r}: lb > ub")
        self._constraints.append(
            _Constraint(
                g=g / ca.DM(scale_v),  # a new expression: the caller's is not kept
                lb=lb_v / scale_v,
                ub=ub_v / scale_v,
                scale=scale_v,
                group=str(group),
                stage=int(stage),
                time=time,
                order=len(self._constraints),
                continuity=False,
            )
        )
        self._version += 1

    def second_order_cone(
        self,
        t,
        v,
        *,
        nlp_form,
        group: str,
        stage: int,
        time=None,
        scale=1.0,
        cone_scale=None,
    ) -> None:
        r"""Declare the second-order cone :math:`\|v\|_2 \le t`.

        ``t`` (a scalar) and ``v`` (a column) are physical expressions, affine in the decision
        variables for a conic solver (any function of the NLP parameters). NLP solvers (IPOPT,
        fatrop) see one ordinary row :math:`\text{nlp\_form} / \sigma \ge 0` in its place,
        exactly as :meth:`constraint` would add it (same group, stage, time, scale, position),
        so :meth:`nlp`, :meth:`rows` and :meth:`violations` do not know the difference. The
        builder keeps ``(t, v)`` with that row (:meth:`cones`); a conic back-end
        (:class:`~rvd.transcription.solvers.Clarabel`) replaces the row by the exact cone.

        Args:
            t, v: physical expressions of the cone :math:`\|v\|_2 \le t`.
            nlp_form: the scalar physical expression, :math:`\ge 0` where the cone holds, that
                NLP solvers get (e.g. :math:`t^2 - v\cdot v` with a bound :math:`t \ge 0`
                elsewhere, or :math:`t - \|v\|_\epsilon`); the caller chooses the form that
                suits its NLP solver.
            group, stage, time: as for :meth:`constraint`.
            scale: :math:`\sigma`, physical size of ``nlp_form`` (as for :meth:`constraint`).
            cone_scale: physical size of ``t`` and ``v`` (the conic solver sees
                :math:`\|v / s\| \le t / s`); default ``scale`` (right when ``nlp_form`` has
                the units of ``t``; for :math:`t^2 - v\cdot v` pass the size of ``t``).
        """
        t, v = self._expression(t), self._expression(v)
        if t.numel() != 1:
            raise InputError(f"second-order cone of group {group!r}: t must be a scalar, got "
                             f"{t.shape}")
        v = v if v.size2() == 1 else ca.vec(v)
        if v.numel() == 0:
            raise InputError(f"second-order cone of group {group!r}: v is empty")
        nlp_form = self._expression(nlp_form)
        if nlp_form.numel() != 1:
            raise InputError(f"second-order cone of group {group!r}: nlp_form must be one "
                             f"scalar row, got {nlp_form.shape}")
        cone_scale = float(_column(scale, 1, f"cone group {group!r} scale")[0]) \
            if cone_scale is None else float(cone_scale)
        if not (math.isfinite(cone_scale) and cone_scale > 0.0):
            raise InputError(f"second-order cone of group {group!r}: cone_scale must be finite "
                             f"and positive, got {cone_scale!r}")
        self.constraint(nlp_form, lb=0.0, ub=math.inf, group=group, stage=stage, time=time,
                        scale=scale)
        self._constraints[-1].cone = (t, v, cone_scale)
        self._version += 1

    def continuity(self, target: str, value, *, stage: int, time=None, group="dynamics") -> None:
        r"""Add the gap-closing rows :math:`w_{\text{target}} - \text{value} / s = 0`.

        ``target`` is a variable of stage ``stage + 1``; ``value`` the physical expression of
        stage-``stage`` quantities it must equal (the end state of interval ``stage``). Written
        in the scaled variable, the coefficient on ``w_target`` is exactly ``1.0`` (what fatrop's
        structure detection requires); the rows' scale is the target's scale, so violations are
        physical. The builder places continuity targets first in their stage, in the order their
        continuity rows were added.
        """
        var = self._var(target)
        if var.stage != int(stage) + 1:
            raise InputError(
                f"continuity target {target!r} is in stage {var.stage}; a continuity row of "
                f"stage {stage} must target a variable of stage {int(stage) + 1}"
            )
        if var.continuity_rank is not None:
            raise InputError(f"variable {target!r} is already the target of a continuity row")
        if not (isinstance(value, (ca.SX, ca.MX)) and value.size2() == 1):
            value = ca.vec(value)
        if value.numel() != var.scale.size:
            raise InputError(
                f"continuity into {target!r}: value has {value.numel()} rows, "
                f"expected {var.scale.size}"
            )
        var.continuity_rank = self._n_continuity
        self._n_continuity += 1
        m = var.scale.size
        self._constraints.append(
            _Constraint(
                g=var.w - value / ca.DM(var.scale),
                lb=np.zeros(m),
                ub=np.zeros(m),
                scale=var.scale.copy(),
                group=str(group),
                stage=int(stage),
                time=time,
                order=len(self._constraints),
                continuity=True,
                target=var.name,
            )
        )
        self._version += 1

    def minimize(self, expr, *, scale: float = 1.0) -> None:
        """Add ``expr / scale`` to the objective (``scale`` makes the solver's f O(1))."""
        if not (math.isfinite(scale) and scale > 0.0):
            raise InputError(f"objective scale must be finite and positive, got {scale!r}")
        if isinstance(expr, (int, float)):
            expr = self.sym(expr)
        if expr.numel() != 1:
            raise InputError(f"objective term must be a scalar expression, got {expr.shape}")
        self._objective = self._objective + expr / scale
        self._version += 1

    # ------------------------------------------------------------------ assembly

    def nlp(self) -> dict:
        """``dict(x=w, p=parameters, f=objective, g=rows)`` for ``casadi.nlpsol``, in stage
        order."""
        asm = self._assembly()
        return {"x": asm["x"], "p": asm["p"], "f": self._objective, "g": asm["g"]}

    def bounds(self) -> NLPBounds:
        """Scaled ``lbx, ubx, lbg, ubg, x0`` in the order of :meth:`nlp`."""
        asm = self._assembly()
        vs, cs = asm["variables"], asm["constraints"]
        cat = np.concatenate
        return NLPBounds(
            lbx=cat([v.lb / v.scale for v in vs]) if vs else np.zeros(0),
            ubx=cat([v.ub / v.scale for v in vs]) if vs else np.zeros(0),
            lbg=cat([c.lb for c in cs]) if cs else np.zeros(0),
            ubg=cat([c.ub for c in cs]) if cs else np.zeros(0),
            x0=cat([v.init / v.scale for v in vs]) if vs else np.zeros(0),
        )

    def equality(self) -> list[bool]:
        """Per row of :meth:`nlp`'s ``g``: is it an equality (``lbg == ubg``)? (fatrop option)."""
        b = self.bounds()
        return [bool(v) for v in (b.lbg == b.ubg)]

    @property
    def n_w(self) -> int:
        """Number of scalar decision variables."""
        return sum(v.scale.size for v in self._variables)

    @property
    def n_g(self) -> int:
        """Number of scalar constraint rows."""
        return sum(c.scale.size for c in self._constraints)

    def rows(self) -> list[RowInfo]:
        """Metadata of every row of :meth:`nlp`'s ``g``, in order (e.g. to label multipliers)."""
        out: list[RowInfo] = []
        for c in self._assembly()["constraints"]:
            for i in range(c.scale.size):
                out.append(RowInfo(c.group, c.stage, c.time, i, float(c.scale[i]), c.continuity))
        return out

    def cones(self) -> list[ConeInfo]:
        """The second-order cones of :meth:`second_order_cone`, in the order of their rows."""
        out: list[ConeInfo] = []
        row = 0
        for c in self._assembly()["constraints"]:
            if c.cone is not None:
                t, v, scale = c.cone
                out.append(ConeInfo(row, c.group, c.stage, c.time, t, v, scale))
            row += c.scale.size
        return out

    def conic_issues(self, *, first_only: bool = False) -> list[str]:
        """Why this NLP is not a second-order cone program in ``w`` (empty if it is): see
        :func:`rvd.transcription.conic.conic_issues`."""
        from rvd.transcription.conic import conic_issues

        return conic_issues(self, first_only=first_only)

    def conic_form(self):
        """The NLP as a conic program (:class:`rvd.transcription.conic.ConicForm`), built once;
        InputError naming the first offending row group if it is not one."""
        from rvd.transcription.conic import ConicForm

        return ConicForm(self)

    def unscale(self, w) -> np.ndarray:
        """Physical values :math:`z = s\\,w` of all variables, in the order of :meth:`nlp`."""
        asm = self._assembly()
        return np.asarray(w, dtype=float).ravel() * asm["scale_x"]

    def variable_values(self, w) -> dict[str, np.ndarray]:
        """Physical value of each named variable at the scaled point ``w``."""
        z = self.unscale(w)
        asm = self._assembly()
        return {v.name: z[sl] for v, sl in zip(asm["variables"], asm["slices"], strict=True)}

    def value(self, expr, w, p=None):
        """Evaluate physical expression(s) of the builder's variables at the scaled point ``w``.

        Returns a float for a scalar, a 1-D array for a column, else a 2-D array; a list or
        tuple of expressions gives a list of those (one Function call for all of them).
        Parameters take their current values unless ``p`` (all of them, in order) is given.

        The evaluating Function is built once per expression object and cached (the cache
        keeps the expression alive, so its identity stays unique; at most
        ``_VALUE_CACHE_SIZE`` entries, oldest dropped first).
        """
        if isinstance(expr, (int, float)):
            return float(expr)
        many = isinstance(expr, (list, tuple))
        exprs = list(expr) if many else [expr]
        asm = self._assembly()
        key = id(expr)
        hit = self._value_cache.get(key)
        if hit is None or hit[2] != self._version:
            outputs = [self.sym(e) if isinstance(e, (int, float)) else e for e in exprs]
            fn = ca.Function("rvd_nlp_value", [asm["x"], asm["p"]], outputs)
            hit = (expr, fn, self._version)
            self._value_cache.pop(key, None)
            self._value_cache[key] = hit
            while len(self._value_cache) > _VALUE_CACHE_SIZE:
                self._value_cache.pop(next(iter(self._value_cache)))
        p_dm = self._parameter_dm() if p is None else ca.DM(np.asarray(p, float).ravel())
        results = hit[1].call([ca.DM(np.asarray(w, dtype=float).ravel()), p_dm])
        values = [_as_numpy(r) for r in results]
        return values if many else values[0]

    # ------------------------------------------------------------------ diagnosis

    def violations(self, w, *, tol: float = 0.0) -> list[Violation]:
        """Rows violated by more than ``tol`` (physical units), worst first."""
        asm = self._assembly()
        g_val, t_val = asm["eval_gt"](np.asarray(w, dtype=float).ravel(),
                                      self._parameter_dm())
        g_val = np.asarray(g_val).ravel()
        t_val = np.asarray(t_val).ravel()
        b = self.bounds()
        viol = np.maximum(np.maximum(b.lbg - g_val, g_val - b.ubg), 0.0) * asm["scale_g"]
        out = [
            Violation(
                group=asm["row_group"][i],
                stage=int(asm["row_stage"][i]),
                time=float(t_val[i]),
                row=int(asm["row_index"][i]),
                violation=float(viol[i]),
            )
            for i in np.nonzero(viol > tol)[0]
        ]
        out.sort(key=lambda v: -v.violation)
        return out

    def worst_by_group(self, w) -> dict[str, Violation]:
        """For every constraint group, its worst row at ``w`` (violation 0 when satisfied)."""
        asm = self._assembly()
        worst: dict[str, Violation] = {}
        for v in self.violations(w, tol=-1.0):  # every row, worst first
            if v.group not in worst:
                worst[v.group] = v
        for group in asm["groups"]:
            worst.setdefault(group, Violation(group, -1, math.nan, -1, 0.0))
        return worst

    def format_worst(self, w) -> str:
        """A table of :meth:`worst_by_group`, one line per group, worst group first."""
        rows = sorted(self.worst_by_group(w).values(), key=lambda v: -v.violation)
        lines = [f"{'group':<24} {'stage':>6} {'time [s]':>12} {'row':>4} {'violation':>11}"]
        lines += [
            f"{v.group:<24} {v.stage:>6d} {v.time:>12.6g} {v.row:>4d} {v.violation:>11.3e}"
            for v in rows
        ]
        return "\n".join(lines)

    def stage_structure_issues(self) -> list[str]:
        """Reasons the NLP does not have the stage-wise structure fatrop detects (empty if fine).

        Checks, from sparsity only: every non-continuity row depends on variables of its own
        stage only; continuity row ``i`` of stage ``k`` on stage ``k`` and, in stage ``k+1``,
        on component ``i`` of its target only (fatrop's :math:`x_{k+1} - F(x_k, u_k)`); the
        objective Hessian has no entry coupling two stages.
        """
        asm = self._assembly()
        x, g = asm["x"], asm["g"]
        col_stage = asm["col_stage"]
        first_col = {
            v.name: sl.start for v, sl in zip(asm["variables"], asm["slices"], strict=True)
        }
        target_col = np.full(g.numel(), -1)
        start = 0
        for c in asm["constraints"]:
            m = c.scale.size
            if c.target is not None:
                target_col[start : start + m] = first_col[c.target] + np.arange(m)
            start += m
        issues: list[str] = []
        jac = ca.jacobian(g, x).sparsity()
        rows, cols = jac.get_triplet()
        foreign: dict[int, set[int]] = {}
        for r, c in zip(rows, cols, strict=True):
            own = int(asm["row_stage"][r])
            if int(col_stage[c]) != own and c != target_col[r]:
                foreign.setdefault(r, set()).add(int(col_stage[c]))
        for r, stages in sorted(foreign.items()):
            kind = "continuity row" if asm["row_continuity"][r] else "row"
            issues.append(
                f"{kind} {r} (group {asm['row_group'][r]!r}, stage {asm['row_stage'][r]}, row "
                f"{asm['row_index'][r]}) depends on stages {sorted(stages)}"
            )
        hess = ca.hessian(self._objective, x)[0].sparsity()
        for r, c in zip(*hess.get_triplet(), strict=True):
            if col_stage[r] != col_stage[c]:
                issues.append(
                    f"objective couples stage {int(col_stage[r])} and {int(col_stage[c])}"
                )
                break
        return issues

    # ------------------------------------------------------------------ solving

    def shared_functions(self, key) -> dict:
        """A dict, one per ``key`` and builder structure, in which solver constructions of
        this NLP keep the derivative Functions they can share (see
        :meth:`rvd.transcription.solvers.Ipopt.construct`); emptied when the structure
        changes."""
        if self._shared[0] != self._version:
            self._shared = (self._version, {})
        return self._shared[1].setdefault(key, {})

    def solver(self, spec=None):
        """Build a solver of this NLP once (:class:`rvd.transcription.solvers.BuiltSolver`);
        ``spec`` is a solver object (``Ipopt()``, ``Fatrop()``, ``Highs()``, ``Clarabel()``)
        or its name."""
        from rvd.transcription.solvers import BuiltSolver, solver_spec

        return BuiltSolver(self, solver_spec(spec))

    def solve(self, plugin="ipopt", opts: dict | None = None, *, x0=None,
              require_success: bool = True) -> NLPSolution:
        """Build a solver (``plugin``: a name or solver object; ``opts``: extra CasADi
        options) and solve from :meth:`bounds` (or the scaled guess ``x0``).

        Raises:
            NLPSolveError: the solver reports failure and ``require_success``; the message
                carries :meth:`format_worst` of the last iterate.
        """
        from rvd.transcription.solvers import solver_spec

        spec = solver_spec(plugin)
        if opts is not None:  # exactly these CasADi options (and what the structure needs)
            spec = replace(spec.with_casadi_options(opts), defaults=False)
        sol = self.solver(spec).solve(x0=x0)
        if require_success and not sol.success:
            raise NLPSolveError(
                f"{spec.name} did not converge ({sol.return_status}); worst constraint rows:\n"
                + self.format_worst(sol.w),
                sol,
            )
        return sol

    # ------------------------------------------------------------------ internals

    def _parameter_dict(self) -> dict[str, np.ndarray]:
        values = {n: prm.value for n, prm in self._parameters.items() if prm.derive is None}
        derived = [prm for prm in self._parameters.values() if prm.derive is not None]
        if derived and self._derived_at == (self._p_version, self._version):
            values.update({prm.name: prm.value for prm in derived})
        elif derived:
            plain = [prm for prm in self._parameters.values() if prm.derive is None]
            syms = ca.vertcat(*[prm.sym for prm in plain]) if plain else self.sym(0, 1)
            vals = ca.DM(np.concatenate([prm.value for prm in plain]) if plain else np.zeros(0))

            def value_of(expr):
                if isinstance(expr, (int, float)):
                    return np.array([float(expr)])
                out = ca.Function("rvd_parameter_value", [syms], [expr])(vals)
                return np.asarray(out, float).ravel(order="F")

            for prm in derived:
                prm.value = _column(prm.derive(value_of), prm.value.size,
                                    f"derived parameter {prm.name!r}")
                values[prm.name] = prm.value
            self._derived_at = (self._p_version, self._version)
        return values

    def _expression(self, value):
        """A CasADi expression of the builder's kind from an expression or numbers."""
        if isinstance(value, (ca.SX, ca.MX)):
            return value
        return self.sym(ca.DM(value))

    def _var(self, name: str) -> _Variable:
        try:
            return self._by_name[name]
        except KeyError:
            raise InputError(f"no variable named {name!r}") from None

    def _row_scale(self, scale, m: int, group: str) -> np.ndarray:
        scale_v = _column(scale, m, f"constraint group {group!r} scale")
        if not np.all(np.isfinite(scale_v) & (scale_v > 0.0)):
            raise InputError(f"constraint group {group!r}: scale must be finite and positive")
        return scale_v

    def _assembly(self) -> dict:
        if self._assembled is not None and self._assembled[0] == self._version:
            return self._assembled[1]

        def var_key(v: _Variable):
            # continuity targets first in their stage, in the order of their continuity rows
            if v.continuity_rank is not None:
                return (v.stage, 0, v.continuity_rank)
            return (v.stage, 1, v.order)

        def con_key(c: _Constraint):
            return (c.stage, 0 if c.continuity else 1, c.order)

        variables = sorted(self._variables, key=var_key)
        constraints = sorted(self._constraints, key=con_key)
        x = ca.vertcat(*[v.w for v in variables]) if variables else self.sym(0, 1)
        g = ca.vertcat(*[c.g for c in constraints]) if constraints else self.sym(0, 1)
        slices, start = [], 0
        for v in variables:
            slices.append(slice(start, start + v.scale.size))
            start += v.scale.size
        row_group: list[str] = []
        row_stage, row_index, row_cont, times = [], [], [], []
        for c in constraints:
            m = c.scale.size
            row_group += [c.group] * m
            row_stage += [c.stage] * m
            row_index += list(range(m))
            row_cont += [c.continuity] * m
            t = math.nan if c.time is None else c.time
            times += [t] * m
        params = list(self._parameters.values())
        p = ca.vertcat(*[prm.sym for prm in params]) if params else self.sym(0, 1)
        t_expr = ca.vertcat(*[self.sym(t) if isinstance(t, (int, float)) else t for t in times])
        if not times:
            t_expr = self.sym(0, 1)
        asm = {
            "variables": variables,
            "constraints": constraints,
            "slices": slices,
            "x": x,
            "g": g,
            "scale_x": np.concatenate([v.scale for v in variables]) if variables else np.zeros(0),
            "scale_g": np.concatenate([c.scale for c in constraints])
            if constraints
            else np.zeros(0),
            "col_stage": np.concatenate([np.full(v.scale.size, v.stage) for v in variables])
            if variables
            else np.zeros(0, dtype=int),
            "row_group": row_group,
            "row_stage": np.asarray(row_stage, dtype=int),
            "row_index": np.asarray(row_index, dtype=int),
            "row_continuity": np.asarray(row_cont, dtype=bool),
            "groups": list(dict.fromkeys(row_group)),
            "p": p,
            "eval_gt": ca.Function("rvd_nlp_rows", [x, p], [g, t_expr]),
        }
        self._assembled = (self._version, asm)
        return asm
