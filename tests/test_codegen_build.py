"""rvd.codegen.build.compiled: generated C loaded back, cached by source, compiler and flags."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from rvd.codegen import build

pytestmark = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")


def test_other_flags_give_another_library_of_the_same_function(tmp_path, monkeypatch):
    """A Function compiled again with other flags is compiled with those flags (the cache of
    already compiled Functions is keyed by the flags too), and gives the VM's numbers."""
    monkeypatch.setenv("RVD_CACHE_DIR", str(tmp_path))
    x = ca.SX.sym("x", 3)
    f = ca.Function("rvd_test_flags", [x], [ca.sin(x) * ca.sqrt(ca.sumsqr(x))])
    o1 = build.compiled(f)
    o2 = build.compiled(f, flags=("-O2", "-fPIC", "-shared"))
    assert o1 is not None and o2 is not None, build.last_failure()
    assert o1 is build.compiled(f)  # the same flags: the library already loaded
    assert o1 is not o2
    assert len(list(tmp_path.glob("rvd_test_flags_*.so"))) == 2
    v = np.array([0.3, -1.2, 2.5])
    for g in (o1, o2):
        assert np.allclose(np.asarray(g(v)), np.asarray(f(v)), rtol=1e-15, atol=0)
