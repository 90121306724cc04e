"""``rvd functions [NAME] [--json]``: the named CasADi Functions of rvd (:mod:`rvd.registry`),
each with its inputs and outputs, their shapes and units."""

from __future__ import annotations

import argparse
import json

from rvd.commands import command


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", metavar="NAME",
                   help="one Function, e.g. rvd_cw_xdot (default: every registered Function)")
    p.add_argument("--json", action="store_true",
                   help="print a JSON list of {name, description, source, inputs, outputs}, "
                        "each input/output {name, shape, unit}")


@command("functions", "List rvd's named CasADi Functions: inputs, outputs, shapes, units.",
         _arguments)
def run(args: argparse.Namespace) -> int:
    from rvd import registry

    # an unknown NAME raises InputError (one line with the closest names; exit 2)
    infos = [registry.function_info(args.name)] if args.name else registry.functions()
    if args.json:
        print(json.dumps([info.as_dict() for info in infos], indent=2))
    else:
        print("\n\n".join(info.format() for info in infos))
    return 0
