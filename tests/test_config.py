"""Problem-file validation: every bad input gets one message naming its key."""

import copy
import math
import tomllib

import pytest

from rvd.config import load_problem, parse_problem
from rvd.errors import InputError

BASE = tomllib.loads('''
name = "vbar_approach"
[target]
altitude_m = 400000.0
inclination_deg = 51.6
[dynamics]
model = "cw"
[horizon]
duration_s = 2700.0
intervals = 100
[initial]
position_m = [-1000.0, 0.0, 0.0]
velocity_m_s = [0.0, 0.0, 0.0]
[final]
position_m = [-10.0, 0.0, 0.0]
velocity_m_s = [0.0, 0.0, 0.0]
[thrust]
max_accel_m_s2 = 0.005
limit = "per-axis"
[objective]
kind = "fuel-l1"
[[constraint]]
kind = "approach-cone"
apex_m = [0.0, 0.0, 0.0]
axis = [-1.0, 0.0, 0.0]
half_angle_deg = 20.0
''')


def edited(**changes):
    data = copy.deepcopy(BASE)
    for path, value in changes.items():
        keys = path.split("__")
        node = data
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        if value is KeyError:
            del node[keys[-1]]
        else:
            node[keys[-1]] = value
    return data


def test_base_problem_parses_with_defaults_and_si_units():
    p = parse_problem(copy.deepcopy(BASE))
    # "auto": chosen by problem class (rvd.approach.auto), resolved when solving
    assert p.horizon.method == "auto" and p.horizon.degree == 3 and p.solver == "auto"
    assert p.target.gravity == "point_mass"
    assert p.target.inclination_rad == pytest.approx(math.radians(51.6))
    assert p.constraints[0].params["half_angle_rad"] == pytest.approx(math.radians(20.0))
    assert p.objective_kind == "fuel-l1"


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"name": KeyError}, "missing key 'name'"),
        ({"horizon__duraton_s": 10.0}, "unknown key.*'horizon.duraton_s'"),
        ({"horizon__duration_s": -5.0}, "horizon.duration_s must be positive"),
        ({"horizon__duration_s": "long"}, "horizon.duration_s must be a number"),
        ({"horizon__intervals": 2.5}, "horizon.intervals must be an integer"),
        ({"horizon__method": "euler"}, "horizon.method = 'euler' is not one of"),
        ({"initial__position_m": [1.0, 2.0]}, "initial.position_m must have 3 elements"),
        ({"initial__position_m": [1.0, "a", 2.0]}, r"initial.position_m\[1\] must be a finite"),
        ({"final__velocity_m_s": KeyError}, "missing key 'final.velocity_m_s'"),
        ({"thrust__limit": "norm"}, "fuel-l1 models per-axis thrusters"),
        ({"dynamics__model": "hill"}, "dynamics.model = 'hill' is not one of"),
        ({"target__altitude_m": KeyError}, r"\[target\] needs altitude_m"),
        ({"objective__kind": "time"}, "horizon.duration_s fixes the final time"),
        ({"constraint__0__half_angle_deg": 95.0}, "must be below 90 deg"),
        ({"constraint__0__axis": [0.0, 0.0, 0.0]}, r"constraint\[0\].axis must not be the zero"),
        ({"constraint__0__kind": "keep-in-box"}, r"constraint\[0\].kind = 'keep-in-box'"),
        ({"constraint__0__radius_m": 4.0}, r"unknown key.*'constraint\[0\].radius_m'"),
        ({"solver": {"name": "snopt"}}, "solver.name = 'snopt' is not one of"),
    ],
)
def test_bad_input_names_the_key(changes, match):
    with pytest.raises(InputError, match=match):
        parse_problem(edited(**changes))


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_problem(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(InputError, match="malformed TOML"):
        load_problem(bad)


def test_cw_needs_circular_target():
    data = edited(target__altitude_m=KeyError)
    data["target"].update(semi_major_axis_m=7.0e6, eccentricity=0.05)
    with pytest.raises(InputError, match="needs a circular target orbit"):
        parse_problem(data)
    data["dynamics"]["model"] = "nonlinear"
    assert parse_problem(data).target.eccentricity == 0.05
