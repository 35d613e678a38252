"""The native FMUs as files (fmus/native): they validate, declare exactly the pythonfmu FMUs'
interface (FMI 2.0 and 3.0), carry linux64/win64 binaries and compilable sources, are
byte-identical when rebuilt, and refuse catalogue parameters outside their ``min``/``max``."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from native_support import Protocol, fmi_headers, run_host

from hydrocosim.fmus import interface
from hydrocosim.fmus.native import NATIVE_MODELS, NativeBuildError, build_native_fmus
from hydrocosim.fmus.native import build as native_build
from hydrocosim.fmus.physics.parameters import catalogue
from hydrocosim.fmus.variables import scalars

MODELS = list(NATIVE_MODELS)


@pytest.fixture(scope="module")
def fmus(native_fmus, native_fmus3):
    return {2: native_fmus, 3: native_fmus3}


@pytest.fixture(scope="module")
def pythonfmu(built_fmus, built_fmus3, tmp_path_factory):
    """The pythonfmu FMU of every native model (the LoadSchedule is FMI 2.0 only)."""
    from hydrocosim.fmus.build import build_load_schedule

    schedule = build_load_schedule(tmp_path_factory.mktemp("load-schedule"))
    return {2: {**built_fmus, "LoadSchedule": schedule}, 3: built_fmus3}


PAIRS = [(fmi, m) for fmi in (2, 3) for m in MODELS if not (fmi == 3 and m == "LoadSchedule")]
"""(FMI version, model) of every native FMU with a pythonfmu FMU of the same version."""


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", MODELS)
def test_native_fmu_validates(fmus, fmi, model):
    assert validate_fmu(str(fmus[fmi][model])) == []


def _variables(path: Path) -> list[tuple]:
    md = read_model_description(str(path))
    return [
        (
            v.name,
            v.valueReference,
            v.type,
            v.causality,
            v.variability,
            v.initial,
            v.unit,
            v.start,
            v.description,
            v.declaredType
            and (
                v.declaredType.name,
                [(i.name, i.value, i.description) for i in v.declaredType.items],
            ),
            v.min,
            v.max,
            v.shape,
        )
        for v in md.modelVariables
    ]


def _units(path: Path) -> dict:
    md = read_model_description(str(path))
    return {
        u.name: (
            u.baseUnit.kg,
            u.baseUnit.m,
            u.baseUnit.s,
            u.baseUnit.A,
            u.baseUnit.rad,
            u.baseUnit.factor,
        )
        for u in md.unitDefinitions
    }


@pytest.mark.parametrize(("fmi", "model"), PAIRS)
def test_native_interface_is_the_pythonfmu_interface(fmus, pythonfmu, fmi, model):
    """Variable by variable: name, value reference, type, causality, variability, initial,
    unit, start value (FMI 2.0 outputs included) and description; units and texts."""
    native, python = fmus[fmi][model], pythonfmu[fmi][model]
    native_vars, python_vars = _variables(native), _variables(python)
    assert [v[0] for v in native_vars] == [v[0] for v in python_vars]
    for a, b in zip(native_vars, python_vars, strict=True):
        if fmi == 2 and a[3] == "output":  # the start of an output is the value at instantiation
            assert float(a[7]) == pytest.approx(float(b[7]), rel=1e-12, abs=1e-18), a[0]
            a, b = a[:7] + a[8:], b[:7] + b[8:]
        assert a == b
    assert _units(native) == _units(python)
    md_n, md_p = read_model_description(str(native)), read_model_description(str(python))
    for attr in ("modelName", "description", "author", "version", "variableNamingConvention"):
        assert getattr(md_n, attr) == getattr(md_p, attr), attr
    assert md_n.coSimulation.modelIdentifier == md_p.coSimulation.modelIdentifier == model
    # what only the native FMU can do
    assert not md_n.coSimulation.needsExecutionTool and md_p.coSimulation.needsExecutionTool
    assert md_n.coSimulation.canGetAndSetFMUstate and md_n.coSimulation.canSerializeFMUstate


def test_native_fmi3_load_schedule_has_the_fmi2_interface(fmus, pythonfmu):
    """No pythonfmu3 LoadSchedule exists: the FMI 3.0 native one declares the FMI 2.0
    pythonfmu one's variables (name, value reference, causality, unit, description; the
    arrays whole, at their first element's value reference), and the independent ``time``
    after them; no String."""
    three = read_model_description(str(fmus[3]["LoadSchedule"])).modelVariables
    two = read_model_description(str(pythonfmu[2]["LoadSchedule"])).modelVariables
    key = [
        (v.name, v.valueReference, v.causality, v.unit, v.description)
        for v in two
        if "[" not in v.name or v.name.endswith("[1]")
    ]
    key = [(n.removesuffix("[1]"), *rest) for n, *rest in key]
    n = interface.LOAD_CHANGES
    assert [(v.name, v.valueReference, v.causality, v.unit, v.description) for v in three] == [
        *key,
        ("time", 3 + 3 * n, "independent", "s", "Simulation time"),
    ]
    assert [v.type for v in three] == ["Float64", "Int32", *["Float64"] * 5]
    assert [v.shape for v in three] == [(), (), (n,), (n,), (n,), (), ()]


@pytest.mark.parametrize("model", MODELS)
def test_native_interface_is_generated_from_the_one_definition(fmus, model):
    md = read_model_description(str(fmus[2][model]))
    variables = interface.block_variables(model)
    assert [v.name for v in md.modelVariables] == [name for name, *_ in scalars(variables)]
    cat = catalogue()
    for v in md.modelVariables:
        if v.name in cat:
            assert float(v.start) == cat[v.name].value and v.unit == cat[v.name].unit
    feed = interface.FEEDTHROUGH[model]
    index = {name: vr + 1 for name, vr, *_ in scalars(variables)}
    for unknown in md.outputs:  # ModelStructure states the direct feedthrough
        expected = sorted(index[d] - 1 for d in feed[unknown.variable.name])
        got = sorted(md.modelVariables.index(d) for d in unknown.dependencies)
        assert got == expected, unknown.variable.name


@pytest.mark.parametrize("fmi", [2, 3])
def test_native_fmu_carries_both_platforms_and_its_sources(fmus, fmi):
    linux, windows = ("linux64", "win64") if fmi == 2 else ("x86_64-linux", "x86_64-windows")
    for model, path in fmus[fmi].items():
        names = set(zipfile.ZipFile(path).namelist())
        assert f"binaries/{linux}/{model}.so" in names
        if native_build.windows_compiler() is not None:
            assert f"binaries/{windows}/{model}.dll" in names
        zf = zipfile.ZipFile(path)
        if fmi == 2:  # FMI 2.0 lists them in the model description
            files = _xml(zf.read("modelDescription.xml")).iter("File")
        else:  # FMI 3.0 in sources/buildDescription.xml
            files = _xml(zf.read("sources/buildDescription.xml")).iter("SourceFile")
        sources = [s.attrib["name"] for s in files]
        assert sources and all(f"sources/{s}" in names for s in sources)
        assert f"sources/{NATIVE_MODELS[model].source}" in names
        assert f"sources/fmi{fmi}Functions.h" in names and "sources/config.h" in names


def _xml(data: bytes):
    from lxml import etree

    return etree.fromstring(data)


def test_build_description_follows_the_fmi3_schema(fmus):
    from lxml import etree

    schema_dir = fmi_headers().parent / "schema" / "fmi3"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "fmi3BuildDescription.xsd")))
    for path in fmus[3].values():
        doc = etree.fromstring(zipfile.ZipFile(path).read("sources/buildDescription.xml"))
        assert schema.validate(doc), schema.error_log


@pytest.mark.slow  # six models compiled twice, and the host: 16-18 s on a loaded machine
@pytest.mark.parametrize("fmi", [2, 3])
def test_sources_compile_without_warnings_into_a_working_binary(fmus, fmi, tmp_path, native_host):
    """A source FMU: ``sources/`` alone (no define, no other header) compiles with -Wall
    -Wextra -Werror, for Linux and (with mingw-w64) Windows, and the binary steps; every
    other model's sources compile so too."""
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off"]
    cc = native_build.host_compiler()
    for model in MODELS:
        other = tmp_path / model
        with zipfile.ZipFile(fmus[fmi][model]) as zf:
            zf.extractall(other)
        names = sorted(p.name for p in (other / "sources").glob("*.c"))
        done = subprocess.run(
            [cc, *flags, "-c", *names], cwd=other / "sources", capture_output=True
        )
        assert done.returncode == 0 and done.stderr == b"", (model, done.stderr.decode())
    path = fmus[fmi]["GovernorServo"]
    out = tmp_path / "unzipped"
    with zipfile.ZipFile(path) as zf:
        zf.extractall(out)
    src = out / "sources"
    c_files = sorted(p.name for p in src.glob("*.c"))
    platform = "linux64" if fmi == 2 else "x86_64-linux"
    library = out / "binaries" / platform / "GovernorServo.so"
    library.unlink()
    subprocess.run(
        [cc, "-shared", "-fPIC", *flags, "-o", str(library), *c_files, "-lm"], cwd=src, check=True
    )
    mingw = native_build.windows_compiler()
    if mingw is not None:
        subprocess.run([mingw, "-shared", *flags, "-o", "x.dll", *c_files], cwd=src, check=True)
    rebuilt = tmp_path / "GovernorServo.fmu"
    with zipfile.ZipFile(rebuilt, "w") as zf:
        for p in sorted(out.rglob("*")):
            if p.is_file():
                zf.write(p, str(p.relative_to(out)))
    p = Protocol(0.1, 0.01, inputs=[("speed", 0.0, 0.01)], outputs=["opening"])
    run = run_host(native_host, rebuilt, p, tmp_path)
    assert run.returncode == 0 and run.fails == []
    assert run.rows[-1, 1] < -1e-3  # the governor closes on overspeed


