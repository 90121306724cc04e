"""Sphinx configuration of the rvd documentation (build: ``docs/build``, see docs/README.md).

Sphinx + MyST + myst-nb: rvd's docstrings are reStructuredText with ``:math:`` roles and
``.. math::`` blocks (Henderson's equations), which Sphinx's autodoc renders as they are, while
the guide is written in Markdown (MyST) and the notebooks are executed and rendered by myst-nb
at build time. The generated parts (API pages, the CLI reference, the file-format reference
from :mod:`rvd.schema`, the equation-to-function tables, the LVLH figure, the notebook copies)
are written by ``_ext/rvd_docs.py`` when the build starts.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS.parent))
# the notebooks' kernels import the test oracles (tests/oracles) from the repository root, as
# nbmake's do (it runs them with cwd = notebooks/, whose parent is the root)
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(DOCS.parent), *filter(None, [os.environ.get("PYTHONPATH")])])

project = "rvd"
author = "the rvd developers"
copyright = "the rvd developers, Apache-2.0"  # noqa: A001
release = "0.1.0"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.doctest",
    "rvd_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "README.md", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints",
                    "jupyter_execute"]
root_doc = "index"

# every reference must resolve (broken references are warnings, and -W makes them errors)
nitpicky = True
# names that are not Python objects of rvd: the types of third-party libraries in docstrings
# and signatures, and the informal type words of numpydoc-style "Parameters" sections
nitpick_ignore_regex = [
    (r"py:.*", r"(ca|casadi|np|numpy|numpy\.typing|scipy|matplotlib|argparse|pathlib|"
               r"collections\.abc|typing|dataclasses|enum|os|io|subprocess|threading|"
               r"concurrent\.futures|types|signal|warnings)(\..*)?"),
    (r"py:class", r"(SX|MX|DM|Function|ndarray|ArrayLike|Path|Any|Callable|Iterable|"
                  r"Iterator|Mapping|Sequence|Namespace|ArgumentParser|Figure|Axes|"
                  r"NoneType|optional|callable|array|array-like|array_like|ClassVar|"
                  r"module|TextIO|Popen|Event|Lock|dtype|float64)"),
    (r"py:class", r"(int|float|str|bool|dict|list|tuple|None|object|bytes|type|complex)"
                  r"( or .*|, .*|\[.*)?"),
    (r"py:class", r"[0-9(].*"),  # shapes in napoleon types: "(3,)", "(6, N)"
    (r"py:class", r"True|False|None"),  # "bool, default False" in an Args type
    # prose that napoleon reads as the "type" of an Args/Returns/Attributes entry: a real
    # class name has no space, quote, bracket or slash and does not start in lower case
    (r"py:class", r".*[ '\"\[\]/,:].*|[a-z_].*|\..*"),
    (r"py:.*", r"_[A-Za-z].*|.*\._[A-Za-z].*"),  # private helpers named in signatures
]

# an ambiguous short reference in a docstring (``N``, ``b``) still links to one of its targets;
# a TOML example in a docstring that is a schema sketch, not valid TOML, is shown unhighlighted
suppress_warnings = ["ref.python", "misc.highlighting_failure"]

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# notebooks: executed at build time (a failing cell fails the build), never cached stale
nb_execution_mode = "force"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# every public function, class and module-level name a module defines (also those its
# __all__ leaves out: other pages and docstrings refer to them)
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True,
                           "member-order": "bysource", "ignore-module-all": True}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_preserve_defaults = False
autoclass_content = "both"
napoleon_google_docstring = True
napoleon_numpy_docstring = True
napoleon_use_ivar = True  # "Attributes:" sections as fields (autodoc documents the attributes)
add_module_names = False

html_theme = "furo"
html_title = "rvd documentation"
html_static_path = ["_static"]
html_show_sourcelink = False

# the guide's examples run from the repository root, as a user types them
doctest_global_setup = f"import os\nos.chdir({str(DOCS.parent)!r})\n"
