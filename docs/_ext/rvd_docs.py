"""The generated parts of the rvd documentation, and its build-time checks (a Sphinx extension).

When the build starts (``builder-inited``) it writes, from the code itself:

* ``reference/api/*.rst``: one page per module of the ``rvd`` package (autodoc);
* ``reference/cli.md``: the usage and options of every ``rvd`` sub-command (from the parser of
  :mod:`rvd.cli`, i.e. the same text as ``rvd CMD --help``);
* ``reference/formats.md``: the file-format reference, from :mod:`rvd.schema` (the tables the
  file validators read);
* ``theory/_cited_*.md``: per source, every equation number cited in a docstring and the
  functions that cite it;
* ``_generated/lvlh_axes.svg``: the figure of the LVLH axes (``lvlh_figure.py``);
* ``notebooks/*.ipynb``: copies of ``../notebooks/`` (myst-nb executes them).

The ``rvd-run`` directive runs an ``rvd`` command at build time in a scratch folder (holding
``ocp/`` and ``models/``) and shows the command, its output and its exit code; ``:expect:``
is the exit code it must give (a different one is a build warning, so an error with ``-W``),
``:image:`` a figure the command wrote, shown below it.

When the build ends (``build-finished``, html) it warns (``-W``: fails) when a public name of
an rvd module (:func:`public_names`) is not in the API reference, a sub-command is not in the
CLI reference, or an internal link of the built HTML does not resolve
(:func:`check_internal_links`). A short or re-exported reference (``InputError``,
``rvd.transcription.Radau``) resolves to the one rvd object of that name
(:func:`resolve_short_names`).
"""

from __future__ import annotations

import html.parser
import importlib
import inspect
import logging as logging_module
import os
import pkgutil
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from urllib.parse import unquote, urlsplit

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

DOCS = Path(__file__).resolve().parent.parent
ROOT = DOCS.parent
LOG = logging.getLogger("rvd_docs")

#: modules not documented as API: the ``python -m rvd`` entry point (importing it runs rvd)
SKIP_MODULES = {"rvd.__main__"}


# --------------------------------------------------------------------------------------------
# Public names
# --------------------------------------------------------------------------------------------


def rvd_modules() -> list[str]:
    """Every module of the rvd package (importable, sorted), without :data:`SKIP_MODULES`."""
    import rvd

    names = ["rvd"]
    for info in pkgutil.walk_packages(rvd.__path__, "rvd."):
        if info.name in SKIP_MODULES or info.name.startswith("rvd._models"):
            continue
        names.append(info.name)
    return sorted(names)


def public_names(module_name: str) -> list[str]:
    """The public names of a module, as autodoc documents them: ``__all__`` when the module
    has one, else every name not starting with ``_`` that is defined in the module (functions,
    classes and module-level data assigned there)."""
    module = importlib.import_module(module_name)
    if hasattr(module, "__all__"):
        return list(module.__all__)
    out = []
    for name, value in vars(module).items():
        if name.startswith("_") or inspect.ismodule(value):
            continue
        if inspect.isfunction(value) or inspect.isclass(value):
            if getattr(value, "__module__", None) == module_name:
                out.append(name)
    return sorted(out)


# --------------------------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------------------------


