"""Registry hook of the flat-Earth SINS / aircraft model (Lovren & Pieper 1997).

Models: ``aircraft_flat_earth`` (:func:`rvd.sins.equations.aircraft_model`) and
``sins_flat_earth_nav`` (:func:`rvd.sins.equations.navigation_model`). Functions: their
``f(x, u, p)``, the frame, gravity, sensor-error, term and rigid-body Functions of
:mod:`rvd.sins.equations`, and the automatic linear model ``rvd_sins_linear_model``
(:func:`rvd.sins.linearize.jacobian_function`).
"""

from __future__ import annotations

import functools

_SRC = "lovren_pieper_1997_sins_flat_earth"
_LIN_UNITS = ("SI in the paper's coordinates: rows/columns dV [m/s], dbeta, dalpha [rad], "
              "dp, dq, dr [rad/s], phi_x, phi_y, phi_z [rad]")


@functools.cache
def _aircraft():
    from rvd.sins.equations import aircraft_model

    return aircraft_model()


@functools.cache
def _nav():
    from rvd.sins.equations import navigation_model

    return navigation_model()


def _eq():
    from rvd.sins import equations

    return equations


def _jac():
    from rvd.sins.linearize import jacobian_function

    return jacobian_function()


def registry_models() -> dict:
    """Model name -> zero-argument builder (cached: the same object on every call)."""
    return {"aircraft_flat_earth": _aircraft, "sins_flat_earth_nav": _nav}


def registry_entries() -> list[tuple]:
    """``(name, build, description, source, model_name, units)`` for every Function."""
    k_gyro = "(rad/s)/(m/s^2) (columns 0:3), (rad/s)/(m/s^2)^2 (columns 3:8)"
    k_accel = "1 (columns 0:3), 1/(m/s^2) (columns 3:8)"
    return [
        ("rvd_aircraft_xdot", lambda: _aircraft().f,
         "rigid aircraft over a flat Earth, wind-axis force and body-axis moment equations, "
         "f(x, u, p) (model aircraft_flat_earth)",
         f"{_SRC} Eqs. (1)-(17), (35), (58), (77), (78)", "aircraft_flat_earth", {}),
        ("rvd_sins_nav_xdot", lambda: _nav().f,
         "flat-Earth strapdown mechanization driven by the measured specific force and body "
         "rate, f(x, u, p) (model sins_flat_earth_nav)",
         f"{_SRC} Eqs. (1), (7), (16), (17), (35), (58)", "sins_flat_earth_nav", {}),
        ("rvd_sins_C_wind_from_body", lambda: _eq().C_wind_from_body_function(),
         "body -> wind direction cosines from angle of attack and sideslip",
         f"{_SRC} C_b^w of (21) (exact; (48) is its small-angle form), digest R1", None,
         {"alpha": "rad", "beta": "rad", "C_wind_from_body": "1"}),
        ("rvd_sins_gravity_wind", lambda: _eq().gravity_wind_function(),
         "gravity in wind axes from alpha, beta and the 3-2-1 Euler angles",
         f"{_SRC} Eqs. (35), (58)", None,
         {"alpha": "rad", "beta": "rad", "euler_body_from_ned": "rad", "g": "m/s^2",
          "g_wind": "m/s^2"}),
        ("rvd_sins_gyro_error", lambda: _eq().sensor_error_function("gyro"),
         "g-sensitive drift of three body-aligned gyros (mass unbalance and compliance)",
         f"{_SRC} Eq. (28) (digest R14)", None,
         {"f_body": "m/s^2", "K_gyro": k_gyro, "eps_gyro": "rad/s"}),
        ("rvd_sins_accel_error", lambda: _eq().sensor_error_function("accel"),
         "error of three body-aligned accelerometers (scale factor, cross-axis, compliance)",
         f"{_SRC} Eq. (67) (digest R14)", None,
         {"f_body": "m/s^2", "K_accel": k_accel, "eps_accel": "m/s^2"}),
        ("rvd_aircraft_terms", lambda: _eq().terms_function(),
         "aircraft model terms: flow-angle rates (16d), coefficients, aerodynamic force "
         "(wind) and moment (body), thrust, specific force (body, wind), gravity (wind)",
         f"{_SRC} Eqs. (4)-(11), (16), (35); coefficient build-up of the digest §2.8",
         "aircraft_flat_earth",
         {"alpha_dot": "rad/s", "beta_dot": "rad/s", "C_force_wind": "1 (C_D, C_Y, C_L)",
          "C_moment_body": "1 (C_l, C_M, C_N)", "F_aero_wind": "N", "F_thrust_body": "N",
          "M_aero_body": "N m", "f_body": "m/s^2", "f_wind": "m/s^2", "g_wind": "m/s^2"}),
        ("rvd_aircraft_force_equations", lambda: _eq().force_equations_function(),
         "the force equation in body axes (1) (v-dot of the body velocity) and the residual of "
         "the wind-axis form (7) for a given state rate",
         f"{_SRC} Eqs. (1), (3), (4), (7), (45), (47)", "aircraft_flat_earth",
         {"vdot_body": "m/s^2", "residual_wind": "m/s^2"}),
        ("rvd_aircraft_omegadot", lambda: _eq().omegadot_function(),
         "rotational dynamics of an xz-symmetric rigid body (inputs Jx, Jy, Jz, Jxz)",
         f"{_SRC} Eqs. (2), (77), (78) (digest R12)", None,
         {"omega_body_ned_body": "rad/s", "M_body": "N m", "J_xz_set": "kg m^2",
          "omegadot_body_ned_body": "rad/s^2"}),
        ("rvd_sins_linear_model", _jac,
         "automatic linearization at a steady reference in the paper's error coordinates: A, "
         "B and the gyro/accelerometer error input matrices E_g, E_a",
         f"{_SRC} Eqs. (41), (89), Table I; Jacobians mapped by (1.2b) of the digest §3.8",
         "aircraft_flat_earth",
         {"A": _LIN_UNITS, "B": _LIN_UNITS + "; columns per rad (per unit throttle)",
          "E_g": _LIN_UNITS + "; columns per rad/s of gyro error",
          "E_a": _LIN_UNITS + "; columns per m/s^2 of accelerometer error"}),
    ]
