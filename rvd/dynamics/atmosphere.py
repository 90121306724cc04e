r"""Atmospheric density for the drag terms of the two-vehicle 6-DOF set.

Source: henderson_1992_nasa_cr185676 Eqs. (4.3)-(4.6) use the density :math:`\rho_{atm}` in the
dynamic pressure :math:`\bar q = \tfrac12\rho_{atm}V_R^2` but give no atmosphere model ("Not in
report"). The model here is the piecewise-exponential table of Vallado, *Fundamentals of
Astrodynamics and Applications*, 4th ed. (2013), Table 8-4 (U.S. Standard Atmosphere 1976 /
CIRA-72), shipped as ``models/atmosphere/exponential.toml`` and read by
:func:`load_exponential_table`.

Deviation: Vallado's altitude is the height above the ellipsoid; :mod:`rvd.dynamics.sixdof`
passes the spherical altitude :math:`|X| - R_e`. Near the poles that reads up to
:math:`R_e f` ~ 21 km low, i.e. the density up to ~40 % high at 400 km, inside the factor-of-2
solar-activity spread an exponential model ignores anyway.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from rvd.datafile import read_toml
from rvd.errors import InputError
from rvd.gravity import models_dir

_VALLADO = "Vallado (2013), Fundamentals of Astrodynamics and Applications, 4th ed., Table 8-4"


@dataclass(frozen=True, eq=False)
class ExponentialAtmosphere:
    """A piecewise-exponential density table (band ``i`` from ``base_altitude_m[i]`` up to the
    next base; the last band extends upward without limit).

    Attributes:
        name: identifier of the table.
        source: citation of the numbers.
        base_altitude_m: (n,) strictly increasing band base altitudes h0 [m].
        density_kg_m3: (n,) density at each base rho0 [kg/m^3], positive.
        scale_height_m: (n,) scale height of each band H [m], positive.
    """

    name: str
    source: str
    base_altitude_m: np.ndarray
    density_kg_m3: np.ndarray
    scale_height_m: np.ndarray

    @property
    def bands(self) -> int:
        return int(self.base_altitude_m.size)


def _array(data: dict, key: str, path: Path) -> np.ndarray:
    if key not in data:
        raise InputError(f"atmosphere file {path}: missing key {key!r}")
    try:
        arr = np.array(data[key], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"atmosphere file {path}: {key} must be a list of numbers") from None
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"atmosphere file {path}: {key} must be a non-empty list of numbers")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"atmosphere file {path}: {key} must be finite")
    arr.setflags(write=False)
    return arr


def load_exponential_table(path: str | Path | None = None) -> ExponentialAtmosphere:
    """Read a piecewise-exponential atmosphere table (TOML).

    ``path`` defaults to ``models/atmosphere/exponential.toml`` (the folder of
    :func:`rvd.gravity.models_dir`). Keys: ``name``, ``source``, ``base_altitude_m``,
    ``density_kg_m3``, ``scale_height_m`` (equal-length lists, SI). Raises
    :class:`rvd.errors.InputError` naming what is wrong.
    """
    path = Path(path) if path is not None else models_dir() / "atmosphere" / "exponential.toml"
    data = read_toml(path, "atmosphere")
    allowed = {"name", "source", "base_altitude_m", "density_kg_m3", "scale_height_m"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise InputError(f"atmosphere file {path}: unknown key(s) {unknown}; allowed: "
                         f"{sorted(allowed)}")
    h0 = _array(data, "base_altitude_m", path)
    rho0 = _array(data, "density_kg_m3", path)
    scale = _array(data, "scale_height_m", path)
    if not (h0.size == rho0.size == scale.size):
        raise InputError(f"atmosphere file {path}: base_altitude_m, density_kg_m3 and "
                         f"scale_height_m have {h0.size}, {rho0.size}, {scale.size} entries")
    if np.any(np.diff(h0) <= 0):
        raise InputError(f"atmosphere file {path}: base_altitude_m must be strictly increasing")
    if np.any(rho0 <= 0) or np.any(scale <= 0):
        raise InputError(f"atmosphere file {path}: densities and scale heights must be positive")
    return ExponentialAtmosphere(name=str(data.get("name", path.stem)),
                                 source=str(data.get("source", str(path))),
                                 base_altitude_m=h0, density_kg_m3=rho0, scale_height_m=scale)


def exponential_density(altitude, table: ExponentialAtmosphere):
    r"""Density of a piecewise-exponential atmosphere at ``altitude`` [m] (symbolic or numeric).

    Source: Vallado (2013), Fundamentals of Astrodynamics and Applications, 4th ed., the
    exponential model of Table 8-4 (the numbers are ``table``'s); the density
    :math:`\rho_{atm}` of henderson_1992_nasa_cr185676 Eq. (4.6) (model Not in report).

    .. math::
        \rho(h) = \rho_{0,i}\,\exp\!\Big(-\frac{h - h_{0,i}}{H_i}\Big),\qquad
        i = \max\{\,j : h \ge h_{0,j}\,\}\ (\text{or } 0 \text{ if none})

    Below the first base the first band is used (extrapolated); above the last base the last
    band continues (Vallado's last row is "> 1000 km"). The band's constants are selected by a
    chain of ``ca.if_else`` on the altitude, then one exponential is evaluated: the function is
    smooth inside a band, with the table's small jumps (< 0.15 %) at the band bases.
    """
    h0 = table.base_altitude_m
    rho0 = table.density_kg_m3
    scale = table.scale_height_m
    base, log_rho, height = float(h0[0]), math.log(float(rho0[0])), float(scale[0])
    for i in range(1, table.bands):
        above = altitude >= float(h0[i])
        base = ca.if_else(above, float(h0[i]), base)
        log_rho = ca.if_else(above, math.log(float(rho0[i])), log_rho)
        height = ca.if_else(above, float(scale[i]), height)
    return ca.exp(log_rho - (altitude - base) / height)


@functools.cache
def default_table() -> ExponentialAtmosphere:
    """The shipped table (``models/atmosphere/exponential.toml``), read once."""
    return load_exponential_table()


def density_function(table: ExponentialAtmosphere | None = None) -> ca.Function:
    """``rvd_atmosphere_exponential_density``: altitude_m -> rho_kg_m3 (:func:`exponential_density`
    of ``table``, default the shipped Vallado table)."""
    table = default_table() if table is None else table
    h = ca.SX.sym("altitude_m")
    return ca.Function("rvd_atmosphere_exponential_density", [h],
                       [exponential_density(h, table)], ["altitude_m"], ["rho_kg_m3"])


def registry_entries() -> list[tuple]:
    """``(name, build, description, source, model_name, units)`` for every Function of this
    module."""
    return [
        ("rvd_atmosphere_exponential_density", density_function,
         "piecewise-exponential atmospheric density (Vallado Table 8-4)",
         f"{_VALLADO}; rho_atm of henderson_1992_nasa_cr185676 Eq. (4.6)", None,
         {"altitude_m": "m", "rho_kg_m3": "kg/m^3"}),
    ]
