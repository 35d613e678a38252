"""SSP packages from elsewhere.

Only referenced members are read, sizes checked first; the step count is bounded before
anything is allocated; every malformed package is a one-line exit 2 naming the package, the
member and the field; components unpack into folders of their own; and a package exported
by hydrocosim runs like its scenario, to the last bit, for every coupling scheme."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from interop_support import short_scenario

from hydrocosim import cli
from hydrocosim.errors import ScenarioError
from hydrocosim.interop.run import run_ssp
from hydrocosim.interop.ssp import export_ssp, extract_fmus, read_ssp
from hydrocosim.unit.runner import run_scenario

SCHEMES = [
    ("jacobi", "none"),
    ("jacobi", "linear"),
    ("gauss-seidel", "none"),
    ("gauss-seidel", "linear"),
]


@pytest.fixture(scope="module")
def fmus(built_fmus):
    from hydrocosim.fmus.build import build_load_schedule

    folder = Path(built_fmus["Shafting"]).parent
    return {**built_fmus, "LoadSchedule": build_load_schedule(folder)}


@pytest.fixture(scope="module")
def package(fmus, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pkg")
    return export_ssp(short_scenario(tmp, "load"), tmp / "load.ssp", fmu_paths=fmus)


def rewrite(
    src: Path,
    dst: Path,
    edit: Callable[[str, bytes], bytes | None] = lambda n, d: d,
    extra: dict[str, bytes] | None = None,
    compress: int = zipfile.ZIP_DEFLATED,
) -> Path:
    """A copy of the package ``src`` with ``edit(name, data)`` applied to every member (None
    drops it) and ``extra`` members added."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", compress) as zout:
        for info in zin.infolist():
            data = edit(info.filename, zin.read(info.filename))
            if data is not None:
                zout.writestr(info.filename, data)
        for name, data in (extra or {}).items():
            zout.writestr(name, data)
    return dst


def ssd_edit(old: str, new: str) -> Callable[[str, bytes], bytes | None]:
    def edit(name: str, data: bytes) -> bytes | None:
        if name != "SystemStructure.ssd":
            return data
        text = data.decode()
        assert re.search(old, text), old
        return re.sub(old, new, text, count=1).encode()

    return edit


def ssv_edit(component: str, parameter: str, new: str) -> Callable[[str, bytes], bytes | None]:
    def edit(name: str, data: bytes) -> bytes | None:
        if name != f"resources/{component}.ssv":
            return data
        text = data.decode()
        pattern = rf'(<ssv:Parameter name="{parameter}">\s*)<ssv:\w+ value="[^"]*" />'
        assert re.search(pattern, text), parameter
        return re.sub(pattern, rf"\1{new}", text).encode()

    return edit


# -- the package runs like its scenario, for every scheme --------------------
@pytest.mark.parametrize("kind", ["load", "closure"])
@pytest.mark.parametrize(("scheme", "extrapolation"), SCHEMES)
def test_the_package_runs_like_the_scenario_to_the_last_bit(
    fmus, tmp_path, kind, scheme, extrapolation
):
    path = short_scenario(tmp_path, kind)
    text = path.read_text().replace(
        "step = 0.01", f'step = 0.01\nscheme = "{scheme}"\nextrapolation = "{extrapolation}"'
    )
    path.write_text(text)
    ref = run_scenario(path, fmu_paths=fmus, write=False).result.frame
    ssp = export_ssp(path, tmp_path / "p.ssp", fmu_paths=fmus)
    system = read_ssp(ssp)
    assert system.coupling == {
        "scheme": scheme,
        "order": ["PenstockTurbine", "Shafting", "GovernorServo"],
        "extrapolation": extrapolation,
    }
    out = run_ssp(ssp, write=False)
    assert out.complete, out.error
    got = out.frame
    for column in ref.columns:
        assert np.array_equal(got[column].to_numpy(), ref[column].to_numpy()), column
    if kind == "load":  # the LoadSchedule FMU still runs, and agrees with the schedule
        assert np.array_equal(
            got["LoadSchedule.load_torque"].to_numpy(),
            np.where(ref["time"].to_numpy() >= 1.0, -0.05, 0.0),
        )


