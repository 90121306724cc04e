"""Every named model Function of rvd, and the model descriptions, by name.

::

    rvd.function("rvd_cw_xdot")          # the casadi.Function, built on first request, cached
    rvd.functions()                      # [FunctionInfo(name, description, source, inputs, ...)]
    rvd.model("rel_nonlinear_j2_aug")    # a ModelDescription (rvd.modeling)
    rvd.models()

The registry holds builders, not Functions: importing it builds nothing. A Function is built
the first time it is asked for (by :func:`function`, :func:`function_info` or the listing
:func:`functions`, which builds them all: 0.5-1 s, about half of it the EGM96 ones) and the
same object is returned afterwards. A Function that belongs to a model description (the
``f`` of :func:`model`) is that description's ``f``, so the two caches never disagree.

Registered (``<field>`` = ``point_mass``, ``j2``, ``egm96`` (degree and order 12),
``<model>`` = ``linear``, ``nonlinear``, ``<m>`` = ``rk4``, ``rkg``):

* ``rvd_cw_xdot``, ``rvd_cw_aug_xdot``, ``rvd_rel_linear_xdot``, ``rvd_lvlh_rates``;
* ``rvd_gravity_<field>_accel``, ``_px``, ``_potential``, ``_accel_eci``;
* ``rvd_ref_<field>``, ``rvd_rel_<model>_<field>_xdot``, ``_aug_xdot``, ``_tv_xdot``,
  ``rvd_inertial_<field>_aug_xdot``;
* ``rvd_lvlh_from_inertial_<field>``, ``rvd_inertial_from_lvlh_<field>``: the two converters
  of :func:`rvd.dynamics.relative_motion.inertial_functions`, which names them
  ``rvd_lvlh_from_inertial`` and ``rvd_inertial_from_lvlh`` for every field; the registry
  returns them renamed with the field (same expression, unique C symbol);
* ``rvd_cw_aug_xdot_<m>_step``, ``rvd_rel_<model>_<field>_aug_xdot_<m>_step``: one step
  ``(x0, u, p, h) -> xf`` of :func:`rvd.integrators.step_function`.

* from the modules of :data:`EXTENSION_MODULES` (each lists its own): attitude
  (``rvd_euler_omegadot``, ``rvd_gravity_gradient_torque``, ``rvd_quat_qdot``,
  ``rvd_rigid_body_xdot``, ...), ``rvd_atmosphere_exponential_density``, the two-vehicle 6-DOF
  (``rvd_sixdof_<f>_xdot``, ``rvd_sixdof_<f>_rkg_step``, ... for ``<f>`` = ``point_mass``,
  ``j2``) and the docking-port control parameters (``rvd_docking_port_position``,
  ``_port_velocity``, ``_port_acceleration``, ``_attitude_control``, ``_rate_command``, ...).

Models: ``cw``, ``rel_<model>_<field>_aug``, ``rel_<model>_<field>_tv``,
``inertial_<field>_aug``, ``rigid_body``, ``sixdof_point_mass``, ``sixdof_j2``.

Units come from :data:`UNITS`, keyed by input/output name. The placeholder names ``x``, ``u``,
``p``, ``xdot``, ``x0``, ``xf`` of the ``f(x, u, p)`` Functions and of their steps mean different
vectors in different Functions; their units are read from the Function's model description
(:meth:`rvd.modeling.ModelDescription.units_text`) instead.
"""

from __future__ import annotations

import difflib
import functools
import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca

from rvd.errors import InputError
from rvd.modeling import ModelDescription
from rvd.transcription.shooting import INTEGRATORS

__all__ = ["UNITS", "FunctionInfo", "function", "function_info", "function_names",
           "functions", "model", "model_names", "model_of", "models", "placeholder"]

#: Fields whose Functions are registered (rvd.gravity.load_field names; egm96 at full degree).
FIELDS = ("point_mass", "j2", "egm96")
#: Relative-motion models with a field (CW has no field).
FIELD_MODELS = ("linear", "nonlinear")
#: One-step integrators registered for the CW and augmented models.
STEP_METHODS = INTEGRATORS  # the RK one-step methods (rvd.transcription.shooting)

