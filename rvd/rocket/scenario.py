r"""Rocket scenario files (``models/scenarios/rocket_*.toml``): a launch, its environment,
a steering law and what ends the run.

``rvd simulate`` recognises a rocket scenario by its top-level ``[rocket]`` table (docking
scenarios have none).

.. code-block:: toml

    [rocket]
    vehicle = "rocket_sounding"          # models/vehicles/<name>.toml, or a path (.toml)
    description = "..."                  # optional
    [launch]
    latitude_deg = 67.9                  # geocentric latitude of the pad
    longitude_deg = 21.1                 # geographic longitude (H_G = 0 at t = 0)
    altitude_m = 0.0
    azimuth_deg = 0.0                    # of the nose, from north towards east
    elevation_deg = 85.0                 # initial pitch above the horizon (90: vertical)
    [environment]
    earth = "round"                      # "round" or "flat" (fixed launch horizon, homogeneous
                                         #   gravity g0 = 9.80665 m/s^2, no rotation)
    gravity = "central"                  # "central" or "j2" (round Earth)
    rotation = true                      # Earth rotation (round Earth)
    atmosphere = true                    # false: vacuum
    [guidance]
    mode = "none"                        # "none" (unguided), "pitch_programme", "gravity_turn"
    time_s = [0, 10, 60]                 # pitch_programme: pitch above the horizon [deg],
    pitch_deg = [90, 80, 40]             #   linear in time; must cover the whole burn
    kick_time_s = 8.0                    # gravity_turn: vertical rise, then a pitch-over to
    kick_duration_s = 4.0                #   kick_pitch_deg, then the nose follows the
    kick_pitch_deg = 85.0                #   Earth-relative velocity
    natural_frequency_rad_s = 1.5        # attitude loop (guided modes): PD on the nose
    damping_ratio = 0.8                  #   direction, through the gimbal
    [run]
    stop = "apogee"                      # "burnout", "apogee" or "impact"
    max_time_s = 600.0
    step_s = 0.01                        # RK4 step
    output_step_s = 0.5                  # JSON/plot sampling
    orthogonality_tolerance = 1e-6       # max |A_V A_V^T - U| (4.1-17) before the run is
                                         #   declared failed (exit 3): step_s too large

What ends a run (``status``): ``burnout`` (end of the thrust curve, with ``stop =
"burnout"``), ``apogee`` (altitude rate through zero downwards, with ``stop = "apogee"``),
``impact`` (altitude through zero, always), ``time limit`` (``max_time_s``). All four are normal
ends (exit 0). Bad input is exit 2; an integration failure (a non-finite state, or the
orthogonality monitor (4.1-17) above ``orthogonality_tolerance``) is exit 3 and writes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rvd.datafile import read_toml
from rvd.errors import InputError
from rvd.rocket.files import Reader
from rvd.rocket.vehicle import RocketVehicle, load_rocket_vehicle

__all__ = ["RocketScenario", "is_rocket_document", "load_rocket_scenario",
           "parse_rocket_scenario"]

GUIDANCE_MODES = ("none", "pitch_programme", "gravity_turn")
STOPS = ("burnout", "apogee", "impact")


@dataclass(frozen=True)
class RocketScenario:
    path: str
    vehicle: RocketVehicle
    description: str
    latitude: float
    longitude: float
    altitude_m: float
    azimuth: float
    elevation: float
    earth: str
    gravity: str
    rotation: bool
    atmosphere: bool
    mode: str
    programme_t: np.ndarray | None
    programme_pitch: np.ndarray | None
    kick_time_s: float
    kick_duration_s: float
    kick_pitch: float
    natural_frequency: float
    damping_ratio: float
    stop: str
    max_time_s: float
    step_s: float
    output_step_s: float
    orthogonality_tolerance: float = 1e-6


def is_rocket_document(data) -> bool:
    """A parsed TOML document is a rocket file when it has a top-level ``[rocket]`` table."""
    return isinstance(data, dict) and isinstance(data.get("rocket"), dict)


def read_rocket_table(top: Reader, path: str) -> tuple[RocketVehicle, str]:
    """``(vehicle, description)`` of the ``[rocket]`` table of a rocket scenario or ascent
    problem: ``vehicle`` is a shipped vehicle name or a ``.toml`` path (relative to the
    file's folder); a vehicle file's error is reported under ``rocket.vehicle``."""
    rk = top.table("rocket")
    ref = rk.raw("vehicle")
    if not isinstance(ref, str) or not ref:
        raise rk.fail("vehicle", f"must be a vehicle name or a path to a .toml file, got {ref!r}")
    description = rk.text("description", "")
    rk.done()
    try:
        vehicle = load_rocket_vehicle(ref, Path(path).parent if ref.endswith(".toml") else None)
    except InputError as exc:
        raise InputError(f"{path}: rocket.vehicle: {exc}") from None
    return vehicle, description


def parse_rocket_scenario(data: dict, path: str = "<string>") -> RocketScenario:
    top = Reader(data, path)
    vehicle, description = read_rocket_table(top, path)
    la = top.table("launch")
    lat = la.number("latitude_deg", lo=-90, hi=90, unit="deg")
    lon = la.number("longitude_deg", lo=-360, hi=360, unit="deg")
    alt = la.number("altitude_m", 0.0, lo=0, hi=1e5, unit="m")
    azi = la.number("azimuth_deg", lo=-360, hi=360, unit="deg")
    elev = la.number("elevation_deg", lo=0, hi=90, unit="deg")
    la.done()
    env = top.table("environment", required=False) or Reader({}, path, "environment")
    earth = env.text("earth", "round", ("round", "flat"))
    grav = env.text("gravity", "central", ("central", "j2"))
    rotation = env.flag("rotation", earth == "round")
    atmosphere = env.flag("atmosphere", True)
    if earth == "flat":
        if grav != "central" and env.has("gravity"):
            raise env.fail("gravity", "a flat Earth has homogeneous gravity: leave it out")
        if rotation:
            raise env.fail("rotation", "a flat Earth does not rotate: set false or leave it out")
    env.done()
    gd = top.table("guidance")
    mode = gd.text("mode", choices=GUIDANCE_MODES)
    prog_t = prog_p = None
    kick_t = kick_d = 0.0
    kick_p = elev
    wn, zeta = 1.0, 0.8
    if mode != "none":
        if vehicle.max_gimbal_rad <= 0:
            raise gd.fail("mode", f"guidance {mode!r} steers with the gimbal, but the vehicle "
                                  f"{vehicle.name!r} has propulsion.max_gimbal_deg = 0")
        wn = gd.number("natural_frequency_rad_s", 1.0, lo=0, lo_open=True, hi=50)
        zeta = gd.number("damping_ratio", 0.8, lo=0, lo_open=True, hi=5)
    if mode == "pitch_programme":
        prog_t = gd.array("time_s", shape=(None,))
        prog_p = gd.array("pitch_deg", shape=(None,))
        if prog_t.size < 2 or prog_t.size != prog_p.size:
            raise gd.fail("pitch_deg", f"needs as many values as guidance.time_s (at least 2), "
                                       f"got {prog_p.size} and {prog_t.size}")
        if np.any(np.diff(prog_t) <= 0):
            raise gd.fail("time_s", "must increase strictly")
        if prog_t[0] > 0 or prog_t[-1] < vehicle.burn_time_s:
            raise gd.fail("time_s", f"the pitch programme covers [{prog_t[0]:g}, "
                                    f"{prog_t[-1]:g}] s, outside its table for part of the burn "
                                    f"[0, {vehicle.burn_time_s:g}] s: it must cover the burn")
        if np.any(np.abs(prog_p) > 90):
            raise gd.fail("pitch_deg", "pitch angles must be in [-90, 90] deg")
        prog_p = np.radians(prog_p)
    elif mode == "gravity_turn":
        kick_t = gd.number("kick_time_s", lo=0, hi=1e4, unit="s")
        kick_d = gd.number("kick_duration_s", lo=0, lo_open=True, hi=1e4, unit="s")
        kick_p = np.radians(gd.number("kick_pitch_deg", lo=0, hi=90, unit="deg"))
        if kick_t + kick_d >= vehicle.burn_time_s:
            raise gd.fail("kick_time_s", f"the pitch-over ends at {kick_t + kick_d:g} s, after "
                                         f"the burn ({vehicle.burn_time_s:g} s)")
    gd.done()
    rn = top.table("run", required=False) or Reader({}, path, "run")
    stop = rn.text("stop", "apogee", STOPS)
    tmax = rn.number("max_time_s", 600.0, lo=0, lo_open=True, hi=1e5, unit="s")
    step = rn.number("step_s", 0.01, lo=1e-4, hi=1.0, unit="s")
    out_step = rn.number("output_step_s", 0.5, lo=step, hi=1e3, unit="s")
    ortho_tol = rn.number("orthogonality_tolerance", 1e-6, lo=0, lo_open=True, hi=1.0)
    if tmax / step > 2e6:
        raise rn.fail("step_s", f"{tmax / step:.3g} steps: at most 2e6 (a larger step_s or a "
                                "smaller max_time_s)")
    rn.done()
    top.done()
    return RocketScenario(
        path=str(path), vehicle=vehicle, description=description, latitude=np.radians(lat),
        longitude=np.radians(lon), altitude_m=alt, azimuth=np.radians(azi),
        elevation=np.radians(elev), earth=earth, gravity=grav, rotation=rotation,
        atmosphere=atmosphere, mode=mode, programme_t=prog_t, programme_pitch=prog_p,
        kick_time_s=kick_t, kick_duration_s=kick_d, kick_pitch=float(kick_p),
        natural_frequency=wn, damping_ratio=zeta, stop=stop, max_time_s=tmax, step_s=step,
        output_step_s=out_step, orthogonality_tolerance=ortho_tol)


def load_rocket_scenario(path: str | Path) -> RocketScenario:
    return parse_rocket_scenario(read_toml(path, "rocket scenario"), str(path))