def test_rebuild_is_byte_identical_and_tokens_are_distinct(tmp_path, native_fmus):
    a = build_native_fmus(tmp_path / "a", 2, models=["GovernorServo"])["GovernorServo"]
    b = build_native_fmus(tmp_path / "b", 2, models=["GovernorServo"])["GovernorServo"]
    assert a.read_bytes() == b.read_bytes()  # binaries for both platforms included
    assert a.read_bytes() == native_fmus["GovernorServo"].read_bytes()  # and the session's
    c = build_native_fmus(tmp_path / "c", 3, models=["GovernorServo"], windows=False)
    tokens = {
        read_model_description(str(a)).guid,
        read_model_description(str(native_fmus["PenstockTurbine"])).guid,
        read_model_description(str(c["GovernorServo"])).instantiationToken,
    }
    assert len(tokens) == 3


def test_unknown_model_and_version_are_one_line_errors(tmp_path):
    with pytest.raises(NativeBuildError, match="no native FMU Turbine; expected one of"):
        build_native_fmus(tmp_path, models=["Turbine"])
    with pytest.raises(NativeBuildError, match="fmi_version must be 2 or 3"):
        build_native_fmus(tmp_path, fmi_version=4)


def test_missing_compilers_are_named(monkeypatch, tmp_path):
    monkeypatch.setattr(native_build.shutil, "which", lambda name: None)
    with pytest.raises(NativeBuildError) as info:
        build_native_fmus(tmp_path, models=["GovernorServo"])
    assert str(info.value).startswith("no C compiler for the linux64 binary: set CC or install gcc")
    assert "\n" not in str(info.value)
    monkeypatch.setattr(native_build, "host_compiler", lambda: "gcc")
    with pytest.raises(NativeBuildError, match="no x86_64-w64-mingw32-gcc for the win64 binary"):
        build_native_fmus(tmp_path, models=["GovernorServo"], windows=True)


