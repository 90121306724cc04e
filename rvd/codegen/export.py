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
import tempfile
import textwrap
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from rvd import outputs
from rvd.errors import InputError

__all__ = ["CODEGEN_OPTIONS", "MARKER", "PRECISIONS", "STRICT_FLAGS", "ExportResult",
           "export_function", "silence_unused_parameters"]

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
    """What :func:`export_function` wrote.

    ``work`` is ``{"arg": sz_arg, "res": sz_res, "iw": sz_iw, "w": sz_w}`` (element counts,
    from the generated header); ``work_bytes`` and ``static_bytes`` are per precision, on an
    LP64 target (8-byte pointers); ``static_bytes`` counts the read-only tables (sparsity
    patterns, constants), there is no writable static data.
    """

    name: str
    out_dir: Path
    files: tuple[str, ...]
    precision: tuple[str, ...]
    work: dict[str, int]
    work_bytes: dict[str, int]
    static_bytes: dict[str, int]
    source_bytes: int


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

    @property
    def numel(self) -> int:
        return self.rows * self.cols


# --------------------------------------------------------------------------------------------
# The export
# --------------------------------------------------------------------------------------------


def export_function(name_or_function: str | ca.Function, out_dir: str | os.PathLike, *,
                    precision: tuple[str, ...] | list[str] = PRECISIONS) -> ExportResult:
    """Write the flight-code package of one Function into ``out_dir`` (see the module text).

    ``name_or_function``: a name of :func:`rvd.registry.function_names` (its units, source
    and model blocks are documented) or a ``casadi.Function`` (the registered one of that
    name gets the same documentation; another gets its names and sizes only).
    ``precision``: the builds the Makefile makes by default, ``"double"`` and/or ``"float"``.

    Raises :class:`InputError` for an unknown name, a bad ``precision``, or an ``out_dir``
    that cannot be (re)placed, before anything is built; a Function whose generated C would
    use the heap is refused too. Nothing is left behind on a failure or an interrupt.
    """
    precision = _precisions(precision)
    name = _name_of(name_or_function)
    target, state = _check_out_dir(out_dir)
    outputs.check_interrupt()
    f, info, model = _resolve(name_or_function)
    ios = _ios(f, info, model)
    outputs.check_interrupt()

    parent = target.parent
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.rvd-", dir=parent))
    except OSError as exc:
        raise InputError(f"--out {os.fspath(out_dir)!r}: cannot write in folder "
                         f"{str(parent)!r}: {exc.strerror}") from None
    try:
        result = _write_package(f, info, ios, tmp, precision)
        outputs.check_interrupt()
        _install(tmp, target, state, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return ExportResult(name, target, result["files"], precision, result["work"],
                        result["work_bytes"], result["static_bytes"], result["source_bytes"])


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


def _ios(f: ca.Function, info, model) -> tuple[_IO, ...]:
    """Every input and output with its C parameter name, size, unit and blocks."""
    from rvd import registry

    units = {}
    if info is not None:
        units = {("in", n): u for n, _, u in info.inputs}
        units.update({("out", n): u for n, _, u in info.outputs})
    items = []
    used: set[str] = set()
    for kind, names, size in (("in", f.name_in(), f.size_in), ("out", f.name_out(), f.size_out)):
        for i, io_name in enumerate(names):
            rows, cols = size(i)
            param = io_name if io_name.isidentifier() and io_name.isascii() else f"{kind}{i}"
            if param in _C_KEYWORDS or param in used or param.startswith("rvd_"):
                param = f"{kind}_{param}"
            used.add(param)
            blocks = ()
            placeholder = registry.placeholder(io_name)
            if model is not None and placeholder is not None:
                blocks = _blocks(model, *placeholder)
            items.append(_IO(kind, i, io_name, param, int(rows), int(cols),
                             units.get((kind, io_name), ""), blocks))
    return tuple(items)


def _blocks(model, vec: str, rate: bool):
    from rvd.model import rate_unit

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


def _generate(f: ca.Function, folder: Path) -> tuple[str, str]:
    cg = ca.CodeGenerator(f"{f.name()}.c", CODEGEN_OPTIONS)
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


def _write_package(f: ca.Function, info, ios, folder: Path, precision) -> dict:
    name = f.name()
    api = _api(name)
    source, header = _generate(f, folder)
    work = _work_sizes(name, header)
    externals = _external_names(name, header)
    tables = _TABLE.findall(source)
    static_bytes = {p: sum(int(n) * (8 if t == "casadi_int" or p == "double" else 4)
                           for t, n in tables) for p in precision}
    real = {"double": 8, "float": 4}
    work_bytes = {p: 8 * (work["arg"] + work["res"]) + 8 * work["iw"] + real[p] * work["w"]
                  for p in precision}
    texts = {
        f"{api}.h": _wrapper_header(name, info, ios, work, externals),
        f"{api}.c": _wrapper_source(name, ios, work),
        "rvd_demo.c": _demo_source(name, info, ios),
        "Makefile": _makefile(name, precision),
    }
    if "float" in precision:
        texts[f"{name}_f.c"] = _float_source(name)
    files = sorted([f"{name}.c", f"{name}.h", *texts, "README.md", MARKER])
    texts["README.md"] = _readme(name, info, ios, work, work_bytes, static_bytes, precision,
                                 len(source.encode()), files)
    for file_name, text in texts.items():
        (folder / file_name).write_text(text, encoding="utf-8")
    marker = {"written_by": "rvd codegen", "function": name, "rvd": _rvd_version(),
              "casadi": ca.__version__, "precision": list(precision), "files": files,
              "build_products": _build_products(name)}
    (folder / MARKER).write_text(json.dumps(marker, indent=2) + "\n", encoding="utf-8")
    return {"files": tuple(files), "work": work, "work_bytes": work_bytes,
            "static_bytes": static_bytes, "source_bytes": len(source.encode())}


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


def _prose(text: str, width: int = 92) -> list[str]:
    """``text`` as comment lines `` * ...`` of at most ``width`` characters (ASCII)."""
    return textwrap.wrap(_ascii(text), width, initial_indent=" * ", subsequent_indent=" * ",
                         break_long_words=False, break_on_hyphens=False) or [" *"]


def _wrapper_header(name: str, info, ios, work, externals) -> str:
    api = _api(name)
    guard = f"RVD_{name.upper()}_WRAPPER_H"
    description = info.description if info is not None else "(not a registered rvd Function)"
    source = info.source if info is not None else "(not given)"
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


def _float_source(name: str) -> str:
    api = _api(name)
    return "\n".join([
        f"/* {name}_f.c: the float build of {name}.c (rvd codegen): casadi_real is float and",
        f" * every external symbol carries the suffix _f ({name}_f, {name}_f_work, ...; CasADi's",
        f" * internal helpers the prefix {name}_f_), so that a program can link both builds.",
        " * Literals and <math.h> calls stay double (C's usual conversions): an operation with",
        " * one of them is evaluated in double and rounded to float. */",
        "#define RVD_FLOAT 1",
        "#define CASADI_CODEGEN_PREFIX",
        f"#define CODEGEN_PREFIX {name}_f_",
        f'#include "{api}.h"',
        f'#include "{name}.c"',
        "",
    ])


# -- rvd_demo.c -------------------------------------------------------------------------------


def _demo_source(name: str, info, ios) -> str:
    api = _api(name)
    ins = [io for io in ios if io.kind == "in"]
    outs = [io for io in ios if io.kind == "out"]
    total = sum(io.numel for io in ins)
    usage = [f"usage: %s [{total} numbers]",
             f"Evaluates {name} once and prints every output, one line each:",
             "  NAME [UNIT] = numbers (%.17g, column-major)",
             f"Give all {total} input numbers, inputs in this order, each column-major,",
             "or none: with no numbers every input is zero.",
             "Inputs:"]
    for io in ins:
        usage.append(f"  {io.name:<20} {io.rows} x {io.cols}  [{io.unit or 'unit not given'}]")
    usage_c = "\n".join(
        [f"  fprintf(to, {_c_string(usage[0] + chr(10))}, prog);"]
        + [f"  fputs({_c_string(line + chr(10))}, to);" for line in usage[1:]])
    arrays, args, reads = [], [], []
    for io in ins:
        if io.numel:
            arrays.append(f"  casadi_real {io.param}[{io.numel}] = {{0}};")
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
    description = _ascii(info.description) if info is not None else ""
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


def _makefile(name: str, precision) -> str:
    api = _api(name)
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
            f"{name}_f.o: {name}_f.c {name}.c {name}.h {api}.h",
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


def _readme(name, info, ios, work, work_bytes, static_bytes, precision, source_bytes,
            files) -> str:
    api = _api(name)
    description = info.description if info is not None else "(not a registered rvd Function)"
    source = info.source if info is not None else "(not given)"
    ins = [io for io in ios if io.kind == "in"]
    outs = [io for io in ios if io.kind == "out"]

    def table(items):
        rows = ["| # | name | size (rows x cols) | unit |", "|---|---|---|---|"]
        for io in items:
            rows.append(f"| {io.index} | `{io.name}` | {io.rows} x {io.cols} | "
                        f"{io.unit or '(not given)'} |")
            for start, stop, bname, bunit, text in io.blocks:
                where = f"{start}" if stop - start == 1 else f"{start}:{stop}"
                rows.append(f"| | {where}: `{bname}` | {stop - start} | {bunit} ({text}) |")
        return "\n".join(rows)

    decl = []
    for io in ios:
        if io.numel:
            decl.append(f"casadi_real {io.param}[{io.numel}];  /* {io.name}, "
                        f"{io.rows} x {io.cols} */")
    call = f"{api}({', '.join(io.param if io.numel else '0' for io in ios)})"
    arg_set = "\n".join(f"arg[{io.index}] = {io.param if io.numel else '0'};" for io in ins)
    res_set = "\n".join(f"res[{io.index}] = {io.param if io.numel else '0'};" for io in outs)
    builds = {"double": f"`lib{name}.a` and `rvd_demo` (double)",
              "float": f"`lib{name}_f.a` and `rvd_demo_f` (float)"}
    mem_rows = ["| | " + " | ".join(precision) + " |", "|---|" + "---|" * len(precision)]
    real = {"double": 8, "float": 4}
    mem_rows.append("| work arrays, 64-bit target (arg, res: 8-byte pointers) | "
                    + " | ".join(f"{work_bytes[p]} B" for p in precision) + " |")
    bytes32 = {p: 4 * (work["arg"] + work["res"]) + 8 * work["iw"] + real[p] * work["w"]
               for p in precision}
    mem_rows.append("| work arrays, 32-bit target (4-byte pointers) | "
                    + " | ".join(f"{bytes32[p]} B" for p in precision) + " |")
    mem_rows.append("| read-only tables (sparsity patterns, constants) | "
                    + " | ".join(f"{static_bytes[p]} B" for p in precision) + " |")
    mem_rows.append("| writable static data | " + " | ".join("0 B" for _ in precision) + " |")
    mem_rows.append("| heap | " + " | ".join("none" for _ in precision) + " |")
    float_row = (f"| `{name}_f.c` | the float build of `{name}.c` (symbols with the suffix "
                 "`_f`) |\n" if "float" in precision else "")
    numbers = sum(io.numel for io in ins)
    example = " ".join(["0"] * min(numbers, 6)) + (" ..." if numbers > 6 else "")
    text = f"""# `{name}`: C code for flight software

{description}.

Exported by `rvd codegen --function {name}` (rvd {_rvd_version()}, CasADi {ca.__version__}).
Source equation: {source}.

## Files

| file | what |
|---|---|
| `{name}.c`, `{name}.h` | CasADi's generated C99 ({source_bytes} bytes): the function, its API |
| `{api}.h`, `{api}.c` | the documented header; the entry point `{api}` |
{float_row}| `rvd_demo.c` | a demo: inputs from the command line, every output printed |
| `Makefile` | static libraries and demos, strict flags |
| `{MARKER}` | says that rvd wrote this folder (`rvd codegen` replaces only such a folder) |

## Inputs

Every input and output is a dense matrix, stored column-major in an array of `casadi_real`
(`double`, or `float` in the float build) of rows x cols numbers. Units are SI; a unit such as
`m (0:3), m/s (3:6)` gives components 0-2 and 3-5; the named blocks of a model vector follow.

{table(ins)}

## Outputs

{table(outs)}

## Call sequence

The simple way (`{api}.h`): the work arrays live on the entry point's stack.

```c
#include "{api}.h"

{chr(10).join(decl)}
/* ... fill the inputs ... */
if ({call} != 0) {{
    /* evaluation failed (CasADi's return value; not expected for this function) */
}}
```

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

A null input pointer reads as zeros; a null output pointer is not written.

## Memory

Work-array sizes (`{name}_work()` and the `{name}_SZ_*` macros): sz_arg = {work['arg']},
sz_res = {work['res']}, sz_iw = {work['iw']}, sz_w = {work['w']} (elements).

{chr(10).join(mem_rows)}

No `malloc`, `calloc`, `realloc` or `free` anywhere (checked in the generated source by the
export, and on the compiled objects with `nm` by rvd's tests). The intermediate values are in
`w` (CasADi's `avoid_stack` option), not in local variables; what `{name}()` still needs on
the stack is the compiler's register spills (measure with GCC's `-fstack-usage`).
`{api}()` puts the work arrays on its stack, about {work_bytes[precision[0]]} bytes
({precision[0]}, 64-bit), on top: call `{name}()` with your own arrays if that is too much for
a task's stack. Code size depends on the target and the flags (`size lib{name}.a`).

## Threading and reentrancy

Reentrant and thread-safe: there is no writable static data and no hidden state; every call
works only in the arrays it is given. Concurrent calls (threads, interrupt handlers) need one
set of work arrays each (`{api}` has its own on its stack). The `mem` argument is
unused; `{name}_checkout()` returns 0 and `{name}_release()`, `_incref()`, `_decref()` do
nothing: they are there for CasADi's generic API.

## Build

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
check the float build on your own inputs before you fly it.

## Demo

```sh
./rvd_demo --help          # the inputs, their order and units
./rvd_demo                 # every input zero
./rvd_demo {example}
```

prints one line per output, `NAME [UNIT] = numbers` with `%.17g`, column-major.

## How the numbers were verified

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
unit quaternion for an attitude).
"""
    return text