_XV = "m (0:3), m/s (3:6)"
_XV_RATE = "m/s (0:3), m/s^2 (3:6)"

#: Unit of each named input/output ("1" dimensionless; "a (0:3), b (3:6)" per component range).
UNITS: dict[str, str] = {
    # relative motion
    "x_ct_lvlh": _XV,
    "xdot_ct_lvlh": _XV_RATE,
    "a_cmd_lvlh": "m/s^2",
    "n": "rad/s",
    "px_lvlh": "1/s^2",
    "omega_lvlh": "rad/s",
    "omegadot_lvlh": "rad/s^2",
    "p_ref_lvlh": "1/s^2 (0:9), rad/s (9:12), rad/s^2 (12:15)",
    "p_ref_eci": "m (0:3), m/s (3:6), rad (6)",
    # target / reference orbit
    "x_tgt_eci": _XV,
    "xdot_tgt_eci": _XV_RATE,
    "x_chaser_eci": _XV,
    "greenwich_angle": "rad",
    "C_eci_from_lvlh": "1",
    "g_tgt_eci": "m/s^2",
    "px_eci": "1/s^2",
    # gravity
    "r_ecef": "m",
    "g_ecef": "m/s^2",
    "px_ecef": "1/s^2",
    "r_eci": "m",
    "g_eci": "m/s^2",
    "dg_dgreenwich_eci": "m/s^2/rad",
    # LVLH rates (rvd.frames)
    "v_eci": "m/s",
    "a_eci": "m/s^2",
    "j_eci": "m/s^3",
    "omega_lvlh_eci_lvlh": "rad/s",
    "omegadot_lvlh_eci_lvlh": "rad/s^2",
    # integrator steps
    "h": "s",
}

#: Input/output names whose meaning depends on the Function: units from its model description.
_PLACEHOLDERS = {"x": ("x", False), "x0": ("x", False), "xf": ("x", False),
                 "xdot": ("x", True), "u": ("u", False), "p": ("p", False)}

_HENDERSON = "henderson_1992_nasa_cr185676"
_GILL = f"{_HENDERSON} Appendix A (Runge-Kutta-Gill; coefficients: Gill 1951)"
_RK4 = "Not in report: classical Runge-Kutta (Kutta 1901)"
_STEP_SOURCES = {"rk4": _RK4, "rkg": _GILL}
_GRAVITY_SOURCES = {
    "point_mass": f"{_HENDERSON} Eq. (B.1)",
    "j2": f"{_HENDERSON} Eqs. (B.6)-(B.8); deviation: J2 = +1.0826e-3, not the printed value",
    "egm96": "Not in the seeds: normalized Cunningham recursion, Montenbruck & Gill (2000) "
             "§3.2.4, EGM96 coefficients to degree and order 12",
}


@dataclass(frozen=True)
class FunctionInfo:
    """What :func:`functions` lists for one Function.

    ``inputs`` and ``outputs`` are tuples of ``(name, (rows, cols), unit)``.
    """

    name: str
    description: str
    source: str
    inputs: tuple[tuple[str, tuple[int, int], str], ...]
    outputs: tuple[tuple[str, tuple[int, int], str], ...]

    def as_dict(self) -> dict:
        """JSON-ready: inputs/outputs as ``{"name", "shape": [rows, cols], "unit"}``."""
        def io(items):
            return [{"name": n, "shape": list(s), "unit": u} for n, s, u in items]
        return {"name": self.name, "description": self.description, "source": self.source,
                "inputs": io(self.inputs), "outputs": io(self.outputs)}

    def format(self) -> str:
        """A few lines: name and description, source, one line per input and output."""
        rows = [("in", *i) for i in self.inputs] + [("out", *o) for o in self.outputs]
        width = max(len(r[1]) for r in rows) if rows else 0
        lines = [f"{self.name}  {self.description}", f"  source: {self.source}"]
        for kind, name, shape, unit in rows:
            dims = f"({shape[0]}, {shape[1]})"
            lines.append(f"  {kind:<3} {name:<{width}}  {dims:<8}  {unit}")
        return "\n".join(lines)