# -- bounded reading ---------------------------------------------------------------
def test_only_referenced_members_are_read(package, tmp_path, monkeypatch):
    # an unreferenced parameter set (of 64 MiB) and another member nothing names
    extra = {"resources/unused.ssv": bytes(64 << 20), "junk/huge.bin": bytes(64 << 20)}
    big = rewrite(package, tmp_path / "big.ssp", extra=extra)
    opened: list[str] = []
    original = zipfile.ZipFile.open

    def recording(self, name, *args, **kwargs):
        opened.append(name if isinstance(name, str) else name.filename)
        return original(self, name, *args, **kwargs)

    monkeypatch.setattr(zipfile.ZipFile, "open", recording)
    system = read_ssp(big)
    assert "junk/huge.bin" not in opened and "resources/unused.ssv" not in opened
    assert set(opened) == {"SystemStructure.ssd"} | {
        f"resources/{c}.ssv" for c in system.components
    }


def test_a_decompression_bomb_is_refused_before_it_is_read(package, tmp_path, capsys):
    def bomb(name, data):
        return bytes(20 << 20) if name == "resources/Shafting.ssv" else data

    ssp = rewrite(package, tmp_path / "bomb.ssp", bomb)
    assert cli.main(["run", str(ssp), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"{ssp}: SystemStructure.ssd: Component Shafting ParameterBinding source: " in err
    assert "resources/Shafting.ssv is 20971520 bytes unpacked; expected at most" in err


def _cli_limited(*args: str) -> subprocess.CompletedProcess:
    """The command line in a process of its own, its memory capped at 8 GiB and its time at
    two minutes: a regression must fail this test, not exhaust the machine."""

    def cap() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (8 << 30, 8 << 30))

    return subprocess.run(
        [sys.executable, "-m", "hydrocosim.cli", *args, "--no-progress"],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=cap if sys.platform != "win32" else None,
    )


def test_too_many_steps_are_refused_before_any_allocation(package, tmp_path):
    ssp = rewrite(package, tmp_path / "long.ssp", ssd_edit(r'stopTime="[^"]*"', 'stopTime="1e6"'))
    proc = _cli_limited("run", str(ssp), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr
    assert f"{ssp}: SystemStructure.ssd: DefaultExperiment stopTime: expected at most " in err
    assert "10000000 steps of 0.01 s, got 1e+08" in err
    proc = _cli_limited("run", str(package), "--end", "1e7", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "expected at most 10000000 steps" in proc.stderr


# -- malformed packages --------------------------------------------------------------
CASES = {
    "fmu missing": (
        lambda n, d: None if n == "resources/Shafting.fmu" else d,
        "SystemStructure.ssd: Component Shafting source: expected an FMU in the package, "
        "got 'resources/Shafting.fmu'",
    ),
    "ssv missing": (
        lambda n, d: None if n == "resources/GovernorServo.ssv" else d,
        "SystemStructure.ssd: Component GovernorServo ParameterBinding source: expected "
        "resources/GovernorServo.ssv in the package",
    ),
    "stopTime abc": (
        ssd_edit(r'stopTime="[^"]*"', 'stopTime="abc"'),
        "SystemStructure.ssd: DefaultExperiment stopTime: expected a number, got 'abc'",
    ),
    "step nan": (
        ssd_edit(r'baseStepSize="[^"]*"', 'baseStepSize="nan"'),
        "SystemStructure.ssd: DefaultExperiment FixedStepAlgorithm baseStepSize: nan is not a "
        "number this field takes",
    ),
    "step negative": (
        ssd_edit(r'baseStepSize="[^"]*"', 'baseStepSize="-0.01"'),
        "SystemStructure.ssd: DefaultExperiment FixedStepAlgorithm baseStepSize: expected > 0",
    ),
    "real abc": (
        ssv_edit("Shafting", "m1", '<ssv:Real value="abc" />'),
        "resources/Shafting.ssv: parameter m1: expected a finite Real, got 'abc'",
    ),
    "T_w nan": (
        ssv_edit("PenstockTurbine", "T_w", '<ssv:Real value="nan" />'),
        "resources/PenstockTurbine.ssv: parameter T_w: nan is not a number this field takes",
    ),
    "m1 out of range": (
        ssv_edit("Shafting", "m1", '<ssv:Real value="-1000.0" />'),
        "resources/Shafting.ssv: parameter m1: expected a number in (0, 1e+08] kg, got -1000",
    ),
    "unknown parameter": (
        lambda n, d: (
            d.replace(b'name="k1"', b'name="k_unknown"') if n == "resources/Shafting.ssv" else d
        ),
        "resources/Shafting.ssv: parameter k_unknown: expected a parameter of the FMU Shafting",
    ),
    "boolean abc": (
        ssv_edit("Shafting", "m1", '<ssv:Boolean value="perhaps" />'),
        "resources/Shafting.ssv: parameter m1: expected true or false, got 'perhaps'",
    ),
    "boolean for a real": (
        ssv_edit("Shafting", "m1", '<ssv:Boolean value="true" />'),
        "resources/Shafting.ssv: parameter m1: expected a Real value, got bool",
    ),
    "bad mode": (
        ssv_edit("GovernorServo", "mode", '<ssv:Integer value="3" />'),
        "resources/GovernorServo.ssv: parameter mode: expected one of 1 (pid), 2 (law), got 3",
    ),
    "a String for a choice": (
        ssv_edit("GovernorServo", "mode", '<ssv:String value="law" />'),
        "resources/GovernorServo.ssv: parameter mode: expected an Integer value, got str",
    ),
    "unknown component in a connection": (
        ssd_edit(r'startElement="PenstockTurbine"', 'startElement="Nobody"'),
        "SystemStructure.ssd: Connection Nobody.torque -> Shafting.torque: expected a component",
    ),
    "broken xml": (
        lambda n, d: d[:200] if n == "SystemStructure.ssd" else d,
        "SystemStructure.ssd: expected well-formed XML",
    ),
    "not a zip": (None, "(file): expected an SSP package (a zip archive)"),
    "annotation field": (
        ssd_edit(r"&quot;formulation&quot;: &quot;deviation&quot;", "&quot;formulation&quot;: 3"),
        "SystemStructure.ssd: Annotation org.hydrocosim: scenario.formulation: ",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_malformed_package_is_one_line_exit_2_naming_file_and_field(
    package, tmp_path, capsys, case
):
    edit, expected = CASES[case]
    ssp = tmp_path / "bad.ssp"
    if edit is None:
        ssp.write_bytes(b"not a zip at all")
    else:
        rewrite(package, ssp, edit)
    code = cli.main(["run", str(ssp), "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "internal error" not in err, err
    assert err.startswith(f"hydrocosim: error: {ssp}: "), err
    assert expected in err, err
    assert not (tmp_path / "out").exists()


def test_a_fifo_is_not_read_as_a_package(tmp_path):
    """In a process of its own: reading a FIFO used to block forever."""
    import os

    fifo = tmp_path / "pipe.ssp"
    os.mkfifo(fifo)
    proc = subprocess.run(
        [sys.executable, "-m", "hydrocosim.cli", "run", str(fifo), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr == (
        f"hydrocosim: error: {fifo}: (file): expected an SSP package (a regular file)\n"
    )
    with pytest.raises(ScenarioError, match="expected an SSP package \\(a regular file\\)"):
        read_ssp(tmp_path)  # nor a folder


# -- components unpack into folders of their own --------------------------------
def test_two_components_with_fmus_of_one_file_name_keep_both(package, fmus, tmp_path):
    def same_name(name, data):
        if name == "SystemStructure.ssd":
            text = data.decode()
            for block in ("GovernorServo", "Shafting"):
                text = text.replace(f'source="resources/{block}.fmu"', f'source="{block}/x.fmu"')
            return text.encode()
        return data

    renamed = {"resources/GovernorServo.fmu": "GovernorServo/x.fmu"}
    renamed["resources/Shafting.fmu"] = "Shafting/x.fmu"
    with zipfile.ZipFile(package) as zin, zipfile.ZipFile(tmp_path / "same.ssp", "w") as zout:
        for info in zin.infolist():
            zout.writestr(
                renamed.get(info.filename, info.filename),
                same_name(info.filename, zin.read(info.filename)),
            )
    ssp = tmp_path / "same.ssp"
    files = extract_fmus(ssp, tmp_path / "x")
    assert files["GovernorServo"] != files["Shafting"]
    assert files["GovernorServo"].name == files["Shafting"].name == "x.fmu"
    assert files["Shafting"].read_bytes() == Path(fmus["Shafting"]).read_bytes()
    assert files["GovernorServo"].read_bytes() == Path(fmus["GovernorServo"]).read_bytes()
    a, b = run_ssp(ssp, write=False), run_ssp(package, write=False)
    assert a.complete and np.array_equal(a.frame.to_numpy(), b.frame.to_numpy())
