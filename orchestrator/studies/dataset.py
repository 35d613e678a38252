"""The results of a study as a Parquet dataset: one file per run, written atomically.

Layout of a study folder::

    study.json            what the study is (kind, base scenario and its digest, inputs,
                          design, metrics, column types): checked on --resume
    runs/<run_id>.parquet one row per run, written (temporary file + rename) as it finishes
    results.parquet       all rows in design order, rewritten at the end of a study
    results.csv           the same, as CSV

The file name is the run id, so a run is never stored twice; a study that was interrupted
resumes from the ids already in ``runs/``. Temporary files start with a dot, which pyarrow's
dataset discovery skips.

A study folder follows the rules of a run's output folder (:mod:`hydrocosim.results`): a lock
``.<name>.lock`` beside it refuses a second study into it (exit 2) from the checks to the
end; a folder that holds anything but a study's files (a run's results, a user's own
``results.csv``) is refused; every row carries the ``study`` it belongs to, so a run file of
another study found in ``runs/`` is named and left out, and a run file that cannot be read
(corrupted, empty) is named and removed: ``--resume`` runs it again.
"""

from __future__ import annotations

import contextlib
import fnmatch
import hashlib
import json
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from ..errors import ScenarioError, one_line
from ..results import OutputError, atomic_write, check_output_folder, lock_folder, write_json

RUN_COLUMNS: tuple[tuple[str, str], ...] = (
    ("run_id", "string"),
    ("index", "int64"),
)
"""Leading columns of every row."""
STATUS_COLUMNS: tuple[tuple[str, str], ...] = (
    ("status", "string"),
    ("error", "string"),
    ("wall_s", "float64"),
    ("worker", "string"),
    ("session", "string"),
    ("finished", "string"),
    ("retry", "bool"),
    ("study", "string"),
)
"""Trailing columns of every row: ``status`` is ``complete``, ``incomplete`` (the run stopped
early; metrics over what was computed), ``failed`` (no metrics: bad input, a crash) or ``lost``
(its workers died too often); ``error`` the one-line reason; ``wall_s`` the run's wall time [s]
on the worker; ``worker`` the Dask worker (or process) that ran it; ``session`` the study
invocation that ran it; ``finished`` when (UTC, ISO 8601); ``retry`` whether the cause lay in
the run's environment (its worker, process or files, not its input), so that ``--resume``
runs it again; ``study`` the identity of the study (:func:`study_id`)."""
MANIFEST = "study.json"
RUNS = "runs"
STUDY_FILES = (
    MANIFEST,
    "results.parquet",
    "results.csv",
    "pareto.parquet",
    "pareto.csv",
    "paper.csv",
    "pareto.png",
    "best-*.toml",
    "calibration.json",
    "residuals.csv",
    "residuals.png",
)
"""What a study writes into its folder besides the folders ``runs/`` and ``plots/``."""
STUDY_FOLDERS = (RUNS, "plots")


