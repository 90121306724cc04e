r"""Vehicle files (``models/vehicles/*.toml``) -> frozen, validated :class:`Vehicle` objects, SI.

A vehicle file gives the mass properties, the docking ports, the reaction-control thrusters and
the aerodynamic data of one vehicle, all positions in the file's *structural* frame. The body
axes are the structural frame's axes; the body origin is the centre of mass (CM). The loader
subtracts ``center_of_mass_m`` from every position, so every position of a :class:`Vehicle`
is measured from its CM in body axes (Henderson's :math:`\bar d_i` for a port).

.. code-block:: toml

    # header comment: what vehicle, where the numbers come from
    name = "chaser"
    description = "..."                       # optional
    mass_kg = 8200.0                          # (0, 1e6]
    center_of_mass_m = [x, y, z]              # structural frame
    inertia_kg_m2 = [[Ixx, Ixy, Ixz],         # the inertia matrix about the CM, body axes
                     [Iyx, Iyy, Iyz],         # (H = I omega: the off-diagonal entries are the
                     [Izx, Izy, Izz]]         # negatives of the products of inertia)
    [aero]
    ballistic_coefficient_kg_m2 = 300.0       # m / (C_D S), (0, 1e5]
    center_of_pressure_m = [x, y, z]          # structural frame
    [[port]]                                  # at least one; names unique
    name = "forward"
    position_m = [x, y, z]                    # port centre, structural frame
    q_body_from_port = [w, x, y, z]           # Hamilton, scalar first, unit within 1e-9
    [[thruster]]                              # any number (a passive target may have none);
    name = "aft1_px"                          #   names unique
    position_m = [x, y, z]                    # structural frame
    direction = [x, y, z]                     # of the force ON the vehicle (opposite to the
                                              #   exhaust); any non-zero length (normalized)
    max_thrust_n = 220.0                      # (0, 1e5]
    min_impulse_bit_n_s = 0.4                 # [0, 10 s x max_thrust_n]

Port frame (Henderson's :math:`c_i = ` ``C_body_from_port``): x is the docking axis, pointing
*out* of the vehicle through the port; y and z lie in the port face. A port on the vehicle's
-x face therefore has ``q_body_from_port = [0, 0, 0, 1]`` (180 deg about z).

Checks (an :class:`InputError` of one line naming the file and the key): the mass; the inertia
matrix (3 x 3 finite numbers, symmetric within :data:`SYMMETRY_TOLERANCE` of its largest
entry, positive-definite, principal moments satisfying the triangle inequality
:math:`I_1 + I_2 \ge I_3` within :data:`TRIANGLE_TOLERANCE` relative: a rigid body's moments
do); every position within :data:`MAX_POSITION_M` of the structural origin; the quaternions'
norm; the thruster directions, thrusts and minimum impulse bits; unique names; unknown keys
(with the closest known key as a hint). Whether a layout can push and turn the vehicle along
every axis is :func:`check_controllability` (the scenario loader asks it of the chaser; a
passive target need not pass it).

Allocation. :attr:`Vehicle.thrust_matrix` :math:`B` (6 x K) maps duty fractions
:math:`t \in [0, 1]^K` to the body-axis wrench (force; torque about the CM) at full thrust.
:func:`allocation_table` solves, once per layout, the 12 linear programs

.. math::
    T_{:,j} = \arg\min_{t \ge 0} \sum_k F_k t_k \quad \text{s.t.}\quad B t = \pm e_i

for the signed unit wrench axes :data:`WRENCH_AXES` (column ``2i`` is :math:`+e_i`, ``2i+1`` is
:math:`-e_i`; 1 N or 1 N m): the least propellant (equal specific impulse: propellant is
proportional to the total impulse :math:`\sum_k F_k t_k`) that gives exactly that wrench
component and zero in the other five. The online allocation of a commanded wrench :math:`w` is
then the piecewise-linear, exact and non-negative

.. math::
    t = \sum_{i=1}^{6} \max(w_i, 0)\, T_{:,2i} + \max(-w_i, 0)\, T_{:,2i+1},
    \qquad B t = w,\quad t \ge 0

(:func:`allocate`). It is optimal for a wrench along one axis, and feasible (not always optimal)
for a combination; a duty above 1 means the command exceeds what the layout gives, and
scaling it back is the caller's decision.
"""

from __future__ import annotations

