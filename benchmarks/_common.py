"""What the benchmark scripts share: a JSON-safe copy of their figures and an atomic write."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np


def clean(obj):
    """JSON-safe copy: NaN/inf -> None, numpy arrays and scalars -> Python lists and numbers."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json(path: Path, data: dict) -> None:
    """Written to a temporary file beside ``path`` and renamed: never half-written."""
    text = json.dumps(clean(data), indent=1, allow_nan=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text + "\n", encoding="utf-8")
    os.replace(tmp, path)


def versions(names=("rvd", "casadi", "numpy")) -> dict:
    """The installed version of each distribution of ``names`` (None where absent)."""
    import importlib.metadata

    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def cc_version() -> str:
    """The first line of ``cc --version`` of the compiler rvd.codegen.build uses."""
    import subprocess

    from rvd.codegen import build

    cc = build.compiler()
    if cc is None:
        return "no C compiler"
    try:
        text = subprocess.run([cc, "--version"], capture_output=True, text=True,
                              timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return cc
    return text.splitlines()[0] if text else cc


def git_state() -> str:
    """The checkout's short HEAD, and whether tracked files differ from it."""
    import subprocess

    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "--no-optional-locks", "status", "--porcelain",
                                "--untracked-files=no"], cwd=root, capture_output=True,
                               text=True, timeout=30).stdout.strip()
        return f"{head}{' + uncommitted changes' if dirty else ''}" if head else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def buffered(F, args) -> Callable[[], object]:
    """A call of ``F`` on ``args`` through ``Function.buffer()``: inputs and outputs bound
    once to numpy memory, no conversion, no allocation per call (the arrays stay referenced
    by the returned closure)."""
    buf, trigger = F.buffer()
    ins = [np.ascontiguousarray(np.asarray(a, float).ravel(order="F")) for a in args]
    outs = [np.zeros(F.nnz_out(i)) for i in range(F.n_out())]
    for i, a in enumerate(ins):
        buf.set_arg(i, memoryview(a))
    for i, a in enumerate(outs):
        buf.set_res(i, memoryview(a))

    def run():
        assert buf is not None and ins and outs
        trigger()

    run.outs = outs
    return run
