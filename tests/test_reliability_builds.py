"""The same sources and inputs give byte-identical FMUs, packages and
result files (GUIDs derived from the content, fixed zip timestamps, no path as typed)."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import pytest
from extras import importorskip
from interop_support import short_scenario
from reliability_support import CLOSURE, write

from hydrocosim.fmus.build import build_fmus, build_load_schedule
from hydrocosim.interop.ssp import export_ssp
from hydrocosim.unit.runner import run_scenario


def _bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(Path(folder).iterdir()) if p.is_file()}


@pytest.mark.parametrize("fmi", [2, 3])
def test_building_twice_gives_byte_identical_fmus(tmp_path, fmi):
    from hydrocosim.fmus.build import content_guid

    if fmi == 3:
        importorskip("pythonfmu3", "interop")
    a = build_fmus(tmp_path / "a", fmi_version=fmi)
    b = build_fmus(tmp_path / "b", fmi_version=fmi)
    assert {"PenstockTurbine", "GovernorServo", "Shafting"} <= set(a)
    guids = set()
    for block in a:
        assert a[block].read_bytes() == b[block].read_bytes(), block
        with zipfile.ZipFile(a[block]) as z:
            md = z.read("modelDescription.xml").decode()
            assert "generationDateAndTime" not in md
            assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}
            assert [i.filename for i in z.infolist()] == sorted(z.namelist())
            members = {n: z.read(n) for n in z.namelist()}
        token = "instantiationToken" if fmi == 3 else "guid"
        guid = md.split(f'{token}="', 1)[1].split('"', 1)[0]
        assert guid == content_guid(md, members)  # derived from the content
        guids.add(guid)
    assert len(guids) == len(a)  # one per FMU
    assert (
        build_load_schedule(tmp_path / "a").read_bytes()
        == build_load_schedule(tmp_path / "b").read_bytes()
    )


def test_the_guid_changes_with_the_content():
    from hydrocosim.fmus.build import content_guid

    md = '<fmiModelDescription fmiVersion="2.0" guid="x" modelName="M"/>'
    one = content_guid(md, {"modelDescription.xml": b"", "resources/a.py": b"x = 1\n"})
    assert one == content_guid(md.replace('guid="x"', 'guid="y"'), {"resources/a.py": b"x = 1\n"})
    assert one != content_guid(md, {"resources/a.py": b"x = 2\n"})
    assert one != content_guid(md.replace('"M"', '"N"'), {"resources/a.py": b"x = 1\n"})


def test_exporting_twice_gives_byte_identical_packages(built_fmus, tmp_path):
    fmus = {**built_fmus, "LoadSchedule": build_load_schedule(tmp_path / "ls")}
    scenario = short_scenario(tmp_path, "load")
    a = export_ssp(scenario, tmp_path / "a.ssp", fmu_paths=fmus)
    b = export_ssp(scenario, tmp_path / "b.ssp", fmu_paths=fmus)
    assert a.read_bytes() == b.read_bytes()
    with zipfile.ZipFile(a) as z:
        assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}


def test_identical_runs_give_identical_files_wherever_started(built_fmus, tmp_path, monkeypatch):
    """The scenario given as an absolute path, then as a relative one from another folder:
    every file of the two result sets is byte-identical (plots and results.json included)."""
    folder = tmp_path / "scen"
    folder.mkdir()
    path = write(folder, CLOSURE.replace("end_time = 0.1", "end_time = 0.3"), "case-1.1.toml")
    first = run_scenario(path.resolve(), out_dir=tmp_path / "a", fmu_paths=built_fmus)
    monkeypatch.chdir(tmp_path)
    second = run_scenario(Path("scen/./case-1.1.toml"), out_dir=Path("b"), fmu_paths=built_fmus)
    assert first.complete and second.complete
    a, b = _bytes(tmp_path / "a"), _bytes(tmp_path / "b")
    assert set(a) == {
        "results.csv",
        "results.json",
        "results.parquet",
        "summary.json",
        "timeseries.png",
        "displacements.png",
        "orbits.png",
        "spectrogram.png",
        "report.html",
    }
    assert a == b
    text = a["results.json"].decode()
    assert '"scenario_file": "case-1.1.toml"' in text and str(tmp_path) not in text
    assert os.sep + "scen" not in a["summary.json"].decode()
