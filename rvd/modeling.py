r"""Model descriptions: a dynamics Function with named, unit-carrying state, control and
parameter blocks (the role acados' ``AcadosModel`` plays).

A :class:`ModelDescription` holds the frozen ``casadi.Function`` ``f(x, u, p) -> xdot`` of one
equation set and, for each of ``x``, ``u`` and ``p``, an ordered tuple of :class:`Block` (a
named slice with its unit and typical scale). Everything above it (transcriptions, costs,
constraints, plots, C headers, error messages) asks it by name::

    model.slice("r_ct_lvlh")              # slice(0, 3) of the state
    model.get("v_ct_lvlh", x=x)           # x[3:6], symbolic or numeric alike
    model.state_labels                    # ("r_ct_lvlh_x", ..., "v_ct_lvlh_z")

never by ``x[0:3]`` or by ``nx == 13``. Block names are unique across x, u and p.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from rvd.errors import InputError

__all__ = ["Block", "Invariant", "ModelDescription", "rate_unit", "units_text", "vector_block"]

_XYZ = ("x", "y", "z")


@dataclass(frozen=True)
class Block:
    """A named slice of a model vector.

    Attributes:
        name: snake_case, frame-qualified (``r_ct_lvlh``, ``q_lvlh_from_body``, ``m``).
        size: number of components.
        unit: SI unit of every component (``"m"``, ``"m/s"``, ``"rad"``, ``"1"``).
        scale: typical magnitude of a component (positive), the default variable scale of an
            OCP; an OCP may override it with the problem's own sizes.
        description: one line for listings and messages.
        components: component labels (``("x", "y", "z")``); default indices ``0, 1, ...``.
    """

    name: str
    size: int
    unit: str
    scale: float = 1.0
    description: str = ""
    components: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise InputError(f"block name {self.name!r} is not an identifier")
        if int(self.size) != self.size or self.size < 0:
            raise InputError(f"block {self.name!r}: size must be a non-negative integer")
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise InputError(f"block {self.name!r}: scale must be finite and positive")
        if self.components is not None and len(self.components) != self.size:
            raise InputError(f"block {self.name!r}: {len(self.components)} component labels "
                             f"for size {self.size}")

    @property
    def labels(self) -> tuple[str, ...]:
        """One label per component: ``name_x`` ... (or ``name`` for a scalar)."""
        if self.size == 1 and self.components is None:
            return (self.name,)
        comps = self.components or tuple(str(i) for i in range(self.size))
        return tuple(f"{self.name}_{c}" for c in comps)


def vector_block(name: str, unit: str, scale: float = 1.0, description: str = "") -> Block:
    """A 3-vector block with components x, y, z."""
    return Block(name, 3, unit, scale, description, _XYZ)


def rate_unit(unit: str) -> str:
    """The unit of the time derivative: ``"m"`` -> ``"m/s"``, ``"m/s"`` -> ``"m/s^2"``,
    ``"rad/s^2"`` -> ``"rad/s^3"``, ``"1"`` -> ``"1/s"``."""
    if unit.endswith("/s"):
        return unit + "^2"
    head, sep, power = unit.rpartition("/s^")
    if sep and power.isdigit():
        return f"{head}/s^{int(power) + 1}"
    return unit + "/s"


def units_text(blocks: Iterable[Block], rate: bool = False) -> str:
    """One line with the unit of every component of a vector made of ``blocks``:
    ``"m (0:3), m/s (3:6)"`` (adjacent blocks with the same unit merged, a single-unit vector
    as the bare unit, a scalar component as ``"rad (12)"``, an empty vector as ``"(empty)"``).
    ``rate=True`` gives the units of its time derivative (:func:`rate_unit`)."""
    runs: list[list] = []  # [unit, start, stop]
    start = 0
    for b in blocks:
        if b.size == 0:
            continue
        unit = rate_unit(b.unit) if rate else b.unit
        if runs and runs[-1][0] == unit:
            runs[-1][2] = start + b.size
        else:
            runs.append([unit, start, start + b.size])
        start += b.size
    if not runs:
        return "(empty)"
    if len(runs) == 1:
        return runs[0][0]
    return ", ".join(f"{u} ({a})" if b - a == 1 else f"{u} ({a}:{b})" for u, a, b in runs)


@dataclass(frozen=True)
class Invariant:
    """A quantity of the state that the exact dynamics conserve or keep at zero
    (``function(x) -> residual``, zero where it holds), e.g. a quaternion's norm - 1."""

    name: str
    function: ca.Function
    description: str = ""


