r"""Aircraft files (``models/aircraft/*.toml``) -> a validated :class:`Aircraft`, SI, and the
parameter vector ``p`` of the flat-Earth model (:mod:`rvd.sins.equations`).

.. code-block:: toml

    name = "navion"
    description = "..."                 # optional
    source = "Nelson (1998) ..."        # where the numbers come from (required)
    [mass]
    mass_kg = 1247.38
    Jx_kg_m2 = 1420.90                  # body-axis moments and the xz product of inertia
    Jy_kg_m2 = 4067.45                  #   (J of lovren_pieper_1997 Eq. (2), xz symmetry)
    Jz_kg_m2 = 4786.04
    Jxz_kg_m2 = 0.0
    [geometry]
    wing_area_m2 = 17.0942
    span_m = 10.1803
    chord_m = 1.7374                    # mean geometric chord c-bar
    [propulsion]
    max_thrust_n = 4000.0               # F_T = max_thrust_n * throttle along +x_body
    [limits]
    CL_max = 1.4                        # stall: a trim needing more lift is refused
    alpha_max_deg = 20.0                # |alpha| of a trim (the paper: valid below ~20 deg)
    aileron_max_deg = 20.0              # |delta_a|, |delta_e|, |delta_r| of a trim
    elevator_max_deg = 25.0
    rudder_max_deg = 25.0
    [aero]
    speed_ref_m_s = 53.645              # V_ref of the speed derivatives (nu = V/V_ref - 1)
    CD0 = 0.05 ...                      # every name of AERO_COEFFICIENTS, per rad

Every coefficient of :data:`AERO_COEFFICIENTS` must be given (a missing one is an
:class:`InputError` naming it; write 0 for a derivative the source does not give).
``CL``: lift, ``Cl``: rolling moment (case matters), ``CM`` pitching, ``CN`` yawing; suffixes
``alpha``, ``beta`` (per rad), ``V`` (:math:`V_{ref}\,\partial C/\partial V`), ``p``, ``q``,
``r``, ``adot``, ``bdot`` (per unit of :math:`b\omega_x/2V`, :math:`\bar c\omega_y/2V`,
:math:`b\omega_z/2V`, :math:`\bar c\dot\alpha/2V`, :math:`b\dot\beta/2V`), ``da``, ``de``,
``dr`` (per rad of aileron, elevator, rudder).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rvd.datafile import read_toml
from rvd.errors import InputError
from rvd.modeling import Block

__all__ = ["AERO_COEFFICIENTS", "PARAMETER_BLOCKS", "Aircraft", "aircraft_names",
           "isa_density", "load_aircraft", "parse_aircraft", "resolve_aircraft_path"]

#: Standard gravity [m/s^2] (the flat-Earth model's constant g; CGPM 1901).
G0 = 9.80665

#: The coefficients of the linear build-up (sins_flat_earth.md §2.8), in parameter order.
AERO_COEFFICIENTS: tuple[str, ...] = (
    "CD0", "CD_alpha", "CD_V", "CD_q", "CD_adot", "CD_de",
    "CL0", "CL_alpha", "CL_V", "CL_q", "CL_adot", "CL_de",
    "CY_beta", "CY_bdot", "CY_p", "CY_r", "CY_da", "CY_dr",
    "Cl_beta", "Cl_bdot", "Cl_p", "Cl_r", "Cl_da", "Cl_dr",
    "CM0", "CM_alpha", "CM_V", "CM_q", "CM_adot", "CM_de",
    "CN_beta", "CN_bdot", "CN_p", "CN_r", "CN_da", "CN_dr",
)

_PHYSICAL = (
    ("mass", "kg", 1000.0, "aircraft mass m"),
    ("Jx", "kg m^2", 1000.0, "moment of inertia about x_body"),
    ("Jy", "kg m^2", 1000.0, "moment of inertia about y_body"),
    ("Jz", "kg m^2", 1000.0, "moment of inertia about z_body"),
    ("Jxz", "kg m^2", 100.0, "product of inertia J_xz (J_13 = -J_xz, lovren_pieper Eq. (2))"),
    ("wing_area", "m^2", 10.0, "wing area S"),
    ("span", "m", 10.0, "wing span b"),
    ("chord", "m", 1.0, "mean geometric chord c-bar"),
    ("max_thrust", "N", 1000.0, "thrust at full throttle, along +x_body through the CG"),
    ("speed_ref", "m/s", 50.0, "reference speed of the speed derivatives"),
    ("rho", "kg/m^3", 1.0, "air density (constant: flat-Earth model)"),
    ("g", "m/s^2", 10.0, "gravitational acceleration (constant, along +z_ned)"),
)

#: The blocks of the model's parameter vector p: the physical data, then the coefficients.
PARAMETER_BLOCKS: tuple[Block, ...] = (
    *(Block(n, 1, u, s, d) for n, u, s, d in _PHYSICAL),
    *(Block(c, 1, "1", 0.1, f"aerodynamic coefficient {c}") for c in AERO_COEFFICIENTS),
)
PARAMETER_NAMES: tuple[str, ...] = tuple(b.name for b in PARAMETER_BLOCKS)

_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


@dataclass(frozen=True)
class Aircraft:
    """One aircraft file, SI. ``aero`` maps every name of :data:`AERO_COEFFICIENTS` to its
    value; ``limits`` holds ``CL_max`` and the trim limits in radians."""

    name: str
    description: str
    source: str
    mass: float
    Jx: float
    Jy: float
    Jz: float
    Jxz: float
    wing_area: float
    span: float
    chord: float
    max_thrust: float
    speed_ref: float
    CL_max: float
    alpha_max: float
    aileron_max: float
    elevator_max: float
    rudder_max: float
    aero: dict = field(default_factory=dict)
    path: str = "<string>"

    def parameters(self, rho: float, g: float = G0) -> np.ndarray:
        """The model's parameter vector p (order of :data:`PARAMETER_BLOCKS`)."""
        phys = {"mass": self.mass, "Jx": self.Jx, "Jy": self.Jy, "Jz": self.Jz,
                "Jxz": self.Jxz, "wing_area": self.wing_area, "span": self.span,
                "chord": self.chord, "max_thrust": self.max_thrust,
                "speed_ref": self.speed_ref, "rho": float(rho), "g": float(g)}
        return np.array([phys[n] if n in phys else self.aero[n] for n in PARAMETER_NAMES])

    def with_aero(self, **changes: float) -> Aircraft:
        """A copy with some coefficients replaced (tests, sensitivity studies)."""
        unknown = set(changes) - set(AERO_COEFFICIENTS)
        if unknown:
            raise InputError(f"unknown coefficient(s) {sorted(unknown)}")
        import dataclasses

        return dataclasses.replace(self, aero={**self.aero, **changes})