import difflib
import functools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rvd.config import _read_description, _read_name, _Table, read_problem_data
from rvd.errors import InputError
from rvd.frames import dcm_from_quat

__all__ = ["MAX_MASS_KG", "MAX_POSITION_M", "MAX_THRUST_N", "WRENCH_AXES", "DockingPort",
           "Thruster", "Vehicle", "allocate", "allocation_table", "check_controllability",
           "load_vehicle", "resolve_vehicle_path", "vehicle_names"]

#: The heaviest vehicle a file may describe [kg] (the ISS is ~4.2e5 kg).
MAX_MASS_KG = 1.0e6
#: Every position (CM, ports, thrusters, centre of pressure) lies within this distance of the
#: structural origin [m] (the ISS is ~110 m across).
MAX_POSITION_M = 500.0
#: The largest thrust of one reaction-control thruster [N] (above: a main engine, not RCS).
MAX_THRUST_N = 1.0e5
#: the weakest thruster [N] (1 mN: micro-propulsion; below it the allocation LP's absolute
#: tolerances are of the order of the thrust itself)
MIN_THRUST_N = 1.0e-3
#: The longest minimum on-time implied by a minimum impulse bit [s] (MIB <= this x thrust).
MAX_MIB_ON_TIME_S = 10.0
#: The largest ballistic coefficient m / (C_D S) [kg/m^2] (a dense sphere is ~1e3..1e4).
MAX_BALLISTIC_COEFFICIENT_KG_M2 = 1.0e5
#: Relative tolerances, ``|I - I^T|`` of the largest ``|I|``; a unit quaternion's norm; the triangle
#: inequality of the principal moments (I1 + I2 - I3 >= -tol max I): round-off of the
#: numbers as printed in a file, not a physical margin.
SYMMETRY_TOLERANCE = 1e-9
QUATERNION_TOLERANCE = 1e-9
TRIANGLE_TOLERANCE = 1e-9
#: A thruster direction shorter than this is refused (it has no direction to normalize).
MIN_DIRECTION_NORM = 1e-12

#: The 12 signed unit wrench axes, in the column order of :func:`allocation_table`.
WRENCH_AXES = ("+Fx", "-Fx", "+Fy", "-Fy", "+Fz", "-Fz", "+Tx", "-Tx", "+Ty", "-Ty", "+Tz", "-Tz")
_AXIS_WORDS = {f"{s}{q}{a}": f"{s}{a.lower()} {'force' if q == 'F' else 'torque'}"
               for s in "+-" for q in "FT" for a in "xyz"}
#: A bare vehicle name (looked up in models_dir()/vehicles/), as opposed to a path.
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


# --------------------------------------------------------------------------------------------
# Dataclasses
# --------------------------------------------------------------------------------------------


def _frozen(a: Any) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Thruster:
    """One reaction-control thruster; position from the CM and force direction, body axes."""

    name: str
    position_m: np.ndarray  # (3,) from the CM, body axes
    direction: np.ndarray  # (3,) unit: the force ON the vehicle (opposite to the exhaust)
    max_thrust_n: float
    min_impulse_bit_n_s: float


@dataclass(frozen=True, eq=False)
class DockingPort:
    r"""A docking port: Henderson's :math:`\bar d_i` (``position_m``, port centre from the CM,
    body axes) and :math:`c_i` (``C_body_from_port``). Port frame: x = the docking axis, out
    of the vehicle through the port; y, z in the port face."""

    name: str
    position_m: np.ndarray  # (3,)
    C_body_from_port: np.ndarray  # (3, 3)