def _write(path: Path, text: str) -> None:
    """Write only when the text changed (keeps Sphinx's incremental build honest)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def generate_api(out: Path | None = None) -> None:
    """One page per rvd module, and their index, into ``out`` (default
    ``docs/reference/api``)."""
    out = DOCS / "reference" / "api" if out is None else out
    modules = rvd_modules()
    wanted = {f"{m}.rst" for m in modules} | {"index.rst"}
    if out.is_dir():
        for stale in out.glob("*.rst"):
            if stale.name not in wanted:
                stale.unlink()
    for m in modules:
        title = f"``{m}``"
        text = f"{title}\n{'=' * len(title)}\n\n.. automodule:: {m}\n"
        exported = reexports(m)
        for name in undocumented_data(m):  # (autodata would show the docstring of its type)
            text += f"\n.. py:data:: {name}\n   :module: {m}\n\n   Public data of the module.\n"
        if exported:  # a package's names are documented where they are defined
            own = [name for name, where in exported if where == m]
            mod = importlib.import_module(m)
            own_code = [n for n in own if inspect.isfunction(getattr(mod, n))
                        or inspect.isclass(getattr(mod, n))]
            text += (f"   :members: {', '.join(own_code)}\n" if own_code
                     else "   :no-members:\n")
            for name in own:
                if name not in own_code:
                    text += (f"\n.. py:data:: {name}\n   :module: {m}\n\n"
                             "   Public data of the package.\n")
            others = [(n, w) for n, w in exported if w != m]
            if others:
                text += "\nIts other public names, documented in their modules:\n\n"
                text += "".join(f"* :py:obj:`{m}.{name} <{where}.{name}>`\n"
                                for name, where in others)
        _write(out / f"{m}.rst", text)
    theory = ":doc:`../../theory/index`" if out == DOCS / "reference" / "api" else "the theory"
    lines = ["API reference", "=============", "",
             "Generated from the docstrings (``sphinx.ext.autodoc``): every module of the ``rvd``",
             "package and every public name (``__all__``, or the public functions and classes",
             "a module defines). Equation numbers (Henderson, Cornelisse, Lovren & Pieper) and",
             f"units are those of the docstrings; {theory} pages map the equations",
             "to these functions.", ""]
    groups: dict[str, list[str]] = {}
    for m in modules:
        parts = m.split(".")
        key = "rvd" if len(parts) <= 2 and not _is_package(m) else ".".join(parts[:2])
        groups.setdefault(key, []).append(m)
    for key in sorted(groups, key=lambda k: (k != "rvd", k)):
        heading = "Core modules" if key == "rvd" else f"``{key}``"
        lines += [heading, "-" * len(heading), "", ".. toctree::", "   :maxdepth: 1", ""]
        lines += [f"   {m}" for m in groups[key]]
        lines.append("")
    _write(out / "index.rst", "\n".join(lines))


def undocumented_data(module_name: str) -> list[str]:
    """Public module-level data (not functions, classes, modules) of a plain module without a
    ``#:`` doc comment: autodoc's ``automodule`` leaves them out, so their pages list them."""
    if _is_package(module_name):
        return []
    from sphinx.pycode import ModuleAnalyzer

    module = importlib.import_module(module_name)
    commented = {name for (_cls, name) in ModuleAnalyzer.for_module(module_name)
                 .find_attr_docs()}
    out = []
    for name in assigned_names(module_name):
        value = getattr(module, name, None)
        if name.startswith("_") or name in commented or inspect.ismodule(value) \
                or inspect.isfunction(value) or inspect.isclass(value):
            continue
        out.append(name)
    return out


def assigned_names(module_name: str) -> list[str]:
    """The names a module assigns at its top level (``X = ...``, ``X: T = ...``)."""
    import ast

    source = inspect.getsource(importlib.import_module(module_name))
    names = []
    for node in ast.parse(source).body:
        targets = node.targets if isinstance(node, ast.Assign) else \
            [node.target] if isinstance(node, ast.AnnAssign) else []
        for t in targets:
            for leaf in ast.walk(t):
                if isinstance(leaf, ast.Name) and leaf.id not in names:
                    names.append(leaf.id)
    return names


def reexports(module_name: str) -> list[tuple[str, str]]:
    """(name, defining module) of the public names a *package* imports from its modules
    (``rvd.transcription.Radau`` is ``rvd.transcription.methods.Radau``); empty for a plain
    module (whose names autodoc documents on its own page)."""
    if not _is_package(module_name):
        return []
    module = importlib.import_module(module_name)
    out = []
    for name in public_names(module_name):
        value = getattr(module, name)
        if inspect.ismodule(value) or f"{module_name}.{name}" in rvd_modules():
            continue  # a name its own sub-module shadows once imported (none today)
        where = _defined_in(name, value, module_name)
        lazy = getattr(module, "_EXPORTS", {})  # rvd.approach: names imported on first use
        out.append((name, where or lazy.get(name) or module_name))
    return out