def test_missing_mingw_skips_win64_with_a_warning(monkeypatch, tmp_path, caplog):
    monkeypatch.setattr(native_build, "windows_compiler", lambda: None)
    path = build_native_fmus(tmp_path, models=["GovernorServo"])["GovernorServo"]
    names = zipfile.ZipFile(path).namelist()
    assert "binaries/linux64/GovernorServo.so" in names
    assert not any(n.startswith("binaries/win64") for n in names)
    assert "no x86_64-w64-mingw32-gcc: the native FMUs get no win64 binary" in caplog.text


def test_catalogue_ranges_are_declared_and_enforced(monkeypatch, tmp_path, native_host):
    """With ``min``/``max`` in the catalogue, the model description declares them and the FMU
    refuses a value outside them with Error and a logged message."""
    original = interface.catalogue_variables

    def with_range(block):
        out = original(block)
        if block == "PenstockTurbine":
            out = [
                v.__class__(**{**vars(v), "min": 0.1, "max": 10.0, "min_exclusive": False})
                for v in out
            ]
        return out

    monkeypatch.setattr(interface, "catalogue_variables", with_range)
    path = build_native_fmus(tmp_path, 2, models=["PenstockTurbine"], windows=False)[
        "PenstockTurbine"
    ]
    md = read_model_description(str(path))
    t_w = next(v for v in md.modelVariables if v.name == "T_w")
    assert (float(t_w.min), float(t_w.max)) == (0.1, 10.0)
    ok = run_host(native_host, path, Protocol(0.02, 0.01, reals={"T_w": 2.0}), tmp_path)
    assert ok.returncode == 0
    bad = run_host(native_host, path, Protocol(0.02, 0.01, reals={"T_w": 12.0}), tmp_path)
    assert bad.returncode == 3 and bad.fails == ["fmi2SetReal 3"]
    assert bad.logs == [
        "3 logStatusError: PenstockTurbine: T_w = 12.0 is outside its range [0.1, 10.0] "
        "(parameters.toml)"
    ]