def isa_density(altitude_m: float) -> float:
    r"""Air density of the ICAO/U.S. 1976 standard atmosphere in the troposphere [kg/m^3].

    Source: U.S. Standard Atmosphere 1976 (not in the seeds; the paper takes ρ constant, so
    the altitude only fixes that constant):
    :math:`\rho = \rho_0\,(1 - L h/T_0)^{g_0/(R L) - 1}`, :math:`\rho_0 = 1.225`,
    :math:`T_0 = 288.15` K, :math:`L = 0.0065` K/m, :math:`R = 287.05287` J/(kg K).
    Valid for 0 <= h <= 11 000 m (else :class:`InputError`).
    """
    h = float(altitude_m)
    if not (math.isfinite(h) and 0.0 <= h <= 11000.0):
        raise InputError(f"--altitude-m {altitude_m!r}: the standard troposphere model covers "
                         "0 to 11000 m")
    T0, L, R = 288.15, 0.0065, 287.05287
    return 1.225 * (1.0 - L * h / T0) ** (G0 / (R * L) - 1.0)


def _reader(data, path):
    from rvd.docking.vehicles import _Reader  # the vehicle files' key-checking reader

    return _Reader(data, path)


def parse_aircraft(data: dict, path: str = "<string>") -> Aircraft:
    """Validate a parsed aircraft document into an :class:`Aircraft` (errors name the key)."""
    from rvd.config import _read_description, _read_name

    top = _reader(data, "")
    name = _read_name(top)
    description = _read_description(top)
    source = " ".join(top.string("source").split())
    if not source or not source.isprintable():
        raise InputError("source must be printable text naming where the numbers come from")
    mass_t = top.table("mass")
    mass = mass_t.number("mass_kg", positive=True)
    Jx = mass_t.number("Jx_kg_m2", positive=True)
    Jy = mass_t.number("Jy_kg_m2", positive=True)
    Jz = mass_t.number("Jz_kg_m2", positive=True)
    Jxz = mass_t.number("Jxz_kg_m2")
    mass_t.done()
    if Jx * Jz - Jxz**2 <= 0:
        raise InputError(f"mass.Jxz_kg_m2 = {Jxz:g}: Jx Jz - Jxz^2 must be positive (the "
                         "inertia matrix is not positive-definite)")
    for a, b, c in ((Jx, Jy, Jz), (Jy, Jz, Jx), (Jz, Jx, Jy)):
        if a + b < c * (1 - 1e-9):
            raise InputError(f"mass: the moments Jx, Jy, Jz = {Jx:g}, {Jy:g}, {Jz:g} kg m^2 "
                             "violate the triangle inequality of a rigid body")
    geo = top.table("geometry")
    wing_area = geo.number("wing_area_m2", positive=True)
    span = geo.number("span_m", positive=True)
    chord = geo.number("chord_m", positive=True)
    geo.done()
    prop = top.table("propulsion")
    max_thrust = prop.number("max_thrust_n", positive=True)
    prop.done()
    lim = top.table("limits")
    CL_max = lim.number("CL_max", positive=True)
    angles = {}
    for key in ("alpha_max_deg", "aileron_max_deg", "elevator_max_deg", "rudder_max_deg"):
        value = lim.number(key, positive=True)
        if value > 90:
            raise InputError(f"limits.{key} = {value:g} must be at most 90 deg")
        angles[key] = math.radians(value)
    lim.done()
    aero_t = top.table("aero")
    speed_ref = aero_t.number("speed_ref_m_s", positive=True)
    aero = {}
    for c in AERO_COEFFICIENTS:
        if not aero_t.has(c):
            raise InputError(f"missing aerodynamic derivative aero.{c} (every coefficient of "
                             "the build-up must be given; write 0 for one the source omits)")
        aero[c] = aero_t.number(c)
    aero_t.done()
    top.done()
    if aero["CL_alpha"] <= 0:
        raise InputError(f"aero.CL_alpha = {aero['CL_alpha']:g} must be positive")
    return Aircraft(name=name, description=description, source=source, mass=mass, Jx=Jx,
                    Jy=Jy, Jz=Jz, Jxz=Jxz, wing_area=wing_area, span=span, chord=chord,
                    max_thrust=max_thrust, speed_ref=speed_ref, CL_max=CL_max,
                    alpha_max=angles["alpha_max_deg"], aileron_max=angles["aileron_max_deg"],
                    elevator_max=angles["elevator_max_deg"],
                    rudder_max=angles["rudder_max_deg"], aero=aero, path=path)


