"""The approach problem as typed, frozen objects in SI units (what ``rvd.config`` builds from
an ``ocp/*.toml`` file, and what :mod:`rvd.approach` solves; the OCP layer never reads the
file schema).

:class:`Problem` holds the target orbit, dynamics model, horizon (with its transcription
method), boundary states, thrust limit, objective weights, typed path constraints
(:mod:`rvd.approach.constraints`), waypoints, verification tolerances and the solver.

:data:`SOLVER_OPTION_RANGES` bounds the solver options a problem may carry and
:func:`check_solver_options` enforces them (the config layer when it reads ``[solver]``, and
:func:`rvd.approach.solve.solver_for` whenever a solver is made), so that no out-of-range
value reaches IPOPT (which would print its option help on stdout and fail).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from rvd.approach.constraints import PathConstraint
from rvd.errors import InputError

__all__ = ["SOLVER_OPTION_RANGES", "Horizon", "Problem", "TargetOrbit", "Waypoint",
           "check_solver_options"]

#: solver option -> (type, smallest, largest) accepted for every solver. ``print_level``:
#: IPOPT's own range (0..12; fatrop takes the same integer, HiGHS and Clarabel read it as
#: on/off). ``tol``: below 1e-14 no solver converges in double precision, above 1e-2 an
#: "optimal" point is not one. ``max_iter``: IPOPT's counter is a C int; a million
#: iterations of these problems is hours.
SOLVER_OPTION_RANGES: dict[str, tuple[type, float, float]] = {
    "max_iter": (int, 1, 1_000_000),
    "tol": (float, 1e-14, 1e-2),
    "print_level": (int, 0, 12),
}


def check_solver_options(options: dict[str, Any], prefix: str = "solver.") -> None:
    """Refuse (:class:`InputError` naming ``prefix + key``) a solver option that is unknown,
    of the wrong type or outside :data:`SOLVER_OPTION_RANGES`."""
    for key, value in options.items():
        if key not in SOLVER_OPTION_RANGES:
            raise InputError(f"{prefix}{key} is not a solver option rvd passes on (known: "
                             f"{sorted(SOLVER_OPTION_RANGES)})")
        kind, low, high = SOLVER_OPTION_RANGES[key]
        is_int = isinstance(value, int) and not isinstance(value, bool)
        ok_type = is_int if kind is int else (is_int or isinstance(value, float))
        if not ok_type:
            raise InputError(f"{prefix}{key} must be {'an integer' if kind is int else 'a number'}"
                             f", got {value!r}")
        if not (math.isfinite(value) and low <= value <= high):
            raise InputError(f"{prefix}{key} = {value!r} is outside [{low:g}, {high:g}]")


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
    solver: str = "auto"  # a file's default too ([solver] name)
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
