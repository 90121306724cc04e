"""``rvd solve``: solve a fuel-optimal approach problem (``ocp/*.toml``).

``--json`` and ``--plot`` are written all or none (nothing on a failed solve or an
interrupt; existing files stay untouched), refused up front when they name an input, each
other, a folder or an unwritable place; ``--json -`` prints the JSON on stdout.

A file with a top-level ``[rocket]`` table is a rocket ascent problem (``ocp/rocket_*.toml``,
:mod:`rvd.rocket.ascent`), solved by :func:`rvd.rocket.cli.solve_command` instead."""

from __future__ import annotations

import argparse
import json

from rvd.commands import command
from rvd.config import METHODS, SOLVERS
from rvd.errors import InputError


def _solve_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.toml", help="approach problem (see ocp/)")
    p.add_argument("--json", metavar="OUT",
                   help="write the solution as JSON (- : to stdout, the summary then on stderr)")
    p.add_argument("--plot", metavar="OUT.png",
                   help="write a figure of the solution: .png, .pdf or .svg")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--solver", choices=SOLVERS,
                   help="override [solver] name")
    p.add_argument("--intervals", type=int, metavar="N", help="override [horizon] intervals")
    p.add_argument("--method", choices=METHODS,
                   help="override [horizon] method")
    p.add_argument("--warm-start", metavar="PREVIOUS.json",
                   help="initial guess from a previous solution's JSON")
    p.add_argument("--force", action="store_true",
                   help="solve a problem beyond the size limits (rvd.approach.limits)")


@command("solve", "Solve a fuel-optimal approach problem (ocp/*.toml); exit 2 on bad input, "
         "3 if it cannot be solved or verified.", _solve_arguments)
def run_solve(args: argparse.Namespace) -> int:
    """Outputs are one atomic set (:class:`rvd.outputs.OutputSet`): checked before the
    problem is read, written only once the solve succeeded, renamed into place together."""
    import dataclasses
    import sys

    from rvd import outputs
    from rvd.approach import report, solve_problem
    from rvd.approach.summary import summary_table, warning_lines
    from rvd.config import load_problem
    from rvd.errors import SolveError
    from rvd.rocket.cli import is_rocket_file, solve_command

    if is_rocket_file(args.file):  # a top-level [rocket] table: rvd.rocket.ascent
        return solve_command(args)
    out = outputs.OutputSet({"--json": args.json, "--plot": args.plot},
                            inputs={"FILE.toml": args.file, "--warm-start": args.warm_start},
                            figures={"--plot"}, stdout={"--json"})
    if args.intervals is not None and args.intervals < 1:
        raise InputError(f"--intervals must be >= 1, got {args.intervals}")
    with out:  # the temporaries exist from here: the folders are writable
        problem = load_problem(args.file)
        horizon_changes = {}
        if args.intervals is not None:
            horizon_changes["intervals"] = args.intervals
        if args.method is not None:
            horizon_changes["method"] = args.method
        if horizon_changes:
            problem = dataclasses.replace(
                problem, horizon=dataclasses.replace(problem.horizon, **horizon_changes))
        if args.json == "-" and problem.solver_options.get("print_level", 0) > 0:
            raise InputError("--json - writes the JSON to stdout, where [solver] print_level "
                             f"= {problem.solver_options['print_level']} would print the "
                             "solver's log too: use a file for --json, or print_level = 0")
        warm = _read_warm_start(args.warm_start) if args.warm_start else None
        outputs.check_interrupt()
        result = solve_problem(problem, solver=args.solver, warm_start=warm,
                               force=args.force)
        outputs.check_interrupt()  # a solver may return (not raise) after SIGINT
        if result.status != "optimal":
            raise SolveError(f"{result.status}: {result.message}")
        out.write_record(lambda: report.result_json_text(result),
                         lambda tmp, fmt: report.plot_result(
                             result, tmp, fmt=fmt, verified=report.verified_of(result)))
        out.commit()
    if not args.quiet:
        out.print_summary(summary_table(result))
    for line in warning_lines(result):  # --quiet too
        print(outputs.printable(line), file=sys.stderr)
    return 0


def _read_warm_start(path: str) -> dict:
    """The JSON object of a previous solution (its keys checked; the values are checked
    against the problem when it is used)."""
    try:
        with open(path, encoding="utf-8") as fh:
            warm = json.load(fh)
    except OSError as exc:
        raise InputError(f"--warm-start {path}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"--warm-start {path}: not UTF-8 text ({exc.reason} at byte "
                         f"{exc.start})") from None
    except ValueError as exc:  # json.JSONDecodeError, and numbers too large to parse
        raise InputError(f"--warm-start {path}: not JSON: {exc}") from None
    if not isinstance(warm, dict):
        got = "null" if warm is None else type(warm).__name__
        raise InputError(f"--warm-start {path}: expected a JSON object (the --json output "
                         f"of rvd solve), got {got}")
    for key in ("t_s", "position_m", "velocity_m_s"):
        if key not in warm:
            raise InputError(f"--warm-start {path}: no key {key!r}")
    return warm