def _probe_values(v: interface.Variable) -> list:
    """Each bound of ``v``, the neighbouring values on either side (doubles, or integers for
    an Integer or Enumeration), and non-finite values for a Real."""
    import math

    lo, hi = v.bounds
    if v.type != "Real":
        return [x + d for x in (lo, hi) if x is not None for d in (-1, 0, 1)]
    out = [math.nan, math.inf, -math.inf]
    for bound in (lo, hi):
        if bound is not None:
            out += [bound, math.nextafter(bound, -math.inf), math.nextafter(bound, math.inf)]
    if v.integer and v.min is not None:  # a count: whole numbers only
        out += [v.min + 0.5, v.min + 1.0, math.nextafter(v.min + 1.0, math.inf)]
    return out


@pytest.mark.parametrize("model", MODELS)
def test_native_ranges_are_the_python_ranges_at_every_bound(native_fmus, model):
    """At every bound of every ranged Real, Integer and Enumeration parameter (exclusive
    bounds, ``substep``, the counts and every element of the closure law's and the load
    schedule's arrays too), the native FMU accepts exactly the values the Python shells accept
    (:func:`~hydrocosim.fmus.interface.parameter_problem`)."""
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    path = native_fmus[model]
    md = read_model_description(str(path))
    unzipped = extract(str(path))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="ranges",
    )
    fmu.instantiate(loggingOn=False)
    checked = 0
    try:
        for name, vr, v, k in scalars(interface.block_variables(model)):
            if v.type not in ("Real", "Integer", "Enumeration") or v.causality != "parameter":
                continue
            setter = fmu.setReal if v.type == "Real" else fmu.setInteger
            for value in _probe_values(v):
                python_accepts = interface.parameter_problem(name, value) is None
                try:
                    setter([vr], [value])
                    native_accepts = True
                except FMICallException:
                    native_accepts = False
                assert native_accepts == python_accepts, (name, value)
                checked += 1
            setter([vr], [v.start[k] if v.size else v.start])
    finally:
        fmu.freeInstance()
    assert checked >= 6  # substep (or more) at both bounds