def _defined_in(name: str, value, skip: str) -> str | None:
    """The rvd module (other than ``skip``) that defines ``value`` under ``name``."""
    where = getattr(value, "__module__", None)
    if (inspect.isfunction(value) or inspect.isclass(value)) and where and where != skip:
        return where
    for m in rvd_modules():
        if m == skip or _is_package(m):
            continue
        mod = importlib.import_module(m)
        if mod.__dict__.get(name, None) is value and name in assigned_names(m):
            return m
    return None


def _is_package(name: str) -> bool:
    return hasattr(importlib.import_module(name), "__path__")


def cli_commands() -> dict:
    from rvd.commands import load_all

    return dict(sorted(load_all().items()))


def generate_cli() -> None:
    from rvd.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    lines = ["# CLI reference", "",
             "Generated from the parser of `rvd` (the text of `rvd COMMAND --help`). Every",
             "command exits 0 on success, 2 on bad input, 3 when the problem is not solved or",
             "not verified, 4 on an internal error (with a report file) and 130 when",
             "interrupted: see {doc}`../guide/exit-codes`; the guide has a worked example of",
             "each command.", "", "```text", _usage(parser), "```", ""]
    os.environ.setdefault("COLUMNS", "100")
    for name in cli_commands():
        p = sub.choices[name]
        lines += [f"(cli-{name})=", f"## `rvd {name}`", "", "```text", _usage(p), "```", ""]
    _write(DOCS / "reference" / "cli.md", "\n".join(lines))


def _usage(parser) -> str:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"
    try:
        text = parser.format_help()
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return text.replace("```", "'''").rstrip()


def generate_formats() -> None:
    from rvd.schema import format_reference_markdown

    _write(DOCS / "reference" / "formats.md", format_reference_markdown())


#: source label -> how the code names it (in docstrings and registry sources)
SOURCES = {
    "henderson": re.compile(r"henderson", re.IGNORECASE),
    "cornelisse": re.compile(r"cornelisse", re.IGNORECASE),
    "lovren": re.compile(r"lovren|pieper", re.IGNORECASE),
}
#: the source a docstring cites when it names none: by package
PACKAGE_SOURCE = {"rvd.rocket": "cornelisse", "rvd.sins": "lovren"}
#: an equation number in parentheses: (2.20), (4.2-58a), (B.6), (C.13); Lovren & Pieper
#: number theirs plainly: (41), (16a)
_EQ_DOTTED = re.compile(r"\((?:eq\.?\s*)?([A-C]\.\d+|\d+\.\d+(?:-\d+)?[a-z]?)\)")
_EQ_PLAIN = re.compile(r"\((?:eq\.?\s*)?(\d{1,2}[a-z]?)\)")
_EQ_RANGE = re.compile(r"\(([A-C]?\.?\d+(?:\.\d+)?)\)\s*-\s*\(([A-C]?\.?\d+(?:\.\d+)?)\)")


def _sources_named(text: str) -> list[str]:
    return [k for k, pattern in SOURCES.items() if pattern.search(text)]


def _equations(text: str, source: str) -> set[str]:
    found = set(_EQ_DOTTED.findall(text))
    if source == "lovren":
        found |= set(_EQ_PLAIN.findall(text)) - {"0"}
    return found


def citations() -> dict[str, dict[str, set[str]]]:
    """source -> {equation label -> {qualified Python names}}, from the docstrings of every rvd
    module, class, function and method: a docstring that names one source (``henderson
    (2.9)``) or, naming none, lies in a module or package of one source (its module docstring
    names it, or :data:`PACKAGE_SOURCE`), has its parenthesized equation numbers counted."""
    found: dict[str, dict[str, set[str]]] = {k: {} for k in SOURCES}
    for m in rvd_modules():
        module = importlib.import_module(m)
        module_doc = inspect.getdoc(module) or ""
        named = _sources_named(module_doc)
        default = next((v for k, v in PACKAGE_SOURCE.items() if m.startswith(k)),
                       named[0] if len(named) == 1 else None)
        for qual, doc in _docstrings(module):
            here = _sources_named(doc)
            source = here[0] if len(here) == 1 else (default if not here else None)
            if source is None:
                continue
            for eq in _equations(doc, source):
                found[source].setdefault(eq, set()).add(qual)
    return found


