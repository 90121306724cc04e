"""Issue 7: every ``rvd`` command fails safely. One test (at least) per kind of outcome of the
issue that the error boundary, the output set and the interrupt handling own: each failed on
the code before the fix (noted as "before:").

In-process tests call :func:`rvd.cli.main`; the interrupt tests run ``python -m rvd`` in a
subprocess and send it SIGINT/SIGTERM in each phase (parsing, build, solve, writing), with a
bounded wait.
"""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import rvd.approach
import rvd.approach.report
import rvd.config
import rvd.outputs
from rvd.cli import main
from rvd.outputs import printable

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"
FINAL = ROOT / "ocp" / "final_approach_closing_speed.toml"
PNG = b"\x89PNG\r\n\x1a\n"


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def problem(tmp_path) -> Path:
    path = tmp_path / "problem.toml"
    path.write_bytes(VBAR.read_bytes())
    return path


@pytest.fixture
def no_solve(monkeypatch):
    """Fails the test if anything is solved (bad input must be refused before the work)."""

    def refuse(*args, **kwargs):
        raise AssertionError("bad input must be refused before solving")

    import rvd.approach.solve

    monkeypatch.setattr(rvd.approach, "solve_problem", refuse)
    monkeypatch.setattr(rvd.approach.solve, "ApproachSolver", refuse)  # rvd sweep's builds


@pytest.fixture(autouse=True)
def report_home(tmp_path, monkeypatch) -> Path:
    """Internal-error reports go under tmp_path, never into the user's ~/.local/state."""
    home = tmp_path / "state"
    monkeypatch.setenv("XDG_STATE_HOME", str(home))
    return home


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def one_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


# --------------------------------------------------------------------------------------------
# Lost or wrong files
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("spelling", ["same", "dot", "symlink"])
def test_json_naming_the_problem_file_is_refused_and_the_file_unchanged(problem, capsys,
                                                                         no_solve, spelling):
    # before: exit 0, the problem file overwritten by the JSON
    before = problem.read_bytes()
    if spelling == "same":
        out = problem
    elif spelling == "dot":
        out = problem.parent / "." / problem.name
    else:
        out = problem.parent / "link.json"
        out.symlink_to(problem)
    code, _, err = run(["solve", problem, "--json", out], capsys)
    assert code == 2
    line = one_line(err)
    assert "--json" in line and "FILE.toml" in line
    assert problem.read_bytes() == before


def test_warm_start_file_as_output_is_refused(problem, tmp_path, capsys, no_solve):
    warm = tmp_path / "warm.json"
    warm.write_text('{"t_s": [], "position_m": [], "velocity_m_s": []}')
    before = warm.read_bytes()
    code, _, err = run(["solve", problem, "--warm-start", warm, "--plot", tmp_path / "f.png",
                        "--json", warm], capsys)
    assert code == 2 and "--warm-start" in one_line(err)
    assert warm.read_bytes() == before
    assert listing(tmp_path) == ["problem.toml", "warm.json"]


def test_json_and_plot_naming_one_file_are_refused(problem, tmp_path, capsys, no_solve):
    # before: exit 0, the JSON silently replaced by the PNG
    for name in ("same.png", "same.json"):
        code, _, err = run(["solve", problem, "--json", tmp_path / name, "--plot",
                            tmp_path / name], capsys)
        assert code == 2
        line = one_line(err)
        assert "--json" in line and "--plot" in line and "same file" in line
    assert listing(tmp_path) == ["problem.toml"]