@dataclass(frozen=True)
class _Entry:
    name: str
    build: Callable[[], ca.Function]
    description: str
    source: str
    model: str | None = None  # the model description that gives placeholder units
    units: dict[str, str] = field(default_factory=dict)  # per-Function overrides


# --------------------------------------------------------------------------------------------
# Builders (nothing here runs at import)
# --------------------------------------------------------------------------------------------


@functools.cache
def _field(name: str):
    from rvd import gravity

    return gravity.load_field(name)


def _rm():
    from rvd.dynamics import relative_motion

    return relative_motion


def _model_builders() -> dict[str, Callable[[], ModelDescription]]:
    rm = _rm  # imported when a builder runs
    out: dict[str, Callable[[], ModelDescription]] = {"cw": lambda: rm().cw_model()}
    for fname in FIELDS:
        for m in FIELD_MODELS:
            out[f"rel_{m}_{fname}_aug"] = functools.partial(
                lambda m, f: rm().augmented_model(m, _field(f)), m, fname)
            out[f"rel_{m}_{fname}_tv"] = functools.partial(
                lambda m, f: rm().reference_parameter_model(m, _field(f)), m, fname)
        out[f"inertial_{fname}_aug"] = functools.partial(
            lambda f: rm().inertial_point_model(_field(f)), fname)
    for module in _extensions():
        out.update(getattr(module, "registry_models", dict)())
    return out


def _renamed(f: ca.Function, name: str) -> ca.Function:
    """``f`` under another name (an SX Function called on SX symbols inlines: same numbers)."""
    args = f.sx_in()
    return ca.Function(name, args, f.call(args), f.name_in(), f.name_out())


def _step(model_name: str, method: str) -> ca.Function:
    from rvd.integrators import step_function

    return step_function(model(model_name).f, method)


def _converter(fname: str, which: int, key: str) -> ca.Function:
    return _renamed(_rm().inertial_functions(_field(fname))[which], key)