def registry_citations() -> dict[str, dict[str, set[str]]]:
    """source -> {equation label -> {registered Function names}}, from the ``source`` field of
    every registered CasADi Function (``henderson_1992_nasa_cr185676 Eq. (2.20)``)."""
    import rvd

    found: dict[str, dict[str, set[str]]] = {k: {} for k in SOURCES}
    for info in rvd.functions():
        named = _sources_named(info.source)
        if len(named) != 1:
            continue
        text = info.source
        for a, b in _EQ_RANGE.findall(text):
            text += f" ({a}) ({b})"
        for eq in _equations(text, named[0]):
            found[named[0]].setdefault(eq, set()).add(info.name)
    return found


def _docstrings(module):
    yield module.__name__, inspect.getdoc(module) or ""
    for name, value in vars(module).items():
        if name.startswith("_"):
            continue
        if (inspect.isfunction(value) or inspect.isclass(value)) \
                and getattr(value, "__module__", None) == module.__name__:
            yield f"{module.__name__}.{name}", inspect.getdoc(value) or ""
            if inspect.isclass(value):
                for attr, member in vars(value).items():
                    if attr.startswith("_") or not (inspect.isfunction(member)
                                                    or isinstance(member, property)):
                        continue
                    yield f"{module.__name__}.{name}.{attr}", inspect.getdoc(member) or ""


def _eq_key(label: str):
    return [(0, int(p), "") if p.isdigit() else (1, 0, p) for p in re.split(r"(\d+)", label)
            if p]


def generate_citations() -> None:
    python = citations()
    registered = registry_citations()
    documented = None
    for src in SOURCES:
        labels = sorted(set(python[src]) | set(registered[src]), key=_eq_key)
        rows = ["| equation | registered CasADi Functions | Python functions, classes, modules |",
                "|---|---|---|"]
        for eq in labels:
            funcs = ", ".join(f"`{f}`" for f in sorted(registered[src].get(eq, ())))
            where = ", ".join(_ref(q, documented) for q in sorted(python[src].get(eq, ())))
            rows.append(f"| ({eq}) | {funcs} | {where} |")
        if len(rows) == 2:
            rows.append("| - | nothing in the code cites this source yet | |")
        _write(DOCS / "theory" / f"_cited_{src}.md", "\n".join(rows) + "\n")


def _ref(qual: str, documented) -> str:
    module = importlib.import_module(qual.split(".")[0])
    del module
    parts = qual.split(".")
    # a module, or an object of a module
    for i in range(len(parts), 0, -1):
        head = ".".join(parts[:i])
        try:
            importlib.import_module(head)
        except ImportError:
            continue
        if i == len(parts):
            return f"{{py:mod}}`{qual}`"
        return f"{{py:obj}}`{qual}`"
    return f"`{qual}`"


def generate_figure() -> None:
    target = DOCS / "_generated" / "lvlh_axes.svg"
    script = DOCS / "lvlh_figure.py"
    if target.exists() and target.stat().st_mtime >= script.stat().st_mtime:
        return
    subprocess.run([sys.executable, str(script), str(target)], check=True)


def copy_notebooks() -> None:
    out = DOCS / "notebooks"
    out.mkdir(exist_ok=True)
    wanted = set()
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        wanted.add(nb.name)
        dest = out / nb.name
        if not dest.exists() or dest.read_bytes() != nb.read_bytes():
            shutil.copyfile(nb, dest)
    for stale in out.glob("*.ipynb"):
        if stale.name not in wanted:
            stale.unlink()


def notebook_names() -> list[str]:
    return sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))


def on_builder_inited(app) -> None:
    if app.config.rvd_docs_api_only:  # tests/test_docs_reference.py: the API pages alone
        generate_api(Path(app.srcdir) / "reference" / "api")
        return
    generate_figure()
    copy_notebooks()
    generate_api()
    generate_cli()
    generate_formats()
    generate_citations()


# --------------------------------------------------------------------------------------------
# The rvd-run directive
# --------------------------------------------------------------------------------------------