def aircraft_dir() -> Path:
    """``models_dir()/aircraft``: where a bare aircraft name is looked up."""
    from rvd.gravity import models_dir

    return models_dir() / "aircraft"


def aircraft_names() -> list[str]:
    """Bare names of the shipped aircraft files."""
    folder = aircraft_dir()
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def resolve_aircraft_path(value: str | Path) -> Path:
    """A path (``.toml`` or with a separator) as given; a bare name as
    ``models_dir()/aircraft/<name>.toml``."""
    if isinstance(value, str) and not value.endswith(".toml") and "/" not in value \
            and "\\" not in value:
        if not _NAME.fullmatch(value):
            raise InputError(f"aircraft {value!r} is neither a name nor a path to a .toml file")
        path = aircraft_dir() / f"{value}.toml"
        if not path.is_file():
            raise InputError(f"no shipped aircraft {value!r} (shipped: "
                             f"{', '.join(aircraft_names()) or 'none'})")
        return path
    return Path(value)


def load_aircraft(value: str | Path) -> Aircraft:
    """Read and validate an aircraft file (a path, or a bare shipped name such as
    ``navion``); every error is an :class:`InputError` naming the file and the key."""
    path = resolve_aircraft_path(value)
    data = read_toml(path, "aircraft")
    try:
        return parse_aircraft(data, str(path))
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
