"""``rvd simulate``: fly a closed-loop docking scenario (``models/scenarios/*.toml``) to contact.

Exit 0 when the chaser docks inside the capture envelope; 3 when it misses (contact outside
the envelope, or beyond the thruster authority) or times out: the JSON and the figure are
still written then (they are the complete record of a run whose status says what happened),
and the reason is printed on stderr even with ``--quiet``. Bad input (a scenario or vehicle
file, an argument) is exit 2 with one line naming the key.

A file with a top-level ``[rocket]`` table is a rocket scenario (``models/scenarios/rocket_*.toml``,
:mod:`rvd.rocket.scenario`) and is flown by :func:`rvd.rocket.cli.simulate_command` instead
(exit 0 on every normal end: burnout, apogee, impact, time limit; 3 on an integration failure;
``--engine`` and ``--force`` do not apply to it)."""

from __future__ import annotations

import argparse

from rvd.commands import command


def _simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.toml", help="docking scenario (see models/scenarios/)")
    p.add_argument("--json", metavar="OUT",
                   help="write the run as JSON (- : to stdout, the summary then on stderr)")
    p.add_argument("--plot", metavar="OUT.png",
                   help="write a figure of the run: .png, .pdf or .svg")
    p.add_argument("--quiet", action="store_true", help="print nothing when it docks")
    p.add_argument("--force", action="store_true",
                   help="fly a run beyond the size limits (rvd.docking.simulate.check_size)")
    p.add_argument("--engine", choices=("auto", "c", "casadi"), default="auto",
                   help="evaluate the closed loop as compiled C (c: cached after the first "
                        "run), with CasADi's virtual machine (casadi), or C when a compiler "
                        "works (auto, the default)")


@command("simulate", "Fly a closed-loop docking scenario (models/scenarios/*.toml) to contact; "
         "exit 2 on bad input, 3 if it misses or times out.", _simulate_arguments)
def run_simulate(args: argparse.Namespace) -> int:

    from rvd import outputs
    from rvd.docking import report
    from rvd.docking.scenario import load_scenario
    from rvd.docking.simulate import simulate
    from rvd.errors import SolveError
    from rvd.rocket.cli import is_rocket_file, simulate_command

    if is_rocket_file(args.file):  # a top-level [rocket] table: rvd.rocket.scenario
        return simulate_command(args)
    # the scenario first (it is quick): the vehicle files it names are inputs an output must
    # not replace, as much as the scenario itself
    scenario = load_scenario(args.file)
    inputs = {"FILE.toml": args.file,
              "the chaser's vehicle file": scenario.chaser.vehicle.source,
              "the target's vehicle file": scenario.target.vehicle.source}
    out = outputs.OutputSet({"--json": args.json, "--plot": args.plot}, inputs=inputs,
                            figures={"--plot"}, stdout={"--json"})
    with out:
        outputs.check_interrupt()
        result = simulate(scenario, engine=args.engine, force=args.force)
        outputs.check_interrupt()
        out.write_record(lambda: report.json_text(result),
                         lambda tmp, fmt: report.plot(result, tmp, fmt=fmt))
        out.commit()
    if not args.quiet or result.status != "docked":
        out.print_summary(report.summary(result))
    if result.status != "docked":
        raise SolveError(f"{result.status}: {result.reason}")
    return 0
