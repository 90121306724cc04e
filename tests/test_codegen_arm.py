"""The generated C on a 32-bit ARM target: cross-compiled and run under user-mode emulation.

Issue 9 item 4: where a cross compiler can be installed from Debian's packages (``.ci/run``
installs ``gcc-arm-linux-gnueabihf``, ``libc6-dev-armhf-cross`` and ``qemu-user``), the
exports are built for ARMv7-A with hardware floating point (``-mfloat-abi=hard``, VFPv3-D16:
a Cortex-A/R class flight processor) with the strict flags of their own Makefiles, and their
demos run under ``qemu-arm``. The truth: the host (x86-64) evaluation of the same Function, in
CasADi's virtual machine: a model Function to 1e-12 relative in double and 1e-5 in float (a
different compiler, libm and instruction set: round-off only), and the onboard guidance solver
printing what ``rvd guidance`` prints (the two pinned lines, equal to the printed digits)
and its float build within 1e-5 of the thrust bound with the same status. Skipped where the
tools are absent (the tests install nothing themselves).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from rvd import registry
from rvd.approach import onboard
from rvd.codegen import export
from rvd.config import load_problem

ROOT = Path(__file__).resolve().parents[1]
VBAR = ROOT / "ocp" / "vbar_approach.toml"
CROSS = "arm-linux-gnueabihf-"
CC, AR = shutil.which(f"{CROSS}gcc"), shutil.which(f"{CROSS}ar")
QEMU, MAKE = shutil.which("qemu-arm"), shutil.which("make")
SYSROOT = Path("/usr/arm-linux-gnueabihf")
pytestmark = pytest.mark.skipif(
    None in (CC, AR, QEMU, MAKE) or not SYSROOT.is_dir(),
    reason="no ARM cross compiler and qemu-arm (.ci/run installs gcc-arm-linux-gnueabihf, "
           "libc6-dev-armhf-cross and qemu-user)")

TARGET_FLAGS = "-O1 -march=armv7-a -mfpu=vfpv3-d16 -mfloat-abi=hard"
FUNCTION = "rvd_gravity_j2_px"
PROBLEM = load_problem(VBAR)
SPEC = onboard.onboard_spec(PROBLEM)
STATES = [((-1000.0, 0.0, 0.0, 0.0, 0.0, 0.0), SPEC.duration),
          ((-640.5, 12.25, -33.0, 0.21, -0.004, 0.05), 1800.0),
          ((-10.4, 0.2, -0.3, 0.004, -0.001, 0.002), 20.0),
          ((-5000.0, 200.0, 1500.0, 2.0, 0.1, -1.0), 300.0)]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """``{"function": folder, "guidance": folder}``, both made for ARM (double and float)."""
    root = tmp_path_factory.mktemp("arm")
    folders = {"function": export.export_function(FUNCTION, root / "function").out_dir,
               "guidance": export.export_guidance(VBAR, root / "guidance",
                                                  measure=False).out_dir}
    jobs = [subprocess.Popen([MAKE, f"CC={CC}", f"AR={AR}", f"CFLAGS={TARGET_FLAGS}"],
                             cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True) for folder in folders.values()]
    for job in jobs:
        log, _ = job.communicate(timeout=900)
        assert job.returncode == 0, log[-3000:]
    for folder in folders.values():
        kind = subprocess.run(["file", "-b", str(folder / "rvd_demo")], capture_output=True,
                              text=True).stdout if shutil.which("file") else "ARM"
        assert "ARM" in kind, kind
    return folders


def _arm(folder: Path, program: str, numbers):
    proc = subprocess.run([QEMU, "-L", str(SYSROOT), str(folder / program),
                           *(f"{v:.17g}" for v in numbers)], capture_output=True, text=True,
                          timeout=120, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def _relative(c, ref):
    return float(np.max(np.abs(c - ref)) / max(np.max(np.abs(ref)), 1e-300))


def test_model_function_on_arm_equals_the_host_in_double_and_float(built):
    f = registry.function(FUNCTION)
    rng = np.random.default_rng(2)
    for _ in range(3):
        r = rng.normal(0, 1, 3)
        r *= rng.uniform(6.6e6, 4.2e7) / np.linalg.norm(r)
        ref = {f.name_out(i): np.asarray(v, float).ravel(order="F")
               for i, v in enumerate(f(r))}
        r32 = r.astype(np.float32).astype(float)
        ref32 = {f.name_out(i): np.asarray(v, float).ravel(order="F")
                 for i, v in enumerate(f(r32))}
        for program, numbers, want, rtol in (("rvd_demo", r, ref, 1e-12),
                                             ("rvd_demo_f", r32, ref32, 1e-5)):
            lines = _arm(built["function"], program, numbers).splitlines()
            assert [line.split(" [")[0] for line in lines] == f.name_out()
            for line in lines:
                name = line.split(" [")[0]
                values = np.array(line.split("=", 1)[1].split(), float)
                assert _relative(values, want[name]) <= rtol, (program, name)


def _pinned(stdout: str):
    first, second = stdout.splitlines()
    code = int(second.split()[1])
    assert second == f"status: {code} {onboard.STATUS_WORDS[code]}"
    return np.array(first.split(), float), code


def test_guidance_demo_on_arm_prints_what_the_python_solver_gives(built):
    f = onboard.guidance_function(SPEC)
    for state, t_go in STATES:
        u0, _, _, status, _ = (np.asarray(v, float).ravel() for v in
                               f(state, t_go, SPEC.x_f, np.zeros(6)))
        u_arm, code = _pinned(_arm(built["guidance"], "rvd_demo", [*state, t_go]))
        assert code == int(status[0])
        # the demo prints %.12e: equal to the printed digits
        assert np.max(np.abs(u_arm - u0)) <= 1e-12 * max(np.max(np.abs(u0)), SPEC.a_max)
        u_f, code_f = _pinned(_arm(built["guidance"], "rvd_demo_f", [*state, t_go]))
        assert code_f == code
        assert np.max(np.abs(u_f - u0)) <= 1e-5 * SPEC.a_max
