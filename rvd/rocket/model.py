"""Registry hook of the rigid variable-mass rocket model (Cornelisse ch. 4).

Models: ``rocket_rigid`` (19 states: the book's 18 with the mass; central + J2 gravity),
``rocket_rigid_quat`` (the quaternion alternative, 14 states), ``rocket_rigid_uniform``
(homogeneous gravity), ``rocket_ascent_flat`` (the point-mass ascent of :mod:`rvd.rocket.ascent`).
Functions: their ``f`` and invariants, and the frames and kinematics of
:mod:`rvd.rocket.frames` / :mod:`rvd.rocket.eom` (A_G, A_HG, A_VH, Euler angles and rates,
the horizon rate, the orthogonality monitor (4.1-17), latitude and longitude (4.3-12)).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import casadi as ca

_SRC = "cornelisse_rigid_rocket_eom_ch4"


@functools.cache
def _model(kind: str, attitude: str):
    from rvd.rocket import eom

    return eom.rigid_rocket_model(kind, attitude)


@functools.cache
def _ascent():
    from rvd.rocket import ascent

    return ascent.ascent_flat_model()


def registry_models() -> dict[str, Callable]:
    """Model name -> zero-argument builder (cached)."""
    return {
        "rocket_rigid": lambda: _model("spherical", "dcm"),
        "rocket_rigid_quat": lambda: _model("spherical", "quaternion"),
        "rocket_rigid_uniform": lambda: _model("uniform", "dcm"),
        "rocket_ascent_flat": _ascent,
    }


def _frames_function(name: str) -> ca.Function:
    from rvd.rocket import eom
    from rvd.rocket import frames as rf

    sx = ca.SX.sym
    if name == "rvd_rocket_C_ecef_from_eci":
        h = sx("greenwich_angle")
        return ca.Function(name, [h], [rf.C_ecef_from_eci(h)], ["greenwich_angle"],
                           ["C_ecef_from_eci"])
    if name == "rvd_rocket_C_ned_from_ecef":
        lat, lon = sx("latitude"), sx("longitude")
        return ca.Function(name, [lat, lon], [rf.C_ned_from_ecef(lat, lon)],
                           ["latitude", "longitude"], ["C_ned_from_ecef"])
    if name == "rvd_rocket_C_body_from_ned":
        y, pch, b = sx("yaw"), sx("pitch"), sx("bank")
        return ca.Function(name, [y, pch, b], [rf.C_body_from_ned(y, pch, b)],
                           ["yaw", "pitch", "bank"], ["C_body_from_ned"])
    if name == "rvd_rocket_euler_angles":
        C = sx("C_body_from_ned", 3, 3)
        return ca.Function(name, [C], [rf.euler_angles_from_dcm(C)], ["C_body_from_ned"],
                           ["yaw_pitch_bank_cos_pitch"])
    if name == "rvd_rocket_euler_rates":
        a, w = sx("yaw_pitch_bank", 3), sx("omega_body_ned_body", 3)
        return ca.Function(name, [a, w], [eom.euler_rates(a, w)],
                           ["yaw_pitch_bank", "omega_body_ned_body"], ["yaw_pitch_bank_rate"])
    if name == "rvd_rocket_horizon_rate":
        r, v, we = sx("r_cm_eci", 3), sx("v_cm_eci", 3), sx("omega_earth")
        return ca.Function(name, [r, v, we], [eom.horizon_rate_ned(r, v, we)],
                           ["r_cm_eci", "v_cm_eci", "omega_earth"], ["omega_ned_eci_ned"])
    if name == "rvd_rocket_orthogonality_error":
        C = sx("C_body_from_eci", 3, 3)
        return ca.Function(name, [C], [rf.orthogonality_error(C)], ["C_body_from_eci"],
                           ["orthogonality_error"])
    if name == "rvd_rocket_latitude_longitude":
        r = sx("r_cm_ecef", 3)
        return ca.Function(name, [r], [rf.latitude_longitude(r)], ["r_cm_ecef"],
                           ["radius_latitude_longitude"])
    raise KeyError(name)  # pragma: no cover - internal names only


def registry_entries() -> list[tuple]:
    """``(name, build, description, source, model_name, units)`` for every Function."""
    out = []
    for model_name, kind, att, text in (
            ("rocket_rigid", "spherical", "dcm", "direction cosines, central + J2 gravity"),
            ("rocket_rigid_quat", "spherical", "quaternion", "quaternion, central + J2 gravity"),
            ("rocket_rigid_uniform", "uniform", "dcm", "direction cosines, homogeneous gravity")):
        build = functools.partial(lambda k, a: _model(k, a).f, kind, att)
        out.append((f"rvd_{model_name}_xdot", build,
                    f"rigid variable-mass rocket, {text}, f(x, u, p) (model {model_name})",
                    f"{_SRC} Eqs. (4.2-52), (4.2-53), (4.2-58a-f), (4.3-6), (4.3-9)",
                    model_name, {}))
        inv = functools.partial(lambda k, a: _model(k, a).invariants[0].function, kind, att)
        if att == "dcm":
            out.append((f"rvd_{model_name}_orthogonality_residual", inv,
                        f"invariant of model {model_name}: upper triangle of A_V A_V^T - U",
                        f"{_SRC} Eq. (4.1-17)", model_name, {"orthogonality_residual": "1"}))
        else:
            out.append((f"rvd_{model_name}_quat_norm_error", inv,
                        f"invariant of model {model_name}: q.q - 1",
                        f"{_SRC}: quaternion alternative to (4.3-6)", model_name,
                        {"quat_norm_error": "1"}))
    out.append(("rvd_rocket_ascent_flat_xdot", lambda: _ascent().f,
                "point-mass ascent, flat Earth, vacuum, pitch control (model rocket_ascent_flat)",
                f"{_SRC} Eqs. (4.2-52), (4.2-58a-c) in the vertical plane", "rocket_ascent_flat",
                {}))
    frames = [
        ("rvd_rocket_C_ecef_from_eci", "A_G = R_3(H_G): inertial -> rotating geocentric",
         "(4.1-5)-(4.1-7)", {"greenwich_angle": "rad", "C_ecef_from_eci": "1"}),
        ("rvd_rocket_C_ned_from_ecef", "A_HG: rotating geocentric -> north-east-down",
         "(4.1-8), (4.1-9)", {"latitude": "rad", "longitude": "rad", "C_ned_from_ecef": "1"}),
        ("rvd_rocket_C_body_from_ned", "A_VH = R_1(bank) R_2(pitch) R_3(yaw)",
         "(4.1-10), (4.1-11)", {"yaw": "rad", "pitch": "rad", "bank": "rad",
                                "C_body_from_ned": "1"}),
        ("rvd_rocket_euler_angles", "yaw, pitch, bank and cos(pitch) of A_VH (singular at "
         "cos(pitch) = 0)", "(4.1-11) inverted (rigid_rocket.md §3c)",
         {"C_body_from_ned": "1", "yaw_pitch_bank_cos_pitch": "rad (0:3), 1 (3)"}),
        ("rvd_rocket_euler_rates", "Euler-angle rates from the body rate relative to NED",
         "(4.3-25)-(4.3-27)", {"yaw_pitch_bank": "rad", "omega_body_ned_body": "rad/s",
                               "yaw_pitch_bank_rate": "rad/s"}),
        ("rvd_rocket_horizon_rate", "angular velocity of the NED frame, NED axes",
         "reconstructed §7 of rigid_rocket.md (the lost (4.3-13)-(4.3-23))",
         {"r_cm_eci": "m", "v_cm_eci": "m/s", "omega_earth": "rad/s",
          "omega_ned_eci_ned": "rad/s"}),
        ("rvd_rocket_orthogonality_error", "max |A_V A_V^T - U|, the integration monitor",
         "(4.1-17)", {"C_body_from_eci": "1", "orthogonality_error": "1"}),
        ("rvd_rocket_latitude_longitude", "geocentric distance, latitude and longitude",
         "(4.3-11), (4.3-12)", {"r_cm_ecef": "m", "radius_latitude_longitude":
                                "m (0), rad (1:3)"}),
    ]
    for name, text, eqs, units in frames:
        out.append((name, functools.partial(_frames_function, name), text,
                    f"{_SRC} Eqs. {eqs}", None, units))
    return out