def study_id(manifest: Mapping[str, Any]) -> str:
    """The identity of a study: a hash of its kind, base scenario digest and identity (what
    ``--resume`` compares), 16 hex digits."""
    keys = {k: manifest.get(k) for k in ("kind", "base_digest", "identity")}
    text = json.dumps(keys, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _stderr(text: str) -> None:
    print(text, file=sys.stderr)


_TYPES = {"string": pa.string(), "int64": pa.int64(), "float64": pa.float64(), "bool": pa.bool_()}


def schema_of(columns: Sequence[tuple[str, str]]) -> pa.Schema:
    """The pyarrow schema of ``(name, type)`` columns."""
    return pa.schema([(name, _TYPES[kind]) for name, kind in columns])


class RunStore:
    """The runs of one study in a folder (see the module docstring), or only in memory when
    ``folder`` is ``None``."""

    def __init__(
        self,
        folder: Path | None,
        manifest: Mapping[str, Any],
        columns: Sequence[tuple[str, str]],
        echo: Callable[[str], None] | None = None,
    ) -> None:
        self.folder = Path(folder) if folder is not None else None
        """The study folder, or ``None``."""
        self.manifest = dict(manifest)
        """What the study is (written as ``study.json``)."""
        self.columns = list(columns)
        """``(name, type)`` of every column, in order."""
        self.schema = schema_of(self.columns)
        """The rows' pyarrow schema."""
        self.study = study_id(self.manifest)
        """This study's identity (the ``study`` column of its rows)."""
        self.echo = echo or _stderr
        """Where the lines about skipped or removed run files go."""
        self.skipped: set[str] = set()
        """Run files of ``runs/`` left out: another study's, or not of the study's schema."""
        self._memory: dict[str, dict[str, Any]] = {}
        self._lock: Any = None

    @contextlib.contextmanager
    def locked(self, resume: bool) -> Iterator[int]:
        """Take the folder's lock (``.<name>.lock`` beside it; exit 2 if another study or run
        holds it), then :meth:`check`; yields the number of runs already stored and releases
        the lock on exit. The lock is held for the whole study: the runs, the consolidated
        results and the plots."""
        if self.folder is None:
            yield self.check(resume)
            return
        check_output_folder(self.folder, "--out")
        self.folder.parent.mkdir(parents=True, exist_ok=True)
        self._lock = lock_folder(self.folder, "--out")
        try:
            yield self.check(resume)
        finally:
            lock, self._lock = self._lock, None
            lock.release()

    @property
    def runs_dir(self) -> Path | None:
        """Folder of the per-run files."""
        return self.folder / RUNS if self.folder is not None else None

    def open(self, resume: bool) -> int:
        """:meth:`check`, then create the folder and ``study.json``. Returns the number of
        runs already stored."""
        n = self.check(resume)
        if self.folder is None:
            return n
        self.folder.mkdir(parents=True, exist_ok=True)
        assert self.runs_dir is not None
        self.runs_dir.mkdir(exist_ok=True)
        write_json(self.folder / MANIFEST, self.manifest)
        return n

    def check(self, resume: bool) -> int:
        """Check that the folder is new, or with ``resume`` holds the same study (writes
        nothing). Returns the number of runs already stored.

        :class:`ScenarioError` if the folder holds runs and ``resume`` is False, or holds
        another study."""
        if self.folder is None:
            return 0
        manifest_file = self.folder / MANIFEST
        self._check_contents()
        existing = self.done_ids()
        if manifest_file.exists():
            try:
                old = json.loads(manifest_file.read_text())
            except (OSError, ValueError) as exc:
                raise ScenarioError(str(manifest_file), "(file)", f"cannot read: {exc}") from None
            if existing and not resume:
                raise ScenarioError(
                    str(self.folder),
                    "--out",
                    f"expected a new folder: it holds {len(existing)} runs of a study; "
                    "pass --resume to continue it or choose another --out",
                )
            for key in ("kind", "base_digest", "identity"):
                if old.get(key) != self.manifest.get(key):
                    raise ScenarioError(
                        str(manifest_file),
                        key,
                        "expected the same study to resume (another scenario, inputs or "
                        "design); choose another --out",
                    )
        elif existing:
            raise ScenarioError(
                str(self.folder), "--out", f"holds {len(existing)} runs but no {MANIFEST}"
            )
        if resume:
            self._check_run_files()
        return len(self.done_ids())

    def _check_contents(self) -> None:
        """A study folder holds a study's files only (:data:`STUDY_FILES`), or nothing: the
        results of a run, a user's own files or another tool's are never mixed with a
        study's or replaced (:class:`~hydrocosim.results.OutputError`, exit 2)."""
        assert self.folder is not None
        if not self.folder.is_dir():
            return
        names = sorted(os.listdir(self.folder))
        ours = [n for n in names if n.startswith(".") and n.endswith(".tmp")]
        for name in names:
            path = self.folder / name
            folder_ok = name in STUDY_FOLDERS and path.is_dir() and not path.is_symlink()
            file_ok = path.is_file() and any(fnmatch.fnmatchcase(name, p) for p in STUDY_FILES)
            if folder_ok or file_ok:
                ours.append(name)
        foreign = [n for n in names if n not in ours]
        if foreign or (names and MANIFEST not in names and RUNS not in names):
            shown = ", ".join((foreign or names)[:5]) + (", ..." if len(foreign) > 5 else "")
            raise OutputError(
                str(self.folder),
                "--out",
                f"holds files that are not a study's ({shown}); expected a new or empty folder "
                "or a study folder (a study never mixes its files with others or replaces them)",
            )

    def _check_run_files(self) -> None:
        """Read every stored run once: a file that cannot be read as a row of this study's
        schema is named and removed (its run is done again); a row of another study (its
        ``study`` differs, or its ``run_id`` is not its file name) is named and left out."""
        assert self.runs_dir is not None
        for path in sorted(self.runs_dir.glob("*.parquet")):
            if path.name.startswith("."):
                continue
            try:
                # read as rows() reads it: with the study's schema
                table = ds.dataset([str(path)], format="parquet", schema=self.schema).to_table()
                if table.num_rows != 1:
                    raise ValueError(f"{table.num_rows} rows, expected one")
                row = table.to_pylist()[0]
            except (OSError, ValueError, pa.ArrowException) as exc:
                path.unlink(missing_ok=True)
                self.echo(
                    f"{path}: cannot be read ({type(exc).__name__}: {one_line(str(exc))[:200]}); "
                    "removed, its run is done again"
                )
                continue
            study = row.get("study")
            if row.get("run_id") != path.stem or (study is not None and study != self.study):
                self.skipped.add(path.name)
                self.echo(f"{path}: a run of another study; left out of this study's results")

    def done_ids(self) -> set[str]:
        """Run ids already stored."""
        if self.runs_dir is None:
            return set(self._memory)
        if not self.runs_dir.is_dir():
            return set()
        return {
            p.stem
            for p in self.runs_dir.glob("*.parquet")
            if not p.name.startswith(".") and p.name not in self.skipped
        }

    def row_table(self, rows: Sequence[Mapping[str, Any]]) -> pa.Table:
        """Rows as a table of the study's schema (missing columns are null)."""
        names = self.schema.names
        return pa.Table.from_pylist([{k: r.get(k) for k in names} for r in rows], self.schema)

    def write(self, row: Mapping[str, Any]) -> None:
        """Store one run (atomically: a reader never sees half a file)."""
        row = {**row, "study": self.study}
        self._memory[str(row["run_id"])] = dict(row)
        if self.runs_dir is not None:
            self.skipped.discard(f"{row['run_id']}.parquet")
        if self.runs_dir is None:
            return
        table = self.row_table([row])
        atomic_write(self.runs_dir / f"{row['run_id']}.parquet", lambda p: pq.write_table(table, p))

    def rows(self, ids: Sequence[str] | None = None) -> pd.DataFrame:
        """The stored rows (of ``ids`` only, if given), in design order."""
        if self.runs_dir is None or not self.runs_dir.is_dir():
            frame = self.row_table(list(self._memory.values())).to_pandas()
        else:
            files = [
                str(p)
                for p in sorted(self.runs_dir.glob("*.parquet"))
                if not p.name.startswith(".") and p.name not in self.skipped
            ]
            if not files:
                frame = self.row_table([]).to_pandas()
            else:
                frame = ds.dataset(files, format="parquet", schema=self.schema).to_table()
                frame = frame.to_pandas()
            # another study's rows never enter this one's (rows of earlier versions: no study)
            if "study" in frame:
                frame = frame[frame["study"].isna() | (frame["study"] == self.study)]
        if ids is not None:
            frame = frame[frame["run_id"].isin(set(ids))]
        frame = frame.drop_duplicates("run_id", keep="last")
        return frame.sort_values("index", kind="stable").reset_index(drop=True)

    def consolidate(self) -> dict[str, Path]:
        """Write ``results.parquet`` and ``results.csv`` (every row, design order)."""
        if self.folder is None:
            return {}
        frame = self.rows()
        table = pa.Table.from_pandas(frame, schema=self.schema, preserve_index=False)
        return {
            "parquet": atomic_write(
                self.folder / "results.parquet", lambda p: pq.write_table(table, p)
            ),
            "csv": atomic_write(
                self.folder / "results.csv", lambda p: frame.to_csv(p, index=False)
            ),
        }


def read_study(folder: Path | str) -> pd.DataFrame:
    """Every run of a study folder (its ``runs/`` files), in design order."""
    folder = Path(folder)
    manifest = json.loads((folder / MANIFEST).read_text())
    store = RunStore(folder, manifest, [tuple(c) for c in manifest["columns"]])
    return store.rows()