def _entries() -> dict[str, _Entry]:
    rm = _rm
    entries: list[_Entry] = []

    def add(name, build, description, source, model_name=None, units=None):
        entries.append(_Entry(name, build, description, source, model_name, dict(units or {})))

    def model_f(model_name):
        return lambda: model(model_name).f

    add("rvd_cw_xdot", lambda: rm().cw_function(),
        "Clohessy-Wiltshire relative motion, LVLH", f"{_HENDERSON} Eq. (2.20)")
    add("rvd_cw_aug_xdot", model_f("cw"),
        "Clohessy-Wiltshire as f(x, u, p), p = (n,) (model cw)",
        f"{_HENDERSON} Eq. (2.20)", "cw")
    add("rvd_cw_zoh", lambda: rm().cw_zoh_function(),
        "exact zero-order-hold transition (Phi, Gamma) of Clohessy-Wiltshire over a step h",
        f"{_HENDERSON} Eq. (2.20) solved in closed form (Clohessy & Wiltshire 1960)",
        units={"Phi": "1 (position/velocity rows: m/m, m/(m/s), (m/s)/m ...)",
               "Gamma": "s^2 (rows 0:3), s (rows 3:6)"})
    add("rvd_rel_linear_xdot", lambda: rm().linear_function(),
        "relative motion linearized with the gravity gradient, reference quantities as inputs",
        f"{_HENDERSON} Eq. (2.15)")
    add("rvd_lvlh_rates", _lvlh_rates,
        "LVLH frame of a reference state, its angular velocity and rate (rvd.frames)",
        f"{_HENDERSON} a_o of (2.1); omega, omegadot: Not in report (henderson.md §1.5)")
    for method in STEP_METHODS:
        add(f"rvd_cw_aug_xdot_{method}_step", functools.partial(_step, "cw", method),
            f"one {method.upper()} step of rvd_cw_aug_xdot (u held over the step)",
            _STEP_SOURCES[method], "cw")

    for fname in FIELDS:
        gsrc = _GRAVITY_SOURCES[fname]
        grav = f"rvd_gravity_{fname}"
        add(f"{grav}_accel", functools.partial(lambda f: _field(f).acceleration_function(),
                                               fname),
            f"{fname} gravitational acceleration, ECEF", gsrc)
        add(f"{grav}_px", functools.partial(lambda f: _field(f).px_function(), fname),
            f"{fname} gravity and its gradient Px = dG/dX (automatic), ECEF",
            f"{gsrc}; Px by automatic differentiation (checked against Appendix C)")
        add(f"{grav}_potential", functools.partial(lambda f: _field(f).potential_function(),
                                                   fname),
            f"{fname} gravity potential U (G = grad U)", gsrc, units={"u": "m^2/s^2"})
        add(f"{grav}_accel_eci", functools.partial(lambda f: _field(f).eci_function(), fname),
            f"{fname} gravity, Px and dG/d(greenwich_angle) at an ECI position",
            f"{gsrc}; ECEF = rot3(greenwich_angle) ECI")
        add(f"rvd_ref_{fname}", functools.partial(lambda f: rm().reference_function(_field(f)),
                                                  fname),
            f"geodesic target in {fname}: LVLH frame, rates, gravity and Px",
            f"{_HENDERSON} Eqs. (2.13)-(2.14); a_o of (2.1)")
        for m in FIELD_MODELS:
            msrc = f"{_HENDERSON} Eq. (2.9)" if m == "nonlinear" else f"{_HENDERSON} Eq. (2.15)"
            add(f"rvd_rel_{m}_{fname}_xdot",
                functools.partial(lambda m, f: rm().relative_function(m, _field(f)), m, fname),
                f"{m} relative motion about a geodesic target in {fname}, and the target's "
                "own motion", msrc)
            aug = f"rel_{m}_{fname}_aug"
            add(f"rvd_{aug}_xdot", model_f(aug),
                f"{m} relative motion in {fname} with the target state and Greenwich angle as "
                f"states, f(x, u, p) (model {aug})",
                f"{msrc}; Appendix A states 27-32", aug)
            tv = f"rel_{m}_{fname}_tv"
            add(f"rvd_{tv}_xdot", model_f(tv),
                f"{m} relative motion in {fname}, reference orbit as time-varying parameters "
                f"(model {tv})", msrc, tv)
            for method in STEP_METHODS:
                add(f"rvd_{aug}_xdot_{method}_step",
                    functools.partial(_step, aug, method),
                    f"one {method.upper()} step of rvd_{aug}_xdot (u held over the step)",
                    _STEP_SOURCES[method], aug)
        inert = f"inertial_{fname}_aug"
        add(f"rvd_{inert}_xdot", model_f(inert),
            f"one body in {fname}, ECI, with the Greenwich angle (model {inert})",
            f"{_HENDERSON} Appendix A states 27-32, Appendix B", inert)
        for which, stem, text, src in (
                (0, "rvd_lvlh_from_inertial", "chaser LVLH relative state from two ECI states",
                 "Eqs. (2.3)-(2.4)"),
                (1, "rvd_inertial_from_lvlh", "chaser ECI state from its LVLH relative state",
                 "Eqs. (2.2), (2.4)")):
            key = f"{stem}_{fname}"
            add(key, functools.partial(_converter, fname, which, key),
                f"{text}, LVLH of a geodesic target in {fname} (rvd.dynamics.relative_motion."
                f"inertial_functions names it {stem})", f"{_HENDERSON} {src}")
    for module in _extensions():
        for name, build, description, source, model_name, units in module.registry_entries():
            add(name, build, description, source, model_name, units)
    return {e.name: e for e in entries}


#: Modules that register their own Functions and models: each has ``registry_entries()`` ->
#: ``[(name, build, description, source, model name or None, {io name: unit})]`` and may have
#: ``registry_models()`` -> ``{model name: builder}``. Imported when the registry is first
#: asked for, never at import.
EXTENSION_MODULES = ("rvd.dynamics.attitude", "rvd.dynamics.atmosphere", "rvd.dynamics.sixdof",
                     "rvd.dynamics.docking", "rvd.sins.model", "rvd.rocket.model")


def _extensions():
    return [importlib.import_module(name) for name in EXTENSION_MODULES]


