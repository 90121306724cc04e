r"""Objective terms as typed objects: each asks the OCP for the quantities it needs.

Running (Lagrange) terms are integrated with the transcription's own quadrature
(:meth:`rvd.transcription.Trajectory.quadrature`), so the cost converges at the order of the
dynamics; terminal (Mayer) terms read a named block of the final state from the model
description. The OCP minimizes :math:`J = \sum_k w_k J_k` in physical units, scaled by
:math:`\sum_k w_k J_k^{ref}` so that the solver sees an O(1) objective.

* :class:`FuelL1` (per-axis thrusters): :math:`\int \sum_i |a_i|\,dt` as
  :math:`\int \sum_i (a_i^+ + a_i^-)\,dt` [m/s];
* :class:`FuelL2` (one gimballed thruster): :math:`\int \|a\|\,dt` as :math:`\int\sigma\,dt`
  with :math:`\sigma \ge \|a\|` [m/s];
* :class:`Energy`: :math:`\int a\cdot a\,dt` [m^2/s^3];
* :class:`Time`: the horizon length :math:`T` [s] (free final time);
* :class:`Mayer`: :math:`\pm x_N[\text{block}]` (e.g. ``Mayer("m", sign=-1)``: maximize the
  final mass of a model that has an ``m`` state block).

Source: not in the seeds; the fuel forms are the standard ones (e.g. Fehse 2003 §5; the L1/L2
distinction of per-axis and gimballed thrusters).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca

from rvd.errors import InputError

__all__ = ["OBJECTIVE_TYPES", "Energy", "FuelL1", "FuelL2", "Mayer", "ObjectiveTerm", "Time",
           "terms_from_weights"]


@dataclass(frozen=True)
class ObjectiveTerm:
    """One weighted term; :meth:`expression` returns (physical expression, reference size)."""

    weight: float = 1.0

    kind: ClassVar[str] = ""
    unit: ClassVar[str] = ""

    def expression(self, ocp):  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class _Fuel(ObjectiveTerm):
    """Delta-v: the running fuel rate of the control model ``control_kind``."""

    unit: ClassVar[str] = "m/s"
    control_kind: ClassVar[str] = ""
    control_text: ClassVar[str] = ""

    def expression(self, ocp):
        ctrl = ocp.ctrl
        if ctrl.kind != self.control_kind:
            raise InputError(f"objective {self.kind} needs the {self.control_text} control "
                             "model")
        return (ocp.traj.quadrature(lambda x, w: ctrl.fuel_rate(w)),
                max(ocp.velocity_scale, 1e-6))


@dataclass(frozen=True)
class FuelL1(_Fuel):
    kind: ClassVar[str] = "fuel-l1"
    control_kind: ClassVar[str] = "l1"
    control_text: ClassVar[str] = "per-axis (a+, a-)"


@dataclass(frozen=True)
class FuelL2(_Fuel):
    kind: ClassVar[str] = "fuel-l2"
    control_kind: ClassVar[str] = "l2"
    control_text: ClassVar[str] = "gimballed (a, sigma)"


@dataclass(frozen=True)
class Energy(ObjectiveTerm):
    kind: ClassVar[str] = "energy"
    unit: ClassVar[str] = "m^2/s^3"

    def expression(self, ocp):
        ctrl = ocp.ctrl
        ref = max(ocp.velocity_scale, 1e-6) ** 2 / ocp.duration_guess
        return ocp.traj.quadrature(lambda x, w: ca.sumsqr(ctrl.accel(w))), ref


@dataclass(frozen=True)
class Time(ObjectiveTerm):
    kind: ClassVar[str] = "time"
    unit: ClassVar[str] = "s"

    def expression(self, ocp):
        return ocp.traj.T, ocp.duration_guess


@dataclass(frozen=True)
class Mayer(ObjectiveTerm):
    """``sign * x_N[block]`` (a scalar block of the model's final state), scaled by the
    block's typical scale."""

    block: str = ""
    sign: float = 1.0
    kind: ClassVar[str] = "mayer"

    def expression(self, ocp):
        d = ocp.model.description
        if not d.has(self.block) or d.vector_of(self.block) != "x":
            raise InputError(f"objective term on the final {self.block!r}: the model "
                             f"{d.name!r} has no such state block")
        value = d.get(self.block, x=ocp.traj.X[-1])
        if value.numel() != 1:
            raise InputError(f"objective term on the final {self.block!r}: not a scalar block")
        return self.sign * value, d.block(self.block).scale


#: the problem files' objective kinds -> classes
OBJECTIVE_TYPES: dict[str, type[ObjectiveTerm]] = {
    cls.kind: cls for cls in (FuelL1, FuelL2, Energy, Time)
}


def terms_from_weights(weights: dict[str, float]) -> tuple[ObjectiveTerm, ...]:
    """Typed terms from ``{kind: weight}`` (the problem file's objective)."""
    out = []
    for kind, weight in weights.items():
        if kind not in OBJECTIVE_TYPES:
            raise InputError(f"objective kind {kind!r} is not one of {list(OBJECTIVE_TYPES)}")
        out.append(OBJECTIVE_TYPES[kind](weight=float(weight)))
    return tuple(out)
