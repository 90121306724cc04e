"""``rvd guidance FILE.toml --state X Y Z VX VY VZ [--time-to-go T]``: the first control of
the onboard guidance solver (:func:`rvd.approach.onboard.guidance_function`, the CasADi
version of what ``rvd codegen FILE.toml`` exports) at one relative state.

Prints exactly two lines (pinned: the exported demo ``rvd_demo`` prints the same)::

    <u0_x> <u0_y> <u0_z>          each with C's printf "%.12e", m/s^2, LVLH
    status: <code> <word>          0 converged | 1 max_iter | 2 bad_time

The state is LVLH (x along V-bar, y = -orbit normal, z toward the Earth centre), m and m/s;
the final state is the problem's, the warm start zero (a cold start). ``T`` defaults to the
problem's duration; a ``T <= 0`` is the solver's own case (status 2, zero control). Bad input
(an unreadable or invalid file, a problem the onboard solver cannot represent, a number that
is not finite, not six state numbers) is one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import math
import re

from rvd.commands import command
from rvd.errors import InputError

#: Tokens argparse should read as values, not options: every float literal with a leading
#: minus (its own pattern knows only "-12" and "-1.5", not "-1e3", "-.5e-2", "-inf", "-nan").
_NEGATIVE_NUMBER = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.toml", help="approach problem (see ocp/)")
    p.add_argument("--state", nargs="+", metavar="X",
                   help="current relative state X Y Z VX VY VZ [m, m/s], LVLH")
    p.add_argument("--time-to-go", metavar="T", default=None,
                   help="time to the final time [s] (default: the problem's duration)")
    if hasattr(p, "_negative_number_matcher"):  # argparse internals (Python 3.8 .. 3.13)
        p._negative_number_matcher = _NEGATIVE_NUMBER


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise InputError(f"{what}: {text!r} is not a finite number")
    return value


def format_control(u0) -> str:
    """The first line: three numbers, ``%.12e`` each, separated by single spaces."""
    return " ".join(f"{float(v):.12e}" for v in u0)


def format_status(code: int) -> str:
    """The second line: ``status: <code> <word>``."""
    from rvd.approach.onboard import STATUS_WORDS

    return f"status: {code} {STATUS_WORDS[code]}"


@command("guidance", "First control of the onboard guidance solver at a state (two lines: "
         "u0 [m/s^2], status); exit 2 on bad input.", _arguments)
def run(args: argparse.Namespace) -> int:
    import numpy as np

    from rvd.approach.onboard import guidance_function, onboard_spec
    from rvd.config import load_problem

    if args.state is None:
        raise InputError("--state X Y Z VX VY VZ is required (the relative state, m and m/s)")
    if len(args.state) != 6:
        raise InputError(f"--state needs 6 numbers (X Y Z VX VY VZ, m and m/s), got "
                         f"{len(args.state)}")
    names = ("X", "Y", "Z", "VX", "VY", "VZ")
    state = np.array([_number(t, f"--state {n}") for t, n in zip(args.state, names,
                                                                  strict=True)])
    t_go = None if args.time_to_go is None else _number(args.time_to_go, "--time-to-go")
    problem = load_problem(args.file)
    spec = onboard_spec(problem)
    f = guidance_function(spec)
    u0, _, _, status, _ = f(state, spec.duration if t_go is None else t_go,
                            np.asarray(spec.x_f), np.zeros(6))
    print(format_control(np.asarray(u0).ravel()))
    print(format_status(int(status)))
    return 0
