"""The references of the documentation are complete, and its link check can fail.

* a Sphinx build of the API pages alone (autodoc, as the site builds them) documents every
  public name of every rvd module (``__all__``, else the functions and classes it defines),
  counted here from the package itself and looked up in the built inventory;
* the CLI reference holds every sub-command with its full ``--help`` text;
* the internal-link checker of the build finds a missing page and a missing anchor in a
  hand-made site, and accepts a correct one.
"""

from __future__ import annotations

import importlib
import inspect
import pickle
import pkgutil
import sys

import pytest

import rvd
from rvd.gravity import models_dir

ROOT = models_dir().parent
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))
pytestmark = pytest.mark.filterwarnings("ignore:The mapping interface for autodoc options")


def _public(module_name: str) -> list[str]:
    module = importlib.import_module(module_name)
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [n for n, v in vars(module).items() if not n.startswith("_")
            and (inspect.isfunction(v) or inspect.isclass(v)) and v.__module__ == module_name]


@pytest.fixture(scope="module")
def api_inventory(tmp_path_factory) -> set[str]:
    from sphinx.cmd.build import build_main

    src = tmp_path_factory.mktemp("api")
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    conf = conf.replace("DOCS = Path(__file__).resolve().parent", f"DOCS = Path({str(DOCS)!r})")
    (src / "conf.py").write_text(conf + "\nrvd_docs_api_only = True\nhtml_static_path = []\n"
                                 "extensions = [e for e in extensions if e != 'myst_nb']\n"
                                 "source_suffix = {'.rst': 'restructuredtext'}\n",
                                 encoding="utf-8")
    (src / "index.rst").write_text("API\n===\n\n.. toctree::\n\n   reference/api/index\n",
                                   encoding="utf-8")
    doctrees = src / "_doctrees"
    code = build_main(["-q", "-W", "--keep-going", "-b", "dummy", "-d", str(doctrees), str(src),
                       str(src / "_out")])
    assert code == 0, "the API pages build with warnings (see the output above)"
    with open(doctrees / "environment.pickle", "rb") as fh:
        env = pickle.load(fh)
    py = env.domaindata["py"]
    return set(py["objects"]) | set(py["modules"])


def test_every_public_name_is_in_the_api_reference(api_inventory):
    modules = ["rvd"] + [m.name for m in pkgutil.walk_packages(rvd.__path__, "rvd.")
                         if m.name != "rvd.__main__" and not m.name.startswith("rvd._models")]
    assert len(modules) > 60
    missing = []
    for m in modules:
        if m not in api_inventory:
            missing.append(m)
        module = importlib.import_module(m)
        for name in _public(m):
            value = getattr(module, name)
            if f"{m}.{name}" in api_inventory or f"{m}.{name}" in modules:
                continue
            # a re-export counts where it is defined (rvd.transcription.Radau)
            where = getattr(value, "__module__", None) if (inspect.isfunction(value)
                                                           or inspect.isclass(value)) else None
            where = where or getattr(module, "_EXPORTS", {}).get(name)
            if where is None:
                where = next((o for o in modules if o != m and
                              getattr(importlib.import_module(o), name, object()) is value
                              and f"{o}.{name}" in api_inventory), None)
            if where is None or f"{where}.{name}" not in api_inventory:
                missing.append(f"{m}.{name}")
    assert missing == []


def test_every_cli_command_is_in_the_cli_reference():
    import rvd_docs

    from rvd.cli import build_parser
    from rvd.commands import load_all

    rvd_docs.generate_cli()
    page = (DOCS / "reference" / "cli.md").read_text(encoding="utf-8")
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    commands = load_all()
    assert {"solve", "sweep", "simulate", "codegen", "guidance", "px", "functions"} <= set(commands)
    for name in commands:
        assert f"## `rvd {name}`" in page, name
        for action in sub.choices[name]._actions:  # every option of the command is shown
            for flag in action.option_strings:
                assert flag in page, (name, flag)
    # and every command has a page of the guide, or is a documented exception
    guide = {p.stem for p in (DOCS / "guide").glob("*.md")}
    assert set(commands) - guide == set()


def test_the_internal_link_check_finds_missing_pages_and_anchors(tmp_path):
    import rvd_docs

    (tmp_path / "sub").mkdir()
    (tmp_path / "index.html").write_text(
        '<a href="sub/page.html#here">ok</a> <a href="sub/page.html#nowhere">bad anchor</a>'
        ' <a href="missing.html">bad page</a> <a href="https://example.com/x">external</a>'
        ' <img src="sub/figure.svg"> <a href="#top">self</a><div id="top"></div>',
        encoding="utf-8")
    (tmp_path / "sub" / "page.html").write_text('<h1 id="here">x</h1><a href="../index.html">'
                                                "up</a>", encoding="utf-8")
    (tmp_path / "sub" / "figure.svg").write_text("<svg/>", encoding="utf-8")
    problems = rvd_docs.check_internal_links(tmp_path)
    assert len(problems) == 2
    assert any("nowhere" in p for p in problems)
    assert any("missing.html" in p for p in problems)
    (tmp_path / "index.html").write_text('<a href="sub/page.html#here">ok</a>', encoding="utf-8")
    assert rvd_docs.check_internal_links(tmp_path) == []
