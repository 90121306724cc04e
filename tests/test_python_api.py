"""The Python API gives exactly the problem of the file: ocp/vbar_approach.toml built from the
typed objects of rvd.approach.problem (as docs/guide/python-api.md shows) solves to the same
delta-v as the file, and the two Problem objects are equal field by field (but the source)."""

import dataclasses
import math
import tomllib

from rvd.approach import solve_problem
from rvd.approach.problem import Horizon, Problem, TargetOrbit
from rvd.config import load_problem, parse_problem
from rvd.constants import R_EARTH
from rvd.gravity import models_dir

ROOT = models_dir().parent


def python_problem() -> Problem:
    target = TargetOrbit(semi_major_axis_m=R_EARTH + 400e3, eccentricity=0.0,
                         inclination_rad=math.radians(51.6), raan_rad=0.0, arg_perigee_rad=0.0,
                         true_anomaly_rad=0.0, gravity="point_mass")
    horizon = Horizon(duration_s=2700.0, max_duration_s=None, min_duration_s=0.0,
                      intervals=100, method="auto", degree=3, control="zoh", integrator="rk4",
                      substeps=1)
    return Problem(
        name="vbar_approach", description="V-bar approach, in Python", source="<python>",
        target=target, model="cw", horizon=horizon,
        initial_position_m=(-1000.0, 0.0, 0.0), initial_velocity_m_s=(0.0, 0.0, 0.0),
        final_position_m=(-10.0, 0.0, 0.0), final_velocity_m_s=(0.0, 0.0, 0.0),
        max_accel_m_s2=0.005, thrust_limit="per-axis", objective_weights={"fuel-l1": 1.0},
        solver="auto", position_tolerance_m=2.0, velocity_tolerance_m_s=2e-3)


def test_the_dataclass_defaults_are_the_files():
    """A Problem given no solver and no tolerances reads as a file without [solver] and
    [verification]: the same defaults."""
    text = (ROOT / "ocp" / "vbar_approach.toml").read_text()
    data = tomllib.loads(text)
    data.pop("solver", None)
    data.pop("verification", None)
    from_file = parse_problem(data)
    given = python_problem()
    defaults = {f.name: f.default for f in dataclasses.fields(Problem)}
    bare = dataclasses.replace(given, **{k: defaults[k] for k in (
        "solver", "position_tolerance_m", "velocity_tolerance_m_s")})
    for name in ("solver", "solver_options", "initial_guess", "verification_model",
                 "position_tolerance_m", "velocity_tolerance_m_s"):
        assert getattr(bare, name) == getattr(from_file, name), name


def test_the_typed_objects_state_the_file_problem():
    from_file = load_problem(ROOT / "ocp" / "vbar_approach.toml")
    ours = python_problem()
    for f in dataclasses.fields(Problem):
        if f.name in ("source", "description"):
            continue
        assert getattr(ours, f.name) == getattr(from_file, f.name), f.name


def test_python_api_delta_v_equals_the_file_to_1e_9():
    from_file = solve_problem(load_problem(ROOT / "ocp" / "vbar_approach.toml"))
    ours = solve_problem(python_problem())
    assert from_file.status == ours.status == "optimal"
    assert abs(ours.delta_v_m_s - from_file.delta_v_m_s) <= 1e-9
    # and the answer is the physics one: a V-bar transfer of 990 m in half an orbit costs
    # well under the two-impulse CW bound of a radial hop (~2 * 990 n / 4 ~ 1.1 m/s) and above 0
    assert 0.1 < ours.delta_v_m_s < 1.2