class RvdRun(SphinxDirective):
    """``rvd-run``: run an rvd command at build time and show it with its output.

    The argument is the command line after ``rvd`` (as a user types it from the repository
    root). Options: ``:expect:`` the exit code it must give (default 0); ``:image:`` a file it
    writes, shown below; ``:head:`` show only the first N lines of the output; ``:shell:``
    further shell commands to run after it in the same folder (e.g. ``make -C out``), shown and
    run with ``bash -c``; ``:setup:`` shell commands run (and shown) before it, e.g. to write
    a faulty file."""

    required_arguments = 1
    final_argument_whitespace = True
    option_spec = {"expect": directives.nonnegative_int, "image": directives.unchanged,
                   "head": directives.nonnegative_int, "shell": directives.unchanged,
                   "setup": directives.unchanged}

    def run(self):
        command = self.arguments[0]
        expect = self.options.get("expect", 0)
        with tempfile.TemporaryDirectory(prefix="rvd-docs-") as tmp:
            for folder in ("ocp", "models"):
                os.symlink(ROOT / folder, Path(tmp) / folder)
            env = dict(os.environ, COLUMNS="100", PYTHONWARNINGS="ignore")
            env.pop("RVD_MODELS_DIR", None)
            prologue = ""
            if "setup" in self.options:
                setup = self.options["setup"]
                pre = subprocess.run(["bash", "-c", setup], cwd=tmp, env=env,
                                     capture_output=True, text=True, timeout=600)
                prologue = f"$ {setup}\n{pre.stdout}{pre.stderr}"
                if pre.returncode != 0:
                    LOG.warning(f"rvd-run: `{setup}` exited {pre.returncode}:\n{pre.stderr}",
                                location=self.get_location())
            rvd = [sys.executable, "-m", "rvd", *shlex.split(command)]
            proc = subprocess.run(rvd, cwd=tmp, env=env, capture_output=True, text=True,
                                  timeout=600)
            shown = f"{prologue}$ rvd {command}\n{proc.stdout}{proc.stderr}".rstrip()
            if "head" in self.options:
                lines = shown.splitlines()
                if len(lines) > self.options["head"] + 1:
                    shown = "\n".join(lines[:self.options["head"] + 1] + ["..."])
            shown += f"\n$ echo $?\n{proc.returncode}"
            if proc.returncode != expect:
                LOG.warning(f"rvd-run: `rvd {command}` exited {proc.returncode}, expected "
                            f"{expect}:\n{proc.stdout}{proc.stderr}", location=self.get_location())
            if "shell" in self.options:
                script = self.options["shell"]
                sh = subprocess.run(["bash", "-c", script], cwd=tmp, env=env,
                                    capture_output=True, text=True, timeout=600)
                shown += f"\n$ {script}\n{sh.stdout}{sh.stderr}".rstrip()
                if sh.returncode != 0:
                    LOG.warning(f"rvd-run: `{script}` exited {sh.returncode}:\n{sh.stderr}",
                                location=self.get_location())
            block = nodes.literal_block(shown, shown)
            block["language"] = "console"
            result = [block]
            image = self.options.get("image")
            if image:
                produced = Path(tmp) / image
                if not produced.exists():
                    LOG.warning(f"rvd-run: `rvd {command}` did not write {image}",
                                location=self.get_location())
                else:
                    dest_dir = DOCS / "_generated" / "runs"
                    dest_dir.mkdir(parents=True, exist_ok=True)
                    dest = dest_dir / f"{self.env.docname.replace('/', '_')}_{Path(image).name}"
                    shutil.copyfile(produced, dest)
                    rel = os.path.relpath(dest, Path(self.env.doc2path(self.env.docname)).parent)
                    result.append(nodes.image(uri=rel.replace(os.sep, "/"),
                                              alt=f"figure written by rvd {command}"))
                    self.env.note_dependency(str(dest))
        return result


# --------------------------------------------------------------------------------------------
# Checks when the build is done
# --------------------------------------------------------------------------------------------


class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.hrefs: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "a" and a.get("name"):
            self.ids.add(a["name"])
        for key in ("href", "src"):
            if tag in ("a", "link", "img", "script") and a.get(key):
                self.hrefs.append(a[key])


