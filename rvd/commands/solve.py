"""``rvd solve``: solve a fuel-optimal approach problem (``ocp/*.toml``)."""

from __future__ import annotations

import argparse
import json

from rvd.commands import command
from rvd.config import METHODS, SOLVERS
from rvd.errors import InputError


def _solve_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.toml", help="approach problem (see ocp/)")
    p.add_argument("--json", metavar="OUT", help="write the solution as JSON")
    p.add_argument("--plot", metavar="OUT.png", help="write a figure of the solution")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--solver", choices=SOLVERS,
                   help="override [solver] name")
    p.add_argument("--intervals", type=int, metavar="N", help="override [horizon] intervals")
    p.add_argument("--method", choices=METHODS,
                   help="override [horizon] method")
    p.add_argument("--warm-start", metavar="PREVIOUS.json",
                   help="initial guess from a previous solution's JSON")


@command("solve", "Solve a fuel-optimal approach problem (ocp/*.toml); exit 2 on bad input, "
         "3 if it cannot be solved.", _solve_arguments)
def run_solve(args: argparse.Namespace) -> int:
    import dataclasses
    from pathlib import Path

    from rvd.approach import solve_problem
    from rvd.approach.report import plot_result, summary_table, write_json
    from rvd.config import load_problem
    from rvd.errors import SolveError

    problem = load_problem(args.file)
    horizon_changes = {}
    if args.intervals is not None:
        if args.intervals < 1:
            raise InputError(f"--intervals must be >= 1, got {args.intervals}")
        horizon_changes["intervals"] = args.intervals
    if args.method is not None:
        horizon_changes["method"] = args.method
    if horizon_changes:
        problem = dataclasses.replace(
            problem, horizon=dataclasses.replace(problem.horizon, **horizon_changes))
    for out, label in ((args.json, "--json"), (args.plot, "--plot")):
        if out is not None and not Path(out).resolve().parent.is_dir():
            raise InputError(f"{label}: folder of {out!r} does not exist")
    warm = None
    if args.warm_start:
        try:
            with open(args.warm_start, encoding="utf-8") as fh:
                warm = json.load(fh)
            for key in ("t_s", "position_m", "velocity_m_s"):
                if key not in warm:
                    raise InputError(f"--warm-start {args.warm_start}: no key {key!r}")
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"--warm-start {args.warm_start}: {exc}") from None
    result = solve_problem(problem, solver=args.solver, warm_start=warm)
    if result.status != "optimal":
        raise SolveError(f"{result.status}: {result.message}")
    if args.json:
        write_json(result, args.json)
    if args.plot:
        plot_result(result, args.plot)
    if not args.quiet:
        print(summary_table(result))
        if result.verification and not result.verification["within_tolerance"]:
            print("warning: the verified terminal miss exceeds the problem's tolerance "
                  "([verification] position_tolerance_m / velocity_tolerance_m_s)")
    return 0