@dataclass(frozen=True, eq=False)
class Vehicle:
    """A rigid vehicle: mass properties, ports, thrusters; positions from the CM, body axes
    (``center_of_mass_m`` alone is as given in the file's structural frame)."""

    name: str
    description: str
    mass_kg: float
    inertia_kg_m2: np.ndarray  # (3, 3) about the CM, body axes, symmetric positive-definite
    center_of_mass_m: np.ndarray  # (3,) structural frame
    ballistic_coefficient_kg_m2: float  # m / (C_D S)
    center_of_pressure_m: np.ndarray  # (3,) from the CM, body axes
    ports: tuple[DockingPort, ...]
    thrusters: tuple[Thruster, ...]
    source: str

    def port(self, name: str) -> DockingPort:
        """The port called ``name``; :class:`InputError` listing the known names otherwise."""
        for p in self.ports:
            if p.name == name:
                return p
        raise InputError(f"vehicle {self.name!r} has no port {name!r} (its ports: "
                         f"{', '.join(repr(p.name) for p in self.ports)})")

    @property
    def cd_area_m2(self) -> float:
        """:math:`C_D S = m / \\beta` [m^2]."""
        return self.mass_kg / self.ballistic_coefficient_kg_m2

    @property
    def thrust_matrix(self) -> np.ndarray:
        r"""(6, K): column k is the wrench of thruster k at full thrust, body axes,

        .. math:: B_{:,k} = \begin{pmatrix} F_k \hat d_k \\ F_k\, s_k \times \hat d_k
                  \end{pmatrix}

        (force [N]; torque about the CM [N m]; :math:`s_k` from the CM)."""
        out = np.zeros((6, len(self.thrusters)))
        for k, th in enumerate(self.thrusters):
            out[:3, k] = th.max_thrust_n * th.direction
            out[3:, k] = th.max_thrust_n * np.cross(th.position_m, th.direction)
        return out

    @property
    def max_thrust_n(self) -> np.ndarray:
        """(K,) the thrusters' full thrust [N], in the order of :attr:`thrusters`."""
        return np.array([th.max_thrust_n for th in self.thrusters], dtype=float)


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------