def check_internal_links(outdir: str | Path) -> list[str]:
    """Every internal ``href``/``src`` of the built HTML that does not resolve: a missing file,
    or a ``#fragment`` that is not an ``id`` of the page it points to. External links
    (with a scheme, or ``//``) are not followed (the build has no network)."""
    outdir = Path(outdir)
    pages = {p: _Links() for p in outdir.rglob("*.html")}
    for page, parser in pages.items():
        parser.feed(page.read_text(encoding="utf-8", errors="replace"))
    problems = []
    for page, parser in sorted(pages.items()):
        for href in parser.hrefs:
            parts = urlsplit(href)
            if parts.scheme or href.startswith("//"):
                continue
            target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            rel = page.relative_to(outdir)
            if not target.exists():
                problems.append(f"{rel}: link {href!r}: no such file")
                continue
            frag = unquote(parts.fragment)
            if frag and target.suffix == ".html":
                ids = pages[target].ids if target in pages else set()
                if frag not in ids:
                    problems.append(f"{rel}: link {href!r}: no id {frag!r} in "
                                    f"{target.relative_to(outdir)}")
    return problems


def documented_objects(app) -> set[str]:
    """The fully qualified Python names in the build's inventory (autodoc's objects)."""
    return set(app.env.get_domain("py").objects)


def missing_public_names(objects: set[str], documented_modules: set[str] = frozenset()
                         ) -> list[str]:
    """Public names (:func:`public_names`) of rvd modules that the reference does not
    document: neither under the module, nor (a re-export) under the module defining it."""
    missing = []
    modules = set(rvd_modules())
    for m in rvd_modules():
        if m not in objects and m not in documented_modules:
            missing.append(m)
        module = importlib.import_module(m)
        for name in public_names(m):
            if f"{m}.{name}" in objects or f"{m}.{name}" in modules:  # (shadowed by a module)
                continue
            where = _defined_in(name, getattr(module, name, None), m) \
                or getattr(module, "_EXPORTS", {}).get(name)
            if where is None or f"{where}.{name}" not in objects:
                missing.append(f"{m}.{name}")
    return missing


def on_build_finished(app, exception) -> None:
    if exception is not None:
        return
    if app.builder.name == "html" or app.config.rvd_docs_api_only:
        modules = set(app.env.get_domain("py").modules)
        for name in missing_public_names(documented_objects(app), modules):
            LOG.warning(f"public name {name} is not in the API reference")
    if app.builder.name != "html" or app.config.rvd_docs_api_only:
        return
    cli = (DOCS / "reference" / "cli.md").read_text(encoding="utf-8")
    for name in cli_commands():
        if f"## `rvd {name}`" not in cli:
            LOG.warning(f"sub-command {name} is not in the CLI reference")
    for problem in check_internal_links(app.outdir):
        LOG.warning(f"broken internal link: {problem}")


def keep_public_data(app, what, name, obj, skip, options):
    """Document every public module-level name of an rvd module (autodoc skips data without a
    ``#:`` comment even with ``undoc-members``; they are public all the same)."""
    if what != "module" or not skip or name.startswith("_"):
        return None
    if inspect.ismodule(obj) or inspect.isfunction(obj) or inspect.isclass(obj):
        return None
    return False