def _lvlh_rates() -> ca.Function:
    from rvd import frames

    return frames.lvlh_rates_function()


# --------------------------------------------------------------------------------------------
# Lookup
# --------------------------------------------------------------------------------------------

_FUNCTIONS: dict[str, ca.Function] = {}
_MODELS: dict[str, ModelDescription] = {}


@functools.cache
def _registry() -> dict[str, _Entry]:
    return _entries()


@functools.cache
def _model_registry() -> dict[str, Callable[[], ModelDescription]]:
    return _model_builders()


def _unknown(kind: str, name: str, known, listing: str) -> InputError:
    names = list(known)
    close = difflib.get_close_matches(str(name), names, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return InputError(f"unknown {kind} {name!r}{hint} ({listing} lists all {len(names)})")


def function_names() -> list[str]:
    """Names of every registered Function (builds nothing)."""
    return list(_registry())


def model_names() -> list[str]:
    """Names of every registered model description (builds nothing)."""
    return list(_model_registry())


def _entry(name: str) -> _Entry:
    try:
        return _registry()[name]
    except (KeyError, TypeError):
        raise _unknown("Function", name, _registry(), "`rvd functions`") from None


def function(name: str) -> ca.Function:
    """The registered ``casadi.Function`` ``name``, built on first request and cached.

    Raises :class:`rvd.errors.InputError` for an unknown name, with the closest names.
    """
    entry = _entry(name)
    if name not in _FUNCTIONS:
        f = entry.build()
        if f.name() != name:  # pragma: no cover - a registry bug, not a user error
            raise RuntimeError(f"registry entry {name!r} built Function {f.name()!r}")
        _FUNCTIONS[name] = f
    return _FUNCTIONS[name]


def model(name: str) -> ModelDescription:
    """The registered :class:`rvd.modeling.ModelDescription` ``name`` (built once, cached)."""
    builders = _model_registry()
    if name not in builders:
        raise _unknown("model", name, builders, "rvd.registry.model_names()")
    if name not in _MODELS:
        _MODELS[name] = builders[name]()
    return _MODELS[name]


def models() -> list[ModelDescription]:
    """Every registered model description (builds them all)."""
    return [model(name) for name in _model_registry()]


def unit(entry_name: str, io_name: str) -> str:
    """Unit of input/output ``io_name`` of Function ``entry_name``: the Function's own
    override, else (placeholders x, u, p, xdot, x0, xf) its model description, else
    :data:`UNITS`. Raises ``KeyError`` for a name without a unit (a registry bug)."""
    entry = _entry(entry_name)
    if io_name in entry.units:
        return entry.units[io_name]
    if entry.model is not None and io_name in _PLACEHOLDERS:
        kind, rate = _PLACEHOLDERS[io_name]
        return model(entry.model).units_text(kind, rate)
    return UNITS[io_name]


def model_of(name: str) -> str | None:
    """The name of the model description whose blocks name the placeholder inputs and outputs
    (``x``, ``u``, ``p``, ``xdot``, ``x0``, ``xf``) of Function ``name``, or None."""
    return _entry(name).model


def placeholder(io_name: str) -> tuple[str, bool] | None:
    """``(vector, is_rate)`` of a placeholder input/output name (``"xdot"`` -> ``("x",
    True)``), or None for a name with a fixed meaning."""
    return _PLACEHOLDERS.get(io_name)


def function_info(name: str) -> FunctionInfo:
    """The :class:`FunctionInfo` of Function ``name`` (builds it)."""
    entry = _entry(name)
    f = function(name)
    inputs = tuple((n, (f.size1_in(i), f.size2_in(i)), unit(name, n))
                   for i, n in enumerate(f.name_in()))
    outputs = tuple((n, (f.size1_out(i), f.size2_out(i)), unit(name, n))
                    for i, n in enumerate(f.name_out()))
    return FunctionInfo(name, entry.description, entry.source, inputs, outputs)


def functions() -> list[FunctionInfo]:
    """Every registered Function's :class:`FunctionInfo`, in registration order (builds them
    all: 0.5-1 s, about half of it the EGM96 Functions)."""
    return [function_info(name) for name in _registry()]