def _offsets(blocks: tuple[Block, ...]) -> dict[str, slice]:
    out, start = {}, 0
    for b in blocks:
        out[b.name] = slice(start, start + b.size)
        start += b.size
    return out


def block_slices(blocks: Iterable[Block]) -> dict[str, slice]:
    """Block name -> its slice in the vector made of ``blocks`` (in order)."""
    return _offsets(tuple(blocks))


def pack_blocks(blocks: Iterable[Block], values: Mapping[str, object],
                what: str = "vector") -> np.ndarray:
    """The numeric vector made of ``blocks``, assembled by block name from ``values`` (block
    name -> its ``size`` numbers, a matrix flattened column-major); every block must be given
    and no other name, else :class:`InputError` naming ``what`` and the block."""
    values = dict(values)
    parts = []
    for b in blocks:
        if b.name not in values:
            raise InputError(f"{what} block {b.name!r} not given")
        arr = np.asarray(values.pop(b.name), float).reshape(-1, order="F")
        if arr.size != b.size:
            raise InputError(f"{what} block {b.name!r} has {b.size} components, got "
                             f"{arr.size}")
        parts.append(arr)
    if values:
        raise InputError(f"{what}: no block(s) {sorted(values)}")
    return np.concatenate(parts) if parts else np.zeros(0)


