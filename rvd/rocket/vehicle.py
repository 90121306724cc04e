r"""Rocket vehicle files (``models/vehicles/rocket_*.toml``) -> validated :class:`RocketVehicle`.

.. code-block:: toml

    kind = "rocket_vehicle"
    name = "rocket_sounding"
    description = "..."                     # optional
    source = "..."                          # where the numbers come from, or "illustrative"
    [mass]
    total_kg = 1100.0                       # at ignition
    propellant_kg = 700.0                   # < total_kg
    [inertia]                               # principal moments about the CM, body axes
    full_kg_m2 = [Ixx, Iyy, Izz]            # at ignition: positive, I1 + I2 >= I3
    empty_kg_m2 = [Ixx, Iyy, Izz]           # at burnout (linear in the mass in between)
    [propulsion]
    exhaust_velocity_m_s = 2300.0           # V_e (4.2-15)
    mass_flow_kg_s = 35.0                   # constant mass flow ...
    burn_time_s = 20.0                      # ... for burn_time_s
    # or: thrust_curve = [[t_s, mass_flow_kg_s], ...]   (linear in between; from t = 0)
    exit_pressure_pa = 50000.0              # p_e (pressure thrust (p_e - p_a) A_e)
    exit_area_m2 = 0.05
    nozzle_exit_m = [-3.5, 0.0, 0.0]        # centre of mass flow r_e from the CM (y, z:
                                            # thrust misalignment)
    max_gimbal_deg = 5.0                    # thrust-vector control range (0: none)
    [aerodynamics]                          # optional (none: no aerodynamic loads)
    reference_area_m2, reference_length_m, axial_force_coefficient,
    normal_force_slope_per_rad, center_of_pressure_x_m (from the CM, body x),
    pitch_damping_coefficient_per_rad (C_mq, <= 0)

Checks: every key (unknown keys refused); masses positive, propellant below the total mass;
mass flow never negative; the propellant a thrust curve burns not above the propellant mass;
principal inertia positive with the triangle inequality (a positive-definite inertia of a real
body), empty inertia not above full.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rvd.datafile import read_toml
from rvd.errors import InputError
from rvd.rocket.files import Reader

__all__ = ["RocketVehicle", "load_rocket_vehicle", "parse_rocket_vehicle"]

#: relative slack of the triangle inequality and of the burned-propellant check (round-off of
#: a file's decimal numbers)
TOLERANCE = 1e-9


@dataclass(frozen=True)
class RocketVehicle:
    """A rocket's data, SI. ``mass_flow_table`` is ``(n, 2)``: times [s] from ignition and
    mass flow [kg/s], linear in between, zero after the last time."""

    name: str
    source: str
    path: str
    total_mass_kg: float
    propellant_mass_kg: float
    inertia_full: np.ndarray
    inertia_empty: np.ndarray
    exhaust_velocity_m_s: float
    mass_flow_table: np.ndarray
    exit_pressure_pa: float
    exit_area_m2: float
    nozzle_exit_m: np.ndarray
    max_gimbal_rad: float
    reference_area_m2: float = 0.0
    reference_length_m: float = 1.0
    axial_force_coefficient: float = 0.0
    normal_force_slope_per_rad: float = 0.0
    center_of_pressure_x_m: float = 0.0
    pitch_damping_coefficient_per_rad: float = 0.0

    @property
    def empty_mass_kg(self) -> float:
        return self.total_mass_kg - self.propellant_mass_kg

    @property
    def burn_time_s(self) -> float:
        return float(self.mass_flow_table[-1, 0])

    @property
    def burned_propellant_kg(self) -> float:
        t, m = self.mass_flow_table[:, 0], self.mass_flow_table[:, 1]
        return float(np.sum(0.5 * (m[1:] + m[:-1]) * np.diff(t)))

    def parameters(self) -> dict:
        """The vehicle blocks of :data:`rvd.rocket.eom.PARAMETER_BLOCKS`."""
        return {
            "exhaust_velocity": self.exhaust_velocity_m_s,
            "exit_pressure": self.exit_pressure_pa, "exit_area": self.exit_area_m2,
            "r_exit_body": self.nozzle_exit_m, "mass_full": self.total_mass_kg,
            "mass_empty": self.empty_mass_kg, "inertia_full": self.inertia_full,
            "inertia_empty": self.inertia_empty, "reference_area": self.reference_area_m2,
            "reference_length": self.reference_length_m,
            "axial_force_coefficient": self.axial_force_coefficient,
            "normal_force_slope": self.normal_force_slope_per_rad,
            "x_center_of_pressure": self.center_of_pressure_x_m,
            "pitch_damping_coefficient": self.pitch_damping_coefficient_per_rad,
        }


def _inertia(r: Reader, key: str) -> np.ndarray:
    arr = r.array(key, shape=(3,))
    if not np.all(arr > 0):
        raise r.fail(key, f"the inertia must be positive definite: principal moments must be "
                          f"> 0, got {arr.tolist()}")
    big = arr.max()
    if arr.sum() - big < big * (1 - TOLERANCE):
        raise r.fail(key, f"principal moments {arr.tolist()} violate the triangle inequality "
                          "I1 + I2 >= I3 (no rigid body has them)")
    return arr


def parse_rocket_vehicle(data: dict, path: str = "<string>") -> RocketVehicle:
    """A :class:`RocketVehicle` from a parsed TOML document (module text)."""
    top = Reader(data, path)
    kind = top.text("kind", "rocket_vehicle")
    if kind != "rocket_vehicle":
        raise top.fail("kind", f"must be 'rocket_vehicle' for a rocket vehicle file, got "
                               f"{kind!r}")
    name = top.text("name")
    top.text("description", "")
    source = top.text("source")
    m = top.table("mass")
    total = m.number("total_kg", lo=0, lo_open=True, hi=1e7, unit="kg")
    prop = m.number("propellant_kg", lo=0, hi=1e7, unit="kg")
    if prop >= total:
        raise m.fail("propellant_kg", f"{prop:g} kg is not below mass.total_kg = {total:g} kg "
                                      "(the structure must have mass)")
    m.done()
    i = top.table("inertia")
    full = _inertia(i, "full_kg_m2")
    empty = _inertia(i, "empty_kg_m2")
    if np.any(empty > full * (1 + TOLERANCE)):
        raise i.fail("empty_kg_m2", f"{empty.tolist()} exceeds inertia.full_kg_m2 "
                                    f"{full.tolist()}: burning propellant cannot add inertia")
    i.done()
    pr = top.table("propulsion")
    ve = pr.number("exhaust_velocity_m_s", lo=0, lo_open=True, hi=2e4, unit="m/s")
    if pr.has("thrust_curve"):
        for k in ("mass_flow_kg_s", "burn_time_s"):
            if pr.has(k):
                raise pr.fail(k, "give either thrust_curve or mass_flow_kg_s with burn_time_s, "
                                 "not both")
        table = pr.array("thrust_curve", shape=(None, 2))
        if table.shape[0] < 2:
            raise pr.fail("thrust_curve", "needs at least two rows [t_s, mass_flow_kg_s]")
        if table[0, 0] != 0.0 or np.any(np.diff(table[:, 0]) <= 0):
            raise pr.fail("thrust_curve", "times must start at 0 and increase strictly")
        if np.any(table[:, 1] < 0):
            k = int(np.argmax(table[:, 1] < 0))
            raise pr.fail("thrust_curve", f"negative mass flow {table[k, 1]:g} kg/s at t = "
                                          f"{table[k, 0]:g} s (mass flow must be >= 0)")
    else:
        mdot = pr.number("mass_flow_kg_s", unit="kg/s")
        if mdot < 0:
            raise pr.fail("mass_flow_kg_s", f"negative mass flow {mdot:g} kg/s (must be > 0)")
        if mdot == 0:
            raise pr.fail("mass_flow_kg_s", "must be > 0")
        tb = pr.number("burn_time_s", lo=0, lo_open=True, hi=1e5, unit="s")
        table = np.array([[0.0, mdot], [tb, mdot]])
    pe = pr.number("exit_pressure_pa", 0.0, lo=0, hi=1e8, unit="Pa")
    ae = pr.number("exit_area_m2", 0.0, lo=0, hi=1e3, unit="m^2")
    exit_m = pr.array("nozzle_exit_m", shape=(3,), lo=-1e3, hi=1e3)
    if exit_m[0] >= 0:
        raise pr.fail("nozzle_exit_m", f"x = {exit_m[0]:g} m: the nozzle exit must be aft of "
                                       "the centre of mass (x < 0)")
    gimbal = pr.number("max_gimbal_deg", 0.0, lo=0, hi=30, unit="deg")
    pr.done()
    veh = dict(name=name, source=source, path=str(path), total_mass_kg=total,
               propellant_mass_kg=prop, inertia_full=full, inertia_empty=empty,
               exhaust_velocity_m_s=ve, mass_flow_table=table, exit_pressure_pa=pe,
               exit_area_m2=ae, nozzle_exit_m=exit_m, max_gimbal_rad=np.radians(gimbal))
    a = top.table("aerodynamics", required=False)
    if a is not None:
        veh.update(
            reference_area_m2=a.number("reference_area_m2", lo=0, hi=1e3, unit="m^2"),
            reference_length_m=a.number("reference_length_m", lo=0, lo_open=True, hi=1e3,
                                        unit="m"),
            axial_force_coefficient=a.number("axial_force_coefficient", lo=0, hi=10),
            normal_force_slope_per_rad=a.number("normal_force_slope_per_rad", lo=0, hi=100),
            center_of_pressure_x_m=a.number("center_of_pressure_x_m", lo=-1e3, hi=1e3,
                                            unit="m"),
            pitch_damping_coefficient_per_rad=a.number("pitch_damping_coefficient_per_rad",
                                                       0.0, lo=-1e4, hi=0.0))
        a.done()
    top.done()
    vehicle = RocketVehicle(**veh)
    burned = vehicle.burned_propellant_kg
    if burned > prop * (1 + TOLERANCE):
        raise InputError(f"{path}: propulsion: the mass flow burns {burned:g} kg, more than "
                         f"mass.propellant_kg = {prop:g} kg")
    return vehicle


def rocket_vehicles_dir() -> Path:
    from rvd.gravity import models_dir

    return models_dir() / "vehicles"


def load_rocket_vehicle(ref: str | Path, relative_to: Path | None = None) -> RocketVehicle:
    """Load a rocket vehicle: a bare name (``rocket_sounding``: ``models_dir()/vehicles/
    <name>.toml``) or a path (relative ones against ``relative_to``)."""
    text = str(ref)
    if isinstance(ref, str) and not text.endswith(".toml") and "/" not in text \
            and "\\" not in text:
        path = rocket_vehicles_dir() / f"{text}.toml"
    else:
        path = Path(ref)
        if relative_to is not None and not path.is_absolute():
            path = relative_to / path
    return parse_rocket_vehicle(read_toml(path, "rocket vehicle"), str(path))
