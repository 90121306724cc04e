"""``rvd codegen --function NAME --out DIR``: export one registered model Function as a
flight-code package (:mod:`rvd.codegen.export`): C99 without heap memory, a documented
header, a Makefile for static libraries (double and float) and a demo program, a README.

``DIR`` is written atomically (a temporary sibling folder renamed into place): it may be
missing, empty, or an earlier export (then it is replaced); a file or a folder with other
content is refused (exit 2), as is an unknown NAME (one line with the closest names).
Nothing is left half written on an error or an interrupt."""

from __future__ import annotations

import argparse

from rvd.commands import command


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--function", metavar="NAME", required=True,
                   help="the registered Function to export (`rvd functions` lists them), "
                        "e.g. rvd_gravity_j2_px")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the folder to write (missing, empty, or an earlier rvd export)")


@command("codegen", "Export a model Function as C for flight software (C99, no heap, "
         "double and float builds, header, Makefile, demo, README); exit 2 on bad input.",
         _arguments)
def run(args: argparse.Namespace) -> int:
    from rvd import outputs
    from rvd.codegen.export import export_function

    result = export_function(args.function, args.out)
    work = result.work
    lines = [
        f"{result.name}: wrote {result.out_dir} ({len(result.files)} files, "
        f"{result.source_bytes} bytes of generated C)",
        f"  work arrays: sz_arg {work['arg']}, sz_res {work['res']}, sz_iw {work['iw']}, "
        f"sz_w {work['w']} ("
        + ", ".join(f"{result.work_bytes[p]} B {p}" for p in result.precision) + ")",
        "  read-only data: " + ", ".join(f"{result.static_bytes[p]} B {p}"
                                         for p in result.precision) + "; no heap",
        f"  build: make -C {result.out_dir}  (see README.md)",
    ]
    print(outputs.printable("\n".join(lines), newlines=True))
    return 0
