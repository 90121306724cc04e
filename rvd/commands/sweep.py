"""``rvd sweep``: solve an approach problem over a grid of file keys (a parametric sweep).

``rvd sweep FILE.toml --vary KEY=START:STOP:COUNT [--vary ...] [--json OUT] [--plot OUT.png]
[--quiet]``: the logic is :func:`rvd.approach.sweep.run_sweep`; this module parses the
arguments, draws the progress bar (stderr, a TTY only), prints the summary table and writes
the outputs atomically. Exit 0 when every point was processed (some may be infeasible), 2 on
bad input (nothing written), 3 when no point solved.
"""

from __future__ import annotations

import argparse
import shutil
import sys

from rvd.commands import command
from rvd.errors import InputError

#: above this many points the table shows the first and last TABLE_EDGE rows only
TABLE_FULL = 40
TABLE_EDGE = 10
_BAR = 20


def _sweep_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.toml", help="approach problem (see ocp/)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=START:STOP:COUNT",
                   help="a numeric key of the file (horizon.duration_s, initial.position_m[0], "
                   "constraint[1].half_angle_deg ...) and its grid numpy.linspace(START, STOP, "
                   "COUNT); repeat for a grid of every combination")
    p.add_argument("--json", metavar="OUT",
                   help="write every point as JSON (- : to stdout, the table then on stderr)")
    p.add_argument("--plot", metavar="OUT.png",
                   help="write the trade curve (one key) or delta-v map (two keys): .png, "
                        ".pdf or .svg")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no table")
    p.add_argument("--no-verify", action="store_true",
                   help="skip the truth-model re-integration of each optimal point")
    p.add_argument("--force", action="store_true",
                   help="lift the problem-size limits (rvd.approach.limits) for every point")


def _format_value(v) -> str:
    return str(v) if isinstance(v, int) else f"{v:.6g}"


class _ProgressBar:
    """One stderr line rewritten with ``\\r``:
    ``sweep 12/50 [=====...............] horizon.duration_s=2400 optimal``."""

    def __init__(self, stream):
        self.stream, self.width = stream, 0

    def __call__(self, done: int, total: int, point) -> None:
        filled = round(_BAR * done / total)
        values = " ".join(f"{k}={_format_value(v)}" for k, v in point.values.items())
        line = f"sweep {done}/{total} [{'=' * filled}{'.' * (_BAR - filled)}] {values} " \
               f"{point.status}"
        line = line[:shutil.get_terminal_size((100, 24)).columns - 1]  # one line, never wrapped
        self.stream.write("\r" + line.ljust(self.width))
        self.width = max(self.width, len(line))
        self.stream.flush()

    def close(self) -> None:
        if self.width:  # keep the last state of the bar on its line
            self.stream.write("\n")
            self.stream.flush()


def summary_table(result) -> str:
    """One row per point (values, status, delta-v, iterations, solve time); more than
    :data:`TABLE_FULL` points: the first and last :data:`TABLE_EDGE` rows and a count."""
    keys = [k.key for k in result.keys]
    head = [*keys, "status", "delta-v [m/s]", "iter", "solve [ms]", "warm from"]
    rows = []
    for p in result.points:
        rows.append([*(_format_value(p.values[k]) for k in keys), p.status,
                     "-" if p.delta_v_m_s is None else f"{p.delta_v_m_s:.6f}",
                     str(p.iterations), f"{p.solve_time_s * 1e3:.1f}",
                     "-" if p.warm_started_from is None else str(p.warm_started_from)])
    skipped = 0
    if len(rows) > TABLE_FULL:
        skipped = len(rows) - 2 * TABLE_EDGE
        rows = rows[:TABLE_EDGE] + [None] + rows[-TABLE_EDGE:]
    widths = [max(len(h), *(len(r[i]) for r in rows if r is not None))
              for i, h in enumerate(head)]

    def fmt(cells):
        return "  ".join(c.rjust(w) for c, w in zip(cells, widths, strict=True)).rstrip()

    lines = [fmt(head), fmt(["-" * w for w in widths])]
    for r in rows:
        lines.append(f"  ... {skipped} more points ..." if r is None else fmt(r))
    counts = ", ".join(f"{n} {s}" for s, n in result.counts().items() if n)
    lines.append(f"{len(result.points)} points ({counts}); {result.builds} build(s) "
                 f"{result.build_time_s:.2f} s, solve time {result.solve_time_s:.3f} s total, "
                 f"{result.iterations} iterations; wall time {result.wall_time_s:.2f} s")
    return "\n".join(lines)


@command("sweep", "Solve an approach problem over a grid of values of its file keys "
         "(--vary KEY=START:STOP:COUNT); exit 2 on bad input, 3 if no point solved.",
         _sweep_arguments)
def run_sweep_command(args: argparse.Namespace) -> int:
    from rvd import outputs
    from rvd.approach import sweep
    from rvd.errors import SolveError

    out = outputs.OutputSet({"--json": args.json, "--plot": args.plot},
                            inputs={"FILE.toml": args.file}, figures={"--plot"},
                            stdout={"--json"})
    vary = [sweep.parse_vary(text) for text in args.vary]
    if not vary:
        raise InputError("nothing to sweep: give at least one --vary KEY=START:STOP:COUNT")
    stream = sys.stderr if out.uses_stdout else sys.stdout  # stdout: the JSON alone
    bar = _ProgressBar(sys.stderr) if not args.quiet and sys.stderr.isatty() else None

    def progress(done, total, point):
        outputs.check_interrupt()  # between points: SIGINT ends the sweep, nothing written
        if bar is not None:
            bar(done, total, point)

    with out:  # the temporaries exist from here: the folders are writable
        try:
            result = sweep.run_sweep(args.file, vary, progress=progress,
                                     verify=not args.no_verify, force=args.force)
        finally:
            if bar is not None:
                bar.close()
        if "--json" in out:
            out.write_text("--json", sweep.sweep_json_text(result))
        if "--plot" in out:
            from rvd.approach.report import quiet_matplotlib

            with quiet_matplotlib():  # no glyph warnings on stderr
                out.write("--plot", lambda tmp: sweep.plot_sweep(result, tmp,
                                                                 fmt=out.format("--plot")))
        out.commit()  # also when no point solved: the record says why
    if not args.quiet:
        print(outputs.printable(summary_table(result), newlines=True), file=stream)
    counts = result.counts()
    if counts["optimal"] == 0:
        first = next((p for p in result.points if p.message), None)
        reason = f"; first: {first.message.splitlines()[0]}" if first else ""
        summary = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        raise SolveError(f"no point of the sweep solved ({summary}){reason}")
    return 0