class _Reader(_Table):
    """A :class:`rvd.config._Table` that remembers every key it was asked for, so that an
    unknown key is reported with the closest known one ("did you mean ...?")."""

    def __init__(self, data: Any, path: str):
        super().__init__(data, path)
        self.asked: list[str] = []

    def has(self, name: str) -> bool:
        self.asked.append(name)
        return super().has(name)

    def raw(self, name: str, default: Any = ...) -> Any:
        self.asked.append(name)
        return super().raw(name, default)

    def table(self, name: str, required: bool = True) -> _Reader:
        self.asked.append(name)
        if name not in self.data:
            if required:
                raise InputError(f"missing table [{self.key(name)}]")
            return _Reader({}, self.key(name))
        return _Reader(self.data.pop(name), self.key(name))

    def tables(self, name: str, required: bool = False) -> list[_Reader]:
        """An array of tables (``[[name]]``), each as a reader keyed ``name[i]``."""
        value = self.raw(name, ... if required else [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise InputError(f"{self.key(name)} must be an array of tables ([[{self.key(name)}]])")
        return [_Reader(v, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def done(self) -> None:
        if not self.data:
            return
        known = sorted(set(self.asked))
        parts = []
        for k in sorted(self.data):
            close = difflib.get_close_matches(str(k), known, n=1, cutoff=0.6)
            parts.append(repr(self.key(k)) + (f" (did you mean {self.key(close[0])!r}?)"
                                              if close else ""))
        plural = "s" if len(parts) > 1 else ""
        raise InputError(f"unknown key{plural} {', '.join(parts)}; known here: "
                         f"{', '.join(known)}")

    def position(self, name: str) -> np.ndarray:
        v = np.array(self.vector(name))
        if norm3(v) > MAX_POSITION_M:
            raise InputError(f"{self.key(name)} = {v.tolist()} is {norm3(v):.1f} m "
                             f"from the structural origin (above {MAX_POSITION_M:g} m)")
        return v

    def text(self, name: str) -> str:
        value = self.string(name)
        if not value.strip() or not value.isprintable() or len(value) > 100:
            raise InputError(f"{self.key(name)} = {value!r} must be a printable name of 1 to "
                             "100 characters")
        return value


def _read_inertia(t: _Reader) -> np.ndarray:
    key = t.key("inertia_kg_m2")
    rows = t.raw("inertia_kg_m2")
    if not (isinstance(rows, list) and len(rows) == 3
            and all(isinstance(r, list) and len(r) == 3 for r in rows)):
        raise InputError(f"{key} must be a 3 x 3 array of numbers ([[Ixx, Ixy, Ixz], ...])")
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InputError(f"{key}[{i}][{j}] must be a finite number, got {v!r}")
    inertia = np.array(rows, dtype=float)
    scale = np.max(np.abs(inertia))
    if scale == 0:
        raise InputError(f"{key} is all zeros: not positive-definite")
    asym = np.abs(inertia - inertia.T)
    if asym.max() > SYMMETRY_TOLERANCE * scale:
        i, j = np.unravel_index(np.argmax(asym), asym.shape)
        i, j = min(i, j), max(i, j)
        raise InputError(f"{key} is not symmetric: [{i}][{j}] = {inertia[i, j]:g} but "
                         f"[{j}][{i}] = {inertia[j, i]:g} kg m^2")
    inertia = 0.5 * (inertia + inertia.T)
    moments = np.linalg.eigvalsh(inertia)  # ascending
    if moments[0] <= 0:
        raise InputError(f"{key} is not positive-definite (eigenvalues "
                         f"{', '.join(f'{m:g}' for m in moments)} kg m^2)")
    i1, i2, i3 = moments
    if i1 + i2 - i3 < -TRIANGLE_TOLERANCE * i3:
        raise InputError(f"{key} is not physically realizable: its principal moments "
                         f"{i1:g}, {i2:g}, {i3:g} kg m^2 violate the triangle inequality "
                         f"I1 + I2 >= I3 ({i1 + i2:g} < {i3:g})")
    return inertia


def norm3(v) -> float:
    """Euclidean length without overflow (``math.hypot``; numpy's norm of 1e300 entries is
    inf, with a warning)."""
    return math.hypot(*(float(c) for c in v))


def _quaternion_dcm(t: _Reader, name: str) -> np.ndarray:
    q = np.array(t.vector(name, length=4))
    norm = math.hypot(*q)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise InputError(f"{t.key(name)} = {q.tolist()} is not normalized (norm = {norm:.12g}; "
                         "a unit Hamilton quaternion [w, x, y, z] is expected)")
    return np.array(dcm_from_quat(q / norm), dtype=float)


def _unique(items, what: str, key: str) -> None:
    seen: set[str] = set()
    for i, item in enumerate(items):
        if item.name in seen:
            raise InputError(f"{key}[{i}].name = {item.name!r}: a second {what} of that name "
                             "(names must be unique)")
        seen.add(item.name)


def parse_vehicle(data: dict, source: str = "<string>") -> Vehicle:
    """Validate a parsed vehicle document (dict) into a :class:`Vehicle` (errors name the key;
    :func:`load_vehicle` adds the file)."""
    top = _Reader(data, "")
    name = _read_name(top)
    description = _read_description(top)
    mass = top.number("mass_kg", positive=True)
    if mass > MAX_MASS_KG:
        raise InputError(f"mass_kg = {mass:g} kg is above {MAX_MASS_KG:g} kg")
    cm = top.position("center_of_mass_m")
    inertia = _read_inertia(top)

    aero = top.table("aero")
    beta = aero.number("ballistic_coefficient_kg_m2", positive=True)
    if beta > MAX_BALLISTIC_COEFFICIENT_KG_M2:
        raise InputError(f"{aero.key('ballistic_coefficient_kg_m2')} = {beta:g} kg/m^2 is "
                         f"above {MAX_BALLISTIC_COEFFICIENT_KG_M2:g} kg/m^2")
    cp = aero.position("center_of_pressure_m") - cm
    aero.done()

    ports = []
    port_tables = top.tables("port")
    if not port_tables:
        raise InputError("a vehicle needs at least one docking port ([[port]] with name, "
                         "position_m, q_body_from_port)")
    for p in port_tables:
        ports.append(DockingPort(name=p.text("name"),
                                 position_m=_frozen(p.position("position_m") - cm),
                                 C_body_from_port=_frozen(_quaternion_dcm(p, "q_body_from_port"))))
        p.done()
    _unique(ports, "port", "port")

    thrusters = []
    for th in top.tables("thruster"):
        th_name = th.text("name")
        position = th.position("position_m") - cm
        direction = np.array(th.vector("direction"))
        length = norm3(direction)
        if length < MIN_DIRECTION_NORM:
            raise InputError(f"{th.key('direction')} = {direction.tolist()} has zero length: "
                             "give the direction of the force on the vehicle")
        thrust = th.number("max_thrust_n", positive=True)
        if thrust < MIN_THRUST_N:
            raise InputError(f"{th.key('max_thrust_n')} = {thrust:g} N is below "
                             f"{MIN_THRUST_N:g} N (no docking thruster is that weak)")
        if thrust > MAX_THRUST_N:
            raise InputError(f"{th.key('max_thrust_n')} = {thrust:g} N is above "
                             f"{MAX_THRUST_N:g} N (a reaction-control thruster)")
        mib = th.number("min_impulse_bit_n_s", nonnegative=True)
        if mib > MAX_MIB_ON_TIME_S * thrust:
            raise InputError(f"{th.key('min_impulse_bit_n_s')} = {mib:g} N s is more than "
                             f"{MAX_MIB_ON_TIME_S:g} s of full thrust ({thrust:g} N)")
        th.done()
        thrusters.append(Thruster(name=th_name, position_m=_frozen(position),
                                  direction=_frozen(direction / length), max_thrust_n=thrust,
                                  min_impulse_bit_n_s=mib))
    _unique(thrusters, "thruster", "thruster")
    top.done()
    return Vehicle(name=name, description=description, mass_kg=mass,
                   inertia_kg_m2=_frozen(inertia), center_of_mass_m=_frozen(cm),
                   ballistic_coefficient_kg_m2=beta, center_of_pressure_m=_frozen(cp),
                   ports=tuple(ports), thrusters=tuple(thrusters), source=source)


def vehicles_dir() -> Path:
    """``models_dir()/vehicles``: where a bare vehicle name is looked up."""
    from rvd.gravity import models_dir

    return models_dir() / "vehicles"


def vehicle_names() -> list[str]:
    """The bare names of the shipped spacecraft (``models_dir()/vehicles/*.toml``; the rockets
    of :mod:`rvd.rocket`, ``rocket_*.toml``, are not docking vehicles)."""
    folder = vehicles_dir()
    if not folder.is_dir():
        return []
    return sorted(p.stem for p in folder.glob("*.toml") if not p.stem.startswith("rocket_"))


def resolve_vehicle_path(value: str | Path, relative_to: Path | None = None
                         ) -> tuple[Path, str]:
    """The file a vehicle reference names, and how it was found (for error messages).

    A :class:`~pathlib.Path`, or a string ending in ``.toml`` or holding a path separator, is a
    path (relative ones against ``relative_to``, else the working folder); any other string is
    a bare name, looked up as ``models_dir()/vehicles/<name>.toml``."""
    if isinstance(value, str) and not value.endswith(".toml") and "/" not in value \
            and "\\" not in value:
        if not _NAME.fullmatch(value):
            raise InputError(f"vehicle name {value!r} is neither a name (letters, digits, _ . -) "
                             "nor a path to a .toml file")
        path = vehicles_dir() / f"{value}.toml"
        known = ", ".join(vehicle_names()) or "none"
        return path, (f"the name {value!r} is looked up as models_dir()/vehicles/{value}.toml;"
                      f" shipped vehicles: {known}")
    path = Path(value)
    if relative_to is not None and not path.is_absolute():
        return relative_to / path, f"a path relative to the folder {str(relative_to)!r}"
    return path, ""


def load_vehicle(path_or_name: str | Path, relative_to: Path | None = None) -> Vehicle:
    """Read and validate a vehicle file: a path to a ``.toml`` file, or a bare name resolved as
    ``models_dir()/"vehicles"/f"{name}.toml"`` (:func:`resolve_vehicle_path`). The file checks
    are those of :func:`rvd.config.read_problem_data`; every error is one :class:`InputError`
    line naming the file and the key."""
    path, how = resolve_vehicle_path(path_or_name, relative_to)
    try:
        exists = path.exists()
    except OSError as exc:  # e.g. a name too long for the file system
        raise InputError(f"vehicle file {str(path)[:200]!r}: {exc.strerror}") from None
    if not exists:
        raise InputError(f"vehicle file {str(path)!r} does not exist" + (f" ({how})" if how
                                                                         else ""))
    data = read_problem_data(path, kind="vehicle")
    try:
        return parse_vehicle(data, source=str(path))
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


# --------------------------------------------------------------------------------------------
# Controllability and allocation
# --------------------------------------------------------------------------------------------


def _unit_wrench(j: int) -> np.ndarray:
    e = np.zeros(6)
    e[j // 2] = 1.0 if j % 2 == 0 else -1.0
    return e


#: The allocation of a unit wrench must reproduce it to this [N or N m] (round-off of the
#: basis solve of a 6 x 6 system with entries up to ~1e4; far below any thruster's MIB).
ALLOCATION_RESIDUAL = 1e-9


def _min_propellant(B: np.ndarray, thrust: np.ndarray, wrench: np.ndarray) -> np.ndarray | None:
    """argmin sum(thrust * t) s.t. B t = wrench, t >= 0 (HiGHS dual simplex), or None when no
    non-negative combination gives ``wrench``. The simplex answer is a basic solution; it is
    re-solved on its support so that B t = wrench holds to round-off."""
    from scipy.optimize import linprog

    if B.shape[1] == 0:
        return None
    res = linprog(thrust, A_eq=B, b_eq=wrench, bounds=(0, None), method="highs-ds",
                  options={"primal_feasibility_tolerance": 1e-10,
                           "dual_feasibility_tolerance": 1e-10})
    if res.status == 2:  # infeasible
        return None
    if res.status != 0:
        raise RuntimeError(f"allocation LP failed: {res.message}")
    t = np.clip(res.x, 0.0, None)
    support = t > 1e-12 * max(t.max(), 1e-300)
    refined, *_ = np.linalg.lstsq(B[:, support], wrench, rcond=None)
    if np.all(refined >= 0):
        candidate = np.zeros_like(t)
        candidate[support] = refined
        if np.abs(B @ candidate - wrench).max() <= np.abs(B @ t - wrench).max():
            t = candidate
    residual = np.abs(B @ t - wrench).max()
    if residual > ALLOCATION_RESIDUAL:
        raise RuntimeError(f"allocation LP residual {residual:g} above {ALLOCATION_RESIDUAL:g}")
    return t


def _axis_solutions(vehicle: Vehicle) -> list[np.ndarray | None]:
    B = np.ascontiguousarray(vehicle.thrust_matrix, dtype=float)
    thrust = np.ascontiguousarray(vehicle.max_thrust_n, dtype=float)
    return list(_axis_solutions_of(B.tobytes(), thrust.tobytes(), B.shape[1]))


@functools.lru_cache(maxsize=32)
def _axis_solutions_of(B_bytes: bytes, thrust_bytes: bytes, k: int):
    """The 12 LPs of a layout, once per layout (loading checks it, the simulation uses it)."""
    B = np.frombuffer(B_bytes).reshape(6, k)
    thrust = np.frombuffer(thrust_bytes)
    out = []
    for j in range(12):
        t = _min_propellant(B, thrust, _unit_wrench(j))
        if t is not None:
            t = np.array(t)
            t.flags.writeable = False
        out.append(t)
    return tuple(out)


def _refuse_missing(vehicle: Vehicle, solutions) -> None:
    missing = [_AXIS_WORDS[a] for a, t in zip(WRENCH_AXES, solutions, strict=True) if t is None]
    if missing:
        raise InputError(f"{vehicle.source}: thruster: the layout of vehicle {vehicle.name!r} "
                         f"cannot produce {', '.join(missing)} (no non-negative combination of "
                         f"its {len(vehicle.thrusters)} thrusters gives it)")


def check_controllability(vehicle: Vehicle) -> None:
    """Refuse (:class:`InputError` naming every missing signed axis, "cannot produce -x force")
    a thruster layout whose thrust matrix does not positively span the 6 wrench axes: each of
    the 12 signed unit wrenches :math:`\\pm e_j` must be ``thrust_matrix @ t`` for some
    ``t >= 0`` (a feasibility LP per axis, scipy.optimize.linprog/HiGHS)."""
    _refuse_missing(vehicle, _axis_solutions(vehicle))


def allocation_table(vehicle: Vehicle) -> np.ndarray:
    """(K, 12): column j is the least-propellant non-negative duty vector (fraction of full
    thrust per thruster, per N or N m) that gives exactly the signed unit wrench
    ``WRENCH_AXES[j]`` (see the module docstring). :class:`InputError` as
    :func:`check_controllability` when an axis cannot be produced."""
    solutions = _axis_solutions(vehicle)
    _refuse_missing(vehicle, solutions)
    return np.column_stack(solutions)


def allocate(table: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    r"""Duty vector (K,) of a commanded body wrench ``[F; T]`` (6,):
    :math:`t = \sum_i \max(w_i,0) T_{:,2i} + \max(-w_i,0) T_{:,2i+1}`; exact and non-negative
    (not saturated: a duty above 1 is beyond the layout)."""
    w = np.asarray(wrench, dtype=float).reshape(6)
    return table[:, 0::2] @ np.maximum(w, 0.0) + table[:, 1::2] @ np.maximum(-w, 0.0)
