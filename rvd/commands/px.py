"""``rvd px``: the gravity-gradient matrix Px in LVLH at a reference state, as JSON."""

from __future__ import annotations

import argparse
import json

import numpy as np

from rvd.commands import command
from rvd.errors import InputError


def _gravity_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--field", default="j2",
                   help="point_mass | j2 | egm96 | path to a .toml/.gfc file (default j2)")
    p.add_argument("--degree", type=int, default=None, help="truncate a harmonic field")
    p.add_argument("--order", type=int, default=None, help="truncate a harmonic field")
    p.add_argument("--r-eci", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"),
                   help="reference position, ECI [m]")
    p.add_argument("--v-eci", type=float, nargs=3, required=True, metavar=("VX", "VY", "VZ"),
                   help="reference velocity, ECI [m/s]")
    p.add_argument("--greenwich-angle", type=float, default=0.0, help="[rad] (default 0)")


@command("px", "Gravity-gradient matrix Px in LVLH at a reference state (JSON to stdout).",
         _gravity_arguments)
def run_px(args: argparse.Namespace) -> int:
    from rvd import frames, gravity

    try:
        field = gravity.load_field(args.field, args.degree, args.order)
        px = gravity.px_lvlh(field, args.r_eci, args.v_eci, args.greenwich_angle)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    r = np.asarray(args.r_eci)
    C_ecef = np.asarray(frames.C_ecef_from_eci(args.greenwich_angle))
    out = {
        "field": field.name,
        "px_lvlh_1_s2": px.tolist(),
        "px_lvlh_over_mu_r3": (px / (field.mu / np.linalg.norm(r) ** 3)).tolist(),
        "g_ecef_m_s2": field.acceleration(C_ecef @ r).tolist(),
    }
    print(json.dumps(out, indent=2))
    return 0

