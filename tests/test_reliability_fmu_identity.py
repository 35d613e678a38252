"""An FMU hydrocosim built and then edited is refused before it is loaded: its instantiation
token is a hash of its content, recomputed and compared (fmus/integrity.py). A model
description with the Shafting's x1/y1 value references swapped ran "complete" with the two
outputs exchanged. A binary that does not load is named by its FMU (or the package's member)
and its place in it, not by a temporary folder already removed."""

from __future__ import annotations

import os
import re
import zipfile
from pathlib import Path

import pytest
from reliability_support import CLOSURE, write
from test_reliability_ssp import rewrite

from hydrocosim import cli
from hydrocosim.fmus.integrity import content_problem
from hydrocosim.interop.ssp import export_ssp


def swap_x1_y1(src: Path, dst: Path) -> Path:
    """A copy of a Shafting FMU with the value references of x1 and y1 exchanged."""

    def edit(name: str, data: bytes) -> bytes:
        if name != "modelDescription.xml":
            return data
        text = data.decode()
        vr = {
            n: re.search(rf'name="{n}" valueReference="(\d+)"', text).group(1)  # type: ignore[union-attr]
            for n in ("x1", "y1")
        }
        for n, other in (("x1", "y1"), ("y1", "x1")):
            text = text.replace(
                f'name="{n}" valueReference="{vr[n]}"', f'name="{n}" valueReference="@{vr[other]}"'
            )
        return text.replace('valueReference="@', 'valueReference="').encode()

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, edit(info.filename, zin.read(info.filename)))
    return dst


@pytest.mark.parametrize("kind", ["pythonfmu", "native", "native3"])
def test_an_fmu_with_swapped_value_references_is_refused(
    kind, built_fmus, native_fmus, native_fmus3, tmp_path, capsys
):
    fmus = {"pythonfmu": built_fmus, "native": native_fmus, "native3": native_fmus3}[kind]
    assert content_problem(fmus["Shafting"]) is None
    swapped = swap_x1_y1(fmus["Shafting"], tmp_path / "Shafting.fmu")
    assert "its model description is not the one it was built with" in content_problem(swapped)
    path = write(tmp_path, CLOSURE + f'\n[fmus]\nShafting = "{swapped}"\n')
    out = tmp_path / "o"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hydrocosim: error: {path}: fmus.Shafting: ") and err.count("\n") == 1
    assert f"FMU {swapped}: its model description is not the one it was built with" in err
    assert not out.exists()


def test_a_package_with_an_edited_fmu_is_refused_naming_its_member(native_fmus, tmp_path, capsys):
    pkg = export_ssp(write(tmp_path, CLOSURE), tmp_path / "p.ssp", fmu_paths=native_fmus)
    member = next(n for n in zipfile.ZipFile(pkg).namelist() if n.endswith("Shafting.fmu"))
    swapped = swap_x1_y1(native_fmus["Shafting"], tmp_path / "swapped.fmu")
    bad = rewrite(
        pkg, tmp_path / "bad.ssp", lambda n, d: swapped.read_bytes() if n == member else d
    )
    assert cli.main(["run", str(bad), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: SystemStructure.ssd: Component Shafting source {member}: its model " in err


def garbage_binary(src: Path, dst: Path) -> Path:
    def edit(name: str, data: bytes) -> bytes:
        return b"\x7fELF not really a library" if name.endswith("Shafting.so") else data

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, edit(info.filename, zin.read(info.filename)))
    return dst


def test_a_binary_that_does_not_load_is_named_by_its_fmu(native_fmus, tmp_path, capsys):
    bad = garbage_binary(native_fmus["Shafting"], tmp_path / "Shafting.fmu")
    path = write(tmp_path, CLOSURE + f'\n[fmus]\nShafting = "{bad}"\n')
    cwd = os.getcwd()
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert os.getcwd() == cwd  # fmpy left a failed load in the FMU's folder, then removed
    err = capsys.readouterr().err
    assert f"cannot load the binary of {bad} for this platform: " in err, err
    assert "binaries/linux64/Shafting.so" in err and "/tmp" not in err.replace(str(tmp_path), "")
    # in a package: the package and its member
    pkg = export_ssp(write(tmp_path, CLOSURE), tmp_path / "p.ssp", fmu_paths=native_fmus)
    member = next(n for n in zipfile.ZipFile(pkg).namelist() if n.endswith("Shafting.fmu"))
    broken = rewrite(pkg, tmp_path / "bad.ssp", lambda n, d: bad.read_bytes() if n == member else d)
    assert cli.main(["run", str(broken), "--out", str(tmp_path / "o2"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"cannot load the binary of {broken}: {member} for this platform: " in err, err
    assert "hydrocosim_ssp_" not in err and "binaries/linux64/Shafting.so" in err
