"""Bad input: every error in a scenario file is one line naming the file, the field and
what was expected; the CLI exits 2 with no traceback unless --debug. A property-based test feeds
random and mutated scenario files to the loader."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from orchestrator_mocks import MOCK_PATHS, mock_factory
from reliability_support import (
    CLOSURE,
    LOAD_STEP,
    assert_one_line_error,
    edit_fmu,
    toml_dumps,
    write,
)

from hydrocosim import cli
from hydrocosim.errors import EXIT_BAD_INPUT, ScenarioError
from hydrocosim.unit.runner import run_scenario
from hydrocosim.unit.scenario import Scenario, load_scenario
from hydrocosim.unit.suite import discover

ROOT = Path(__file__).resolve().parents[1] / "scenarios"


def _edit(old: str, new: str, base: str = CLOSURE) -> str:
    assert base.count(old) == 1, old
    return base.replace(old, new)


# (scenario text, field, expected) for every kind of error of the issue, and a few more
FILE_ERRORS = {
    "unknown key": (
        _edit("step = 0.01", "step = 0.01\nstpe = 0.02"),
        "coupling.stpe",
        "unknown field",
    ),
    "unknown section": (CLOSURE + "[solver]\nmethod = 'rk4'\n", "solver", "unknown field"),
    "wrong type (text for a number)": (
        _edit("step = 0.01", 'step = "fast"'),
        "coupling.step",
        "valid number",
    ),
    "wrong type (Boolean for a number)": (
        _edit("end_time = 0.1", "end_time = true"),
        "scenario.end_time",
        "not a Boolean",
    ),
    "wrong type (number for a table)": ("load = 3\n" + CLOSURE, "load", "valid dictionary"),
    "negative step": (_edit("step = 0.01", "step = -0.01"), "coupling.step", "greater than 0"),
    "zero step": (_edit("step = 0.01", "step = 0.0"), "coupling.step", "greater than 0"),
    "step larger than the end time": (
        _edit("step = 0.01", "step = 0.5"),
        "coupling.step",
        "expected a step <= scenario.end_time = 0.1 s",
    ),
    "end not a whole number of steps": (
        _edit("end_time = 0.1", "end_time = 0.105"),
        "scenario.end_time",
        "whole number",
    ),
    "too many steps": (
        _edit("step = 0.01", "step = 1e-12"),
        "coupling.step",
        "expected at most 10000000 steps",
    ),
    "infinite end time": (
        _edit("end_time = 0.1", "end_time = inf"),
        "scenario.end_time",
        "finite number",
    ),
    "nan step": (_edit("step = 0.01", "step = nan"), "coupling.step", "finite number"),
    "law times do not increase": (
        _edit("[4.0, 0.7]", "[0.0, 0.7]"),
        "governor.law",
        "times must increase strictly",
    ),
    "law times go back": (
        _edit("[20.0, 0.0]", "[3.0, 0.0]"),
        "governor.law",
        "times must increase strictly",
    ),
    "law opening above 1": (
        _edit("[4.0, 0.7]", "[4.0, 1.2]"),
        "governor.law",
        "openings must lie in [0, 1]",
    ),
    "law opening below 0": (
        _edit("[20.0, 0.0]", "[20.0, -0.1]"),
        "governor.law",
        "openings must lie in [0, 1]",
    ),
    "law infinite time": (_edit("[20.0, 0.0]", "[inf, 0.0]"), "governor.law.2.0", "finite number"),
    "law without mode": (
        _edit('mode = "law"\n', ""),
        "governor.law",
        "only used with mode = 'law'",
    ),
    "unknown scheme": (
        _edit("step = 0.01", 'step = 0.01\nscheme = "newton"'),
        "coupling.scheme",
        "'jacobi' or 'gauss-seidel'",
    ),
    "missing required field": (
        _edit('case = "1.1"\n', ""),
        "scenario.case",
        "required field is missing",
    ),
    "not TOML": ("[scenario\ncase = 1", "(syntax)", "not valid TOML"),
}


@pytest.mark.parametrize("kind", list(FILE_ERRORS))
def test_scenario_file_error_is_one_line_naming_file_field_and_expectation(tmp_path, kind):
    text, field, expected = FILE_ERRORS[kind]
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert_one_line_error(exc.value, path, field, expected)
    assert exc.value.exit_code == EXIT_BAD_INPUT


def test_unreadable_files_are_one_line_errors(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe[scenario]\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert_one_line_error(exc.value, path, "(syntax)", "not UTF-8")
    path.write_text("a = " + "[" * 50_000)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert_one_line_error(exc.value, path, "(syntax)", "nested too deeply")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(tmp_path)  # a folder
    assert_one_line_error(exc.value, tmp_path, "(file)", "cannot read")


# -- errors found when the FMUs are opened -------------------------------------------------
def _with_fmu(block: str, file: str) -> str:
    return CLOSURE + f'\n[fmus]\n{block} = "{file}"\n'


def _model_exchange_only(xml: str) -> str:
    start = xml.index("<CoSimulation")
    end = xml.index("/>", start) + 2
    identifier = xml[start:end].split('modelIdentifier="')[1].split('"')[0]
    return xml[:start] + f'<ModelExchange modelIdentifier="{identifier}"/>' + xml[end:]


@pytest.fixture(scope="module")
def bad_fmus(built_fmus, tmp_path_factory) -> Path:
    """A folder with a missing FMU, a text file, a zip without model description and a
    model-exchange-only FMU."""
    import zipfile

    folder = tmp_path_factory.mktemp("bad-fmus")
    (folder / "text.fmu").write_text("this is not an FMU\n")
    (folder / "folder.fmu").mkdir()
    with zipfile.ZipFile(folder / "empty.fmu", "w") as z:
        z.writestr("readme.txt", "no model description here")
    edit_fmu(built_fmus["PenstockTurbine"], folder / "me.fmu", _model_exchange_only)
    return folder


@pytest.mark.parametrize(
    ("file", "expected"),
    [
        ("missing.fmu", "an existing FMU file"),
        ("folder.fmu", "an existing FMU file, "),
        (
            "text.fmu",
            "expected an FMI 2.0 or 3.0 co-simulation FMU: cannot read the model description",
        ),
        (
            "empty.fmu",
            "expected an FMI 2.0 or 3.0 co-simulation FMU: cannot read the model description",
        ),
        ("me.fmu", "expected an FMI 2.0 or 3.0 co-simulation FMU: "),
    ],
)
def test_bad_fmu_file_is_a_scenario_error_on_its_field(built_fmus, bad_fmus, file, expected):
    path = write(bad_fmus, _with_fmu("PenstockTurbine", file), f"with-{file}.toml")
    with pytest.raises(ScenarioError) as exc:
        run_scenario(path, write=False, fmu_paths=built_fmus)
    assert_one_line_error(exc.value, path, "fmus.PenstockTurbine", expected)
    if file == "me.fmu":
        assert "is not a co-simulation FMU" in exc.value.expected
    if file == "folder.fmu":
        assert exc.value.expected.endswith("folder.fmu is not a file")


def test_parameter_the_fmus_do_not_have(tmp_path):
    path = write(tmp_path, CLOSURE + "\n[parameters]\nT_x = 1.0\n")
    with pytest.raises(ScenarioError) as exc:
        run_scenario(path, write=False, fmu_paths=MOCK_PATHS, factory=mock_factory())
    assert_one_line_error(exc.value, path, "parameters.T_x", "expected a parameter of the FMUs")
    assert "T_w" in exc.value.expected  # the choices are listed


# -- the command line: exit 2, one line, no traceback unless --debug -----------------------
@pytest.fixture
def cli_fmus(built_fmus, monkeypatch):
    paths = built_fmus
    import hydrocosim.fmus.build

    monkeypatch.setattr(hydrocosim.fmus.build, "ensure_fmus", lambda *a, **k: dict(paths))
    return paths


CLI_CASES = {
    "unknown key": FILE_ERRORS["unknown key"][0],
    "zero step": FILE_ERRORS["zero step"][0],
    "step larger than the end time": FILE_ERRORS["step larger than the end time"][0],
    "law opening above 1": FILE_ERRORS["law opening above 1"][0],
    "law times do not increase": FILE_ERRORS["law times do not increase"][0],
    "missing FMU file": _with_fmu("Shafting", "missing.fmu"),
    "not an FMU": _with_fmu("Shafting", "case.toml"),
    "unknown parameter": CLOSURE + "\n[parameters]\nT_x = 1.0\n",
}


@pytest.mark.parametrize("kind", list(CLI_CASES))
def test_cli_bad_input_exits_2_with_one_line_and_no_traceback(tmp_path, capsys, cli_fmus, kind):
    path = write(tmp_path, CLI_CASES[kind])
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hydrocosim: error: {path}: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert not out.exists()  # refused before anything ran
    assert cli.main(["run", str(path), "--debug", "--no-progress", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.rstrip().splitlines()[-1].startswith("hydrocosim: error: ")


# -- property: random and mutated files either load or fail with the one-line error -------
BASES = [tomllib.loads(p.read_text()) for p in discover(ROOT)[:6]] + [
    tomllib.loads(CLOSURE),
    tomllib.loads(LOAD_STEP),
]
FIELDS = sorted(
    {f"{s}.{k}" for b in BASES for s, t in b.items() if isinstance(t, dict) for k in t}
    | {
        "coupling.order",
        "output.interval",
        "output.variables",
        "load.changes",
        "parameters.T_w",
        "parameters.substep",
        "fmus.Shafting",
        "guarantee.resolution",
        "metrics.windows",
    }
)

scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [
            0.0,
            -0.0,
            1e-300,
            1e300,
            0.01,
            0.1,
            1.0,
            1.5,
            30.0,
            -1.0,
            float("inf"),
            float("-inf"),
            float("nan"),
        ]
    ),
    st.text(max_size=12),
    st.sampled_from(
        [
            "jacobi",
            "gauss-seidel",
            "law",
            "pid",
            "per-unit",
            "deviation",
            "fit5",
            "table1",
            "Shafting.speed",
            "a::b",
            "Shafting",
            "none",
            "linear",
        ]
    ),
    st.dates(),
)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=8,
)


@st.composite
def mutated_data(draw) -> dict:
    data = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 4))):
        section, _, key = draw(st.sampled_from(FIELDS)).partition(".")
        action = draw(st.sampled_from(["set", "set", "delete", "unknown", "section"]))
        table = data.get(section)
        if action == "section":
            data[section] = draw(values)
        elif action == "delete":
            if isinstance(table, dict):
                table.pop(key, None)
            else:
                data.pop(section, None)
        else:
            if not isinstance(table, dict):
                table = data[section] = {}
            name = key if action == "set" else draw(st.text(min_size=1, max_size=8))
            table[name] = draw(values)
    return data


@st.composite
def text_mutations(draw) -> str:
    base = draw(st.sampled_from([CLOSURE, LOAD_STEP, *(p.read_text() for p in discover(ROOT)[:3])]))
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(base)))
        j = draw(st.integers(i, min(len(base), i + 12)))
        base = base[:i] + draw(st.text(max_size=8)) + base[j:]
    return base


overrides = st.dictionaries(st.sampled_from(FIELDS), scalars, max_size=2)


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def _loads_or_one_line_error(path: Path, override: dict | None = None) -> None:
    try:
        scenario = load_scenario(path, override)
    except ScenarioError as exc:
        assert_one_line_error(exc, path)
        assert exc.field and exc.expected
    else:
        assert isinstance(scenario, Scenario)


@settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    content=st.one_of(
        st.binary(max_size=200),
        st.text(max_size=200).map(str.encode),
        text_mutations().map(str.encode),
        mutated_data().map(lambda d: toml_dumps(d).encode()),
    ),
    override=st.one_of(st.none(), overrides),
)
def test_random_and_mutated_files_load_or_fail_with_the_one_line_error(fuzz_dir, content, override):
    path = fuzz_dir / "fuzz.toml"
    path.write_bytes(content)
    _loads_or_one_line_error(path, override)


@settings(
    max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=mutated_data())
def test_mutated_scenarios_round_trip_through_the_writer(fuzz_dir, data):
    # the generator itself: what it writes is what tomllib reads back (so the property test
    # above really feeds these values, not TOML syntax errors only)
    text = toml_dumps(data)
    try:
        back = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return  # e.g. a control character in a generated string
    assert set(back) == set(data)
    path = fuzz_dir / "mutated.toml"
    path.write_text(text)
    _loads_or_one_line_error(path)
