"""Results files: CSV and Parquet with metadata, written atomically (temp file + os.replace).

* ``results.parquet``: the DataFrame; the metadata (scenario, package versions, units, run
  status) is JSON under the schema-metadata key ``hydrocosim``.
* ``results.csv``: the same columns; the metadata is the first line, a comment
  ``# hydrocosim: {json}``. Read it back with :func:`read_csv` (pandas ``comment="#"``).
  Floats are written in shortest round-trip form and read back bit-exactly.
* ``summary.json``: the metrics (:mod:`orchestrator.summary`).
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
from collections.abc import Callable
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

METADATA_KEY = "hydrocosim"
"""Parquet schema-metadata key and CSV comment tag of the metadata."""
CSV_PREFIX = f"# {METADATA_KEY}: "


def package_versions() -> dict[str, str]:
    """Versions of hydrocosim, Python and the packages a result depends on."""
    out = {"python": platform.python_version()}
    for name in ("hydrocosim", "fmpy", "pythonfmu", "numpy", "pandas", "pyarrow", "pydantic"):
        try:
            out[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            out[name] = _source_version() if name == "hydrocosim" else "not installed"
    return out


def _source_version() -> str:
    import tomllib

    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    try:
        return str(tomllib.loads(pyproject.read_text())["project"]["version"]) + "+source"
    except (OSError, KeyError, ValueError):
        return "unknown"


def atomic_write(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file next to ``path``, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json(path: Path, data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    return atomic_write(path, lambda p: p.write_text(text))


def write_parquet(path: Path, frame: pd.DataFrame, meta: dict[str, Any]) -> Path:
    """Write ``frame`` to Parquet with ``meta`` as JSON schema metadata, atomically."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    schema_meta = dict(table.schema.metadata or {})
    schema_meta[METADATA_KEY.encode()] = json.dumps(meta, sort_keys=True).encode()
    table = table.replace_schema_metadata(schema_meta)
    return atomic_write(path, lambda p: pq.write_table(table, p))


def write_csv(path: Path, frame: pd.DataFrame, meta: dict[str, Any]) -> Path:
    """Write ``frame`` to CSV with a ``# hydrocosim: {json}`` first line, atomically."""
    header = CSV_PREFIX + json.dumps(meta, sort_keys=True) + "\n"

    def write(p: Path) -> None:
        with p.open("w", newline="") as fh:
            fh.write(header)
            frame.to_csv(fh, index=False)

    return atomic_write(path, write)


def read_parquet(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Results and metadata from a Parquet file written by :func:`write_parquet`."""
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(METADATA_KEY.encode())
    return table.to_pandas(), (json.loads(raw) if raw else {})


def read_csv(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Results and metadata from a CSV file written by :func:`write_csv` (bit-exact floats)."""
    with Path(path).open() as fh:
        first = fh.readline()
    meta = json.loads(first[len(CSV_PREFIX) :]) if first.startswith(CSV_PREFIX) else {}
    # pandas >= 3 parses floats round-trip by default (and deprecates the option)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    frame = pd.read_csv(path, comment="#", **exact)
    return frame, meta


def write_results(out_dir: Path, frame: pd.DataFrame, meta: dict[str, Any]) -> dict[str, Path]:
    """Write ``results.csv`` and ``results.parquet`` into ``out_dir``."""
    out_dir = Path(out_dir)
    return {
        "csv": write_csv(out_dir / "results.csv", frame, meta),
        "parquet": write_parquet(out_dir / "results.parquet", frame, meta),
    }
