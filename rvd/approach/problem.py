"""The approach problem as typed, frozen objects in SI units (what ``rvd.config`` builds from
an ``ocp/*.toml`` file, and what :mod:`rvd.approach` solves; the OCP layer never reads the
file schema).

:class:`Problem` holds the target orbit, dynamics model, horizon (with its transcription
method), boundary states, thrust limit, objective weights, typed path constraints
(:mod:`rvd.approach.constraints`), waypoints, verification tolerances and the solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from rvd.approach.constraints import PathConstraint

__all__ = ["Horizon", "Problem", "TargetOrbit", "Waypoint"]


@dataclass(frozen=True)
class TargetOrbit:
    semi_major_axis_m: float
    eccentricity: float
    inclination_rad: float
    raan_rad: float
    arg_perigee_rad: float
    true_anomaly_rad: float
    gravity: str
    gravity_degree: int | None = None

    @property
    def circular(self) -> bool:
        return self.eccentricity == 0.0


@dataclass(frozen=True)
class Horizon:
    duration_s: float | None  # fixed final time, or None (free: objective "time")
    max_duration_s: float | None
    min_duration_s: float
    intervals: int
    method: str
    degree: int
    control: str
    integrator: str
    substeps: int

    @property
    def free(self) -> bool:
        return self.duration_s is None


@dataclass(frozen=True)
class Waypoint:
    time_s: float
    position_m: tuple[float, float, float]
    velocity_m_s: tuple[float, float, float] | None
    index: int


@dataclass(frozen=True)
class Problem:
    name: str
    description: str
    source: str
    target: TargetOrbit
    model: str
    horizon: Horizon
    initial_position_m: tuple[float, float, float]
    initial_velocity_m_s: tuple[float, float, float]
    final_position_m: tuple[float, float, float]
    final_velocity_m_s: tuple[float, float, float]
    max_accel_m_s2: float
    thrust_limit: str
    objective_weights: dict[str, float]
    constraints: tuple[PathConstraint, ...] = ()
    waypoints: tuple[Waypoint, ...] = ()
    solver: str = "ipopt"
    solver_options: dict[str, Any] = field(default_factory=dict)
    initial_guess: str = "straight-line"
    verification_model: str = "nonlinear"
    position_tolerance_m: float = 1.0
    velocity_tolerance_m_s: float = 1e-2

    @property
    def objective_terms(self) -> tuple:
        """The objective as typed terms (:mod:`rvd.approach.objectives`)."""
        from rvd.approach.objectives import terms_from_weights

        return terms_from_weights(self.objective_weights)

    @property
    def objective_kind(self) -> str:
        if len(self.objective_weights) == 1:
            return next(iter(self.objective_weights))
        return "weighted"
