"""The rocket branch of ``rvd simulate`` and ``rvd solve`` (dispatched by file content: a
top-level ``[rocket]`` table, :func:`rvd.rocket.scenario.is_rocket_document`)."""

from __future__ import annotations

import argparse

from rvd.errors import InputError

__all__ = ["is_rocket_file", "simulate_command", "solve_command"]


def is_rocket_file(path) -> bool:
    """True when ``path`` reads as TOML with a top-level ``[rocket]`` table; False on any read
    error (the docking/approach loaders then report the file their own way)."""
    from rvd.datafile import read_toml
    from rvd.rocket.scenario import is_rocket_document

    try:
        return is_rocket_document(read_toml(path))
    except (InputError, TypeError, ValueError):
        return False


def simulate_command(args: argparse.Namespace) -> int:
    """Fly a rocket scenario; exit 0 on any normal end (burnout, apogee, impact, time limit)."""
    from rvd import outputs
    from rvd.rocket import report
    from rvd.rocket.scenario import load_rocket_scenario
    from rvd.rocket.simulate import simulate_rocket

    scenario = load_rocket_scenario(args.file)
    out = outputs.OutputSet({"--json": args.json, "--plot": args.plot},
                            inputs={"FILE.toml": args.file,
                                    "the rocket's vehicle file": scenario.vehicle.path},
                            figures={"--plot"}, stdout={"--json"})
    with out:
        outputs.check_interrupt()
        run = simulate_rocket(scenario, interrupt=outputs.check_interrupt)
        outputs.check_interrupt()
        out.write_record(lambda: report.json_text(run),
                         lambda tmp, fmt: report.plot(run, tmp, fmt=fmt))
        out.commit()
    if not args.quiet:
        out.print_summary(report.summary(run))
    return 0


def solve_command(args: argparse.Namespace) -> int:
    """Solve a rocket ascent problem (``ocp/rocket_*.toml``), verify it, print a summary."""
    from rvd import outputs
    from rvd.rocket import ascent

    if args.intervals is not None and args.intervals < 1:
        raise InputError(f"--intervals must be >= 1, got {args.intervals}")
    for flag, value in (("--warm-start", args.warm_start), ("--solver", args.solver),
                        ("--method", args.method)):
        if value is not None and not (flag == "--solver" and value == "ipopt") \
                and not (flag == "--method" and value == "radau"):
            raise InputError(f"{flag} {value}: a rocket ascent problem is solved by Radau "
                             "collocation with IPOPT (no other choice applies)")
    out = outputs.OutputSet({"--json": args.json, "--plot": args.plot},
                            inputs={"FILE.toml": args.file}, figures={"--plot"},
                            stdout={"--json"})
    with out:
        problem = ascent.load_ascent_problem(args.file)
        if args.intervals is not None:
            problem = problem.with_intervals(args.intervals)
        outputs.check_interrupt()
        result = ascent.solve_ascent(problem)
        outputs.check_interrupt()
        out.write_record(lambda: ascent.json_text(result),
                         lambda tmp, fmt: ascent.plot(result, tmp, fmt=fmt))
        out.commit()
    if not args.quiet:
        out.print_summary(ascent.summary(result))
    return 0
