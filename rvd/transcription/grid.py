r"""The time grid, node variables and control parametrisation shared by every scheme.

:class:`TranscriptionGrid` declares, on an :class:`~rvd.transcription.nlp.NLPBuilder`, the node
states :math:`x_k` (stage ``k``, scaled by ``x_scale``), the controls (scaled by ``u_scale``)
and a free final time if asked, and gives each scheme what it needs inside interval ``k`` of
the uniform grid

.. math::

    t_k = t_0 + k\,h, \qquad h = T / N, \qquad t(k, \tau) = t_k + \tau\, h,\ \tau \in [0, 1],

with the control at :math:`\tau`

.. math::

    u(k, \tau) = u_k \ \ (\texttt{"zoh"}), \qquad
    u(k, \tau) = (1 - \tau)\, u_k + \tau\, u_{k+1} \ \ (\texttt{"linear"}).

In the ``"stagewise"`` layout everything interval ``k`` touches is a stage-``k`` quantity: its
end state and (``"linear"``) end control are stage-``k`` variables :math:`x^e_k, u^e_k` tied to
the next node by continuity rows :math:`x_{k+1} = x^e_k,\ u_{k+1} = u^e_k` (fatrop's
gap-closing constraints), and a free time has one copy per stage. In ``"compact"`` the
interval uses :math:`x_{k+1}, u_{k+1}` directly (fewer variables; IPOPT only).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable

import casadi as ca
import numpy as np

from rvd import integrators
from rvd.errors import InputError
from rvd.transcription.nlp import NLPBuilder
from rvd.transcription.trajectory import FreeTime
from rvd.validation import vector

__all__ = ["CONTROLS", "LAYOUTS", "TranscriptionGrid"]

CONTROLS = ("zoh", "linear")
LAYOUTS = ("stagewise", "compact", "condensed")

def check_dynamics(f) -> tuple[int, int, int]:
    """Validate ``f(x, u, p) -> xdot`` (outputs after xdot allowed: the schemes read the first
    only); return ``(nx, nu, np)``. :func:`rvd.integrators.check_dynamics` does the checking."""
    return integrators.check_dynamics(f, extra_outputs=True)


def _scale_vector(values, n: int, label: str) -> np.ndarray:
    return vector(np.asarray(values, dtype=float).ravel(), n, label, positive=True)


def _profile(spec, n: int, default: float, label: str) -> Callable[[float], np.ndarray]:
    """A callable ``t -> array(n)`` from ``None``, an array-like or a callable of time."""
    if spec is None:
        return lambda t: np.full(n, default)
    if callable(spec):

        def evaluate(t: float) -> np.ndarray:
            arr = np.asarray(spec(t), dtype=float).ravel()
            if arr.size == 1:
                arr = np.full(n, float(arr[0]))
            if arr.size != n:
                raise InputError(f"{label}({t}) returned {arr.size} values, expected {n}")
            return arr

        return evaluate
    arr = np.asarray(spec, dtype=float).ravel()
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise InputError(f"{label}: expected {n} values, got {arr.size}")
    return lambda t: arr.copy()


class TranscriptionGrid:
    """Node variables, controls, free time and per-interval helpers for one transcription.

    Built by :func:`rvd.transcription.transcribe`; schemes call :meth:`h`, :meth:`time`,
    :meth:`control`, :meth:`state_variable`, :meth:`end_state` and :meth:`xdot`.
    """

    def __init__(
        self,
        builder: NLPBuilder,
        f: ca.Function,
        *,
        N: int,
        T,
        x_scale,
        u_scale,
        p=None,
        control: str = "zoh",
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
    ):
        self.nx, self.nu, n_p = check_dynamics(f)
        if isinstance(N, bool) or int(N) != N or N < 1:
            raise InputError(f"N must be a positive integer, got {N!r}")
        if control not in CONTROLS:
            raise InputError(f"control must be one of {CONTROLS}, got {control!r}")
        if layout not in LAYOUTS:
            raise InputError(f"layout must be one of {LAYOUTS}, got {layout!r}")
        self.builder, self.f, self.N = builder, f, int(N)
        self.control_kind, self.layout, self.t0, self.prefix = control, layout, float(t0), prefix
        self.x_scale = _scale_vector(x_scale, self.nx, "x_scale")
        self.u_scale = _scale_vector(u_scale, max(self.nu, 1), "u_scale")[: self.nu]
        if p is None:
            if n_p != 0:
                raise InputError(f"dynamics {f.name()!r} takes {n_p} parameters; pass p")
            p = ca.DM.zeros(f.sparsity_in(2))
        if callable(p) and isinstance(T, FreeTime):
            raise InputError("time-varying parameters p(t) need a fixed final time T")
        self.p = p

        # numeric final time for guesses and bounds
        if isinstance(T, FreeTime):
            self._T_num = float(T.init)
        elif isinstance(T, numbers.Real):
            if not (math.isfinite(T) and T > 0.0):
                raise InputError(f"T must be finite and positive, got {T}")
            T = float(T)
            self._T_num = T
        else:
            self._T_num = None if T_guess is None else float(T_guess)
        self._x_guess = _profile(x_guess, self.nx, 0.0, "x_guess")
        self._u_guess = _profile(u_guess, self.nu, 0.0, "u_guess")
        self._x_lb = _profile(x_lb, self.nx, -math.inf, "x_lb")
        self._x_ub = _profile(x_ub, self.nx, math.inf, "x_ub")
        self._u_lb = _profile(u_lb, self.nu, -math.inf, "u_lb")
        self._u_ub = _profile(u_ub, self.nu, math.inf, "u_ub")
        needs_time = any(callable(s) for s in (x_guess, u_guess, x_lb, x_ub, u_lb, u_ub))
        if self._T_num is None and needs_time:
            raise InputError("T is an expression: pass T_guess to evaluate guess/bound callables")

        self._time_cache: dict = {}
        self._time_numeric: dict = {}  # id(time expression) -> its value at the nominal T
        #: (name, "x" | "u", grid position k + tau) of every state/control variable, so that a
        #: built NLP can take new guesses and bounds (:meth:`set_guess`, :meth:`set_bounds`)
        self.declared: list[tuple[str, str, float]] = []
        self._boundary = {"x_initial": x_initial, "x_final": x_final}

        # ---- node states x_0..x_N (stage k), node controls (linear), free time copies
        self._x_final_rows = None
        if layout == "condensed":
            # states are expressions of x_0 and the controls (filled in by close_interval)
            x_init = np.asarray(x_initial if x_initial is not None else np.nan, float).ravel()
            if x_init.size != self.nx or not np.all(np.isfinite(x_init)):
                raise InputError("layout 'condensed' needs a fully specified x_initial")
            if any(v is not None for v in (x_lb, x_ub)):
                raise InputError("layout 'condensed' has no state variables to bound: use path "
                                 "constraints on the trajectory points")
            if control != "zoh" or isinstance(T, FreeTime):
                raise InputError("method 'exact-zoh' (layout 'condensed') needs zoh controls "
                                 "and a fixed T")
            # x_0 and the fixed components of x_N are NLP parameters (a built NLP is re-solved
            # from other boundary states by setting them)
            self.X = [builder.parameter(self._name("x_initial"), self.nx, value=x_init)]
            self.X += [None] * self.N
            self._x_final_rows = None if x_final is None else np.asarray(x_final, float).ravel()
            self._x_final_par = None
            if self._x_final_rows is not None and np.any(~np.isnan(self._x_final_rows)):
                self._x_final_par = builder.parameter(
                    self._name("x_final"), self.nx,
                    value=np.nan_to_num(self._x_final_rows, nan=0.0))
            x_initial = x_final = None  # handled here, not by variable bounds
        else:
            self.X = [self.state_variable(f"x[{k}]", k, float(k)) for k in range(self.N + 1)]
        self.U_node = None
        if control == "linear" and self.nu:
            self.U_node = [self.control_variable(f"u[{k}]", k, float(k)) for k in range(N + 1)]
        self._T_stage = None
        if isinstance(T, FreeTime):
            scale = T.scale if T.scale is not None else T.init
            if layout == "stagewise":
                self._T_stage = [
                    builder.variable(
                        self._name(f"T[{k}]"),
                        1,
                        lb=T.lb,
                        ub=T.ub,
                        init=T.init,
                        scale=scale,
                        stage=k,
                    )
                    for k in range(self.N + 1)
                ]
                self.T = self._T_stage[0]
            else:
                self.T = builder.variable(
                    self._name("T"), 1, lb=T.lb, ub=T.ub, init=T.init, scale=scale, stage=0
                )
        else:
            self.T = T
        # ---- zero-order-hold controls u_0..u_{N-1} (stage k)
        self.U_zoh = None
        if control == "zoh" and self.nu:
            self.U_zoh = [self.control_variable(f"u[{k}]", k, k + 0.5) for k in range(N)]
        self._u_end: dict[int, object] = {}

        if layout != "condensed":
            self._apply_boundary(x_initial, x_final)

    # ------------------------------------------------------------------ re-use of a built NLP

    def _apply_boundary(self, x_initial, x_final) -> None:
        for which, values, k in (("x_initial", x_initial, 0), ("x_final", x_final, self.N)):
            if values is None:
                continue
            fixed = np.asarray(values, dtype=float).ravel()
            if fixed.size != self.nx:
                raise InputError(f"{which}: expected {self.nx} values, got {fixed.size}")
            name = self._name(f"x[{k}]")
            var_lb = np.where(np.isnan(fixed), self._x_lb(self.numeric_time(k, 0.0)), fixed)
            var_ub = np.where(np.isnan(fixed), self._x_ub(self.numeric_time(k, 0.0)), fixed)
            self.builder.set_bounds(name, lb=var_lb, ub=var_ub)
            guess = self._x_guess(self.numeric_time(k, 0.0))
            self.builder.set_init(name, np.where(np.isnan(fixed), guess, fixed))

    def set_boundary(self, x_initial=None, x_final=None) -> None:
        """New initial / final states (``nan`` leaves a component free, as at the build; the
        same components must be fixed): bounds of x_0 / x_N, or the condensed layout's
        parameters."""
        if self.layout == "condensed":
            if x_initial is not None:
                self.builder.set_parameter(self._name("x_initial"), x_initial)
            if x_final is not None and self._x_final_par is not None:
                xf = np.asarray(x_final, float).ravel()
                if not np.array_equal(np.isnan(xf), np.isnan(self._x_final_rows)):
                    raise InputError("x_final must fix the same components as at the build")
                self.builder.set_parameter(self._name("x_final"), np.nan_to_num(xf, nan=0.0))
            return
        for which, values in (("x_initial", x_initial), ("x_final", x_final)):
            if values is not None and self._boundary[which] is not None:
                old = np.isnan(np.asarray(self._boundary[which], float).ravel())
                if not np.array_equal(old, np.isnan(np.asarray(values, float).ravel())):
                    raise InputError(f"{which} must fix the same components as at the build")
        self._boundary = {"x_initial": self._boundary["x_initial"] if x_initial is None
                          else x_initial,
                          "x_final": self._boundary["x_final"] if x_final is None else x_final}
        self._apply_boundary(x_initial, x_final)

    def set_guess(self, x_guess=None, u_guess=None, T_num: float | None = None) -> None:
        """New initial guesses (arrays or callables of time, as for the build) for every
        state and control variable; ``T_num``: the horizon the callables are evaluated on."""
        if T_num is not None:
            self._T_num = float(T_num)
        if x_guess is not None:
            self._x_guess = _profile(x_guess, self.nx, 0.0, "x_guess")
        if u_guess is not None:
            self._u_guess = _profile(u_guess, self.nu, 0.0, "u_guess")
        for name, kind, k_tau in self.declared:
            t = self.t0 + k_tau * self._T_num / self.N if self._T_num is not None else math.nan
            self.builder.set_init(name, (self._x_guess if kind == "x" else self._u_guess)(t))
        if self.layout != "condensed":
            self._apply_boundary(self._boundary["x_initial"], self._boundary["x_final"])

    def set_control_bounds(self, u_lb=None, u_ub=None) -> None:
        """New bounds on every control variable (arrays or callables of time)."""
        if u_lb is not None:
            self._u_lb = _profile(u_lb, self.nu, -math.inf, "u_lb")
        if u_ub is not None:
            self._u_ub = _profile(u_ub, self.nu, math.inf, "u_ub")
        for name, kind, k_tau in self.declared:
            if kind == "u":
                t = self.t0 + k_tau * self._T_num / self.N if self._T_num is not None else \
                    math.nan
                self.builder.set_bounds(name, lb=self._u_lb(t), ub=self._u_ub(t))

    # ------------------------------------------------------------------ names and time

    def _name(self, name: str) -> str:
        return f"{self.prefix}{name}"

    def h(self, k: int):
        """Length of interval ``k`` [s] (uses the stage-``k`` copy of a free time)."""
        if self._T_stage is not None:
            return self._T_stage[k] / self.N
        # one expression for every interval (T / N, built once: the graph shares it)
        h = self.__dict__.get("_h_shared")
        if h is None or h[0] is not self.T:
            h = self._h_shared = (self.T, self.T / self.N)
        return h[1]

    def time(self, k: int, tau: float):
        r"""Physical time :math:`t_0 + (k + \tau)\, h` [s] of fraction ``tau`` of interval ``k``.

        One expression per grid position (cached), whose number at the nominal horizon
        :meth:`_numeric` knows without evaluating it."""
        key = (int(k), float(tau))
        cached = self._time_cache.get(key)
        if cached is not None:
            return cached
        if self._T_stage is not None:
            t = self.t0 + (k + tau) * (self._T_stage[min(k, self.N)] / self.N)
        elif isinstance(self.T, float):
            t = self.t0 + (k + tau) * self.T / self.N
        else:
            t = self.t0 + (k + tau) * self.h(k)
        self._time_cache[key] = t
        if not isinstance(t, float) and self._T_stage is None:
            self._time_numeric[id(t)] = self.numeric_time(k, tau)
        return t

    def numeric_time(self, k: int, tau: float) -> float:
        """:meth:`time` evaluated with the numeric final time (for guesses and bounds)."""
        if self._T_num is None:
            return math.nan
        return self.t0 + (k + tau) * self._T_num / self.N

    # ------------------------------------------------------------------ variables

    def state_variable(self, name: str, stage: int, k_tau: float):
        """A state-sized variable at grid position ``k_tau`` = k + tau, with x bounds/guess."""
        t = self.t0 + k_tau * self._T_num / self.N if self._T_num is not None else math.nan
        self.declared.append((self._name(name), "x", float(k_tau)))
        return self.builder.variable(
            self._name(name),
            self.nx,
            lb=self._x_lb(t),
            ub=self._x_ub(t),
            init=self._x_guess(t),
            scale=self.x_scale,
            stage=stage,
        )

    def control_variable(self, name: str, stage: int, k_tau: float):
        """A control-sized variable at grid position ``k_tau``, with u bounds/guess."""
        t = self.t0 + k_tau * self._T_num / self.N if self._T_num is not None else math.nan
        self.declared.append((self._name(name), "u", float(k_tau)))
        return self.builder.variable(
            self._name(name),
            self.nu,
            lb=self._u_lb(t),
            ub=self._u_ub(t),
            init=self._u_guess(t),
            scale=self.u_scale,
            stage=stage,
        )

    def end_state(self, k: int):
        """The state at the end of interval ``k`` as the scheme should use it.

        ``"compact"``: the node state :math:`x_{k+1}`. ``"stagewise"``: a new stage-``k``
        variable :math:`x^e_k` (the driver ties it to :math:`x_{k+1}` by continuity).
        """
        if self.layout == "compact":
            return self.X[k + 1]
        return self.state_variable(f"x_end[{k}]", k, k + 1.0)

    def control(self, k: int, tau: float):
        """Control :math:`u(k, \\tau)` inside interval ``k`` (physical expression)."""
        if not self.nu:
            return ca.DM.zeros(0, 1)
        if self.control_kind == "zoh":
            return self.U_zoh[k]
        u_start = self.U_node[k]
        if tau == 0.0:
            return u_start
        u_end = self.end_control(k)
        if tau == 1.0:
            return u_end
        return (1.0 - tau) * u_start + tau * u_end

    def end_control(self, k: int):
        """End-of-interval control ("linear"): :math:`u_{k+1}`, or :math:`u^e_k` (stagewise)."""
        if self.layout == "compact":
            return self.U_node[k + 1]
        if k not in self._u_end:
            self._u_end[k] = self.control_variable(f"u_end[{k}]", k, k + 1.0)
        return self._u_end[k]

    def xdot(self, x, u, t=None):
        """The dynamics :math:`f(x, u, p)` (first output of ``f``) at physical time ``t``.

        With time-varying parameters (``p`` a callable of time, fixed ``T`` only) the
        parameters are ``p(t)`` at the point's time (evaluated at the nominal horizon when
        ``T`` is a parameter): known functions of time such as the reference orbit's LVLH rate
        and gravity gradient enter the NLP as constants, or as NLP parameters when ``p(t)``
        returns symbols (the OCP then sets their values for every solve).
        """
        if callable(self.p):
            if t is None:
                raise InputError("time-varying parameters need the time of each point")
            value = self.p(self._numeric(t))
            if not isinstance(value, ca.SX | ca.MX):
                value = ca.DM(value)
            return self.f.call([x, u, value])[0]
        return self.f.call([x, u, self.p])[0]

    def builder_is_parameter(self, expr) -> bool:
        """Is ``expr`` free of decision variables (a number or NLP parameters only)?"""
        if isinstance(expr, numbers.Real):
            return True
        variables = self.builder._variables
        return not variables or not ca.depends_on(ca.vertcat(expr),
                                                  ca.vertcat(*[v.w for v in variables]))

    def numeric_time_of(self, t) -> float:
        """A point's time as a number: itself, or (a time made by :meth:`time`) its value at
        the nominal horizon; nan where it is a decision variable (free time)."""
        if isinstance(t, numbers.Real | ca.DM):
            return float(t)
        return self._time_numeric.get(id(t), math.nan)

    def _numeric(self, t) -> float:
        value = self.numeric_time_of(t)
        if math.isnan(value):
            raise InputError("time-varying parameters need a numeric time at each point")
        return value

    # ------------------------------------------------------------------ continuity

    def close_interval(self, k: int, x_end) -> None:
        """Tie interval ``k`` to node ``k+1``: :math:`x_{k+1} = x^e_k`, then controls and time.

        ``x_end`` is the interval's end state (an expression of stage-``k`` quantities), or
        ``None`` when the scheme already used :math:`x_{k+1}` itself (compact collocation).
        """
        b = self.builder
        t_next = self.time(k, 1.0)
        if self.layout == "condensed":
            self.X[k + 1] = x_end
            if k == self.N - 1 and self._x_final_rows is not None:
                keep = np.nonzero(~np.isnan(self._x_final_rows))[0]
                if keep.size:
                    rows = ca.vertcat(*[x_end[int(i)] - self._x_final_par[int(i)]
                                        for i in keep])
                    b.constraint(rows, group="final-state", stage=k, time=t_next,
                                 scale=self.x_scale[keep])
            return
        if x_end is not None:
            b.continuity(self._name(f"x[{k + 1}]"), x_end, stage=k, time=t_next)
        if self.layout == "stagewise" and self.U_node is not None:
            b.continuity(self._name(f"u[{k + 1}]"), self.end_control(k), stage=k, time=t_next)
        if self._T_stage is not None:
            b.continuity(self._name(f"T[{k + 1}]"), self._T_stage[k], stage=k, time=t_next)