@dataclass(frozen=True)
class ModelDescription:
    """One equation set as ``f(x, u, p) -> xdot`` with named blocks.

    Attributes:
        name: the model's name (``cw``, ``rel_nonlinear_j2``); ``f.name()`` is its C symbol.
        f: ``casadi.Function`` with inputs ``(x, u, p)`` (columns, u or p may be empty) and
            ``xdot`` first among its outputs.
        states, controls, parameters: the blocks of x, u and p, in order.
        invariants: optional conserved quantities.
        source: the seed and equation numbers (``henderson_1992_nasa_cr185676 Eq. (2.20)``).
        time_varying_parameters: ``p`` is a known function of time (the reference orbit's
            quantities) rather than a constant.
    """

    name: str
    f: ca.Function
    states: tuple[Block, ...]
    controls: tuple[Block, ...]
    parameters: tuple[Block, ...] = ()
    invariants: tuple[Invariant, ...] = ()
    source: str = ""
    time_varying_parameters: bool = False
    _slices: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        f = self.f
        if not isinstance(f, ca.Function) or f.n_in() != 3 or f.n_out() < 1:
            raise InputError(f"model {self.name!r}: f must be a casadi.Function f(x, u, p) -> "
                             "xdot")
        for i, (label, blocks) in enumerate((("state", self.states), ("control", self.controls),
                                             ("parameter", self.parameters))):
            n = sum(b.size for b in blocks)
            if f.numel_in(i) != n or (n and f.size2_in(i) != 1):
                raise InputError(f"model {self.name!r}: the {label} blocks have {n} components, "
                                 f"f's input {i} is {f.size_in(i)}")
        if f.size_out(0) != (f.numel_in(0), 1):
            raise InputError(f"model {self.name!r}: xdot is {f.size_out(0)}, expected "
                             f"({f.numel_in(0)}, 1)")
        names = [b.name for b in (*self.states, *self.controls, *self.parameters)]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise InputError(f"model {self.name!r}: block names {sorted(dup)} are not unique")
        for kind, blocks in (("x", self.states), ("u", self.controls), ("p", self.parameters)):
            for name, sl in _offsets(blocks).items():
                self._slices[name] = (kind, sl)

    # ------------------------------------------------------------------ sizes and names

    @property
    def nx(self) -> int:
        return int(self.f.numel_in(0))

    @property
    def nu(self) -> int:
        return int(self.f.numel_in(1))

    @property
    def n_p(self) -> int:
        return int(self.f.numel_in(2))

    def has(self, name: str) -> bool:
        return name in self._slices

    def block(self, name: str) -> Block:
        kind, _ = self._where(name)
        return next(b for b in self.blocks(kind) if b.name == name)

    def slice(self, name: str) -> slice:
        """The slice of block ``name`` in its vector (x, u or p)."""
        return self._where(name)[1]

    def vector_of(self, name: str) -> str:
        """``"x"``, ``"u"`` or ``"p"``: which vector block ``name`` belongs to."""
        return self._where(name)[0]

    def get(self, name: str, *, x=None, u=None, p=None):
        """Block ``name`` of the given vector (CasADi or numpy alike)."""
        kind, sl = self._where(name)
        vec = {"x": x, "u": u, "p": p}[kind]
        if vec is None:
            raise InputError(f"model {self.name!r}: block {name!r} is in {kind}; pass {kind}=")
        return vec[sl]

    def labels(self, kind: str) -> tuple[str, ...]:
        """One label per component of ``kind`` (``"x"``, ``"u"``, ``"p"``)."""
        return tuple(lbl for b in self.blocks(kind) for lbl in b.labels)

    def units(self, kind: str) -> tuple[str, ...]:
        """The unit of every component of ``kind``."""
        return tuple(b.unit for b in self.blocks(kind) for _ in range(b.size))

    state_labels = property(lambda self: self.labels("x"))
    state_units = property(lambda self: self.units("x"))
    control_labels = property(lambda self: self.labels("u"))
    control_units = property(lambda self: self.units("u"))
    parameter_labels = property(lambda self: self.labels("p"))
    parameter_units = property(lambda self: self.units("p"))

    def scale_vector(self, kind: str, overrides: Mapping[str, float | Iterable[float]] | None
                     = None) -> np.ndarray:
        """Per-component scale of ``kind`` (``"x"``, ``"u"``, ``"p"``) from the blocks'
        typical scales, with ``overrides`` by block name."""
        blocks = self.blocks(kind)
        overrides = dict(overrides or {})
        parts = []
        for b in blocks:
            value = overrides.pop(b.name, b.scale)
            arr = np.broadcast_to(np.asarray(value, float), (b.size,)).copy()
            parts.append(arr)
        if overrides:
            raise InputError(f"model {self.name!r}: no {kind} block(s) {sorted(overrides)}")
        return np.concatenate(parts) if parts else np.zeros(0)

    def blocks(self, kind: str) -> tuple[Block, ...]:
        """The blocks of ``kind`` (``"x"``, ``"u"`` or ``"p"``), in order."""
        try:
            return {"x": self.states, "u": self.controls, "p": self.parameters}[kind]
        except KeyError:
            raise InputError(f"kind must be 'x', 'u' or 'p', got {kind!r}") from None

    def pack(self, kind: str, values: Mapping[str, object]) -> np.ndarray:
        """The numeric vector ``kind`` (``"x"``, ``"u"``, ``"p"``) assembled by block name from
        ``values`` (block name -> its ``size`` numbers); every block of ``kind`` must be given
        and no other name (:func:`pack_blocks`)."""
        return pack_blocks(self.blocks(kind), values, f"model {self.name!r}: {kind}")

    def units_text(self, kind: str, rate: bool = False) -> str:
        """Units of vector ``kind`` in one line (:func:`units_text`), e.g. ``"m (0:3), m/s
        (3:6)"``; ``rate=True`` for its time derivative (``xdot``)."""
        return units_text(self.blocks(kind), rate)

    def describe(self) -> str:
        """A few lines: the Function, its blocks with sizes and units, the source."""
        lines = [f"{self.name}: {self.f.name()}  ({self.source})" if self.source
                 else f"{self.name}: {self.f.name()}"]
        for label, blocks in (("x", self.states), ("u", self.controls), ("p", self.parameters)):
            for b in blocks:
                lines.append(f"  {label} {b.name}[{b.size}] [{b.unit}]  {b.description}".rstrip())
        return "\n".join(lines)

    def _where(self, name: str) -> tuple[str, slice]:
        try:
            return self._slices[name]
        except KeyError:
            raise InputError(f"model {self.name!r} has no block {name!r} (blocks: "
                             f"{sorted(self._slices)})") from None