def resolve_short_names(app, env, node, contnode):
    """A Python reference that names an rvd object by a short or re-exported path
    (``InputError``, ``NLPBuilder.solve``, ``rvd.transcription.Radau``) resolves to the one
    documented rvd object whose qualified name ends with the longest tail of the target that
    matches exactly one object."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    if not target or " " in target:
        return None
    objects = env.get_domain("py").objects
    parts = target.split(".")
    for i in range(len(parts)):
        tail = ".".join(parts[i:])
        candidates = [name for name in objects
                      if name.startswith("rvd") and (name == tail or name.endswith("." + tail))]
        if len(candidates) == 1:
            break
        if len(candidates) > 1:
            return None  # ambiguous: leave it to Sphinx (a warning)
    else:
        return None
    from sphinx.util.nodes import make_refnode

    entry = objects[candidates[0]]
    return make_refnode(app.builder, node.get("refdoc", ""), entry.docname, entry.node_id,
                        contnode, candidates[0])


#: ``|x|`` in a docstring is an absolute value or a norm, never a substitution (rvd defines
#: none): escaped, so that docutils shows it as written
_BARS = re.compile(r"(?<![\\\w`|])\|([^|\s`](?:[^|`\n]*[^|\s`])?)\|(?![\w`|])")


def escape_absolute_values(app, what, name, obj, options, lines) -> None:
    in_literal = False
    for i, line in enumerate(lines):
        stripped = line.strip()
        if stripped.endswith("::") or (stripped.startswith(".. ") and "::" in stripped):
            in_literal = True
            continue
        if in_literal and stripped and not line.startswith((" ", "\t")):
            in_literal = False
        if in_literal or "``" in line and _BARS.search(line.replace("``", "")) is None:
            continue
        pieces = line.split("``")
        for j in range(0, len(pieces), 2):  # outside inline literals only
            pieces[j] = _BARS.sub(r"\\|\1\\|", pieces[j])
        lines[i] = "``".join(pieces)


class KnownGaps(logging_module.Filter):
    """Drops the warnings listed in ``docs/known_gaps.txt`` (docstring defects in modules
    another issue owns, each line ``location-substring | message-substring``), counting them,
    so that ``-W`` fails on every other warning. The list is printed at the end of the build;
    an entry that no longer matches anything is itself a warning (the list only shrinks)."""

    def __init__(self):
        super().__init__()
        self.entries = []
        path = DOCS / "known_gaps.txt"
        if path.exists():
            for line in path.read_text(encoding="utf-8").splitlines():
                if line.strip() and not line.startswith("#"):
                    where, _, what = line.partition(" | ")
                    self.entries.append((where.strip(), what.strip()))
        self.hits = dict.fromkeys(self.entries, 0)

    def filter(self, record) -> bool:
        if record.levelno < logging_module.WARNING:
            return True
        location = getattr(record, "location", None)
        if isinstance(location, nodes.Node):
            from sphinx.util.logging import get_node_location

            location = get_node_location(location)
        message = record.getMessage()
        if message.startswith("docs/known_gaps.txt"):  # the report of a stale entry itself
            return True
        text = f"{location or ''} {message}"
        for entry in self.entries:
            if entry[0] in text and entry[1] in text:
                self.hits[entry] += 1
                return False
        return True


_GAPS = KnownGaps()


_READ_ALL = {"value": False}


def note_full_read(app, env, docnames) -> None:
    """Whether this build reads every document (a stale entry can only be told then: a cached
    document does not repeat its warnings)."""
    _READ_ALL["value"] = set(docnames) >= set(env.found_docs)


def report_gaps(app, exception) -> None:
    if exception is not None or app.builder.name != "html" or not _READ_ALL["value"]:
        return
    tolerated = sum(_GAPS.hits.values())
    if _GAPS.entries:
        LOG.info(f"rvd_docs: {tolerated} warnings of docs/known_gaps.txt tolerated "
                 f"({len(_GAPS.entries)} entries)")
    for entry, hits in _GAPS.hits.items():
        if hits == 0:
            LOG.warning(f"docs/known_gaps.txt entry no longer matches a warning: {entry}")


def _attribute_docstrings_are_prose() -> None:
    """Napoleon reads the first line of a data, attribute or property docstring as
    ``type: description``; rvd's ``#:`` comments and property docstrings are prose ("WGS-84
    flattening (source: NIMA ...)", "J2: the zonal coefficient"), so keep them as written."""
    from sphinx.ext.napoleon.docstring import GoogleDocstring

    GoogleDocstring._parse_attribute_docstring = lambda self: self._consume_to_end()


def setup(app):
    _attribute_docstrings_are_prose()
    for handler in logging_module.getLogger("sphinx").handlers:  # before -W counts a warning
        handler.filters.insert(0, _GAPS)
    app.connect("env-before-read-docs", note_full_read)
    app.connect("build-finished", report_gaps)
    app.add_config_value("rvd_docs_api_only", False, "env")
    app.connect("missing-reference", resolve_short_names)
    app.connect("builder-inited", on_builder_inited)
    app.connect("build-finished", on_build_finished)
    app.connect("autodoc-skip-member", keep_public_data)
    app.connect("autodoc-process-docstring", escape_absolute_values)
    app.add_directive("rvd-run", RvdRun)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
