"""``rvd codegen FILE.toml --out DIR`` and ``rvd codegen --function NAME --out DIR``: C code
for flight software (:mod:`rvd.codegen.export`): C99 without heap memory, a documented header,
a Makefile for static libraries (double and float) and a demo program, a README.

``FILE.toml`` (an ``ocp/`` approach problem) exports its onboard guidance solver
(:func:`rvd.codegen.export.export_guidance`: the shrinking-horizon MPC of
:mod:`rvd.approach.onboard`, with a demo ``rvd_demo X Y Z VX VY VZ [T_GO]`` that prints the
control to apply now and the solver status, as ``rvd guidance FILE.toml --state ...`` does);
a problem that solver cannot represent is refused (exit 2). ``FILE.toml`` a docking scenario
(``models/scenarios/*.toml``, with a ``[chaser]`` table) exports its guidance law
(:func:`rvd.codegen.export.export_docking`: ``rvd_docking_command``, one control period of
measurement, commands and thruster allocation, the law ``rvd simulate`` flies; the demo
evaluates it at the scenario's initial state). ``--function NAME`` exports one
registered model Function (:func:`rvd.codegen.export.export_function`). Exactly one of the
two is given (exit 2 otherwise).

``DIR`` is written atomically (a temporary sibling folder renamed into place): it may be
missing, empty, or an earlier export (then it is replaced); a file or a folder with other
content is refused (exit 2), as is an unknown NAME (one line with the closest names).
Nothing is written on bad input, nothing is left half written on an error or an interrupt."""

from __future__ import annotations

import argparse

from rvd.commands import command


def _arguments(p: argparse.ArgumentParser) -> None:
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("file", metavar="FILE.toml", nargs="?", default=None,
                      help="an approach problem (ocp/*.toml): export its onboard guidance "
                           "solver; or a docking scenario (models/scenarios/*.toml): export "
                           "its guidance law")
    what.add_argument("--function", metavar="NAME",
                      help="the registered Function to export (`rvd functions` lists them), "
                           "e.g. rvd_gravity_j2_px")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="the folder to write (missing, empty, or an earlier rvd export)")


def _is_docking_scenario(path: str) -> bool:
    """A docking scenario (a ``[chaser]`` table, models/scenarios/) rather than an approach
    problem; the file's own errors (missing, not TOML) are raised here, exit 2."""
    from rvd.config import read_problem_data

    return isinstance(read_problem_data(path, kind="input file").get("chaser"), dict)


@command("codegen", "Export C for flight software (C99, no heap, double and float builds, "
         "header, Makefile, demo, README): the onboard guidance solver of FILE.toml (ocp/), the "
         "docking guidance law of FILE.toml (models/scenarios/), or one "
         "model Function (--function NAME); exit 2 on bad input.", _arguments)
def run(args: argparse.Namespace) -> int:
    from rvd import outputs
    from rvd.codegen import export

    if args.file is not None and _is_docking_scenario(args.file):
        result = export.export_docking(args.file, args.out)
    elif args.file is not None:
        result = export.export_guidance(args.file, args.out)
    else:
        result = export.export_function(args.function, args.out)
    work = result.work
    lines = [
        f"{result.name}: wrote {result.out_dir} ({len(result.files)} files, "
        f"{result.source_bytes} bytes of generated C)",
        f"  work arrays: sz_arg {work['arg']}, sz_res {work['res']}, sz_iw {work['iw']}, "
        f"sz_w {work['w']} ("
        + ", ".join(f"{result.work_bytes[p]} B {p}" for p in result.precision) + ")",
        "  read-only data: " + ", ".join(f"{result.static_bytes[p]} B {p}"
                                         for p in result.precision) + "; no heap",
    ]
    if result.sections:
        lines.append("  measured here (cc -O2): code " + ", ".join(
            f"{result.sections[p]['text']} B {p}" for p in result.precision)
            + "; static memory " + ", ".join(
            f"{result.static_memory_bytes(p)} B {p}" for p in result.precision)
            + f" (budget {export.STATIC_MEMORY_BUDGET} B)")
    for p, t in result.timing.items():
        lines.append(f"  closed loop here ({p}): median {t['median_ns'] / 1e3:.1f} us, worst "
                     f"{t['max_ns'] / 1e3:.1f} us per call; final miss "
                     f"{t['miss_position_m']:.3g} m, {t['miss_velocity_m_s']:.3g} m/s"
                     + (f"; WARNING: not finite in {int(t['not_finite'] + t['grid_not_finite'])}"
                        f" of {int(t['steps'] + t['grid_calls'])} calls, do not fly this build "
                        "(README.md)" if t["not_finite"] + t["grid_not_finite"] else ""))
    lines.append(f"  build: make -C {result.out_dir}  (see README.md)")
    print(outputs.printable("\n".join(lines), newlines=True))
    return 0
