"""``rvd codegen SCENARIO.toml``: the docking guidance law as flight C (issue 9).

The export of :func:`rvd.codegen.export.export_docking` is built with the strict flags (its
Makefile) and, in a copy, with the sanitizers; its demo is run at the scenario's initial state
(compiled in) and at perturbed states given on the command line. The truth is the Python
(CasADi virtual machine) evaluation of the same law, :func:`rvd.docking.guidance.
command_function`, the one ``rvd simulate`` flies: double to 1e-12 (same operations, same
order), float on-times and diagnostics to 1e-4 of their largest value (single precision
through the exact difference form of gravity at 6.8e6 m).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from rvd import frames
from rvd.cli import main
from rvd.docking import guidance
from rvd.docking import simulate as sim
from rvd.docking.scenario import load_scenario, scenarios_dir
from rvd.dynamics import atmosphere
from rvd.modeling import block_slices

CC, MAKE, NM = shutil.which("cc"), shutil.which("make"), shutil.which("nm")
pytestmark = pytest.mark.skipif(None in (CC, MAKE, NM),
                                reason="the C export tests need cc, make and nm")

SCENARIO = scenarios_dir() / "rotating_target.toml"  # every term: a tumbling target
SANITIZE = "-fsanitize=address,undefined"
DOUBLE_RTOL = 1e-12
FLOAT_RTOL = 1e-4


def _law():
    scenario = load_scenario(SCENARIO)
    field = sim._field(scenario.orbit.gravity)
    model = sim._model(scenario.orbit.gravity)
    K, G = len(scenario.chaser.vehicle.thrusters), len(scenario.guidance.gates)
    f = guidance.command_function(field, atmosphere.default_table(), K, G)
    x0 = sim.initial_state(scenario, field, model)
    return (scenario, model, f, x0, sim.model_parameters(scenario, model),
            sim.loop_parameters(scenario, x0, model))


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("docking")
    out = root / "export"
    assert main(["codegen", str(SCENARIO), "--out", str(out)]) == 0
    sanitized = root / "sanitized"
    shutil.copytree(out, sanitized)
    jobs = [subprocess.Popen([MAKE, "CFLAGS=-O1"], cwd=out, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True),
            subprocess.Popen([MAKE, f"CFLAGS=-O0 -g {SANITIZE} -fno-sanitize-recover=all",
                              f"LDFLAGS={SANITIZE}", "rvd_demo"], cwd=sanitized,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)]
    for job in jobs:
        log, _ = job.communicate(timeout=900)
        assert job.returncode == 0, log[-3000:]
    return out, sanitized


def _run(folder: Path, program: str, numbers=(), env=None):
    proc = subprocess.run([str(folder / program), *(f"{v:.17g}" for v in numbers)],
                          capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    out = {}
    for line in proc.stdout.splitlines():
        name, _, rest = line.partition(" [")
        out[name] = np.array(rest.split("=", 1)[1].split(), float)
    return out, proc


def _python(f, x, carry, p, p_loop):
    return {f.name_out(i): np.asarray(v, float).ravel(order="F")
            for i, v in enumerate(f(x, carry, p, p_loop))}


def _relative(c, py):
    return float(np.max(np.abs(c - py)) / max(np.max(np.abs(py)), 1e-300))


def _perturbed(model, x0, rng):
    x = np.array(x0, float)
    x[model.slice("r_o1_lvlh")] += rng.uniform(-2, 2, 3)
    x[model.slice("v_o1_lvlh")] += rng.uniform(-0.02, 0.02, 3)
    sq = model.slice("q_eci_from_body1")
    turn = np.r_[1.0, rng.uniform(-0.02, 0.02, 3)]
    q = np.asarray(frames.quat_multiply(x[sq], turn / np.linalg.norm(turn))).ravel()
    x[sq] = q / np.linalg.norm(q)
    x[model.slice("omega_body1")] += rng.uniform(-2e-3, 2e-3, 3)
    return x


def test_demo_at_the_compiled_in_scenario_equals_the_law_rvd_simulate_flies(built):
    out, _ = built
    scenario, model, f, x0, p, p_loop = _law()
    c, _ = _run(out, "rvd_demo")
    py = _python(f, x0, np.zeros(f.size1_in(1)), p, p_loop)
    assert list(c) == f.name_out()
    assert np.any(py["on_time"] > 0)  # it fires: the comparison is not of zeros
    for name in f.name_out():
        assert _relative(c[name], py[name]) <= DOUBLE_RTOL, name


def test_demo_at_perturbed_states_in_double_and_float(built):
    out, _ = built
    scenario, model, f, x0, p, p_loop = _law()
    rng = np.random.default_rng(11)
    K = f.size1_in(1)
    loop = block_slices(guidance.loop_blocks(K, len(scenario.guidance.gates)))
    mib, thrust = p_loop[loop["min_impulse_bit"]], p_loop[loop["max_thrust"]]
    for _ in range(3):
        x = _perturbed(model, x0, rng)
        carry = rng.uniform(0, 1, K) * mib / thrust
        numbers = [*x, *carry, *p, *p_loop]
        py = _python(f, x, carry, p, p_loop)
        c, _ = _run(out, "rvd_demo", numbers)
        for name in f.name_out():
            assert _relative(c[name], py[name]) <= DOUBLE_RTOL, name
        c32, _ = _run(out, "rvd_demo_f", numbers)
        for name in ("on_time", "diag"):  # n_body2: the target's hold, simulation only
            assert _relative(c32[name], py[name]) <= FLOAT_RTOL, name
        assert 1e-12 < _relative(c32["on_time"], py["on_time"])  # really single precision
    wrong = _python(f, x * (1 + 1e-9), carry, p, p_loop)
    assert _relative(c["diag"], wrong["diag"]) > DOUBLE_RTOL  # the check can fail


def test_sanitized_demo_runs_clean_and_prints_the_same(built):
    out, sanitized = built
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1", UBSAN_OPTIONS="halt_on_error=1")
    c, proc = _run(sanitized, "rvd_demo", env=env)
    assert "runtime error" not in proc.stderr
    plain, _ = _run(out, "rvd_demo")
    for name in plain:
        assert _relative(c[name], plain[name]) <= DOUBLE_RTOL


def test_library_calls_no_heap_function_and_the_header_documents_every_block(built):
    out, _ = built
    for lib in out.glob("lib*.a"):
        symbols = subprocess.run([NM, str(lib)], capture_output=True, text=True,
                                 check=True).stdout.split()
        assert not {"malloc", "calloc", "realloc", "free"} & set(symbols), lib
    header = (out / "rvd_docking_command_eval.h").read_text()
    _, model, f, *_ = _law()
    K = f.size1_in(1)
    G = len(load_scenario(SCENARIO).guidance.gates)
    for block in (*model.states, *model.parameters, *guidance.loop_blocks(K, G),
                  *guidance.DIAG_BLOCKS):
        assert re.search(rf"\] +{block.name}  \({re.escape(block.unit)}\)  ", header), \
            block.name
    marker = json.loads((out / ".rvd-export.json").read_text())
    assert marker["kind"] == "docking" and marker["scenario"] == "rotating_target"


def test_an_unreadable_scenario_is_exit_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[chaser]\nvehicle = "nope"\n')
    out = tmp_path / "out"
    assert main(["codegen", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.toml" in err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]