def test_plot_failure_leaves_no_json_and_keeps_the_old_one(problem, tmp_path, capsys,
                                                            monkeypatch, report_home):
    # before: the JSON was written, then the plot raised (a traceback, exit 1)
    old = tmp_path / "out.json"
    old.write_text("previous result\n")

    def broken_plot(*args, **kwargs):
        raise RuntimeError("synthetic plot failure")

    monkeypatch.setattr(rvd.approach.report, "plot_result", broken_plot)
    new_json = tmp_path / "new.json"
    code, out, err = run(["solve", problem, "--json", old, "--plot", tmp_path / "f.png"],
                         capsys)
    assert code == 4
    assert old.read_text() == "previous result\n"
    code, out, err = run(["solve", problem, "--json", new_json, "--plot", tmp_path / "f.png"],
                         capsys)
    assert code == 4 and out == ""
    assert listing(tmp_path) == ["out.json", "problem.toml", "state"]  # no temporaries either
    line = one_line(err)
    assert line.startswith("rvd solve: internal error: RuntimeError: synthetic plot failure; "
                           "report written to ")
    report = Path(line.rsplit("report written to ", 1)[1])
    assert report.is_file() and report.parent == report_home / "rvd"
    text = report.read_text()
    assert "Traceback (most recent call last)" in text and "broken_plot" in text
    assert "casadi" in text and "numpy" in text and "python" in text
    assert str(new_json) in text  # the command line


@pytest.mark.parametrize(("suffix", "magic"), [(".png", PNG), (".pdf", b"%PDF-"),
                                               (".svg", b"<?xml"), (".PDF", b"%PDF-")])
def test_figure_format_follows_the_extension(problem, tmp_path, capsys, suffix, magic):
    # before: PNG bytes whatever the extension
    out = tmp_path / f"figure{suffix}"
    code, _, err = run(["solve", problem, "--plot", out, "--quiet"], capsys)
    assert code == 0, err
    data = out.read_bytes()
    assert data.startswith(magic)
    if suffix == ".svg":
        assert b"<svg" in data[:2000]


@pytest.mark.parametrize("name", ["figure.jpg", "figure.txt", "figure"])
def test_other_figure_extensions_are_refused_up_front(problem, tmp_path, capsys, no_solve,
                                                      name):
    code, _, err = run(["solve", problem, "--plot", tmp_path / name, "--json",
                        tmp_path / "out.json"], capsys)
    assert code == 2
    line = one_line(err)
    assert "--plot" in line and ".png" in line and ".pdf" in line and ".svg" in line
    assert listing(tmp_path) == ["problem.toml"]


@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_mode_follows_the_umask(problem, tmp_path, capsys, mask, mode):
    # before: 0600 whatever the umask (mkstemp's mode)
    old = os.umask(mask)
    try:
        code, _, err = run(["solve", problem, "--quiet", "--json", tmp_path / "o.json",
                            "--plot", tmp_path / "o.png"], capsys)
    finally:
        os.umask(old)
    assert code == 0, err
    assert stat.S_IMODE((tmp_path / "o.json").stat().st_mode) == mode
    assert stat.S_IMODE((tmp_path / "o.png").stat().st_mode) == mode


def test_a_replaced_file_keeps_its_mode(problem, tmp_path, capsys):
    out = tmp_path / "o.json"
    out.write_text("old")
    out.chmod(0o640)
    code, _, err = run(["solve", problem, "--quiet", "--json", out], capsys)
    assert code == 0, err
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    assert json.loads(out.read_text())["status"] == "optimal"


def test_symlink_at_the_output_path_is_written_through(problem, tmp_path, capsys):
    # before: the link was replaced by a regular file
    target = tmp_path / "results" / "real.json"
    target.parent.mkdir()
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    code, _, err = run(["solve", problem, "--quiet", "--json", link], capsys)
    assert code == 0, err
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text())["status"] == "optimal"
    assert listing(target.parent) == ["real.json"]


