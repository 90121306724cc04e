"""The file-format reference cannot drift from the validators.

* every key each validator reads (recorded while it parses the shipped files and variants that
  reach each branch) is a key of rvd.schema, and every schema key is read;
* the defaults of rvd.schema are what the loaders give for a file without the key;
* the gravity and atmosphere loaders allow exactly the schema's keys (their messages list them);
* docs/reference/formats.md is rvd.schema's page (regenerated) and shows every key with its unit.
"""

from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path

import pytest

from rvd import config, schema
from rvd.docking import scenario as sc
from rvd.docking import vehicles as vh
from rvd.errors import InputError
from rvd.gravity import models_dir

ROOT = models_dir().parent
DOCS = ROOT / "docs"


def _normalize(path: str) -> str:
    return re.sub(r"\[\d+\]", "[]", path)


@pytest.fixture
def recorder(monkeypatch):
    """Record (dotted path) of every key a validator asks for (raw reads and tables)."""
    seen: set[str] = set()

    def wrap(cls, method):
        original = getattr(cls, method)

        def recorded(self, name, *args, **kwargs):
            seen.add(_normalize(self.key(name)))
            return original(self, name, *args, **kwargs)

        monkeypatch.setattr(cls, method, recorded)

    for cls in (config._Table, vh._Reader):
        for method in ("raw", "table"):
            if method in vars(cls):
                wrap(cls, method)
    wrap(vh._Reader, "tables")
    return seen


def _toml(path: Path) -> dict:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _problem_variants() -> list[dict]:
    base = _toml(ROOT / "ocp" / "vbar_approach.toml")
    docs = [_toml(p) for p in sorted((ROOT / "ocp").glob("*.toml"))
            if "rocket" not in _toml(p)]
    elliptic = copy.deepcopy(base)
    elliptic["target"] = {"semi_major_axis_m": 7.0e6, "eccentricity": 0.01,
                          "gravity": "egm96", "gravity_degree": 4}
    elliptic["dynamics"] = {"model": "linear"}
    timed = copy.deepcopy(base)
    timed["objective"] = {"kind": "weighted", "weights": {"time": 1.0, "fuel-l1": 1.0}}
    timed["horizon"] = {"max_duration_s": 3000.0, "min_duration_s": 100.0}
    l2 = copy.deepcopy(base)
    l2["objective"] = {"kind": "weighted", "weights": {"energy": 1.0, "fuel-l2": 1.0}}
    l2["thrust"]["limit"] = "norm"
    solver = copy.deepcopy(base)
    solver["solver"] = {"name": "ipopt", "max_iter": 100, "tol": 1e-8, "print_level": 0}
    solver["waypoint"] = [{"time_s": 1000.0, "position_m": [-500.0, 0, 0],
                           "velocity_m_s": [0.0, 0, 0]}]
    dummy = {"vector": [1.0, 0.0, 0.0], "positive": 10.0, "number": 0.01}
    constrained = []
    for kind, spec in config.CONSTRAINT_KEYS.items():  # one file per kind, every key given
        doc = copy.deepcopy(base)
        doc["constraint"] = [{"kind": kind, **{
            key: (list(d) if isinstance(d, tuple) else dummy[t] if d is None else d)
            for key, (t, d) in spec.items()}}]
        constrained.append(doc)
    return [*docs, elliptic, timed, l2, solver, *constrained]


def test_every_key_the_problem_validator_reads_is_in_the_schema(recorder):
    for doc in _problem_variants():
        try:
            config.parse_problem(doc)
        except InputError:
            pass  # a variant with dummy constraint values may fail after reading every key
    declared = {k.key for k in schema.formats()["problem"].keys}
    read = {k + "[]" if k + "[]" in declared else k for k in recorder}
    assert read - declared == set()
    assert declared - read == set()


def test_every_key_the_scenario_and_vehicle_validators_read_is_in_the_schema(recorder):
    for path in sorted(sc.scenarios_dir().glob("*.toml")):
        doc = _toml(path)
        if "rocket" in doc:
            continue
        sc.parse_scenario(doc, folder=path.parent)
    doc = _toml(sc.scenarios_dir() / "lvlh_hold.toml")
    doc.setdefault("guidance", {})["gate"] = [{"range_m": 30.0, "max_closing_speed_m_s": 0.1}]
    sc.parse_scenario(doc, folder=sc.scenarios_dir())
    scenario_and_vehicle = ({k.key for k in schema.formats()["scenario"].keys}
                            | {k.key for k in schema.formats()["vehicle"].keys})
    read = {k + "[]" if k + "[]" in scenario_and_vehicle else k for k in recorder}
    assert read - scenario_and_vehicle == set()
    scenario_keys = {k.key for k in schema.formats()["scenario"].keys}
    orbit_elliptic = {"orbit.semi_major_axis_m", "orbit.eccentricity"}  # the files: altitude
    assert scenario_keys - read - orbit_elliptic == set()

    recorder.clear()
    for path in sorted(vh.vehicles_dir().glob("*.toml")):
        doc = _toml(path)
        if "kind" in doc:  # rocket vehicles: another format
            continue
        vh.parse_vehicle(doc)
    declared = {k.key for k in schema.formats()["vehicle"].keys}
    assert {k + "[]" if k + "[]" in declared else k for k in recorder} == declared


