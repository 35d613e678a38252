"""Helpers of the reliability tests (tests/test_reliability_*.py): scenario texts, a small TOML
writer for generated scenario data, and FMU copies with an edited model description."""

from __future__ import annotations

import json
import math
import re
import zipfile
from collections.abc import Callable
from datetime import date, datetime, time
from pathlib import Path
from typing import Any

CLOSURE = """\
[scenario]
case = "1.1"
formulation = "per-unit"
parameter_set = "fit5"
end_time = 0.1

[coupling]
step = 0.01

[governor]
mode = "law"
law = [[0.0, 1.0], [4.0, 0.7], [20.0, 0.0]]
"""
"""A valid closure-law scenario, 10 steps long."""

LOAD_STEP = """\
[scenario]
case = "load-5"
formulation = "deviation"
parameter_set = "table1"
end_time = 0.5

[coupling]
step = 0.01

[load]
changes = [{ time = 0.2, value = -0.05 }]
"""
"""A valid load-step scenario (PID governor), 50 steps long."""


def write(folder: Path, text: str, name: str = "case.toml") -> Path:
    """Write a scenario file and return its path."""
    path = Path(folder) / name
    path.write_text(text)
    return path


def assert_one_line_error(
    err: Exception, path: Path, field: str | None = None, expected: str | None = None
) -> None:
    """``err`` is a one-line ``<file>: <field>: <expected>`` message."""
    text = str(err)
    assert len(text.splitlines()) == 1, text
    assert text.startswith(f"{path}: "), text
    if field is not None:
        assert text.startswith(f"{path}: {field}: "), text
        assert err.field == field, text
    if expected is not None:
        assert expected in err.expected, text


# -- a TOML writer for generated data (tomllib only reads) ------------------------------------
_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE.fullmatch(k) else json.dumps(k, ensure_ascii=False)


def toml_value(v: Any) -> str:
    """One TOML value (inline tables and arrays for nested data)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, datetime | date | time):
        return v.isoformat()
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"no TOML for {v!r}")


def toml_dumps(data: dict[str, Any]) -> str:
    """A TOML document: top-level values, then one ``[table]`` per dict."""
    lines = [f"{_key(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{_key(k)}]")
            lines += [f"{_key(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


# -- FMUs with an edited model description --------------------------------------------------
def edit_fmu(src: Path, dst: Path, edit: Callable[[str], str]) -> Path:
    """Copy the FMU ``src`` to ``dst`` with ``edit`` applied to its modelDescription.xml."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                new = edit(data.decode("utf-8"))
                assert new != data.decode("utf-8"), "the edit changed nothing"
                data = new.encode("utf-8")
            zout.writestr(item, data)
    return dst


def variable_edit(name: str, old: str, new: str) -> Callable[[str], str]:
    """An edit replacing ``old`` by ``new`` inside the ScalarVariable ``name`` only."""

    def edit(xml: str) -> str:
        pattern = re.compile(
            r'<ScalarVariable name="' + re.escape(name) + r'".*?</ScalarVariable>', re.S
        )
        match = pattern.search(xml)
        assert match is not None, name
        block = match.group(0)
        assert old in block, (old, block)
        return xml[: match.start()] + block.replace(old, new, 1) + xml[match.end() :]

    return edit
