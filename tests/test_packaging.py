"""Packaging and entry points: ``python -m rvd``, ``python -m rvd.cli``, the command registry,
the wheel (code and ``models/`` data) and the errors of gravity loading.

The wheel is built once per module, offline (``--no-build-isolation``: the dev extra brings a
setuptools that builds wheels by itself), from a copy of the checkout, so that no ``build/``
folder is left in the work tree and no stale file of an earlier build can leak into it.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

import rvd
import rvd.cli
import rvd.commands
from rvd import gravity
from rvd.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"
PX_STATE = ["--r-eci", "6778137", "0", "0", "--v-eci", "0", "7668.6", "0"]


def run_python(args, cwd, env=None, timeout=300):
    return subprocess.run([sys.executable, *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def env_without_models_dir(**extra):
    env = {k: v for k, v in os.environ.items() if k != "RVD_MODELS_DIR"}
    env.update(extra)
    return env


# --------------------------------------------------------------------------------------------
# Entry points and the command registry
# --------------------------------------------------------------------------------------------


def test_python_m_rvd_version(tmp_path):
    proc = run_python(["-m", "rvd", "--version"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"rvd {rvd.__version__}"


def test_python_m_rvd_cli_solve_sees_the_registered_commands(tmp_path):
    # `python -m rvd.cli` runs rvd/cli.py as __main__, a second copy of that module: the
    # commands must register in rvd.commands, not in rvd.cli (they once answered "invalid
    # choice: 'solve'" here).
    out = tmp_path / "v.json"
    proc = run_python(["-m", "rvd.cli", "solve", VBAR, "--json", out, "--quiet"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    assert json.loads(out.read_text())["status"] == "optimal"


def test_load_all_registers_every_module_of_rvd_commands():
    commands = rvd.commands.load_all()
    assert commands is rvd.commands.COMMANDS
    assert {"px", "solve"} <= set(commands)
    modules = {p.stem for p in Path(rvd.commands.__file__).parent.glob("*.py")
               if not p.stem.startswith("_")}
    assert {run.__module__ for _, _, run in commands.values()} == \
        {f"rvd.commands.{m}" for m in modules}
    sub = next(a for a in rvd.cli.build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == set(commands)


def test_a_new_command_is_one_dropped_in_file(tmp_path, monkeypatch, capsys):
    (tmp_path / "hello_probe.py").write_text(textwrap.dedent('''
        from rvd.commands import command

        def _arguments(p):
            p.add_argument("--who", default="world")

        @command("hello-probe", "Say hello (test probe).", _arguments)
        def run(args):
            print(f"hello {args.who}")
            return 0
    '''))
    monkeypatch.setattr(rvd.commands, "__path__", [*rvd.commands.__path__, str(tmp_path)])
    monkeypatch.delitem(sys.modules, "rvd.commands.hello_probe", raising=False)
    try:
        assert rvd.cli.main(["hello-probe", "--who", "rvd"]) == 0
        assert capsys.readouterr().out == "hello rvd\n"
    finally:
        rvd.commands.COMMANDS.pop("hello-probe", None)
        sys.modules.pop("rvd.commands.hello_probe", None)


def test_a_command_name_defined_twice_is_refused():
    def other_run(args):  # defined in this test module, not in rvd.commands.solve
        return 0

    with pytest.raises(RuntimeError, match="'solve' is defined twice"):
        rvd.commands.command("solve", "again", lambda p: None)(other_run)
    assert rvd.commands.COMMANDS["solve"][2].__module__ == "rvd.commands.solve"


# --------------------------------------------------------------------------------------------
# The wheel
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    anywhere = shutil.ignore_patterns("__pycache__", "*.egg-info", ".*_cache", ".hypothesis")
    at_root = {".git", ".venv", "build", "dist", "out"}  # repository state and build outputs

    def ignore(folder, names):
        return anywhere(folder, names) | (at_root & set(names) if Path(folder) == ROOT else set())

    src = tmp_path_factory.mktemp("src") / "rvd-src"
    shutil.copytree(ROOT, src, ignore=ignore)
    dist = tmp_path_factory.mktemp("dist")
    proc = run_python(["-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                       "-w", dist, src], cwd=dist)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (path,) = dist.glob("rvd-*.whl")
    return path


@pytest.fixture(scope="module")
def unzipped_wheel(wheel, tmp_path_factory) -> Path:
    site = tmp_path_factory.mktemp("site")
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(site)
    return site


def test_wheel_holds_every_package_module_and_models_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "rvd/_models/gravity/egm96.toml" in names
    data = {f"rvd/_models/{p.relative_to(ROOT / 'models').as_posix()}"
            for p in (ROOT / "models").rglob("*") if p.is_file()}
    assert data and data <= names, sorted(data - names)
    # pyproject.toml lists the packages: a new sub-package of rvd/ must be added there.
    code = {p.relative_to(ROOT).as_posix() for p in (ROOT / "rvd").rglob("*.py")
            if "__pycache__" not in p.parts}
    assert {"rvd/__main__.py", "rvd/commands/px.py", "rvd/commands/solve.py"} <= code
    assert code <= names, f"missing from the wheel (add to pyproject.toml): {sorted(code - names)}"
    assert not any(n.startswith(("tests/", "models/", "ocp/", "notebooks/")) for n in names)
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "rvd = rvd.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def test_installed_wheel_finds_its_data_and_solves(unzipped_wheel, tmp_path):
    # PYTHONPATH puts the unzipped wheel ahead of the editable install of this checkout; the
    # working folder is elsewhere and RVD_MODELS_DIR is unset, so the data can only come from
    # the package itself (importlib.resources).
    env = env_without_models_dir(PYTHONPATH=str(unzipped_wheel))
    probe = ("import json, rvd, rvd.gravity as g; f = g.load_field('egm96'); "
             "print(json.dumps({'file': rvd.__file__, 'models': str(g.models_dir()), "
             "'degree': f.degree, 'order': f.order}))")
    proc = run_python(["-c", probe], cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert Path(info["file"]).is_relative_to(unzipped_wheel)
    assert Path(info["models"]) == unzipped_wheel / "rvd" / "_models"
    assert (info["degree"], info["order"]) == (12, 12)  # EGM96 as shipped, to degree 12

    out = tmp_path / "v.json"
    proc = run_python(["-m", "rvd", "solve", VBAR, "--json", out, "--quiet"], cwd=tmp_path,
                      env=env)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(out.read_text())["status"] == "optimal"


# --------------------------------------------------------------------------------------------
# models_dir and the errors of gravity loading
# --------------------------------------------------------------------------------------------


def test_models_dir_honours_the_environment_then_the_checkout(tmp_path, monkeypatch):
    monkeypatch.setenv("RVD_MODELS_DIR", str(tmp_path))
    assert gravity.models_dir() == tmp_path
    with pytest.raises(InputError, match="egm96.toml does not exist"):
        gravity.load_field("egm96")  # the variable is obeyed, not silently bypassed
    monkeypatch.delenv("RVD_MODELS_DIR")
    if Path(rvd.__file__).resolve().parent == ROOT / "rvd":  # a checkout or editable install
        assert gravity.models_dir() == ROOT / "models"
    assert (gravity.models_dir() / "gravity" / "egm96.toml").is_file()


@pytest.mark.parametrize("name, match", [
    ("nosuch", "unknown gravity field 'nosuch'"),
    ("FOLDER", "is a folder"),
    ("FOLDER/nosuch.toml", "does not exist"),
    ("FOLDER/field.txt", "unsupported extension"),
    ("FOLDER/bad.toml", "malformed TOML"),
])
def test_gravity_loading_errors_are_input_errors(tmp_path, name, match):
    (tmp_path / "field.txt").write_text("")
    (tmp_path / "bad.toml").write_text("gm_m3_s2 = ")
    name = name.replace("FOLDER", str(tmp_path))
    with pytest.raises(InputError, match=match) as info:
        gravity.load_field(name)
    assert isinstance(info.value, ValueError)  # callers catching ValueError still do
    assert "\n" not in str(info.value)


def test_px_of_a_folder_says_it_is_a_folder(tmp_path, capsys):
    code = rvd.cli.main(["px", "--field", str(tmp_path), *PX_STATE])
    err = capsys.readouterr().err
    assert code == 2
    assert err == f"rvd px: error: gravity file {tmp_path} is a folder, not a .toml or ICGEM " \
        ".gfc file\n"