def test_schema_defaults_are_the_loaders_defaults():
    doc = _toml(sc.scenarios_dir() / "lvlh_hold.toml")
    doc.pop("guidance", None)
    doc.pop("capture", None)
    s = sc.parse_scenario(doc, folder=sc.scenarios_dir())
    fmt = schema.formats()["scenario"]
    for name in sc.GUIDANCE_RANGES:
        assert fmt.key(f"guidance.{name}").default == getattr(s.guidance, name)
    for name in sc.CAPTURE_RANGES:
        assert fmt.key(f"capture.{name}").default == getattr(s.capture, name)
    p = config.parse_problem(_toml(ROOT / "ocp" / "vbar_approach.toml"))
    pf = schema.formats()["problem"]
    assert pf.key("solver.name").default == p.solver
    assert pf.key("horizon.method").default == p.horizon.method
    assert pf.key("horizon.degree").default == p.horizon.degree
    assert pf.key("solver.initial_guess").default == p.initial_guess


@pytest.mark.parametrize("kind,loader,good", [
    ("gravity", "rvd.gravity.load_field", "gravity/egm96.toml"),
    ("atmosphere", "rvd.dynamics.atmosphere.load_exponential_table",
     "atmosphere/exponential.toml"),
])
def test_gravity_and_atmosphere_loaders_allow_exactly_the_schema_keys(tmp_path, kind, loader,
                                                                      good):
    import importlib

    module, func = loader.rsplit(".", 1)
    load = getattr(importlib.import_module(module), func)
    text = (models_dir() / good).read_text(encoding="utf-8") + '\nnot_a_key = 1\n'
    bad = tmp_path / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as err:
        load(str(bad))
    allowed = set(re.findall(r"'([a-z0-9_]+)'", str(err.value).split("allowed:")[1]))
    assert allowed == {k.key for k in schema.formats()[kind].keys}


def test_the_format_page_is_the_schema_and_shows_every_key_with_its_unit():
    page = (DOCS / "reference" / "formats.md").read_text(encoding="utf-8")
    assert page == schema.format_reference_markdown()
    for fmt in schema.formats().values():
        section = page.split(f"({fmt.name}-format)=")[1].split("-format)=")[0]
        for k in fmt.keys:
            shown = f"`[{k.key}]`" if k.type == "table" else f"`{k.key}`"
            row = next((line for line in section.splitlines() if line.startswith(f"| {shown} |")),
                       None)
            assert row is not None, k.key
            assert row.split(" | ")[2] == k.unit, k.key
            assert k.unit, k.key


def test_units_follow_the_key_names():
    # the unit column is the unit the key's name carries, where it carries one
    for fmt in schema.formats().values():
        for k in fmt.keys:
            if k.name.endswith("_deg"):
                assert k.unit == "deg", k.key
            elif k.name.endswith("_m_s"):
                assert k.unit == "m/s", k.key
            elif k.name.endswith("_m") and not k.name.endswith("_kg_m"):
                assert k.unit == "m", k.key


@pytest.fixture
def rocket_recorder(monkeypatch, recorder):
    """As ``recorder``, for the key-by-key reader of the rocket files too."""
    from rvd.rocket import files

    for method in ("raw", "table"):
        original = getattr(files.Reader, method)

        def recorded(self, name, *args, _original=original, **kwargs):
            recorder.add(_normalize(self.key(name)))
            return _original(self, name, *args, **kwargs)

        monkeypatch.setattr(files.Reader, method, recorded)
    return recorder


def _declared(*names: str) -> set[str]:
    return {k.key for n in names for k in schema.formats()[n].keys}


def test_the_aircraft_and_rocket_loaders_read_exactly_the_declared_keys(rocket_recorder,
                                                                        tmp_path):
    from rvd.rocket.ascent import load_ascent_problem
    from rvd.rocket.scenario import load_rocket_scenario
    from rvd.rocket.vehicle import load_rocket_vehicle, parse_rocket_vehicle
    from rvd.sins.aircraft import load_aircraft

    seen = rocket_recorder
    for path in sorted((models_dir() / "aircraft").glob("*.toml")):
        load_aircraft(path)
    assert seen == _declared("aircraft")

    seen.clear()
    for path in sorted(vh.vehicles_dir().glob("rocket_*.toml")):
        load_rocket_vehicle(path)
    curve = _toml(vh.vehicles_dir() / "rocket_sounding.toml")
    flow = curve["propulsion"].pop("mass_flow_kg_s")
    burn = curve["propulsion"].pop("burn_time_s")
    curve["propulsion"]["thrust_curve"] = [[0.0, flow], [burn, flow]]
    parse_rocket_vehicle(curve)
    assert seen == _declared("rocket_vehicle")

    seen.clear()
    for path in sorted(sc.scenarios_dir().glob("rocket_*.toml")):
        load_rocket_scenario(path)
    vehicle_only = _declared("rocket_vehicle") - {"propulsion.thrust_curve"}
    assert seen - vehicle_only == _declared("rocket_scenario")

    seen.clear()
    for path in sorted((ROOT / "ocp").glob("rocket_*.toml")):
        load_ascent_problem(path)
    assert seen - vehicle_only == _declared("rocket_ascent")
