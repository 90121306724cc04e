"""Export one rvd model Function as a self-contained flight-code package (C99, no heap).

::

    from rvd.codegen.export import export_function
    result = export_function("rvd_gravity_j2_px", "out/j2_px")   # or a casadi.Function
    # make -C out/j2_px: librvd_gravity_j2_px.a, librvd_gravity_j2_px_f.a, rvd_demo, rvd_demo_f

What ``out_dir`` then holds, for a Function ``<name>``:

``<name>.c``, ``<name>.h``
    CasADi's code generator (:data:`CODEGEN_OPTIONS`): C99, only ``<math.h>``, no heap, no
    writable static data; the API ``int <name>(const casadi_real** arg, casadi_real** res,
    casadi_int* iw, casadi_real* w, int mem)`` with caller-provided work arrays of the sizes
    ``<name>_SZ_ARG``, ``_SZ_RES``, ``_SZ_IW``, ``_SZ_W``. One change to CasADi's text
    (:func:`silence_unused_parameters`) makes it pass :data:`STRICT_FLAGS`.
``<name>_f.c``
    the float build of ``<name>.c`` (``casadi_real`` = ``float``, every external symbol with
    the suffix ``_f``, so that a header/library mismatch is a link error, not wrong numbers).
``rvd_<stem>_eval.h``, ``rvd_<stem>_eval.c`` (``<stem>``: ``<name>`` without ``rvd_``)
    the readable header: every input and output with its name, size, unit (and, for the
    ``x``/``u``/``p`` vectors of a model, its named blocks), the source equation, the work
    sizes; and ``int rvd_<stem>_eval(const casadi_real *in..., casadi_real *out...)``, which
    keeps the work arrays on its own stack (``casadi_real``: ``double``, ``float`` in the
    float build).
``rvd_demo.c``, ``Makefile``, ``README.md``
    a demo that reads the inputs from its command line and prints every output; static
    libraries ``lib<name>.a`` (double) and ``lib<name>_f.a`` (float) and the demos
    ``rvd_demo``, ``rvd_demo_f``, all built with :data:`STRICT_FLAGS`; the flight engineer's
    README.
``.rvd-export.json``
    the marker that says rvd wrote the folder (and what is in it).

An onboard guidance solver (:func:`export_guidance`, ``rvd codegen FILE.toml``) is the same
package for the Function :func:`rvd.approach.onboard.guidance_function` of a problem, with a
demo of its own (the initial relative state on the command line, two lines out: the control
to apply now and the solver status, the format ``rvd guidance`` prints), a README on the
solver (shrinking horizon, warm start, call sequence) and the code size, static memory and
time per call measured on the exporting machine.

The folder is written atomically: everything is produced in a temporary sibling folder and
renamed into place. ``out_dir`` may be missing (its parent must exist), an empty folder, or a
folder an earlier export wrote (the marker, and nothing but its files and their build
products): then it is replaced. Anything else (a file, a folder with other content) is
refused with :class:`rvd.errors.InputError` before any work.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import textwrap
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from rvd import outputs
from rvd.errors import InputError

__all__ = ["CODEGEN_OPTIONS", "GUIDANCE_CODEGEN_OPTIONS", "MARKER", "MEASURE_FLAGS",
           "PRECISIONS", "STATIC_MEMORY_BUDGET", "STRICT_FLAGS", "ExportResult",
           "export_function", "export_guidance", "silence_unused_parameters"]

#: The flags every file of an export compiles with (the Makefile's STRICT).
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror")

#: The builds an export can offer.
PRECISIONS = ("double", "float")

#: The file that marks a folder as written by :func:`export_function`.
MARKER = ".rvd-export.json"

#: casadi.CodeGenerator options of an export, and why.
CODEGEN_OPTIONS: dict[str, object] = {
    "with_header": True,       # <name>.h: the prototypes and the <name>_SZ_* work-size macros
    "with_mem": False,         # no memory-object API: the caller passes every work array
    "main": False,             # a library, no main()
    "mex": False,              # no MATLAB entry point
    "cpp": False,              # C, not C++
    "with_export": False,      # no visibility/dllexport attributes: a static library
    "with_import": False,
    "verbose": False,          # no per-operation comments (they triple the size)
    "verbose_runtime": False,  # no printf in the runtime: <math.h> is the only include
    "include_math": True,
    "casadi_real": "double",   # the float build defines casadi_real before including the file
    "casadi_int": "long long int",  # CasADi's own: an export also loads with casadi.external
    "avoid_stack": True,       # intermediates live in the caller's w[], not on the stack
    "codegen_scalars": False,
}

#: C99 keywords (a parameter of rvd_<name>_eval may not be one).
_C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary".split())

_HEAP_CALL = re.compile(r"\b(malloc|calloc|realloc|free)\s*\(")
_SZ_MACRO = re.compile(r"#define (\w+)_SZ_(ARG|RES|IW|W) (\d+)")
_TABLE = re.compile(r"static const (casadi_int|casadi_real) \w+\[(\d+)\]")
#: a function definition at column 0 whose body starts on the next line (CasADi's layout)
_DEFINITION = re.compile(r"^(?:static )?[A-Za-z_][\w \*]*?\b(\w+)\(([^;{}()]*)\)\s*\{[ \t]*$",
                         re.MULTILINE)


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_function` (or :func:`export_guidance`) wrote.

    ``work`` is ``{"arg": sz_arg, "res": sz_res, "iw": sz_iw, "w": sz_w}`` (element counts,
    from the generated header); ``work_bytes`` and ``static_bytes`` are per precision, on an
    LP64 target (8-byte pointers); ``static_bytes`` counts the read-only tables (sparsity
    patterns, constants), there is no writable static data.

    ``sections`` (measured exports only, else empty): per precision, the section sizes in
    bytes of ``<name>.o`` compiled on the exporting machine with the Makefile's flags
    (``{"text", "rodata", "data", "bss"}``, from ``size -A``; ``"stack"``, where the compiler
    reports frame sizes: a bound on the stack one call of ``<name>()`` takes, from GCC's
    ``-fstack-usage``). ``timing``: per precision, what the export's timing program printed
    there as ``key=value`` numbers (a guidance export: ``calls``, ``median_ns``, ``max_ns``
    per call, and ``miss_position_m``, ``miss_velocity_m_s`` of its closed loop), or empty.
    """

    name: str
    out_dir: Path
    files: tuple[str, ...]
    precision: tuple[str, ...]
    work: dict[str, int]
    work_bytes: dict[str, int]
    static_bytes: dict[str, int]
    source_bytes: int
    sections: dict[str, dict[str, int]] = field(default_factory=dict)
    timing: dict[str, dict[str, float]] = field(default_factory=dict)

    def static_memory_bytes(self, precision: str = "double") -> int:
        """Work arrays (if the caller makes them static) plus the object's read-only and
        writable data: measured sections where there are, else the tables in the source."""
        data = self.sections.get(precision)
        if data is None:
            return self.work_bytes[precision] + self.static_bytes[precision]
        return self.work_bytes[precision] + data["rodata"] + data["data"] + data["bss"]


@dataclass(frozen=True)
class _Doc:
    """What an export documents beyond the Function's own names and sizes (keys of
    ``units``, ``notes`` and ``blocks``: ``(kind, io name)``, kind ``"in"``/``"out"``)."""

    description: str
    source: str
    command: str  # the command line that writes such an export
    #: CODEGEN_OPTIONS changed for this export (with the reason in the caller)
    options: Mapping[str, object] = field(default_factory=dict)
    units: Mapping[tuple[str, str], str] = field(default_factory=dict)
    notes: Mapping[tuple[str, str], str] = field(default_factory=dict)
    blocks: Mapping[tuple[str, str], tuple] = field(default_factory=dict)
    #: a demo of its own: ``(name, ios) -> C text`` of rvd_demo.c, and its line in README
    demo: Callable[[str, tuple], str] | None = None
    demo_what: str = "a demo: inputs from the command line, every output printed"
    marker: Mapping[str, object] = field(default_factory=dict)
    #: measured at export: a C timing program (a ``main`` printing ``key=value`` numbers)
    #: built and run with each build, or "" for the section sizes only; None: not measured
    timing_program: str | None = None
    #: ``(sections, facts) -> sections``: the README's sections, changed or added to
    readme: Callable[[dict, dict], dict] | None = None
    #: the Function the float build is generated from (same name and interface; e.g. a
    #: tolerance set for single precision), or None: the double build's source, in float
    float_function: ca.Function | None = None
    #: the generic demo's inputs when its command line has no numbers (input name ->
    #: column-major values; zeros for the others), and what they are, for its usage text
    demo_defaults: Mapping[str, Sequence[float]] = field(default_factory=dict)
    demo_defaults_what: str = "every input is zero"


@dataclass(frozen=True)
class _IO:
    """One input or output as the export documents it."""

    kind: str  # "in" / "out"
    index: int
    name: str  # the Function's name for it
    param: str  # the C parameter name in rvd_<name>_eval
    rows: int
    cols: int
    unit: str
    blocks: tuple[tuple[int, int, str, str, str], ...]  # (start, stop, name, unit, text)
    note: str = ""  # one line: what it is

    @property
    def numel(self) -> int:
        return self.rows * self.cols


# --------------------------------------------------------------------------------------------
# The export
# --------------------------------------------------------------------------------------------


def export_function(name_or_function: str | ca.Function, out_dir: str | os.PathLike, *,
                    precision: tuple[str, ...] | list[str] = PRECISIONS,
                    units: Mapping[str, str] | None = None, description: str | None = None,
                    source: str | None = None) -> ExportResult:
    """Write the flight-code package of one Function into ``out_dir`` (see the module text).

    ``name_or_function``: a name of :func:`rvd.registry.function_names` (its units, source
    and model blocks are documented) or a ``casadi.Function`` (the registered one of that
    name gets the same documentation; another gets its names and sizes only).
    ``precision``: the builds the Makefile makes by default, ``"double"`` and/or ``"float"``.
    ``units`` (input/output name -> unit, e.g. ``{"t_go": "s"}``), ``description`` (one
    sentence) and ``source`` (the equations it implements) document a Function the registry
    does not know, or replace the registry's text.

    Raises :class:`InputError` for an unknown name, a bad ``precision``, or an ``out_dir``
    that cannot be (re)placed, before anything is built; a Function whose generated C would
    use the heap is refused too. Nothing is left behind on a failure or an interrupt.
    """
    precision = _precisions(precision)
    name = _name_of(name_or_function)
    target, state = _check_out_dir(out_dir)
    outputs.check_interrupt()
    f, info, model = _resolve(name_or_function)
    doc = _doc_of(name, info, units, description, source)
    return _export(f, model, doc, target, state, out_dir, precision)


def _doc_of(name: str, info, units, description, source) -> _Doc:
    """The documentation of Function ``name``: its registry entry (``info``, or None),
    with what the caller gives taking precedence."""
    known = {}
    if info is not None:
        known = {("in", n): u for n, _, u in info.inputs}
        known.update({("out", n): u for n, _, u in info.outputs})
    for io_name, unit in (units or {}).items():
        if not isinstance(io_name, str) or not isinstance(unit, str):
            raise InputError(f"units must map input/output names to unit strings, got "
                             f"{io_name!r}: {unit!r}")
        known[("in", io_name)] = known[("out", io_name)] = unit
    if description is None:
        description = info.description if info is not None else \
            "(not a registered rvd Function)"
    if source is None:
        source = info.source if info is not None else "(not given)"
    return _Doc(description=description, source=source, units=known,
                command=f"rvd codegen --function {name}")


def _export(f: ca.Function, model, doc: _Doc, target: Path, state: str, given,
            precision: tuple[str, ...]) -> ExportResult:
    """Write the package of ``f`` into a temporary sibling of ``target`` and rename it into
    place (``target``/``state`` from :func:`_check_out_dir`)."""
    ios = _ios(f, doc, model)
    outputs.check_interrupt()
    parent = target.parent
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.rvd-", dir=parent))
    except OSError as exc:
        raise InputError(f"--out {os.fspath(given)!r}: cannot write in folder "
                         f"{str(parent)!r}: {exc.strerror}") from None
    try:
        result = _write_package(f, doc, ios, tmp, precision)
        outputs.check_interrupt()
        _install(tmp, target, state, given)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return ExportResult(f.name(), target, result["files"], precision, result["work"],
                        result["work_bytes"], result["static_bytes"], result["source_bytes"],
                        result["sections"], result["timing"])