def test_json_dash_is_stdout_and_the_summary_goes_to_stderr(problem, tmp_path, capsys,
                                                             monkeypatch):
    # before: a file named "-"
    monkeypatch.chdir(tmp_path)
    code, out, err = run(["solve", problem, "--json", "-"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "optimal" and len(data["t_s"]) == 101
    assert "delta-v" in err and "Traceback" not in err
    assert not (tmp_path / "-").exists()
    code, out, err = run(["sweep", problem, "--vary", "horizon.duration_s=2400:2700:2",
                          "--no-verify", "--json", "-"], capsys)
    assert code == 0, err
    assert [p["status"] for p in json.loads(out)["points"]] == ["optimal", "optimal"]
    assert "2 points" in err


def test_unwritable_destinations_are_refused_before_solving(problem, tmp_path, capsys,
                                                            no_solve):
    # before: found only after the solve (a traceback)
    folder = tmp_path / "a-folder"
    folder.mkdir()
    cases = [(folder, "is a folder"), (tmp_path / "missing" / "x.json", "does not exist"),
             (Path("/dev/null/x.json"), "not a folder"), (Path("/dev/null"), "not a regular")]
    if os.geteuid() != 0:  # root writes anywhere: permissions cannot be tested as root
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o555)
        cases.append((locked / "x.json", "not writable"))
    for path, match in cases:  # (no_solve: refused up front, before any build or solve)
        code, _, err = run(["solve", problem, "--json", path], capsys)
        assert code == 2, (path, err)
        line = one_line(err)
        assert "--json" in line and match in line, line
    code, _, err = run(["sweep", problem, "--vary", "horizon.duration_s=1:2:2", "--plot",
                        folder], capsys)
    assert code == 2 and "is a folder" in one_line(err)


def test_sweep_outputs_are_one_set(problem, tmp_path, capsys, monkeypatch):
    import rvd.approach.sweep

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(rvd.approach.sweep, "plot_sweep", full_disk)
    code, _, err = run(["sweep", problem, "--vary", "horizon.duration_s=2400:2700:2",
                        "--no-verify", "--json", tmp_path / "s.json", "--plot",
                        tmp_path / "s.pdf"], capsys)
    assert code == 2
    line = one_line(err)
    assert "--plot" in line and "No space left on device" in line
    assert listing(tmp_path) == ["problem.toml"]  # the JSON was produced, and removed


# --------------------------------------------------------------------------------------------
# The error boundary: exit codes, one line, no traceback
# --------------------------------------------------------------------------------------------


def test_internal_error_is_exit_4_with_one_line_and_a_report(problem, capsys, monkeypatch,
                                                            report_home):
    # before: a traceback and exit 1
    def broken(*args, **kwargs):
        raise RuntimeError("synthetic failure\nwith a second line")

    monkeypatch.setattr(rvd.config, "load_problem", broken)
    code, out, err = run(["solve", problem], capsys)
    assert code == 4 and out == ""
    line = one_line(err)
    assert line.startswith("rvd solve: internal error: RuntimeError: synthetic failure ...; "
                           "report written to ")
    report = Path(line.rsplit("report written to ", 1)[1])
    text = report.read_text()
    assert "Traceback" in text and "with a second line" in text and "in broken" in text
    assert str(problem) in text and f"-{os.getpid()}" in report.name


def test_memory_error_is_exit_4_with_one_line(problem, capsys, monkeypatch):
    def exhausted(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(rvd.config, "load_problem", exhausted)
    code, _, err = run(["solve", problem], capsys)
    assert code == 4
    assert one_line(err).startswith("rvd solve: internal error: MemoryError; report written")


def test_report_falls_back_to_the_temp_folder(problem, tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    monkeypatch.setenv("XDG_STATE_HOME", str(blocker))  # <file>/rvd cannot be created
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(rvd.config, "load_problem", lambda *a, **k: 1 / 0)
    code, _, err = run(["solve", problem], capsys)
    assert code == 4
    report = Path(one_line(err).rsplit("report written to ", 1)[1])
    assert report.parent == tmp_path / "tmp" / "rvd" and "ZeroDivisionError" in report.read_text()


def test_undecodable_input_is_bad_input_naming_the_file(problem, tmp_path, capsys,
                                                        monkeypatch):
    # whatever the config layer does with it, a UnicodeDecodeError reaching the boundary
    # is exit 2 naming the input file, not a traceback
    def undecodable(path):
        raise UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte")

    monkeypatch.setattr(rvd.config, "load_problem", undecodable)
    code, _, err = run(["solve", problem], capsys)
    assert code == 2
    line = one_line(err)
    assert str(problem) in line and "not UTF-8" in line


@pytest.mark.parametrize(("content", "match"), [
    (b"\xff\xfe{}", "not UTF-8"), (b"null", "got null"), (b'"a string"', "got str"),
    (b"{not json", "not JSON"), (b"[1, 2]", "got list"), (b'{"t_s": []}', "position_m"),
])
def test_unreadable_warm_start_is_bad_input(problem, tmp_path, capsys, no_solve, content,
                                            match):
    # before: a traceback for null, a list, a non-UTF-8 file
    warm = tmp_path / "warm.json"
    warm.write_bytes(content)
    code, _, err = run(["solve", problem, "--warm-start", warm], capsys)
    assert code == 2
    line = one_line(err)
    assert "--warm-start" in line and match in line


def test_interrupt_turned_into_a_solver_failure_is_still_an_interrupt(problem, tmp_path,
                                                                      capsys, monkeypatch):
    """IPOPT may answer SIGINT with "User_Requested_Stop" (a failed solve, exit 3 before the
    fix) or a library may swallow the KeyboardInterrupt: the flag set by the handler wins."""
    from rvd.approach.solve import solve_problem as real

    def solve_then_signal(*args, **kwargs):
        result = real(*args, **kwargs)
        rvd.outputs.interrupted = signal.SIGINT  # what the handler sets
        result.status, result.message = "failed", "ipopt failed (User_Requested_Stop)"
        return result

    monkeypatch.setattr(rvd.approach, "solve_problem", solve_then_signal)
    code, out, err = run(["solve", problem, "--json", tmp_path / "o.json"], capsys)
    assert code == 130 and out == "" and one_line(err) == "rvd solve: interrupted"
    assert listing(tmp_path) == ["problem.toml"]


def test_sweep_checks_for_an_interrupt_between_points(problem, tmp_path, capsys, monkeypatch):
    from rvd.approach.solve import ApproachSolver

    calls = []
    real = ApproachSolver.solve

    def solve_then_signal(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            rvd.outputs.interrupted = signal.SIGINT  # a swallowed SIGINT
        return real(self, *args, **kwargs)

    monkeypatch.setattr(ApproachSolver, "solve", solve_then_signal)
    code, _, err = run(["sweep", problem, "--vary", "horizon.duration_s=2000:2700:6",
                        "--no-verify", "--json", tmp_path / "s.json"], capsys)
    assert code == 130 and one_line(err) == "rvd sweep: interrupted"
    assert len(calls) == 2  # stopped at the next point
    assert listing(tmp_path) == ["problem.toml"]


def test_interrupt_while_writing_removes_the_set(problem, tmp_path, capsys, monkeypatch):
    def interrupted_plot(*args, **kwargs):
        raise KeyboardInterrupt

    keep = tmp_path / "keep.json"
    keep.write_text("precious")
    monkeypatch.setattr(rvd.approach.report, "plot_result", interrupted_plot)
    code, _, err = run(["solve", problem, "--json", keep, "--plot", tmp_path / "f.svg"],
                       capsys)
    assert code == 130 and one_line(err) == "rvd solve: interrupted"
    assert listing(tmp_path) == ["keep.json", "problem.toml"] and keep.read_text() == "precious"


def test_argparse_errors_keep_exit_2_with_usage(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["solve", "x.toml", "--bogus"])
    assert exc.value.code == 2 and "usage:" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["solve", "x.toml", "--method", "nope"])
    assert exc.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_px_field_folder_says_it_is_a_folder(tmp_path, capsys):
    code, _, err = run(["px", "--field", tmp_path, "--r-eci", "6730000", "0", "0", "--v-eci",
                        "0", "7000", "0"], capsys)
    assert code == 2 and "is a folder" in one_line(err)


def test_broken_pipe_is_a_quiet_success(tmp_path):
    # `rvd functions | head -1`: the reader goes away; no "Exception ignored", exit 0
    proc = subprocess.Popen([sys.executable, "-m", "rvd", "functions", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    proc.stdout.close()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and err == b""


# --------------------------------------------------------------------------------------------
# Control characters in echoed text
# --------------------------------------------------------------------------------------------


def test_printable_escapes_control_characters():
    assert printable("a\x1b[31mred\x07\tb\x7f\x9b") == "a\\x1b[31mred\\x07\\x09b\\x7f\\x9b"
    assert printable("one\ntwo") == "one\\x0atwo"
    assert printable("one\ntwo", newlines=True) == "one\ntwo"
    assert printable("x\u202eevil\u2028") == "x\\u202eevil\\u2028"  # bidi override, separator
    assert printable("caf\u00e9 \u03b1 \\x41") == "caf\u00e9 \u03b1 \\x41"  # kept; idempotent
    assert printable(printable("\x00\udcff")) == "\\x00\\udcff"


def test_control_characters_in_paths_and_names_are_escaped(problem, tmp_path, capsys,
                                                           monkeypatch):
    # before: the escape sequences went to the terminal raw
    bad = tmp_path / "bad\x1b[2Jname\x07.toml"
    bad.write_text("name = [\n")  # malformed TOML: the message starts with the path
    code, _, err = run(["solve", bad], capsys)
    assert code == 2
    line = one_line(err)
    assert "\x1b" not in line and "\x07" not in line and "\\x1b[2Jname\\x07" in line

    import dataclasses

    real = rvd.config.load_problem
    monkeypatch.setattr(rvd.config, "load_problem", lambda path: dataclasses.replace(
        real(path), name="vbar\x1b]0;pwned\x07\rname"))
    code, out, err = run(["solve", problem], capsys)
    assert code == 0, err
    assert "\x1b" not in out and "\x07" not in out and "\r" not in out
    assert "vbar\\x1b]0;pwned\\x07\\x0dname" in out.splitlines()[0]


# --------------------------------------------------------------------------------------------
# Interrupts, in a subprocess: SIGINT/SIGTERM in every phase, exit 130 within 1.5 s
# --------------------------------------------------------------------------------------------

#: the signal must end the process within this many seconds (the issue: within a second;
#: the watchdog allows 0.8 s, plus process exit on a loaded 2-core CI machine)
BOUND_S = 1.5


def _handlers_installed(pid: int) -> bool:
    """SIGTERM caught by the process (Linux /proc): rvd.cli.main has started."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
    caught = next(int(line.split()[1], 16) for line in status.splitlines()
                  if line.startswith("SigCgt:"))
    return bool(caught & (1 << (signal.SIGTERM - 1)))


class Child:
    """``python -m rvd ARGS`` in ``cwd``; stdout lines collected by a thread."""

    def __init__(self, args, cwd: Path, env_home: Path):
        env = dict(os.environ, XDG_STATE_HOME=str(env_home), PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen([sys.executable, "-m", "rvd", *map(str, args)], cwd=cwd,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     env=env, text=True, errors="replace")
        self.lines: list[str] = []
        self.stderr = ""
        self._out = threading.Thread(target=self._read, daemon=True)
        self._out.start()
        self._err = threading.Thread(target=self._read_err, daemon=True)
        self._err.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line)

    def _read_err(self):
        self.stderr = self.proc.stderr.read()

    def wait_until(self, condition, timeout: float) -> None:
        t0 = time.perf_counter()
        while not condition():
            if self.proc.poll() is not None:
                pytest.fail(f"rvd ended before the signal: {self.proc.returncode} "
                            f"{self.stderr}")
            if time.perf_counter() - t0 > timeout:
                self.proc.kill()
                pytest.fail("the phase to interrupt was not reached")
            time.sleep(0.01)

    def interrupt(self, sig) -> tuple[int, float]:
        t0 = time.perf_counter()
        self.proc.send_signal(sig)
        try:
            code = self.proc.wait(timeout=10)
        finally:
            self.proc.kill()
        elapsed = time.perf_counter() - t0
        self._err.join(timeout=5)
        return code, elapsed


@pytest.fixture
def slow_problem(tmp_path) -> Path:
    """The final approach with 400 intervals: ~4 s to build, ~20 s for IPOPT (2 cores);
    IPOPT prints its iterations (print_level 5) so that the test knows it is solving."""
    text = FINAL.read_text().replace("intervals = 100", "intervals = 400")
    path = tmp_path / "slow.toml"
    path.write_text(text + "\n[solver]\nprint_level = 5\n")
    return path


@pytest.mark.parametrize(("sig", "phase"), [
    pytest.param(sig, phase, id=f"{sig.name}-{phase}")
    for phase in ("parse", "build", "solve") for sig in (signal.SIGINT, signal.SIGTERM)
])
def test_signal_in_every_phase_exits_130_quickly_and_writes_nothing(slow_problem, tmp_path,
                                                                    sig, phase):
    # before: SIGINT during the build ignored in 5 of 10 tries; during IPOPT exit 3
    # "ipopt failed"; SIGTERM killed the process (no message, temporaries left)
    keep = tmp_path / "keep.json"
    keep.write_text("precious\n")
    child = Child(["solve", slow_problem, "--json", keep, "--plot", "new.png"], tmp_path,
                  tmp_path / "state")
    child.wait_until(lambda: _handlers_installed(child.proc.pid), timeout=30)
    if phase == "build":
        time.sleep(1.0)  # casadi imported, the NLP under construction (build takes ~4 s)
    elif phase == "solve":
        child.wait_until(lambda: any(line.startswith("iter") for line in child.lines),
                         timeout=60)
        time.sleep(0.2)
    code, elapsed = child.interrupt(sig)
    assert code == 130, child.stderr
    assert elapsed < BOUND_S, f"exit {elapsed:.2f} s after the signal"
    assert "interrupted" in child.stderr and "Traceback" not in child.stderr
    assert "internal error" not in child.stderr and "ipopt failed" not in child.stderr
    assert keep.read_text() == "precious\n"
    assert listing(tmp_path) == ["keep.json", "slow.toml"]  # no new file, no temporary


STUBBORN = """
import sys, time
from rvd import outputs
from rvd.commands import command
from rvd.cli import main

def args(p):
    p.add_argument("--json")

@command("stubborn", "writes a temporary, then ignores KeyboardInterrupt", args)
def run(a):
    out = outputs.OutputSet({"--json": a.json})
    with out:
        out.write_text("--json", "half")
        print("ready", flush=True)
        while True:  # like a C library that swallows the interrupt, or a long C call
            try:
                time.sleep(60)
            except KeyboardInterrupt:
                pass

sys.exit(main(["stubborn", "--json", sys.argv[1]]))
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_watchdog_ends_a_command_that_swallows_the_interrupt(tmp_path, sig):
    """Any registered command gets the boundary: a command that never returns after the
    signal is ended by the watchdog (exit 130) and its temporaries removed."""
    script = tmp_path / "stubborn.py"
    script.write_text(STUBBORN)
    keep = tmp_path / "keep.json"
    keep.write_text("precious\n")
    env = dict(os.environ, XDG_STATE_HOME=str(tmp_path / "state"))
    proc = subprocess.Popen([sys.executable, str(script), str(keep)], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline() == "ready\n"
        assert any(p.name.startswith(".keep.json.") for p in tmp_path.iterdir())
        t0 = time.perf_counter()
        proc.send_signal(sig)
        code = proc.wait(timeout=10)
        elapsed = time.perf_counter() - t0
    finally:
        proc.kill()
    err = proc.stderr.read()
    assert code == 130 and elapsed < BOUND_S, (code, elapsed, err)
    assert err == "rvd stubborn: interrupted\n"
    assert listing(tmp_path) == ["keep.json", "stubborn.py"] and keep.read_text() == "precious\n"


def test_a_signal_while_the_guard_installs_its_handlers_is_exit_130(monkeypatch, capsys):
    """The race CI met once: SIGTERM arrived while interrupt_guard started its watchdog
    thread (the handlers already installed, the boundary of the command not yet entered) and
    the KeyboardInterrupt escaped main() as a traceback. The handler's raise is reproduced at
    that point: main() answers 130 and one line."""
    from rvd import cli, outputs

    real_start = threading.Thread.start

    def start(self):
        if self.name == "rvd-interrupt":
            outputs._on_signal(signal.SIGTERM, None)  # what the handler does: raise
        return real_start(self)

    monkeypatch.setattr(threading.Thread, "start", start)
    monkeypatch.setattr(outputs, "interrupted", None)  # restored at teardown: later tests
    try:                                                # must not see this interrupt
        code = cli.main(["functions"])
    except KeyboardInterrupt:
        pytest.fail("the KeyboardInterrupt escaped rvd.cli.main")
    assert code == 130
    err = capsys.readouterr().err
    assert err == "rvd: interrupted\n", err
