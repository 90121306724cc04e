"""Simulated seconds per wall second of the 19-state rigid rocket (rvd.rocket.eom: the book's 18
states and the mass), peers side by side.

The case: the shipped sounding rocket (``models/vehicles/rocket_sounding.toml``) burning at
32 kg/s through the atmosphere, round rotating Earth with J2, 85 deg elevation, body rates of
a few deg/s, 20 s of flight (within the 25 s burn), the open-loop model ``rvd_rocket_rigid_xdot``
with a constant control (mass flow, a small gimbal deflection).

Peers (the same 20 s; repeats interleaved round robin, garbage collector off; min and median):

* ``casadi step``: the RK4 step Function (:func:`rvd.integrators.step_function`, CasADi's
  virtual machine), one Python call per step of 0.01 s, numpy in and out;
* ``casadi mapaccum``: ``step.mapaccum(2000)``, one call for the whole run;
* ``cvodes``: CasADi's CVODES integrator (Adams, rtol = atol = 1e-10 on the scaled states),
  output at the 2000 step times, one call;
* ``C step``: the step compiled by :func:`rvd.codegen.build.compiled` (``cc -O1``), one Python
  call per step;
* ``C mapaccum``: the compiled ``mapaccum(2000)``, one call (the loop in C).

Each peer's final state is compared with the CasADi step loop (``rdiff``: max over components
of the difference over the component's scale); the RK4 peers agree to round-off, CVODES to the
RK4 truncation error. Compile time is printed separately (zero when the library is cached).

Run: ``.venv/bin/python benchmarks/rocket_bench.py [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time

import casadi as ca
import numpy as np

from rvd.codegen.build import compiled, last_failure
from rvd.gravity import models_dir
from rvd.integrators import step_function
from rvd.rocket import eom
from rvd.rocket.scenario import load_rocket_scenario
from rvd.rocket.simulate import environment_parameters, initial_state

H = 0.01
T_RUN = 20.0
N = int(round(T_RUN / H))


def setup():
    scen = load_rocket_scenario(models_dir() / "scenarios" / "rocket_sounding_ascent.toml")
    p_env = environment_parameters(scen)
    p = eom.parameter_vector({**scen.vehicle.parameters(), **p_env})
    x0 = initial_state(scen, p_env)
    x0[3:6] = [0.02, 0.05, -0.03]
    model = eom.rigid_rocket_model("spherical", "dcm")
    u = np.array([32.0, 0.002, -0.001])
    return model, x0, u, p


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    model, x0, u, p = setup()
    step = step_function(model.f, "rk4")
    acc = step.mapaccum(N)
    U, P, Hs = np.tile(u, (N, 1)).T, np.tile(p, (N, 1)).T, np.full((1, N), H)
    x = ca.SX.sym("x", 19)
    up = ca.SX.sym("up", 3 + p.size)
    integ = ca.integrator("rocket_cvodes", "cvodes",
                          {"x": x, "p": up, "ode": model.f(x, up[:3], up[3:])}, 0.0,
                          (H * np.arange(1, N + 1)).tolist(),
                          {"reltol": 1e-10, "abstol": 1e-10, "linear_multistep_method": "adams",
                           "max_num_steps": 100000})
    t0 = time.perf_counter()
    c_step = compiled(step)
    c_acc = compiled(acc)
    compile_s = time.perf_counter() - t0
    if c_step is None or c_acc is None:
        print(f"generated C unavailable: {last_failure()}")

    def loop(f):
        def run():
            xk = x0
            for _ in range(N):
                xk = f(xk, u, p, H).full().ravel()
            return xk
        return run

    peers = {
        "casadi step": loop(step),
        "casadi mapaccum": lambda: np.asarray(acc(x0, U, P, Hs))[:, -1],
        "cvodes": lambda: np.asarray(integ(x0=x0, p=np.r_[u, p])["xf"])[:, -1],
    }
    if c_step is not None:
        peers["C step"] = loop(c_step)
        peers["C mapaccum"] = lambda: np.asarray(c_acc(x0, U, P, Hs))[:, -1]
    times = {k: [] for k in peers}
    finals = {}
    order = list(peers)
    rng = np.random.default_rng(0)
    gc.disable()
    try:
        for _ in range(args.repeats):
            rng.shuffle(order)
            for k in order:
                t0 = time.perf_counter()
                finals[k] = peers[k]()
                times[k].append(time.perf_counter() - t0)
    finally:
        gc.enable()
    scale = model.scale_vector("x")
    ref = finals["casadi step"]
    base = min(times["casadi step"])
    print(f"rigid rocket, 19 states, {T_RUN:g} s of flight, RK4 h = {H} s ({N} steps); "
          f"compile (or cache load) {compile_s:.2f} s")
    print(f"{'peer':<18}{'min wall [s]':>13}{'median [s]':>12}{'sim s / wall s':>16}"
          f"{'vs step':>9}{'rdiff':>10}")
    for k in peers:
        tmin, tmed = min(times[k]), statistics.median(times[k])
        rdiff = float(np.max(np.abs(finals[k] - ref) / scale))
        print(f"{k:<18}{tmin:13.4f}{tmed:12.4f}{T_RUN / tmin:16.0f}{base / tmin:9.1f}"
              f"{rdiff:10.1e}")
    ortho = np.abs(ref[6:15].reshape(3, 3, order="F") @ ref[6:15].reshape(3, 3, order="F").T
                   - np.eye(3)).max()
    print(f"orthogonality error |A_V A_V^T - U| after {T_RUN:g} s (RK4): {ortho:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