def _precisions(precision) -> tuple[str, ...]:
    if isinstance(precision, str):
        precision = (precision,)
    chosen = tuple(p for p in PRECISIONS if p in precision)
    unknown = [p for p in precision if p not in PRECISIONS]
    if unknown or not chosen:
        raise InputError(f"precision must be one or both of {list(PRECISIONS)}, got "
                         f"{list(precision)!r}")
    return chosen


def _name_of(name_or_function) -> str:
    from rvd import registry

    if isinstance(name_or_function, ca.Function):
        name = name_or_function.name()
    elif isinstance(name_or_function, str):
        name = name_or_function
        registry.model_of(name)  # an unknown name: InputError with the closest names
    else:
        raise InputError(f"expected a Function name or a casadi.Function, got "
                         f"{type(name_or_function).__name__}")
    if not name.isidentifier() or not name.isascii() or name in _C_KEYWORDS:
        raise InputError(f"Function name {name!r} is not a C identifier")
    return name


def _resolve(name_or_function):
    """``(f, info, model)``: the Function, its FunctionInfo (or None) and its model
    description (or None: no model blocks to document)."""
    from rvd import registry

    f = name_or_function
    if isinstance(f, str):
        f = registry.function(f)
    name = f.name()
    registered = name in registry.function_names() and registry.function(name) is f
    if not registered:
        return _dense(f), None, None
    model_name = registry.model_of(name)  # the model description that names x, u, p
    model = registry.model(model_name) if model_name is not None else None
    return _dense(f), registry.function_info(name), model


