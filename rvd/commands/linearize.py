"""``rvd linearize``: trim an aircraft (``models/aircraft/*.toml``) over a flat Earth and print
its automatic linear model in the error coordinates of Lovren & Pieper (1997) and its modes.

Exit 0 with the trim, A, B and the modes; 2 on bad input (a file or key, a missing
derivative, a speed below the stall speed, a trim beyond the file's limits); 3 when the trim
does not converge. ``--json`` is written only on success (``-``: to stdout, the summary then
on stderr)."""

from __future__ import annotations

import argparse

from rvd.commands import command


def _linearize_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="AIRCRAFT.toml",
                   help="aircraft file (see models/aircraft/), or a shipped name (navion)")
    p.add_argument("--speed-m-s", type=float, required=True, metavar="V",
                   help="airspeed of the trim [m/s]")
    p.add_argument("--altitude-m", type=float, default=0.0, metavar="H",
                   help="altitude [m], 0 to 11000 (sets the constant density from the "
                        "standard atmosphere; default 0)")
    p.add_argument("--turn-rate-deg-s", type=float, default=0.0, metavar="RATE",
                   help="steady turn at this heading rate [deg/s], zero sideslip (default 0: "
                        "straight flight; > 0 turns right)")
    p.add_argument("--flight-path-angle-deg", type=float, default=0.0, metavar="GAMMA",
                   help="climb (> 0) or descent angle [deg], within +-30 (default 0: level)")
    p.add_argument("--trim-iterations", type=int, default=50, metavar="N",
                   help="at most N Newton iterations for the trim (default 50; exit 3 if it "
                        "has not converged)")
    p.add_argument("--json", metavar="OUT",
                   help="write trim, state_names, control_names, A, B, E_g, E_a, "
                        "eigenvalues and modes as JSON (- : to stdout, the summary then on "
                        "stderr)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def _json_doc(lin) -> dict:
    import math

    from rvd.sins.linearize import CONTROL_NAMES, LINEAR_STATE_NAMES, LINEAR_STATE_UNITS

    def rows(M):
        return [[float(v) for v in r] for r in M]

    def finite(v):
        return v if math.isfinite(v) else None

    tr = lin.trim
    return {
        "aircraft": tr.aircraft.name,
        "aircraft_source": tr.aircraft.source,
        "trim": {k: finite(v) for k, v in tr.table().items()},
        "state_names": list(LINEAR_STATE_NAMES),
        "state_units": list(LINEAR_STATE_UNITS),
        "control_names": list(CONTROL_NAMES),
        "control_units": ["rad", "rad", "rad", "1"],
        "A": rows(lin.A),
        "B": rows(lin.B),
        "sensor_error_names": {"E_g": ["gyro_x", "gyro_y", "gyro_z"],
                               "E_a": ["accel_x", "accel_y", "accel_z"]},
        "E_g": rows(lin.E_g),
        "E_a": rows(lin.E_a),
        "eigenvalues": [[float(lam.real), float(lam.imag)] for lam in lin.eigenvalues],
        "modes": [{k: finite(v) if isinstance(v, float) else v for k, v in m.items()}
                  for m in lin.modes()],
        "coordinates": "Lovren & Pieper (1997): z = [dV, dbeta, dalpha, dp, dq, dr, phi_x, "
                       "phi_y, phi_z], phi the small-angle body attitude error (Table I)",
    }


def _matrix_text(name, M, rows, cols) -> list[str]:
    width = 12
    tiny = 1e-12 * float(abs(M).max()) if M.size else 0.0  # round-off shown as 0
    lines = [f"{name} ({M.shape[0]} x {M.shape[1]}):",
             " " * 8 + "".join(f"{c:>{width}}" for c in cols)]
    for r, vals in zip(rows, M, strict=True):
        lines.append(f"{r:<8}" + "".join(
            f"{(v if abs(v) > tiny else 0.0):>{width}.5g}" for v in vals))
    return lines


def summary(lin) -> str:
    import math

    from rvd.sins.linearize import CONTROL_NAMES, LINEAR_STATE_NAMES

    tr = lin.trim
    t = tr.table()
    lines = [f"{tr.aircraft.name}: trim at V = {tr.speed:g} m/s, h = {tr.altitude:g} m "
             f"(rho = {tr.rho:.4f} kg/m^3), gamma = {t['flight_path_angle_deg']:g} deg, "
             f"turn rate = {t['turn_rate_deg_s']:g} deg/s",
             f"  alpha {t['angle_of_attack_deg']:.4f} deg, roll {t['roll_deg']:.4f} deg, "
             f"pitch {t['pitch_deg']:.4f} deg, CL {t['CL']:.4f}, load factor "
             f"{t['load_factor']:.4f}",
             f"  aileron {t['aileron_deg']:.4f} deg, elevator {t['elevator_deg']:.4f} deg, "
             f"rudder {t['rudder_deg']:.4f} deg, throttle {t['throttle']:.4f} "
             f"({t['thrust_n']:.1f} N)",
             f"  body rates p, q, r = {t['p_rad_s']:.5g}, {t['q_rad_s']:.5g}, "
             f"{t['r_rad_s']:.5g} rad/s; trim residual {tr.residual:.2g}", ""]
    lines += _matrix_text("A", lin.A, LINEAR_STATE_NAMES, LINEAR_STATE_NAMES)
    lines.append("")
    lines += _matrix_text("B", lin.B, LINEAR_STATE_NAMES, CONTROL_NAMES)
    lines += ["", "modes:", f"  {'mode':<14}{'eigenvalue':>26}{'omega_n':>10}{'zeta':>8}"
              f"{'T [s]':>10}"]
    for m in lin.modes():
        lam = f"{m['real']:.5g} {'+' if m['imag'] >= 0 else '-'} {abs(m['imag']):.5g}j"
        tc, zeta = m["time_constant_s"], m["zeta"]
        zeta_text = f"{zeta:>8.3f}" if math.isfinite(zeta) else f"{'-':>8}"
        lines.append(f"  {m['mode']:<14}{lam:>26}{m['omega_n']:>10.4g}{zeta_text}"
                     f"{tc:>10.4g}")
    return "\n".join(lines)


@command("linearize", "Trim an aircraft (models/aircraft/*.toml) over a flat Earth and print "
         "its automatic linear model (A, B in the error coordinates of Lovren & Pieper 1997) "
         "and its modes; exit 2 on bad input or an unreachable trim, 3 if the trim does not "
         "converge.", _linearize_arguments)
def run_linearize(args: argparse.Namespace) -> int:
    import json
    import math
    import sys

    from rvd import outputs
    from rvd.errors import InputError
    from rvd.sins.aircraft import load_aircraft, resolve_aircraft_path
    from rvd.sins.linearize import linearize, trim

    for option, value in (("--speed-m-s", args.speed_m_s), ("--altitude-m", args.altitude_m),
                          ("--turn-rate-deg-s", args.turn_rate_deg_s),
                          ("--flight-path-angle-deg", args.flight_path_angle_deg)):
        if not math.isfinite(value):
            raise InputError(f"{option} must be a finite number, got {value!r}")
    if args.trim_iterations < 1:
        raise InputError(f"--trim-iterations must be >= 1, got {args.trim_iterations}")
    # a bare name (navion) is resolved first: the file it names is an input --json must not
    # replace
    path = resolve_aircraft_path(args.file)
    out = outputs.OutputSet({"--json": args.json}, inputs={"AIRCRAFT.toml": path},
                            stdout={"--json"})
    with out:
        aircraft = load_aircraft(path)
        outputs.check_interrupt()
        tr = trim(aircraft, args.speed_m_s, args.altitude_m,
                  flight_path_angle=math.radians(args.flight_path_angle_deg),
                  turn_rate=math.radians(args.turn_rate_deg_s),
                  max_iter=args.trim_iterations)
        lin = linearize(tr)
        outputs.check_interrupt()
        if "--json" in out:
            out.write_text("--json", json.dumps(_json_doc(lin), indent=1) + "\n")
        out.commit()
    if not args.quiet:
        stream = sys.stderr if out.uses_stdout else sys.stdout
        print(outputs.printable(summary(lin), newlines=True), file=stream)
    return 0