def _dense(f: ca.Function) -> ca.Function:
    """``f`` with dense inputs and outputs (the documented arrays are full column-major
    matrices): ``f`` itself when they are (every registered Function), else a wrapper."""
    if all(f.sparsity_in(i).is_dense() for i in range(f.n_in())) and \
            all(f.sparsity_out(i).is_dense() for i in range(f.n_out())):
        return f
    sym = ca.SX if f.is_a("SXFunction") else ca.MX
    args = [sym.sym(f.name_in(i), f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
    outs = f.call([ca.project(a, f.sparsity_in(i)) for i, a in enumerate(args)])
    return ca.Function(f.name(), args, [ca.densify(o) for o in outs], f.name_in(), f.name_out())


def _ios(f: ca.Function, doc: _Doc, model) -> tuple[_IO, ...]:
    """Every input and output with its C parameter name, size, unit, blocks and note."""
    from rvd import registry

    units = doc.units
    items = []
    used: set[str] = set()
    for kind, names, size in (("in", f.name_in(), f.size_in), ("out", f.name_out(), f.size_out)):
        for i, io_name in enumerate(names):
            rows, cols = size(i)
            param = io_name if io_name.isidentifier() and io_name.isascii() else f"{kind}{i}"
            if param in _C_KEYWORDS or param in used or param.startswith("rvd_"):
                param = f"{kind}_{param}"
            used.add(param)
            blocks = tuple(doc.blocks.get((kind, io_name), ()))
            placeholder = registry.placeholder(io_name)
            if model is not None and placeholder is not None:
                blocks = _blocks(model, *placeholder)
            items.append(_IO(kind, i, io_name, param, int(rows), int(cols),
                             units.get((kind, io_name), ""), blocks,
                             doc.notes.get((kind, io_name), "")))
    return tuple(items)


def _blocks(model, vec: str, rate: bool):
    from rvd.modeling import rate_unit

    out, start = [], 0
    for b in model.blocks(vec):
        name = f"d/dt {b.name}" if rate else b.name
        unit = rate_unit(b.unit) if rate else b.unit
        out.append((start, start + b.size, name, unit, b.description))
        start += b.size
    return tuple(out)


# --------------------------------------------------------------------------------------------
# out_dir: checked up front, replaced at the end
# --------------------------------------------------------------------------------------------


def _check_out_dir(out_dir) -> tuple[Path, str]:
    """The resolved target folder and its state: ``"new"``, ``"empty"`` or ``"rvd"`` (an
    earlier export); InputError for anything that may not be replaced."""
    given = os.fspath(out_dir)
    if not given:
        raise InputError("--out: empty path")
    target = Path(os.path.realpath(given))  # a symlink is written through
    if not target.parent.is_dir():
        raise InputError(f"--out {given!r}: folder {str(target.parent)!r} does not exist")
    if not os.path.lexists(target):
        return target, "new"
    if not target.is_dir():
        raise InputError(f"--out {given!r} exists and is not a folder: refusing to replace it")
    return target, _folder_state(target, given)


def _folder_state(target: Path, given: str) -> str:
    try:
        entries = sorted(os.listdir(target))
    except OSError as exc:
        raise InputError(f"--out {given!r}: cannot read the folder: {exc.strerror}") from None
    if not entries:
        return "empty"
    marker = target / MARKER
    try:
        data = json.loads(marker.read_text(encoding="utf-8"))
        allowed = set(data["files"]) | set(data["build_products"])
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError(f"--out {given!r} is a folder that is not empty and was not written by "
                         "rvd codegen: refusing to replace it (give a new or empty folder)"
                         ) from None
    extra = [e for e in entries if e not in allowed]
    if extra:
        raise InputError(f"--out {given!r} was written by rvd codegen but now holds other "
                         f"files too ({', '.join(repr(e) for e in extra[:3])}"
                         f"{' ...' if len(extra) > 3 else ''}): refusing to replace it")
    return "rvd"


def _install(tmp: Path, target: Path, state: str, given) -> None:
    """Rename the finished ``tmp`` folder into place (an earlier export is replaced)."""
    mode = 0o777 & ~outputs.umask()
    if state == "rvd":
        with contextlib.suppress(OSError):
            mode = target.stat().st_mode & 0o7777  # a replaced folder keeps its mode
    os.chmod(tmp, mode)
    backup = None
    try:
        if state == "rvd":
            backup = Path(tempfile.mkdtemp(prefix=f".{target.name}.rvd-old-", dir=tmp.parent))
        # the renames are not torn by SIGINT/SIGTERM: a signal arriving inside is raised after
        with outputs.critical():
            if state != "new" or os.path.lexists(target):
                # still what was checked? (another process may have written there since)
                _, now = _check_out_dir(target)
                if now != state and not (state == "new" and now == "empty"):
                    raise InputError(f"--out {os.fspath(given)!r} changed while exporting: "
                                     "nothing written")
            if backup is not None:
                os.rename(target, backup)  # onto the empty placeholder folder
                try:
                    os.rename(tmp, target)
                except BaseException:
                    os.rename(backup, target)
                    raise
            else:
                os.rename(tmp, target)  # a missing or empty target folder
    except OSError as exc:
        raise InputError(f"--out {os.fspath(given)!r}: cannot write: {exc.strerror}") from None
    finally:
        if backup is not None:
            shutil.rmtree(backup, ignore_errors=True)


# --------------------------------------------------------------------------------------------
# The package's files
# --------------------------------------------------------------------------------------------


def silence_unused_parameters(source: str) -> tuple[str, int]:
    """CasADi's C with ``(void)param;`` at the top of every multi-line function body that
    never mentions ``param``: CasADi passes ``iw``, ``w`` and ``mem`` to every generated
    function, used or not, and ``-Wextra -Werror`` rejects an unused parameter. This is the
    only change made to CasADi's text. Returns the text and the number of casts added."""
    lines = source.split("\n")
    casts: dict[int, str] = {}  # line index of a definition -> the line to insert after it
    for m in _DEFINITION.finditer(source):
        first = source.count("\n", 0, m.start())
        last = next((j for j in range(first + 1, len(lines)) if lines[j] == "}"), None)
        if last is None:
            continue
        body = "\n".join(lines[first + 1:last])
        params = []
        for part in m.group(2).split(","):
            words = re.findall(r"[A-Za-z_]\w*", part)
            if words and words[-1] != "void":
                params.append(words[-1])
        unused = [p for p in params if not re.search(rf"\b{re.escape(p)}\b", body)]
        if unused:
            casts[first] = ("  " + " ".join(f"(void){p};" for p in unused)
                            + "  /* unused (added by rvd) */")
    out_lines: list[str] = []
    for i, line in enumerate(lines):
        out_lines.append(line)
        if i in casts:
            out_lines.append(casts[i])
    return "\n".join(out_lines), sum(c.count("(void)") for c in casts.values())


def _generate(f: ca.Function, folder: Path, options=None) -> tuple[str, str]:
    cg = ca.CodeGenerator(f"{f.name()}.c", {**CODEGEN_OPTIONS, **(options or {})})
    cg.add(f)
    cg.generate(str(folder) + os.sep)
    c_path, h_path = folder / f"{f.name()}.c", folder / f"{f.name()}.h"
    source, _ = silence_unused_parameters(c_path.read_text(encoding="utf-8"))
    header = h_path.read_text(encoding="utf-8")
    heap = _HEAP_CALL.search(source)
    if heap:
        raise InputError(f"Function {f.name()!r} cannot be exported without heap memory: its "
                         f"generated C calls {heap.group(1)}()")
    c_path.write_text(source, encoding="utf-8")
    return source, header


def _work_sizes(name: str, header: str) -> dict[str, int]:
    sizes = {kind.lower(): int(n) for stem, kind, n in _SZ_MACRO.findall(header) if stem == name}
    if set(sizes) != {"arg", "res", "iw", "w"}:  # pragma: no cover - a CasADi change
        raise RuntimeError(f"{name}.h has no <name>_SZ_ARG/RES/IW/W macros")
    return sizes


def _external_names(name: str, header: str) -> list[str]:
    """The functions ``<name>.h`` declares (all external symbols of ``<name>.c`` apart from
    CasADi's internal helpers, which carry the CASADI_PREFIX)."""
    names = re.findall(r"^[^#\n][^(\n]*?\b(\w+)\([^)]*\);", header, re.MULTILINE)
    return [n for n in names if n == name or n.startswith(f"{name}_")]


def _ascii(text: str) -> str:
    """Text for a C comment or string: ASCII only, no comment end, no trigraphs."""
    table = {"§": "Sec. ", "–": "-", "—": "-", "’": "'", "‘": "'", "“": '"', "”": '"',
             "×": "x", "°": "deg", "µ": "u", "·": "*"}
    text = "".join(table.get(c, c) for c in text)
    text = text.encode("ascii", "backslashreplace").decode("ascii")
    return text.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")


def _c_string(text: str) -> str:
    text = _ascii(text).replace("\\", "\\\\").replace('"', '\\"').replace("?", "\\?")
    text = text.replace("\n", "\\n")
    return f'"{text}"'


def _write_package(f: ca.Function, doc: _Doc, ios, folder: Path, precision) -> dict:
    name = f.name()
    api = _api(name)
    source, header = _generate(f, folder, doc.options)
    work = _work_sizes(name, header)
    externals = _external_names(name, header)
    tables = _TABLE.findall(source)
    static_bytes = {p: sum(int(n) * (8 if t == "casadi_int" or p == "double" else 4)
                           for t, n in tables) for p in precision}
    real = {"double": 8, "float": 4}
    work_bytes = {p: 8 * (work["arg"] + work["res"]) + 8 * work["iw"] + real[p] * work["w"]
                  for p in precision}
    demo = doc.demo(name, ios) if doc.demo is not None else _demo_source(name, doc, ios)
    body = f"{name}.c" if doc.float_function is None else f"{name}_float.c"
    texts = {
        f"{api}.h": _wrapper_header(name, doc, ios, work, externals),
        f"{api}.c": _wrapper_source(name, ios, work),
        "rvd_demo.c": demo,
        "Makefile": _makefile(name, precision, body),
    }
    if "float" in precision:
        if body != f"{name}.c":
            texts[body] = _float_body(doc.float_function, folder, doc.options, header)
        texts[f"{name}_f.c"] = _float_source(name, body)
    for file_name, text in texts.items():
        (folder / file_name).write_text(text, encoding="utf-8")
    sections, timing = {}, {}
    if doc.timing_program is not None:
        sections, timing = _measure(folder, name, precision, doc.timing_program)
    files = sorted([f"{name}.c", f"{name}.h", *texts, "README.md", MARKER])
    facts_float_body = body if body in texts else None
    facts = {"name": name, "api": api, "work": work, "work_bytes": work_bytes,
             "static_bytes": static_bytes, "precision": precision,
             "options": {**CODEGEN_OPTIONS, **doc.options},
             "source_bytes": len(source.encode()), "files": files, "sections": sections,
             "timing": timing, "float_body": facts_float_body}
    (folder / "README.md").write_text(_readme(doc, ios, facts), encoding="utf-8")
    marker = {"written_by": "rvd codegen", "function": name, **doc.marker,
              "rvd": _rvd_version(), "casadi": ca.__version__, "precision": list(precision),
              "files": files, "build_products": _build_products(name)}
    (folder / MARKER).write_text(json.dumps(marker, indent=2) + "\n", encoding="utf-8")
    return {"files": tuple(files), "work": work, "work_bytes": work_bytes,
            "static_bytes": static_bytes, "source_bytes": len(source.encode()),
            "sections": sections, "timing": timing}


# -- measured at export: section sizes (size -A) and time per call ---------------------------


#: the flags an export is measured with: the Makefile's defaults
MEASURE_FLAGS = (*STRICT_FLAGS, "-O2")


def _measure(folder: Path, name: str, precision, timing_program: str):
    """``(sections, timing)`` of the package in ``folder`` (see :class:`ExportResult`),
    compiled in a subfolder that is removed again; ``({}, {})`` without a C compiler or
    ``size``. A compile that fails with the strict flags is a bug of the export
    (RuntimeError)."""
    from rvd.codegen.build import compiler

    cc, size = compiler(), shutil.which("size")
    if cc is None or size is None:
        return {}, {}
    api = _api(name)
    work = folder / ".rvd-measure"
    work.mkdir()
    try:
        jobs = {p: [cc, *MEASURE_FLAGS, "-fstack-usage", "-I", str(folder), "-c",
                    str(folder / f"{name}{'_f' if p == 'float' else ''}.c"), "-o",
                    str(work / f"{name}_{p}.o")] for p in precision}
        if timing_program:
            (work / "rvd_timing.c").write_text(timing_program, encoding="utf-8")
            for p in precision:
                flag = ["-DRVD_FLOAT"] if p == "float" else []
                jobs[f"eval_{p}"] = [cc, *MEASURE_FLAGS, *flag, "-I", str(folder), "-c",
                                     str(folder / f"{api}.c"), "-o", str(work / f"{api}_{p}.o")]
                jobs[f"main_{p}"] = [cc, *MEASURE_FLAGS, *flag, "-I", str(folder), "-c",
                                     str(work / "rvd_timing.c"), "-o", str(work / f"main_{p}.o")]
        _run_tools(jobs, work)  # a warning of the strict flags: RuntimeError, nothing written
        try:
            sections = {p: _sections(size, work / f"{name}_{p}.o") for p in precision}
        except subprocess.CalledProcessError:  # e.g. $CC a cross compiler `size` cannot read
            return {}, {}
        source = (folder / f"{name}.c").read_text(encoding="utf-8")
        for p in precision:
            stack = _stack_bound(work / f"{name}_{p}.su", source, name, p)
            if stack is not None:
                sections[p]["stack"] = stack
        timing = {}
        if timing_program:
            _run_tools({f"link_{p}": [cc, str(work / f"main_{p}.o"), str(work / f"{api}_{p}.o"),
                                      str(work / f"{name}_{p}.o"), "-lm", "-o",
                                      str(work / f"rvd_timing_{p}")] for p in precision}, work)
            for p in precision:  # one after the other: the timings do not share the machine
                try:
                    out = _run_tools({"run": [str(work / f"rvd_timing_{p}")]}, work)["run"]
                except OSError:  # not a program of this machine ($CC a cross compiler)
                    return sections, {}
                timing[p] = {k: float(v) for k, v in re.findall(r"(\w+)=(\S+)", out)}
        return sections, timing
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _run_tools(jobs: dict[str, list[str]], cwd: Path, timeout_s: float = 600.0):
    """Run the commands of ``jobs`` side by side (interrupts honoured: they are killed);
    return each one's output. RuntimeError naming the first that fails."""
    procs, logs = {}, {}
    try:
        for label, argv in jobs.items():
            logs[label] = open(cwd / f"{label}.log", "w+", encoding="utf-8")  # noqa: SIM115
            procs[label] = subprocess.Popen(argv, cwd=cwd, stdout=logs[label],
                                            stderr=subprocess.STDOUT)
        start = time.monotonic()
        while any(proc.poll() is None for proc in procs.values()):
            outputs.check_interrupt()
            if time.monotonic() - start > timeout_s:
                raise RuntimeError(f"measuring the export: {sorted(jobs)} took more than "
                                   f"{timeout_s:g} s")
            time.sleep(0.02)
        texts = {}
        for label, proc in procs.items():
            logs[label].seek(0)
            texts[label] = logs[label].read()
            if proc.returncode != 0:
                raise RuntimeError(f"measuring the export: {Path(jobs[label][0]).name} exit "
                                   f"{proc.returncode}: {texts[label][-2000:]}")
        return texts
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                with contextlib.suppress(Exception):
                    proc.wait(5)
        for log in logs.values():
            log.close()


def _stack_bound(su: Path, source: str, name: str, precision: str) -> int | None:
    """A bound on the stack one call of ``name()`` takes: the deepest chain of calls in the
    generated ``source`` (the functions each function body calls), each function counted
    with its frame from GCC's ``-fstack-usage`` file ``su`` (a function the compiler inlined
    has no entry there: its frame is inside its caller's). None without the file, or with a
    frame that is not static (a VLA, ``alloca``)."""
    try:
        lines = su.read_text(encoding="utf-8").splitlines()
    except OSError:
        return None
    frames = {}
    for line in lines:
        parts = line.rsplit("\t", 2)
        if len(parts) != 3 or not parts[1].isdigit() or parts[2] != "static":
            return None
        frames[parts[0].rsplit(":", 1)[-1].split(".")[0]] = int(parts[1])
    # the compiled names: CasADi's casadi_X are CODEGEN_PREFIX X (<name>_X, <name>_f_X in the
    # float build), the API's <name>... carry _f after <name> in the float build
    prefix, entry = (f"{name}_f_", f"{name}_f") if precision == "float" else (f"{name}_", name)
    lines = source.split("\n")
    calls: dict[str, set[str]] = {}
    for m in _DEFINITION.finditer(source):
        first = source.count("\n", 0, m.start())
        last = next((j for j in range(first + 1, len(lines)) if lines[j] == "}"), len(lines))
        body = "\n".join(lines[first + 1:last])
        calls[m.group(1)] = set(re.findall(rf"\b(casadi_\w+|{name}\w*)\s*\(", body)) - {
            m.group(1)}

    def compiled(fn: str) -> str:
        if fn.startswith("casadi_"):
            return prefix + fn[len("casadi_"):]
        return entry + fn[len(name):]

    def deepest(fn: str, path: frozenset) -> int:
        below = [deepest(c, path | {c}) for c in calls.get(fn, ()) if c not in path]
        return frames.get(compiled(fn), 0) + max(below, default=0)

    return deepest(name, frozenset({name}))


def _sections(size: str, obj: Path) -> dict[str, int]:
    """``{"text", "rodata", "data", "bss"}`` bytes of an object (``size -A``; every section
    of each kind, e.g. ``.rodata.cst8`` with ``.rodata``)."""
    text = subprocess.run([size, "-A", str(obj)], capture_output=True, text=True,
                          check=True).stdout
    out = dict.fromkeys(("text", "rodata", "data", "bss"), 0)
    for line in text.splitlines():
        parts = line.split()
        if len(parts) < 2 or not parts[1].isdigit():
            continue
        for kind in out:
            if parts[0] == f".{kind}" or parts[0].startswith(f".{kind}."):
                out[kind] += int(parts[1])
    return out


def _api(name: str) -> str:
    """The convenience entry point (and its header's stem): ``rvd_<stem>_eval``, where
    ``<stem>`` is ``name`` without its ``rvd_`` prefix (``rvd_cw_xdot`` -> ``rvd_cw_xdot_eval``,
    declared in ``rvd_cw_xdot_eval.h``)."""
    stem = name[4:] if name.startswith("rvd_") else name
    return f"rvd_{stem}_eval"


def _rvd_version() -> str:
    from rvd import __version__

    return __version__


def _build_products(name: str) -> list[str]:
    api = _api(name)
    return [f"{name}.o", f"{name}_f.o", f"{api}.o", f"{api}_f.o", f"lib{name}.a",
            f"lib{name}_f.a", "rvd_demo", "rvd_demo_f"]


# -- rvd_<name>.h ---------------------------------------------------------------------------


def _io_lines(ios, kind: str) -> list[str]:
    width = max([len(io.name) for io in ios] + [4])
    lines = []
    for io in (io for io in ios if io.kind == kind):
        unit = _ascii(io.unit) if io.unit else "(not given)"
        lines.append(f" *   {io.kind:<3} {io.index:>2}  {io.name:<{width}}  "
                     f"{io.rows} x {io.cols}  unit: {unit}")
        if io.param != io.name:
            lines.append(f" *          C parameter: {io.param}")
        if io.note:
            lines += _prose(io.note, indent=" *          ")
        for start, stop, bname, bunit, text in io.blocks:
            where = f"[{start}]" if stop - start == 1 else f"[{start}:{stop}]"
            lines.append(f" *          {where:<8} {_ascii(bname)}  ({_ascii(bunit)})  "
                         f"{_ascii(text)}")
    return lines


def _eval_prototype(name: str, ios, indent: str = "    ") -> str:
    api = _api(name)
    params = [f"const casadi_real *{io.param}" if io.kind == "in" else f"casadi_real *{io.param}"
              for io in ios]
    return f"int {api}(\n" + ",\n".join(indent + p for p in params) + ")"


def _prose(text: str, width: int = 92, indent: str = " * ") -> list[str]:
    """``text`` as comment lines `` * ...`` of at most ``width`` characters (ASCII)."""
    return textwrap.wrap(_ascii(text), width, initial_indent=indent, subsequent_indent=indent,
                         break_long_words=False, break_on_hyphens=False) or [" *"]


def _wrapper_header(name: str, doc: _Doc, ios, work, externals) -> str:
    api = _api(name)
    guard = f"RVD_{name.upper()}_WRAPPER_H"
    description, source = doc.description, doc.source
    n_in = sum(io.kind == "in" for io in ios)
    stack = [f"arg[{work['arg']}] (const casadi_real *)", f"res[{work['res']}] (casadi_real *)",
             f"iw[{work['iw']}] (casadi_int)", f"w[{work['w']}] (casadi_real)"]
    renames = "\n".join([*(f"#  define {n} {n.replace(name, name + '_f', 1)}"
                            for n in externals), f"#  define {api} {api}_f"])
    numel = "\n".join(f"#define {api}_{io.kind}_{io.param}_numel {io.numel}" for io in ios)
    lines = [
        f"/* {api}.h: {name}",
        f" * exported by rvd codegen (rvd {_rvd_version()}, CasADi {ca.__version__})",
        " *",
        *_prose(description),
        *_prose(f"Source: {source}"),
        " *",
        " * Every input and output is a dense rows x cols matrix stored column-major in an",
        " * array of casadi_real (double; float in the float build), rows*cols numbers long.",
        " * Units are SI; \"a (0:3), b (3:6)\" gives the unit of components 0..2 and 3..5; the",
        " * named blocks of a model vector follow its line.",
        " *",
        " * Inputs:",
        *_io_lines(ios, "in"),
        " *",
        " * Outputs:",
        *_io_lines(ios, "out"),
        " *",
        *_prose(f"Work arrays of {name}() (element counts; the {name}_SZ_* macros of "
                f"{name}.h):"),
        f" *   {', '.join(stack)}.",
        *_prose(f"{api}() keeps them on its own stack: about "
                f"{8 * (work['arg'] + work['res'] + work['iw']) + 8 * work['w']} bytes "
                f"(double, 64-bit), plus the frame of {name}() itself."),
        " *",
        *_prose(f"No heap memory, no writable static data: every call is independent "
                f"(reentrant and thread-safe). The mem argument of {name}() is unused; "
                f"{name}_checkout() always returns 0 and {name}_release(), _incref(), "
                "_decref() do nothing (CasADi's API)."),
        " *",
        *_prose(f"Float build: compile with -DRVD_FLOAT and link lib{name}_f.a. Its symbols "
                "carry the suffix _f (mapped below), so that a header/library mismatch fails "
                "to link."),
        " */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "#ifdef RVD_FLOAT",
        "#  ifndef casadi_real",
        "#    define casadi_real float",
        "#  endif",
        renames,
        "#endif",
        "",
        f'#include "{name}.h"',
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        "",
        "/* casadi_real must be what the library was built with (float with RVD_FLOAT) */",
        "#ifdef RVD_FLOAT",
        f"typedef char {api}_real_is_float[sizeof(casadi_real) == sizeof(float) ? 1 : -1];",
        "#else",
        f"typedef char {api}_real_is_double[sizeof(casadi_real) == sizeof(double) ? 1 : -1];",
        "#endif",
        "",
        f"#define {api}_n_in {n_in}",
        f"#define {api}_n_out {len(ios) - n_in}",
        "/* numbers in each array (rows * cols) */",
        numel,
        "",
        f"/* Evaluate {name} once: inputs first, then outputs, in the order listed above.",
        " * A null input pointer reads as zeros, a null output pointer is not written.",
        f" * Returns 0 on success (the value of {name}()). */",
        _eval_prototype(name, ios) + ";",
        "",
        "#ifdef __cplusplus",
        '} /* extern "C" */',
        "#endif",
        "",
        f"#endif /* {guard} */",
        "",
    ]
    return "\n".join(lines)


# -- rvd_<name>.c, <name>_f.c -----------------------------------------------------------------


def _work_declarations(name: str, work, prefix: str = "rvd_") -> tuple[list[str], dict]:
    decl, ptr = [], {}
    types = {"arg": "const casadi_real *", "res": "casadi_real *", "iw": "casadi_int ",
             "w": "casadi_real "}
    for kind in ("arg", "res", "iw", "w"):
        if work[kind] > 0:
            decl.append(f"  {types[kind]}{prefix}{kind}[{name}_SZ_{kind.upper()}];")
            ptr[kind] = f"{prefix}{kind}"
        else:
            ptr[kind] = "0"
    return decl, ptr


def _wrapper_source(name: str, ios, work) -> str:
    api = _api(name)
    decl, ptr = _work_declarations(name, work)
    ins = [io for io in ios if io.kind == "in"]
    outs = [io for io in ios if io.kind == "out"]
    body = [f"  rvd_arg[{io.index}] = {io.param};" for io in ins]
    body += [f"  rvd_res[{io.index}] = {io.param};" for io in outs]
    unused = [io.param for io in ins if work["arg"] == 0] + \
        [io.param for io in outs if work["res"] == 0]
    lines = [
        f"/* {api}.c: the convenience entry point of {api}.h (rvd codegen).",
        " * Compiled twice by the Makefile: as is (double) and with -DRVD_FLOAT (float). */",
        f'#include "{api}.h"',
        "",
        _eval_prototype(name, ios),
        "{",
        *decl,
        *body,
        *([f"  {' '.join(f'(void){p};' for p in unused)}"] if unused else []),
        f"  return {name}({ptr['arg']}, {ptr['res']}, {ptr['iw']}, {ptr['w']}, 0);",
        "}",
        "",
    ]
    return "\n".join(lines)


def _float_body(f: ca.Function, folder: Path, options, header: str) -> str:
    """The C of ``f`` (the float build's own Function) for ``<name>_float.c``: generated
    beside the double build's, it must declare exactly what ``<name>.h`` declares."""
    scratch = folder / ".float"
    scratch.mkdir()
    try:
        source, float_header = _generate(f, scratch, options)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    if float_header != header:  # pragma: no cover - a caller bug: another interface
        raise RuntimeError(f"the float build's Function {f.name()!r} has another interface")
    return source


def _float_source(name: str, body: str | None = None) -> str:
    api = _api(name)
    body = body or f"{name}.c"
    own = ("" if body == f"{name}.c" else
           f" * It compiles {body}, generated from the float build's own Function (the same\n"
           " * but for what README.md says), not {name}.c.\n")
    return "\n".join([
        f"/* {name}_f.c: the float build of {name}.c (rvd codegen): casadi_real is float and",
        f" * every external symbol carries the suffix _f ({name}_f, {name}_f_work, ...; CasADi's",
        f" * internal helpers the prefix {name}_f_), so that a program can link both builds.",
        " * Literals and <math.h> calls stay double (C's usual conversions): an operation with",
        " * one of them is evaluated in double and rounded to float."
        + ("\n" + own.rstrip("\n") if own else "") + " */",
        "#define RVD_FLOAT 1",
        "#define CASADI_CODEGEN_PREFIX",
        f"#define CODEGEN_PREFIX {name}_f_",
        f'#include "{api}.h"',
        f'#include "{body}"',
        "",
    ])


# -- rvd_demo.c -------------------------------------------------------------------------------


def _demo_source(name: str, doc: _Doc, ios) -> str:
    api = _api(name)
    ins = [io for io in ios if io.kind == "in"]
    outs = [io for io in ios if io.kind == "out"]
    total = sum(io.numel for io in ins)
    usage = [f"usage: %s [{total} numbers]",
             f"Evaluates {name} once and prints every output, one line each:",
             "  NAME [UNIT] = numbers (%.17g, column-major)",
             f"Give all {total} input numbers, inputs in this order, each column-major,",
             f"or none: with no numbers {doc.demo_defaults_what}.",
             "Inputs:"]
    for io in ins:
        usage.append(f"  {io.name:<20} {io.rows} x {io.cols}  [{io.unit or 'unit not given'}]")
    usage_c = "\n".join(
        [f"  fprintf(to, {_c_string(usage[0] + chr(10))}, prog);"]
        + [f"  fputs({_c_string(line + chr(10))}, to);" for line in usage[1:]])
    arrays, args, reads = [], [], []
    for io in ins:
        if io.numel:
            values = doc.demo_defaults.get(io.name)
            init = "{0}" if values is None else _c_doubles(np.ravel(values, order="F"))
            arrays.append(f"  casadi_real {io.param}[{io.numel}] = {init};")
            args.append(io.param)
            reads.append(f"    {{ {io.param}, {io.numel} }},")
        else:
            args.append("0")
    for io in outs:
        if io.numel:
            arrays.append(f"  casadi_real {io.param}[{io.numel}] = {{0}};")
            args.append(io.param)
        else:
            args.append("0")
    prints = []
    for io in outs:
        label = f"{io.name} [{io.unit or 'unit not given'}] ="
        if io.numel:
            prints.append(f"  print_output({_c_string(label)}, {io.param}, {io.numel});")
        else:
            prints.append(f"  print_output({_c_string(label)}, 0, 0);")
    description = _ascii(doc.description)
    lines = [
        f"/* rvd_demo.c: evaluate {name} once from the command line (rvd codegen).",
        f" * {description}",
        " * Built by the Makefile as rvd_demo (double) and rvd_demo_f (float, -DRVD_FLOAT).",
        " * Exit 0 on success, 2 on a bad command line, 1 if the evaluation fails. */",
        "#include <stdio.h>",
        "#include <stdlib.h>",
        "#include <string.h>",
        f'#include "{api}.h"',
        "",
        f"#define N_NUMBERS {total}",
        "",
        "struct rvd_input { casadi_real *values; int n; };",
        "",
        "static void usage(FILE *to, const char *prog)",
        "{",
        usage_c,
        "}",
        "",
        "static void print_output(const char *label, const casadi_real *v, int n)",
        "{",
        "  int i;",
        '  printf("%s", label);',
        '  for (i = 0; i < n; ++i) printf(" %.17g", (double)v[i]);',
        '  printf("\\n");',
        "}",
        "",
        "int main(int argc, char **argv)",
        "{",
        *arrays,
        "  struct rvd_input inputs[] = {",
        *reads,
        "    { 0, 0 }",
        "  };",
        "  int k = 1, i, j;",
        '  if (argc == 2 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {',
        "    usage(stdout, argv[0]);",
        "    return 0;",
        "  }",
        "  if (argc != 1 && argc != 1 + N_NUMBERS) {",
        '    fprintf(stderr, "%s: expected %d numbers or none, got %d\\n", argv[0], N_NUMBERS,'
        " argc - 1);",
        "    usage(stderr, argv[0]);",
        "    return 2;",
        "  }",
        "  for (i = 0; argc > 1 && inputs[i].values != 0; ++i) {",
        "    for (j = 0; j < inputs[i].n; ++j, ++k) {",
        "      char *end = 0;",
        "      double x = strtod(argv[k], &end);",
        "      if (end == argv[k] || *end != '\\0') {",
        '        fprintf(stderr, "%s: argument %d (%s) is not a number\\n", argv[0], k,'
        " argv[k]);",
        "        return 2;",
        "      }",
        "      inputs[i].values[j] = (casadi_real)x;",
        "    }",
        "  }",
        f"  if ({api}({', '.join(args)}) != 0) {{",
        f'    fprintf(stderr, "%s: {name} failed\\n", argv[0]);',
        "    return 1;",
        "  }",
        *prints,
        "  return 0;",
        "}",
        "",
    ]
    return "\n".join(lines)


# -- Makefile ---------------------------------------------------------------------------------


def _makefile(name: str, precision, body: str | None = None) -> str:
    api = _api(name)
    body = body or f"{name}.c"
    goals = []
    if "double" in precision:
        goals += [f"lib{name}.a", "rvd_demo"]
    if "float" in precision:
        goals += [f"lib{name}_f.a", "rvd_demo_f"]
    strict = " ".join(STRICT_FLAGS)
    rules = [
        f"# Makefile of the {name} export (rvd codegen). POSIX make; see README.md.",
        "#   make                 the static libraries and the demo programs",
        "#   make CFLAGS=-O2      other optimisation or target flags (CC, AR, LDFLAGS likewise)",
        "# Every file compiles with STRICT; CFLAGS adds to it, it does not replace it.",
        "CC = cc",
        "AR = ar",
        "CFLAGS = -O2",
        "LDFLAGS =",
        f"STRICT = {strict}",
        "LDLIBS = -lm",
        "",
        f"all: {' '.join(goals)}",
        "",
        f"{name}.o: {name}.c {name}.h",
        f"\t$(CC) $(STRICT) $(CFLAGS) -c {name}.c -o {name}.o",
        f"{api}.o: {api}.c {api}.h {name}.h",
        f"\t$(CC) $(STRICT) $(CFLAGS) -c {api}.c -o {api}.o",
        f"lib{name}.a: {name}.o {api}.o",
        f"\trm -f lib{name}.a",
        f"\t$(AR) rcs lib{name}.a {name}.o {api}.o",
        f"rvd_demo: rvd_demo.c {api}.h {name}.h lib{name}.a",
        f"\t$(CC) $(STRICT) $(CFLAGS) $(LDFLAGS) rvd_demo.c lib{name}.a $(LDLIBS) -o rvd_demo",
        "",
    ]
    if "float" in precision:
        rules += [
            f"{name}_f.o: {name}_f.c {body} {name}.h {api}.h",
            f"\t$(CC) $(STRICT) $(CFLAGS) -c {name}_f.c -o {name}_f.o",
            f"{api}_f.o: {api}.c {api}.h {name}.h",
            f"\t$(CC) $(STRICT) $(CFLAGS) -DRVD_FLOAT -c {api}.c -o {api}_f.o",
            f"lib{name}_f.a: {name}_f.o {api}_f.o",
            f"\trm -f lib{name}_f.a",
            f"\t$(AR) rcs lib{name}_f.a {name}_f.o {api}_f.o",
            f"rvd_demo_f: rvd_demo.c {api}.h {name}.h lib{name}_f.a",
            f"\t$(CC) $(STRICT) $(CFLAGS) -DRVD_FLOAT $(LDFLAGS) rvd_demo.c lib{name}_f.a "
            "$(LDLIBS) -o rvd_demo_f",
            "",
        ]
    rules += [
        "clean:",
        f"\trm -f {' '.join(_build_products(name))}",
        "",
        ".PHONY: all clean",
        "",
    ]
    return "\n".join(rules)


# -- README.md --------------------------------------------------------------------------------


def _io_table(items) -> str:
    notes = any(io.note for io in items)
    rows = ["| # | name | size (rows x cols) | unit |" + (" what |" if notes else ""),
            "|---|---|---|---|" + ("---|" if notes else "")]
    for io in items:
        rows.append(f"| {io.index} | `{io.name}` | {io.rows} x {io.cols} | "
                    f"{io.unit or '(not given)'} |" + (f" {io.note} |" if notes else ""))
        for start, stop, bname, bunit, text in io.blocks:
            where = f"{start}" if stop - start == 1 else f"{start}:{stop}"
            rows.append(f"| | {where}: `{bname}` | {stop - start} | {bunit} ({text}) |"
                        + (" |" if notes else ""))
    return "\n".join(rows)


def _memory_rows(facts) -> list[str]:
    """The README's memory table (and, where measured, the object's sections)."""
    precision, work = facts["precision"], facts["work"]
    real = {"double": 8, "float": 4}
    rows = ["| | " + " | ".join(precision) + " |", "|---|" + "---|" * len(precision)]
    rows.append("| work arrays, 64-bit target (arg, res: 8-byte pointers) | "
                + " | ".join(f"{facts['work_bytes'][p]} B" for p in precision) + " |")
    bytes32 = {p: 4 * (work["arg"] + work["res"]) + 8 * work["iw"] + real[p] * work["w"]
               for p in precision}
    rows.append("| work arrays, 32-bit target (4-byte pointers) | "
                + " | ".join(f"{bytes32[p]} B" for p in precision) + " |")
    rows.append("| read-only tables (sparsity patterns, constants) | "
                + " | ".join(f"{facts['static_bytes'][p]} B" for p in precision) + " |")
    sections = facts["sections"]
    if sections:
        rows.append("| measured `.rodata` of the object (tables, literals) | "
                    + " | ".join(f"{sections[p]['rodata']} B" for p in precision) + " |")
        rows.append("| measured code size (`.text` of the object) | "
                    + " | ".join(f"{sections[p]['text']} B" for p in precision) + " |")
        if all("stack" in sections[p] for p in precision):
            rows.append("| measured stack of one call of the function (bound, GCC "
                        "`-fstack-usage`) | "
                        + " | ".join(f"{sections[p]['stack']} B" for p in precision) + " |")
        rows.append("| measured writable static data (`.data` + `.bss`) | "
                    + " | ".join(f"{sections[p]['data'] + sections[p]['bss']} B"
                                 for p in precision) + " |")
        rows.append("| **static memory**: work arrays (64-bit) + `.rodata` + `.data` + `.bss` | "
                    + " | ".join(f"{_static_memory(facts, p)} B ({_kib(_static_memory(facts, p))})"
                                 for p in precision) + " |")
    else:
        rows.append("| writable static data | " + " | ".join("0 B" for _ in precision) + " |")
    rows.append("| heap | " + " | ".join("none" for _ in precision) + " |")
    return rows


def _static_memory(facts, p: str) -> int:
    s = facts["sections"][p]
    return facts["work_bytes"][p] + s["rodata"] + s["data"] + s["bss"]


def _kib(n: float) -> str:
    return f"{n / 1024:.1f} KiB"


def _readme(doc: _Doc, ios, facts) -> str:
    """The flight engineer's README: its sections in order, as ``doc.readme`` leaves them."""
    sections = _readme_sections(doc, ios, facts)
    if doc.readme is not None:
        sections = doc.readme(sections, {**facts, "ios": ios})
    parts = []
    for title, body in sections.items():
        body = _reflow(body.strip("\n"))
        parts.append(body if title == "" else f"## {title}\n\n{body}")
    return "\n\n".join(parts) + "\n"


def _reflow(markdown: str, width: int = 92) -> str:
    """``markdown`` with its prose paragraphs and ``* `` list items re-wrapped to ``width``
    (names and numbers put into the text make lines of any length); headings, tables and
    code blocks stay as they are."""
    out: list[str] = []
    paragraph: list[str] = []
    bullet = [False]
    fenced = False

    def flush():
        if paragraph:
            first, rest = ("* ", "  ") if bullet[0] else ("", "")
            out.extend(textwrap.wrap(" ".join(paragraph), width, initial_indent=first,
                                     subsequent_indent=rest, break_long_words=False,
                                     break_on_hyphens=False))
            paragraph.clear()
        bullet[0] = False

    for line in markdown.split("\n"):
        if line.startswith("```"):
            flush()
            fenced = not fenced
            out.append(line)
        elif fenced or not line.strip() or line.startswith(("#", "|")):
            flush()
            out.append(line)
        elif line.startswith("* "):
            flush()
            bullet[0] = True
            paragraph.append(line[2:].strip())
        elif line.startswith("  ") and not bullet[0]:
            flush()
            out.append(line)
        else:
            paragraph.append(line.strip())
    flush()
    return "\n".join(out)


def _own_arrays(name: str, ios) -> str:
    """The README's paragraph on calling ``<name>()`` with the caller's own work arrays."""
    ins = [io for io in ios if io.kind == "in"]
    outs = [io for io in ios if io.kind == "out"]
    arg_set = "\n".join(f"arg[{io.index}] = {io.param if io.numel else '0'};" for io in ins)
    res_set = "\n".join(f"res[{io.index}] = {io.param if io.numel else '0'};" for io in outs)
    return f"""\
With your own work arrays (`{name}.h`, CasADi's API), e.g. static ones placed where you
choose, or one set per task:

```c
#include "{name}.h"

const casadi_real *arg[{name}_SZ_ARG];
casadi_real *res[{name}_SZ_RES];
casadi_int iw[{name}_SZ_IW > 0 ? {name}_SZ_IW : 1];
casadi_real w[{name}_SZ_W > 0 ? {name}_SZ_W : 1];
{arg_set}
{res_set}
int status = {name}(arg, res, iw, w, 0);  /* 0: success */
```

A null input pointer reads as zeros; a null output pointer is not written."""


def _readme_sections(doc: _Doc, ios, facts) -> dict[str, str]:
    name, api, work, precision = facts["name"], facts["api"], facts["work"], facts["precision"]
    work_bytes = facts["work_bytes"]
    ins = [io for io in ios if io.kind == "in"]
    outs = [io for io in ios if io.kind == "out"]
    decl = []
    for io in ios:
        if io.numel:
            decl.append(f"casadi_real {io.param}[{io.numel}];  /* {io.name}, "
                        f"{io.rows} x {io.cols} */")
    call = f"{api}({', '.join(io.param if io.numel else '0' for io in ios)})"
    builds = {"double": f"`lib{name}.a` and `rvd_demo` (double)",
              "float": f"`lib{name}_f.a` and `rvd_demo_f` (float)"}
    float_row = (f"| `{name}_f.c` | the float build of `{name}.c` (symbols with the suffix "
                 "`_f`) |\n" if "float" in precision else "")
    if facts.get("float_body"):
        float_row = (f"| `{name}_f.c` | the float build (symbols with the suffix `_f`): "
                     f"compiles `{facts['float_body']}` |\n"
                     f"| `{facts['float_body']}` | the C of the float build's own Function "
                     "(see The guidance solver) |\n")
    numbers = sum(io.numel for io in ins)
    example = " ".join(["0"] * min(numbers, 6)) + (" ..." if numbers > 6 else "")
    code_size = (f"Code size on the exporting machine (`cc {' '.join(MEASURE_FLAGS)}`): "
                 + ", ".join(f"{facts['sections'][p]['text']} B of `.text` ({p})"
                             for p in precision)
                 + f"; on your target: `size lib{name}.a`."
                 if facts["sections"] else
                 f"Code size depends on the target and the flags (`size lib{name}.a`).")
    nbytes = facts["source_bytes"]
    if facts["options"].get("avoid_stack"):
        stack_text = (f"The intermediate values are in `w` (CasADi's `avoid_stack` option), "
                      f"not in local variables; what `{name}()` still needs on the stack is "
                      "the compiler's register spills (measure with GCC's `-fstack-usage`).")
    else:
        stack_text = (f"The scalar intermediates of `{name}()` are local variables (CasADi's "
                      "`avoid_stack` option off: they live in registers and a fixed stack "
                      "frame; vectors stay in `w`); its stack need is static (GCC's "
                      "`-fstack-usage`, no VLA, no `alloca`).")
    s: dict[str, str] = {}
    s[""] = f"""\
# `{name}`: C code for flight software

{doc.description}.

Exported by `{doc.command}` (rvd {_rvd_version()}, CasADi {ca.__version__}).
Source equation: {doc.source}."""
    s["Files"] = f"""\
| file | what |
|---|---|
| `{name}.c`, `{name}.h` | CasADi's generated C99 ({nbytes} bytes): the function, its API |
| `{api}.h`, `{api}.c` | the documented header; the entry point `{api}` |
{float_row}| `rvd_demo.c` | {doc.demo_what} |
| `Makefile` | static libraries and demos, strict flags |
| `{MARKER}` | says that rvd wrote this folder (`rvd codegen` replaces only such a folder) |"""
    s["Inputs"] = f"""\
Every input and output is a dense matrix, stored column-major in an array of `casadi_real`
(`double`, or `float` in the float build) of rows x cols numbers. Units are SI; a unit such as
`m (0:3), m/s (3:6)` gives components 0-2 and 3-5; the named blocks of a model vector follow.

{_io_table(ins)}"""
    s["Outputs"] = _io_table(outs)
    s["Call sequence"] = f"""\
The simple way (`{api}.h`): the work arrays live on the entry point's stack.

```c
#include "{api}.h"

{chr(10).join(decl)}
/* ... fill the inputs ... */
if ({call} != 0) {{
    /* evaluation failed (CasADi's return value; not expected for this function) */
}}
```

{_own_arrays(name, ios)}"""
    s["Memory"] = f"""\
Work-array sizes (`{name}_work()` and the `{name}_SZ_*` macros): sz_arg = {work['arg']},
sz_res = {work['res']}, sz_iw = {work['iw']}, sz_w = {work['w']} (elements).

{chr(10).join(_memory_rows(facts))}

No `malloc`, `calloc`, `realloc` or `free` anywhere (checked in the generated source by the
export, and on the compiled objects with `nm` by rvd's tests). {stack_text}
`{api}()` puts the work arrays on its stack, about {work_bytes[precision[0]]} bytes
({precision[0]}, 64-bit), on top: call `{name}()` with your own arrays if that is too much for
a task's stack. {code_size}"""
    s["Threading and reentrancy"] = f"""\
Reentrant and thread-safe: there is no writable static data and no hidden state; every call
works only in the arrays it is given. Concurrent calls (threads, interrupt handlers) need one
set of work arrays each (`{api}` has its own on its stack). The `mem` argument is
unused; `{name}_checkout()` returns 0 and `{name}_release()`, `_incref()`, `_decref()` do
nothing: they are there for CasADi's generic API."""
    s["Build"] = f"""\
```sh
make                                   # {' and '.join(builds[p] for p in precision)}
make CFLAGS=-O3                        # other flags; the strict ones stay: {' '.join(STRICT_FLAGS)}
make CC=arm-none-eabi-gcc AR=arm-none-eabi-ar CFLAGS="-O2 -mcpu=cortex-m7" lib{name}_f.a
```

Only `libm` is needed. The float build: compile your code with `-DRVD_FLOAT` (it sets
`casadi_real` to `float` and maps the names to their `_f` versions) and link `lib{name}_f.a`;
a mismatch is a link error, and `{api}.h` stops the compile if `casadi_real` differs from
the build. In the float build the literals and `<math.h>` calls stay `double` (C's usual
conversions), so an operation with one of them runs in double and is rounded to float: on a
target without a double-precision FPU those operations are emulated in software. Float keeps
about 7 significant digits of each number, and fewer of a result that is a small difference
of large numbers (a relative state computed from two ECI states of 7e6 m keeps about 0.5 m):
check the float build on your own inputs before you fly it."""
    s["Demo"] = f"""\
```sh
./rvd_demo --help          # the inputs, their order and units
./rvd_demo                 # every input zero
./rvd_demo {example}
```

prints one line per output, `NAME [UNIT] = numbers` with `%.17g`, column-major."""
    s["How the numbers were verified"] = f"""\
The C is CasADi's translation of the same expression graph that rvd evaluates in Python
(`rvd.function("{name}")`): the same operations in the same order. rvd's test suite
(`tests/test_codegen.py`) exports a representative set of Functions (Clohessy-Wiltshire, J2
and EGM96 gravity with Px, an RKG step of the nonlinear relative model and of the two-vehicle
6-DOF model, the docking-port control parameters), builds each with the strict flags and,
separately, with `-fsanitize=address,undefined`, runs the demos on random inputs and compares
with the Python Function: relative error at most 1e-12 in double and 1e-5 in float (the
Python Function evaluated at the float-rounded inputs); `nm` shows no heap calls, no writable
data and no undefined symbols but `libm`'s; one export runs under valgrind memcheck.

To check this export on your own build or target, compare the demo with Python:

```python
import subprocess, numpy as np, rvd
f = rvd.function("{name}")
inputs = [np.random.default_rng(1).standard_normal(f.size_in(i)) for i in range(f.n_in())]
numbers = [f"{{v:.17g}}" for x in inputs for v in x.ravel(order="F")]
lines = subprocess.run(["./rvd_demo", *numbers], capture_output=True, text=True,
                       check=True).stdout.splitlines()
for line, ref in zip(lines, f(*inputs) if f.n_out() > 1 else [f(*inputs)]):
    c = np.array(line.split(" = ")[1].split(), float)
    print(line.split()[0], np.max(np.abs(c - np.ravel(ref, order="F"))))
```

(with inputs in the physical range of the function: a position on an orbit for gravity, a
unit quaternion for an attitude)."""
    return s


# --------------------------------------------------------------------------------------------
# The onboard guidance solver of an approach problem
# --------------------------------------------------------------------------------------------

#: The static-memory budget of a guidance export (work arrays + read-only + writable data).
STATIC_MEMORY_BUDGET = 256 * 1024

#: CODEGEN_OPTIONS changed for a guidance export. ``avoid_stack`` off: the scalar
#: intermediates become local variables, which the compiler keeps in registers. Measured on
#: ocp/vbar_approach.toml's solver (GCC 12, -O2): 45 us per call instead of 78 us, 330 kB of
#: code instead of 457 kB, half the compile time, and the sanitizer build in 3 s instead of
#: 58 s (every w[] access is a checked pointer access); the stack frame stays about the same
#: (5.6 kB against 5.0 kB: GCC spills either way), and it is static (reported in the README).
GUIDANCE_CODEGEN_OPTIONS: dict[str, object] = {"avoid_stack": False}

#: calls the export-time timing program times (after as many to warm up)
TIMING_CALLS = 2000


def export_guidance(problem_path_or_problem, out_dir: str | os.PathLike, *,
                    precision: tuple[str, ...] | list[str] = PRECISIONS,
                    measure: bool = True) -> ExportResult:
    """Write the flight-code package of the onboard guidance solver of an approach problem
    (``rvd codegen FILE.toml --out DIR``).

    ``problem_path_or_problem``: an ``ocp/*.toml`` path (read with
    :func:`rvd.config.load_problem`) or a :class:`rvd.approach.problem.Problem`. The Function
    is :func:`rvd.approach.onboard.guidance_function` of the problem's
    :func:`~rvd.approach.onboard.onboard_spec` (name ``rvd_guidance_<problem>``; inputs
    ``x0, t_go, x_f, lam_ws``, outputs ``u0, U, lam, status, miss``, documented with the
    units and meanings of :data:`rvd.approach.onboard.GUIDANCE_INPUTS` and ``_OUTPUTS``),
    exported as :func:`export_function` does, with a demo of its own:

    ``rvd_demo X Y Z VX VY VZ [T_GO]`` (m, m/s, s; ``T_GO`` defaults to the problem's
    duration; ``x_f`` is the problem's final state, compiled in; ``lam_ws`` = 0) calls the
    solver once and prints exactly two lines, the format ``rvd guidance FILE.toml --state
    ...`` prints from Python::

        -1.234567890123e-04 0.000000000000e+00 5.000000000000e-03
        status: 0 converged

    (the three components of ``u0`` in m/s^2 with ``%.12e``, single spaces; the status code
    and its word of :data:`rvd.approach.onboard.STATUS_WORDS`). A wrong argument count or an
    argument that is not a finite number: a usage message on stderr, exit 2. A time to go
    the solver does not accept (not positive) is its answer, ``status: 2 bad_time``.

    ``measure``: compile the package here (the Makefile's flags) and put its code size,
    static memory, stack and time per call into the README and the result (skipped without
    a C compiler or ``size``).

    Raises :class:`InputError` (nothing written) for a bad ``out_dir`` or ``precision``, a
    problem file that does not load, or a problem the onboard solver cannot represent
    (:func:`rvd.approach.onboard.onboard_spec`).
    """
    from rvd.approach import onboard

    precision = _precisions(precision)
    target, state = _check_out_dir(out_dir)
    problem, where = _problem_of(problem_path_or_problem)
    outputs.check_interrupt()
    spec = onboard.onboard_spec(problem)  # InputError: a problem the solver cannot represent
    f = onboard.guidance_function(spec)
    info = onboard.guidance_info(spec)
    _check_guidance_interface(f, info)
    name = _name_of(f)
    outputs.check_interrupt()
    facts = {"spec": spec, "problem": problem, "where": where, "intervals": spec.intervals,
             "words": tuple(onboard.STATUS_WORDS), "source": info.source}
    notes = {("in", n): text for n, _, _, text in onboard.GUIDANCE_INPUTS}
    notes.update({("out", n): text for n, _, _, text in onboard.GUIDANCE_OUTPUTS})
    doc = _Doc(
        description=info.description,
        source=info.source,
        command=f"rvd codegen {where}",
        options=GUIDANCE_CODEGEN_OPTIONS,
        units=_doc_of(name, info, None, None, None).units,
        notes=notes,
        blocks=_guidance_blocks(),
        demo=lambda n, ios: _guidance_demo(n, facts),
        demo_what=("the demo: the initial relative state on the command line, the control "
                   "to apply now and the solver status out (two lines)"),
        marker={"kind": "guidance", "problem": problem.name, "problem_file": where},
        timing_program=_guidance_timing(name, facts) if measure else None,
        readme=lambda sections, export_facts: _guidance_readme(sections,
                                                               {**export_facts, **facts}),
        float_function=_dense(onboard.guidance_function(spec, precision="float")),
    )
    return _export(_dense(f), None, doc, target, state, out_dir, precision)


def export_docking(scenario_path_or_scenario, out_dir: str | os.PathLike, *,
                   precision: tuple[str, ...] | list[str] = PRECISIONS) -> ExportResult:
    """Write the flight-code package of the docking guidance law of a scenario
    (``rvd codegen models/scenarios/NAME.toml --out DIR``).

    The Function is :func:`rvd.docking.guidance.command_function` for the scenario's gravity
    field, thruster count and gates: ``rvd_docking_command(x, carry, p, p_loop) -> (on_time,
    n_body2, carry_f, diag)``, one control period of measurement (Henderson (5.13), (5.19),
    (5.22), (6.3)-(6.7)), translation and attitude commands ((5.15), (5.21), (6.8), (6.13)),
    allocation over the thruster layout and minimum-impulse-bit carry: the same law ``rvd
    simulate`` flies. Every input and output is documented block by block with units (``x``:
    the 6-DOF state of :func:`rvd.dynamics.sixdof.sixdof_model`; ``p`` its parameters;
    ``p_loop``: :func:`rvd.docking.guidance.loop_blocks`; ``diag``:
    :data:`rvd.docking.guidance.DIAG_BLOCKS`). The demo evaluates it at the scenario's
    initial state with the scenario's parameters compiled in (or at the numbers given on its
    command line) and prints every output.

    Raises :class:`InputError` (nothing written) for a bad ``out_dir`` or ``precision`` or a
    scenario file that does not load.
    """
    from rvd.docking import guidance
    from rvd.docking import simulate as sim
    from rvd.docking.scenario import Scenario, load_scenario
    from rvd.dynamics import atmosphere

    precision = _precisions(precision)
    target, state = _check_out_dir(out_dir)
    if isinstance(scenario_path_or_scenario, Scenario):
        scenario, where = scenario_path_or_scenario, scenario_path_or_scenario.source
    else:
        where = os.fspath(scenario_path_or_scenario)
        scenario = load_scenario(where)
    outputs.check_interrupt()
    field_ = sim._field(scenario.orbit.gravity)
    table = atmosphere.default_table()
    model = sim._model(scenario.orbit.gravity)
    K, G = len(scenario.chaser.vehicle.thrusters), len(scenario.guidance.gates)
    f = guidance.command_function(field_, table, K, G)
    x0 = sim.initial_state(scenario, field_, model)
    p = sim.model_parameters(scenario, model)
    p_loop = sim.loop_parameters(scenario, x0, model)
    loop = guidance.loop_blocks(K, G)
    from rvd.modeling import units_text

    units = {("in", "x"): model.units_text("x"), ("in", "carry"): "s",
             ("in", "p"): model.units_text("p"), ("in", "p_loop"): units_text(loop),
             ("out", "on_time"): "s", ("out", "n_body2"): "N m", ("out", "carry_f"): "s",
             ("out", "diag"): units_text(guidance.DIAG_BLOCKS)}
    notes = {
        ("in", "x"): "the navigation state: both vehicles relative to the geodesic LVLH "
                     "frame, their attitudes and rates, the geodesic point's ECI state and "
                     "the Greenwich angle (rvd.dynamics.sixdof)",
        ("in", "carry"): f"on-time owed to each of the {K} thrusters (the previous period's "
                         "carry_f; zeros at the start)",
        ("in", "p"): "masses, inertias, drag areas and centres of pressure of the two vehicles",
        ("in", "p_loop"): "guidance gains and limits, port geometry, thruster layout and "
                          "allocation table, the target's attitude mode",
        ("out", "on_time"): "on-time of each thruster from the start of the period",
        ("out", "n_body2"): "the target's attitude-hold torque (simulation only)",
        ("out", "carry_f"): "feed back as carry at the next period",
        ("out", "diag"): "measurements and commands of this period",
    }
    doc = _Doc(
        description=f"docking guidance law of scenario {scenario.name}: measure, command, "
                    f"allocate over {K} thrusters, one {1 / scenario.guidance.control_rate_hz:g}"
                    f" s control period",
        source="henderson_1992_nasa_cr185676 Eqs. (5.13)-(5.23), (6.3)-(6.13) (rvd.dynamics."
               "docking); the limiters, gates and allocation of rvd.docking.guidance",
        command=f"rvd codegen {where}",
        units=units, notes=notes,
        blocks={("in", "x"): _block_rows(model.states), ("in", "p"): _block_rows(model.parameters),
                ("in", "p_loop"): _block_rows(loop),
                ("out", "diag"): _block_rows(guidance.DIAG_BLOCKS)},
        marker={"kind": "docking", "scenario": scenario.name, "scenario_file": where},
        demo_defaults={"x": x0, "p": p, "p_loop": p_loop},
        demo_defaults_what=f"the initial state and parameters of scenario {scenario.name} "
                           "(carry zero)",
    )
    return _export(_dense(f), None, doc, target, state, out_dir, precision)


def _problem_of(problem_path_or_problem):
    """``(problem, where)``: the Problem and the name of its file (as given)."""
    from rvd.approach.problem import Problem
    from rvd.config import load_problem

    if isinstance(problem_path_or_problem, Problem):
        return problem_path_or_problem, problem_path_or_problem.source
    if isinstance(problem_path_or_problem, str | os.PathLike):
        path = os.fspath(problem_path_or_problem)
        return load_problem(path), path
    raise InputError(f"expected a problem file or a Problem, got "
                     f"{type(problem_path_or_problem).__name__}")


def _check_guidance_interface(f: ca.Function, info) -> None:
    """``f`` has the pinned interface its FunctionInfo states (RuntimeError if not: a bug of
    the guidance Function, not bad input)."""
    got = (f.name(), [(f.name_in(i), f.size_in(i)) for i in range(f.n_in())],
           [(f.name_out(i), f.size_out(i)) for i in range(f.n_out())])
    want = (info.name, [(n, s) for n, s, _ in info.inputs], [(n, s) for n, s, _ in info.outputs])
    if got != want or [n for n, _ in got[1]] != ["x0", "t_go", "x_f", "lam_ws"] or \
            [n for n, _ in got[2]] != ["u0", "U", "lam", "status", "miss"]:
        raise RuntimeError(f"guidance_function gave {f}, not the pinned interface "
                           f"{info.name}(x0[6],t_go,x_f[6],lam_ws[6])->(u0[3],U[3xN],lam[6],"
                           "status,miss[6])")


def _block_rows(items) -> tuple:
    """``(start, stop, name, unit, description)`` rows of model blocks, in order."""
    out, start = [], 0
    for b in items:
        out.append((start, start + b.size, b.name, b.unit, b.description))
        start += b.size
    return tuple(out)


def _guidance_blocks() -> dict[tuple[str, str], tuple]:
    from rvd.dynamics.relative_motion import CONTROL_BLOCKS, RELATIVE_STATE_BLOCKS

    state = _block_rows(RELATIVE_STATE_BLOCKS)
    return {("in", "x0"): state, ("in", "x_f"): state, ("out", "miss"): state,
            ("out", "u0"): _block_rows(CONTROL_BLOCKS)}


def _c_double(value: float) -> str:
    """A double literal that reads back as ``value`` exactly."""
    text = repr(float(value))
    return text if any(c in text for c in ".en") else text + ".0"


def _c_doubles(values) -> str:
    return "{ " + ", ".join(_c_double(v) for v in values) + " }"


def _numbers(values) -> str:
    return " ".join(f"{v:g}" for v in values)


def _guidance_demo(name: str, facts) -> str:
    """rvd_demo.c of a guidance export: six (or seven) numbers in, two lines out."""
    api = _api(name)
    spec, problem, n, words = facts["spec"], facts["problem"], facts["intervals"], \
        facts["words"]
    listing = ", ".join(f"{c} {w}" for c, w in enumerate(words))
    usage = [
        "usage: %s X Y Z VX VY VZ [T_GO]",
        f"One call of the onboard guidance solver {name}",
        f"(problem {problem.name}: {n} intervals over the time to go, sample period "
        f"{spec.sample_period:g} s).",
        "  X Y Z     chaser position relative to the target, LVLH, m",
        "  VX VY VZ  chaser velocity relative to the target, rate in LVLH, m/s",
        f"  T_GO      time to go, s (default {spec.duration:g}, the problem's duration)",
        "(LVLH: x along V-bar, y = -orbit normal, z toward the Earth centre.)",
        f"The final state x_f is the problem's: r = {_numbers(spec.x_f[:3])} m, "
        f"v = {_numbers(spec.x_f[3:])} m/s; no warm start (lam_ws = 0).",
        "Prints two lines: the control to apply now, u0 (m/s^2, LVLH, %.12e each),",
        f"and 'status: CODE WORD' ({listing}).",
        "Exit 0 after a call (whatever the status), 2 on a bad command line.",
    ]
    usage_c = "\n".join(
        [f"  fprintf(to, {_c_string(usage[0] + chr(10))}, prog);"]
        + [f"  fputs({_c_string(line + chr(10))}, to);" for line in usage[1:]])
    cases = "\n".join(f'    case {c}: return "{w}";' for c, w in enumerate(words))
    lines = [
        f"/* rvd_demo.c: one call of the onboard guidance solver {name} (rvd codegen).",
        f" * Problem {_ascii(problem.name)}: {_ascii(problem.description)}",
        " * Built by the Makefile as rvd_demo (double) and rvd_demo_f (float, -DRVD_FLOAT).",
        " * Output, two lines (the format of `rvd guidance FILE.toml --state ...`):",
        " *   U0X U0Y U0Z          u0 in m/s^2, printf \"%.12e\", single spaces",
        f" *   status: CODE WORD    {listing}",
        " * Exit 0 after a call, 2 on a bad command line, 1 if the call itself fails. */",
        "#include <stdio.h>",
        "#include <stdlib.h>",
        "#include <string.h>",
        f'#include "{api}.h"',
        "",
        f"#define N_INTERVALS {n}",
        "",
        "/* the problem's final state (r_ct_lvlh in m, v_ct_lvlh in m/s) and duration (s) */",
        f"static const double x_f_problem[6] = {_c_doubles(spec.x_f)};",
        f"static const double t_go_problem = {_c_double(spec.duration)};",
        "",
        "static void usage(FILE *to, const char *prog)",
        "{",
        usage_c,
        "}",
        "",
        "static const char *status_word(int code)",
        "{",
        "  switch (code) {",
        cases,
        '    default: return "unknown";',
        "  }",
        "}",
        "",
        "/* 1 (and *value) if text is one finite number, else 0 */",
        "static int read_number(const char *text, double *value)",
        "{",
        "  char *end = 0;",
        "  double x = strtod(text, &end);",
        "  if (end == text || *end != '\\0' || !(x - x == 0.0)) return 0;  /* x - x: nan for"
        " inf, nan */",
        "  *value = x;",
        "  return 1;",
        "}",
        "",
        "int main(int argc, char **argv)",
        "{",
        "  casadi_real x0[6], t_go[1], x_f[6], lam_ws[6] = {0};",
        "  casadi_real u0[3], U[3 * N_INTERVALS], lam[6], status[1], miss[6];",
        "  double value;",
        "  int i, code;",
        '  if (argc == 2 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {',
        "    usage(stdout, argv[0]);",
        "    return 0;",
        "  }",
        "  if (argc != 7 && argc != 8) {",
        '    fprintf(stderr, "%s: expected 6 numbers (the state) or 7 (and the time to go), '
        'got %d\\n", argv[0], argc - 1);',
        "    usage(stderr, argv[0]);",
        "    return 2;",
        "  }",
        "  for (i = 1; i < argc; ++i) {",
        "    if (!read_number(argv[i], &value)) {",
        '      fprintf(stderr, "%s: argument %d (%s) is not a finite number\\n", argv[0], i,'
        " argv[i]);",
        "      usage(stderr, argv[0]);",
        "      return 2;",
        "    }",
        "    if (i <= 6) x0[i - 1] = (casadi_real)value;",
        "    else t_go[0] = (casadi_real)value;",
        "  }",
        "  if (argc == 7) t_go[0] = (casadi_real)t_go_problem;",
        "  for (i = 0; i < 6; ++i) x_f[i] = (casadi_real)x_f_problem[i];",
        f"  if ({api}(x0, t_go, x_f, lam_ws, u0, U, lam, status, miss) != 0) {{",
        f'    fprintf(stderr, "%s: {name} failed\\n", argv[0]);',
        "    return 1;",
        "  }",
        "  code = (int)status[0];",
        '  printf("%.12e %.12e %.12e\\n", (double)u0[0], (double)u0[1], (double)u0[2]);',
        '  printf("status: %d %s\\n", code, status_word(code));',
        "  return 0;",
        "}",
        "",
    ]
    return "\n".join(lines)


def _guidance_timing(name: str, facts) -> str:
    """The timing program of a guidance export (compiled and run at export with each build,
    not part of the package): closed loops on the solver's own model, CW with the exact
    zero-order hold over each sample period (:func:`rvd.dynamics.relative_motion.cw_zoh`, evaluated
    here into constants; the state kept in double), from the problem's initial state to its
    final time, warm-started as a flight loop is, until TIMING_CALLS calls are timed (after
    as many to warm up). Then single cold-started calls off the nominal path: the states
    along the straight line from the initial to the final state (GRID_STATES of them) at
    each of GRID_TIMES times to go. Prints ``key=value``: ``calls``, ``median_ns``,
    ``max_ns`` (CLOCK_MONOTONIC around each call), of the first loop ``miss_position_m``,
    ``miss_velocity_m_s`` (final state against x_f), ``converged`` (calls with status 0),
    ``not_finite`` (calls with a u0, lam or miss not finite), ``steps``, and of the grid
    ``grid_calls``, ``grid_not_finite``."""
    import numpy as np

    from rvd.dynamics.relative_motion import cw_zoh

    api = _api(name)
    spec = facts["spec"]
    steps = spec.steps
    holds = [min(spec.sample_period, spec.duration - k * spec.sample_period)
             for k in range(steps)]
    zoh = {}
    for h in sorted(set(holds)):
        phi, gamma = (np.asarray(ca.DM(m)) for m in cw_zoh(h, spec.n))
        zoh[h] = np.hstack([phi, gamma])  # 6 x 9, row-major below
    kinds = sorted(zoh)
    table = ",\n".join("    " + _c_doubles(zoh[h].ravel()) for h in kinds)
    which = ", ".join(str(kinds.index(h)) for h in holds)
    return "\n".join([
        f"/* rvd_timing.c: {api} in closed loops on CW (rvd codegen, run at export) */",
        "#define _POSIX_C_SOURCE 199309L",
        "#include <math.h>",
        "#include <stdio.h>",
        "#include <stdlib.h>",
        "#include <time.h>",
        f'#include "{api}.h"',
        f"#define CALLS {TIMING_CALLS}",
        f"#define STEPS {steps}",
        "#define GRID_STATES 10",
        "#define GRID_TIMES 8",
        "static double now_ns(void)",
        "{",
        "  struct timespec t;",
        "  clock_gettime(CLOCK_MONOTONIC, &t);",
        "  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;",
        "}",
        "static int by_value(const void *a, const void *b)",
        "{",
        "  double x = *(const double *)a, y = *(const double *)b;",
        "  return (x > y) - (x < y);",
        "}",
        "int main(void)",
        "{",
        "  /* [Phi Gamma] (6 x 9, row-major) of CW over each distinct hold of the loop */",
        f"  static const double zoh[{len(kinds)}][54] = {{\n{table}\n  }};",
        f"  static const int hold[STEPS] = {{ {which} }};",
        f"  static const double x_init[6] = {_c_doubles(spec.x0)};",
        f"  static const double x_end[6] = {_c_doubles(spec.x_f)};",
        f"  const double duration = {_c_double(spec.duration)};",
        f"  const double period = {_c_double(spec.sample_period)};",
        "  static double took[CALLS];",
        "  casadi_real x0[6], t_go[1], x_f[6], lam_ws[6];",
        f"  casadi_real u0[3], U[3 * {spec.intervals}], lam[6], status[1], miss[6];",
        "  double x[6], next[6], start, miss_r = 0, miss_v = 0;",
        "  int i = -CALLS, j, k, m, loop, converged = 0, not_finite = 0, grid_bad = 0;",
        "  for (j = 0; j < 6; ++j) x_f[j] = (casadi_real)x_end[j];",
        "  for (loop = 0; i < CALLS; ++loop) {  /* until CALLS calls after the warm-up ones */",
        "    for (j = 0; j < 6; ++j) { x[j] = x_init[j]; lam_ws[j] = 0; }",
        "    for (k = 0; k < STEPS && (loop == 0 || i < CALLS); ++k, ++i) {",
        "      const double *z = zoh[hold[k]];",
        "      for (j = 0; j < 6; ++j) x0[j] = (casadi_real)x[j];",
        "      t_go[0] = (casadi_real)(duration - k * period);",
        "      start = now_ns();",
        f"      if ({api}(x0, t_go, x_f, lam_ws, u0, U, lam, status, miss) != 0) return 1;",
        "      if (i >= 0 && i < CALLS) took[i] = now_ns() - start;",
        "      for (j = 0; j < 6; ++j) lam_ws[j] = lam[j];",
        "      for (j = 0; j < 6; ++j) {",
        "        next[j] = 0;",
        "        for (m = 0; m < 6; ++m) next[j] += z[9 * j + m] * x[m];",
        "        for (m = 0; m < 3; ++m) next[j] += z[9 * j + 6 + m] * (double)u0[m];",
        "      }",
        "      for (j = 0; j < 6; ++j) x[j] = next[j];",
        "      if (loop == 0) {",
        "        converged += status[0] == 0;",
        "        int bad = 0;",
        "        for (j = 0; j < 6; ++j) bad |= !isfinite((double)lam[j]) ||"
        " !isfinite((double)miss[j]) || (j < 3 && !isfinite((double)u0[j]));",
        "        not_finite += bad;",
        "      }",
        "    }",
        "    if (loop == 0) {",
        "      for (j = 0; j < 3; ++j) miss_r += (x[j] - x_end[j]) * (x[j] - x_end[j]);",
        "      for (j = 3; j < 6; ++j) miss_v += (x[j] - x_end[j]) * (x[j] - x_end[j]);",
        "    }",
        "  }",
        "  for (k = 0; k < GRID_STATES * GRID_TIMES; ++k) {  /* off the nominal path, cold */",
        "    double s = (double)(k % GRID_STATES) / GRID_STATES;",
        "    int bad = 0;",
        "    for (j = 0; j < 6; ++j) {",
        "      x0[j] = (casadi_real)((1 - s) * x_init[j] + s * x_end[j]);",
        "      lam_ws[j] = 0;",
        "    }",
        "    t_go[0] = (casadi_real)(duration * (1.0 - (double)(k / GRID_STATES) / GRID_TIMES));",
        f"    if ({api}(x0, t_go, x_f, lam_ws, u0, U, lam, status, miss) != 0) return 1;",
        "    for (j = 0; j < 6; ++j) bad |= !isfinite((double)lam[j]) ||"
        " !isfinite((double)miss[j]) || (j < 3 && !isfinite((double)u0[j]));",
        "    grid_bad += bad;",
        "  }",
        "  qsort(took, CALLS, sizeof took[0], by_value);",
        '  printf("calls=%d median_ns=%.1f max_ns=%.1f miss_position_m=%.6g '
        'miss_velocity_m_s=%.6g converged=%d not_finite=%d steps=%d grid_calls=%d '
        'grid_not_finite=%d\\n", CALLS, took[CALLS / 2], took[CALLS - 1], sqrt(miss_r),'
        " sqrt(miss_v), converged, not_finite, STEPS, GRID_STATES * GRID_TIMES, grid_bad);",
        "  return 0;",
        "}",
        "",
    ])


def _guidance_measured(facts) -> str:
    """The README's figures of the timing program: time per call and the closed loop on CW
    of each build, judged by the problem's verification tolerance."""
    api, spec, timing = facts["api"], facts["spec"], facts["timing"]
    constant = ("Every call runs the same operations (fixed iteration and trial counts; "
                "a choice between two values is a select, not a skipped computation). To "
                "budget a sample period, time one call on the "
                f"flight processor with the flight flags (a timer read around `{api}()`); on "
                "a single-precision FPU time the float build.")
    if not timing:
        return ("Not measured at export (no C compiler or `size` there, or not asked for).\n\n"
                + constant)
    tol_r, tol_v = spec.position_tolerance_m, spec.velocity_tolerance_m_s
    rows = ["| build | median per call | worst per call | final miss | converged | not "
            "finite: loop, off-path | verdict |", "|---|---|---|---|---|---|---|"]
    bad = []
    for p, t in timing.items():
        ok = (t["miss_position_m"] <= tol_r and t["miss_velocity_m_s"] <= tol_v
              and t["not_finite"] == 0 and t["grid_not_finite"] == 0)
        if not ok:
            bad.append(p)
        rows.append(f"| {p} | {t['median_ns'] / 1e3:.1f} us | {t['max_ns'] / 1e3:.1f} us | "
                    f"{t['miss_position_m']:.3g} m, {t['miss_velocity_m_s']:.3g} m/s | "
                    f"{int(t['converged'])} of {int(t['steps'])} | {int(t['not_finite'])} of "
                    f"{int(t['steps'])}, {int(t['grid_not_finite'])} of "
                    f"{int(t['grid_calls'])} | "
                    + ("passed" if ok else "**FAILED**") + " |")
    warning = ""
    if bad:
        warning = (f"\n\n**Do not fly the {' or the '.join(bad)} build of this solver**: "
                   "above, it gave values that are not finite, or missed the final state "
                   "beyond the problem's tolerance, and its `status` does not always say so "
                   "(a `max_iter` or even `converged` with a zero or wrong `u0`). Use the "
                   "double build, or check `u0`, `lam` and `miss` for finite, plausible "
                   "values on your side.")
    calls = int(next(iter(timing.values()))["calls"])
    return f"""\
Measured at export on the exporting machine (`cc {' '.join(MEASURE_FLAGS)}`): closed loops
over the whole approach, {spec.steps} calls each ({spec.sample_period:g} s apart), from the
problem's initial state, warm-started (`lam` -> `lam_ws`), the state propagated between the
calls on the solver's own model (CW, exact zero-order hold, in double); {calls} calls timed
one by one with CLOCK_MONOTONIC after as many to warm up. The final miss of the loop is judged
by the problem's verification tolerance ({tol_r:g} m, {tol_v:g} m/s); rvd's tests fly the
double build on the exact nonlinear relative motion too. Off-path: cold-started single calls
at states along the straight line from the initial to the final state, at times to go from
the whole duration down to 1/8 of it. A build passes when the loop ends within the tolerance
and no call gives a `u0`, `lam` or `miss` that is not finite.

{chr(10).join(rows)}

The worst time includes whatever else the machine did meanwhile. `converged` counts the
calls with status 0.{warning}

{constant}"""


_STATUS_MEANING = (
    "the KKT residual met the tolerance: apply `u0`",
    "the iteration cap came first: `u0` is the last iterate's control (within the thrust "
    "bounds; check `miss` before flying it)",
    "`t_go` is not positive or not finite: no plan (`u0`, `U`, `lam` = 0; `miss` = `x0 - x_f`):"
    " do not fly it",
)


def _guidance_readme(s: dict[str, str], facts) -> dict[str, str]:
    """The README of a guidance export: the generic sections, with the solver, its call
    sequence (warm start), timing and memory, the demo and its verification its own."""
    name, api, problem, spec = facts["name"], facts["api"], facts["problem"], facts["spec"]
    n, where, precision, words = facts["intervals"], facts["where"], facts["precision"], \
        facts["words"]
    statuses = "\n".join(f"| {c} | `{w}` | {_STATUS_MEANING[c]} |" for c, w in enumerate(words))
    out: dict[str, str] = {}
    out[""] = f"""\
# `{name}`: onboard guidance solver of `{problem.name}`, C for flight software

{problem.description}: the shrinking-horizon guidance solver of this approach problem as
C99 (no heap, no writable static data, reentrant; double and float builds).

Exported by `rvd codegen {where}` (rvd {_rvd_version()}, CasADi {ca.__version__}) from
`rvd.approach.onboard.guidance_function`. Source: {facts['source']}."""
    out["The guidance solver"] = f"""\
Each call plans the rest of the approach from the current relative state `x0`: {n} control
intervals that cover the time to go `t_go` and end at the final state `x_f` (here the
problem's: r = {_numbers(spec.x_f[:3])} m, v = {_numbers(spec.x_f[3:])} m/s). Interval 0
lasts one sample period, T_s = {spec.sample_period:g} s (or `t_go` if less): its control `u0`
(= column 0 of `U`) is the one to apply now, held until the next call. Intervals 1..{n - 1}
share the rest of `t_go` equally (a grid fine where the control acts now, coarse further
out). The plan minimizes the delta-v of per-axis thrusters (the L1 norm of the control, with
a small quadratic term) within |a_i| <= {spec.a_max:g} m/s^2 on each LVLH axis, on the
Clohessy-Wiltshire model (mean motion {spec.n:.10g} rad/s) with the exact zero-order hold;
the terminal condition is soft (weight 1/eps, eps = {spec.eps:g}), so every state gets a
plan, also one from which `x_f` cannot be reached in time: `miss` then shows by how much.

Shrinking horizon: the final time stays fixed. Call the solver once per sample period, with
the new measured state and `t_go` = {spec.duration:g} s (the problem's duration) minus the
time flown: {spec.steps} calls for the whole approach; the last intervals shrink with `t_go`.

The solver is a dual semismooth Newton method on the 6 multipliers of the terminal
condition: {spec.iterations} iterations, each with {spec.line_search_trials} backtracking
trial steps, all of them always run (no data-dependent loop, no solver library; a choice
between two values is a select, both computed): every call does the same work, so its worst
time is its typical time on a quiet processor (see Timing and a closed loop at export). It
starts from the better of the warm start `lam_ws` and the minimum-energy multiplier.
`status` says how it ended:

| status | word | meaning |
|---|---|---|
{statuses}

(status 0 when the KKT residual is at most {spec.kkt_tol:g}, in terminal-weighted metres;
in the float build at most {spec.kkt_tol:g} + {spec.float_kkt_rel:g} max(|C| |v| + |b|), the
size of the terms of the residual `C v - b` (`b` the weighted terminal offset
`S (x_f - Phi x0)`), which bounds its rounding in single precision. `{name}_float.c`, the
float build's source, is generated from the same solver with that tolerance, and differs from
the double build's in it only.)
The mathematics: the docstring of `rvd.approach.onboard`."""
    for key in ("Files", "Inputs", "Outputs"):
        out[key] = s[key]
    out["Call sequence"] = f"""\
Once per sample period ({spec.sample_period:g} s), with the multiplier of the previous call
as the warm start (`lam` -> `lam_ws`; zeros at the first call):

```c
#include <string.h>
#include "{api}.h"

static casadi_real lam_ws[6];                 /* warm start: zeros before the first call */
static const casadi_real x_f[6] = {{ {', '.join(f'{v:g}' for v in spec.x_f)} }};

/* x0: measured relative state (m, m/s, LVLH); t_go: time left (s); a_cmd: out (m/s^2) */
int guidance_step(const casadi_real x0[6], casadi_real t_go, casadi_real a_cmd[3])
{{
  casadi_real u0[3], U[3 * {n}], lam[6], status, miss[6];
  if ({api}(x0, &t_go, x_f, lam_ws, u0, U, lam, &status, miss) != 0) return -1;
  if (status == 2) return 2;                  /* bad_time: no plan, keep lam_ws */
  memcpy(lam_ws, lam, sizeof lam);            /* the warm start of the next call */
  memcpy(a_cmd, u0, sizeof u0);               /* hold until the next call */
  return (int)status;                         /* 0 converged, 1 max_iter */
}}
```

`lam_ws` is the only thing that passes from one call to the next, and the caller keeps it:
the library has no state. A cold start (`lam_ws` = 0) is always allowed (the solver then
starts from the minimum-energy multiplier); a warm start from the previous call saves
iterations when the state follows the plan.

{_own_arrays(name, facts['ios'])}"""
    verdict = ""
    if facts["sections"]:
        worst = max(_static_memory(facts, p) for p in precision)
        verdict = (f"\n\n**Static memory**, the work arrays made static plus the object's "
                   f"read-only and writable data: at most {worst} B = {_kib(worst)} "
                   f"({'within' if worst < STATIC_MEMORY_BUDGET else 'OVER'} the "
                   f"{_kib(STATIC_MEMORY_BUDGET)} budget). Measured with "
                   f"`cc {' '.join(MEASURE_FLAGS)}` and `size -A` on the exporting machine.")
    out["Memory"] = s["Memory"] + verdict
    out["Timing and a closed loop at export"] = _guidance_measured(facts)
    for key in ("Threading and reentrancy", "Build"):
        out[key] = s[key]
    start = _numbers(spec.x0)
    out["Demo"] = f"""\
```sh
./rvd_demo --help
./rvd_demo {start}              # the problem's initial state, t_go = {spec.duration:g} s
./rvd_demo {start} {spec.duration / 2:g}         # and a time to go of {spec.duration / 2:g} s
```

takes the initial relative state as six numbers (X Y Z in m, VX VY VZ in m/s, LVLH) and an
optional seventh, the time to go in s (default {spec.duration:g}, the problem's duration);
`x_f` is the problem's final state, compiled in; no warm start (`lam_ws` = 0). It calls the
solver once and prints exactly two lines:

```
U0X U0Y U0Z
status: CODE WORD
```

the three components of `u0` in m/s^2 with printf `%.12e`, separated by single spaces, and
the status code with its word ({', '.join(f'{c} `{w}`' for c, w in enumerate(words))}).
`rvd guidance {where} --state X Y Z VX VY VZ` (and `--time-to-go T` for a seventh number)
prints the same two lines from the Python (CasADi) version of this solver. A wrong number
of arguments or an argument that is not a finite number: a usage message on stderr and exit
2. `rvd_demo_f` is the float build."""
    out["How the numbers were verified"] = f"""\
The C is CasADi's translation of the expression graph that `rvd guidance` evaluates in
Python: the same operations in the same order. rvd's test suite
(`tests/test_codegen_guidance.py`) exports this problem's solver, builds it with the strict
flags ({' '.join(STRICT_FLAGS)}) and with `-fsanitize=address,undefined`, and checks that

* `rvd_demo` prints what `rvd guidance {where} --state ...` prints, on several states (the
  numbers to 1e-9 relative, the status identical);
* `nm` finds no `malloc`, `calloc`, `realloc` or `free` in the libraries;
* the library, called through ctypes once per sample period in a closed loop on the exact
  nonlinear relative motion (Henderson (2.9), CVODES), brings the chaser to the final state
  within the problem's verification tolerance;
* the static memory stays under {_kib(STATIC_MEMORY_BUDGET)};
* `rvd_demo_f` (float) prints the same status and a control within 1e-5 of the thrust bound
  of the double build's;
* cross-compiled for 32-bit ARM (ARMv7-A, hard float) and run under `qemu-arm`, the demos
  print the host's numbers (`tests/test_codegen_arm.py`, where the cross tools are
  installed)."""
    return out
