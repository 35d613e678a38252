"""Results files, and output folders written as a whole or not at all.

Files of one run:

* ``results.csv``: a plain CSV, the header line first (``time``, ``<Block>.<variable>``);
  floats in shortest round-trip form, read back bit-exactly by :func:`read_csv`.
* ``results.json``: the metadata beside it (scenario, package versions, units, FMUs, run
  status); :func:`read_csv` reads it with the CSV.
* ``results.parquet``: the same columns; the same metadata as JSON under the schema-metadata
  key ``hydrocosim``.
* ``summary.json``: the metrics (:mod:`hydrocosim.unit.summary`).

Every file is written to a temporary name and renamed, and created with the permissions the
umask gives (not the 0600 of a temporary file).

An output folder (``--out``, ``run(out=...)``) is written as a whole by :class:`ResultFolder`:
the new set is built in a hidden sibling folder ``.<name>.partial-*`` and swapped in with one
rename (``renameat2(RENAME_EXCHANGE)`` where the system has it, else two renames that the next
writer completes if a kill falls between them); a reader never sees files of two runs side by
side. The previous set stays in place until the new one is complete on disk. When the new set
is complete the previous one is deleted; when it is incomplete (a failed or interrupted run)
the previous set is moved aside to ``<out>.previous`` (replacing an older one unless the
set being replaced is itself incomplete), so that a failure never destroys a complete result.
A lock file ``.<name>.lock`` beside the folder refuses a second writer (exit 2); a folder
that holds another scenario's results is refused unless ``force``, and one that holds files
hydrocosim did not write is always refused (they would be replaced with it).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import json
import os
import platform
import secrets
import shutil
import stat
import tempfile
import threading
from collections.abc import Callable, Iterable, Mapping
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .errors import EXIT_BAD_INPUT, ScenarioError

METADATA_KEY = "hydrocosim"
"""Parquet schema-metadata key of the metadata."""
CSV_PREFIX = f"# {METADATA_KEY}: "
"""First line of the CSV files of earlier versions (metadata as a comment); still read."""

RUN_FILES = ("results.csv", "results.json", "results.parquet", "summary.json", "report.html")
"""The files of a run's output folder (plus its ``*.png`` plots)."""
PREVIOUS_SUFFIX = ".previous"
"""``<out>.previous``: the set an incomplete run replaced."""


class OutputError(ScenarioError):
    """An output path that cannot be written (exit 2, before anything runs): ``file`` is the
    path, ``field`` the option or keyword that named it (``--out``, ``--json``, ``out``)."""

    exit_code = EXIT_BAD_INPUT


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
    """The version of sources that are not installed as a distribution (fmus/version.py)."""
    from .fmus.version import __version__

    return f"{__version__}+source"


# -- permissions -----------------------------------------------------------------------------
_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process's umask (read from ``/proc`` where it can be, without changing it)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _honour_umask(path: Path, directory: bool = False) -> None:
    """Give ``path`` the mode ``open``/``mkdir`` would have (0666 or 0777 less the umask):
    ``mkstemp``/``mkdtemp`` create 0600/0700."""
    os.chmod(path, (0o777 if directory else 0o666) & ~current_umask())


def make_temp_dir(parent: Path, prefix: str) -> Path:
    """A new folder in ``parent`` with the umask's permissions."""
    path = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    _honour_umask(path, directory=True)
    return path


# -- single files ----------------------------------------------------------------------------
def atomic_write(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file next to ``path``, then rename it to ``path``
    (mode as the umask gives; the temporary is removed if ``write`` raises, Ctrl-C too)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        _honour_umask(Path(tmp))
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json(path: Path, data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    text = json.dumps(data, indent=2, allow_nan=False) + "\n"

    def write(p: Path) -> None:
        p.write_text(text)

    return atomic_write(path, write)


def metadata_path(csv_path: Path) -> Path:
    """The metadata file beside a results CSV: ``results.csv`` -> ``results.json``."""
    return Path(csv_path).with_suffix(".json")


def write_parquet(path: Path, frame: pd.DataFrame, meta: dict[str, Any]) -> Path:
    """Write ``frame`` to Parquet with ``meta`` as JSON schema metadata, atomically."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    schema_meta = dict(table.schema.metadata or {})
    schema_meta[METADATA_KEY.encode()] = json.dumps(meta, sort_keys=True).encode()
    table = table.replace_schema_metadata(schema_meta)
    return atomic_write(path, lambda p: pq.write_table(table, p))


def write_csv(path: Path, frame: pd.DataFrame, meta: dict[str, Any]) -> Path:
    """Write ``frame`` as a plain CSV (header line first) and ``meta`` as JSON beside it
    (:func:`metadata_path`), each atomically; returns the CSV's path."""
    path = Path(path)
    write_json(metadata_path(path), meta)

    def write(p: Path) -> None:
        with p.open("w", newline="") as fh:
            frame.to_csv(fh, index=False)

    return atomic_write(path, write)


def read_parquet(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Results and metadata from a Parquet file written by :func:`write_parquet`."""
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(METADATA_KEY.encode())
    return table.to_pandas(), (json.loads(raw) if raw else {})


def read_csv(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Results and metadata from a CSV written by :func:`write_csv` (bit-exact floats): the
    metadata from the JSON beside it, or from the comment line of an earlier version's CSV."""
    path = Path(path)
    with path.open() as fh:
        first = fh.readline()
    meta: dict[str, Any] = {}
    if first.startswith(CSV_PREFIX):
        meta = json.loads(first[len(CSV_PREFIX) :])
    elif metadata_path(path).is_file():
        meta = json.loads(metadata_path(path).read_text())
    # pandas >= 3 parses floats round-trip by default (and deprecates the option)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    comment = {"comment": "#"} if first.startswith("#") else {}
    frame = pd.read_csv(path, **comment, **exact)
    return frame, meta


def write_results(out_dir: Path, frame: pd.DataFrame, meta: dict[str, Any]) -> dict[str, Path]:
    """Write ``results.csv``, ``results.json`` and ``results.parquet`` into ``out_dir``."""
    out_dir = Path(out_dir)
    csv = write_csv(out_dir / "results.csv", frame, meta)
    return {
        "csv": csv,
        "json": metadata_path(csv),
        "parquet": write_parquet(out_dir / "results.parquet", frame, meta),
    }


# -- checking output paths before a run ------------------------------------------------------
def _nearest_existing(path: Path) -> Path:
    p = path
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def _probe_writable(folder: Path) -> str | None:
    """None if a file can be created in ``folder``, else the reason (tried, not guessed:
    permissions, read-only file systems and ACLs all show)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".hydrocosim-probe-")
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return None


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def _inside(path: Path, folder: Path) -> bool:
    p, f = Path(os.path.realpath(path)), Path(os.path.realpath(folder))
    return p == f or f in p.parents


def _check_creatable(path: Path, option: str) -> None:
    """``path`` does not exist: its nearest existing ancestor must be a writable folder."""
    anc = _nearest_existing(path)
    if not anc.is_dir():
        kind = "a file" if anc.is_file() else "not a folder"
        raise OutputError(str(path), option, f"expected a path in a folder, but {anc} is {kind}")
    reason = _probe_writable(anc)
    if reason is not None:
        raise OutputError(str(path), option, f"cannot create it: {anc} is not writable ({reason})")


def check_output_file(
    path: Path | str,
    option: str = "--json",
    *,
    inputs: Iterable[Path] = (),
    folders: Iterable[Path] = (),
) -> Path:
    """Check, before anything runs, that ``path`` can be written as a file: an existing
    regular file or a new name in a writable folder; not one of the ``inputs`` (the scenario);
    not inside one of the output ``folders`` (each is replaced as a whole).
    :class:`OutputError` (exit 2) otherwise."""
    path = Path(path)
    for given in inputs:
        if os.path.lexists(path) and _same(path, Path(given)):
            raise OutputError(
                str(path), option, "is the input scenario itself; expected another file"
            )
    for folder in folders:
        if _inside(path, Path(folder)):
            raise OutputError(
                str(path),
                option,
                f"is inside the output folder {folder}, which is replaced as a whole; "
                "expected a file elsewhere",
            )
    if os.path.lexists(path):
        st = os.stat(path) if path.exists() else os.lstat(path)
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(str(path), option, "is a folder; expected a file name")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(str(path), option, "is not a regular file; expected a file name")
        reason = _probe_writable(path.parent)
        if reason is not None:
            raise OutputError(
                str(path), option, f"cannot replace it: {path.parent} is not writable ({reason})"
            )
        return path
    _check_creatable(path, option)
    return path


def check_output_folder(
    folder: Path | str, option: str = "--out", *, inputs: Iterable[Path] = ()
) -> Path:
    """Check, before anything runs, that ``folder`` can be written as a result folder: an
    existing folder or a new name under a writable folder, and not the folder of one of the
    ``inputs``' files or one of them. :class:`OutputError` (exit 2) otherwise."""
    folder = Path(folder)
    for given in inputs:
        if os.path.lexists(folder) and (_same(folder, Path(given)) or _inside(Path(given), folder)):
            raise OutputError(
                str(folder),
                option,
                f"holds the input {given}; expected a folder of results only "
                "(it is replaced as a whole)",
            )
    if os.path.lexists(folder):
        if not folder.is_dir():
            kind = "a file" if folder.is_file() else "not a folder"
            raise OutputError(str(folder), option, f"is {kind}; expected a folder")
        parent = Path(os.path.realpath(folder)).parent
        reason = _probe_writable(parent)
        if reason is not None:
            raise OutputError(
                str(folder),
                option,
                f"cannot replace it: {parent} is not writable ({reason}); the new results are "
                "built beside it and swapped in",
            )
        return folder
    _check_creatable(folder, option)
    return folder


# -- locking ---------------------------------------------------------------------------------
class _Lock:
    """An exclusive lock on ``path`` (``flock``; the file is removed on release). A lock of a
    process that died is released by the system, so a kill never leaves a folder locked."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd: int | None = None

    def acquire(self) -> str | None:
        """Take the lock; returns None, or what the holder wrote (``pid host``) if held."""
        try:
            import fcntl
        except ImportError:  # no flock: an exclusive create (a stale file needs removing)
            try:
                self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                return self._holder()
            self._stamp()
            return None
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    return self._holder()
                raise
            try:  # the file may have been removed by the previous holder meanwhile
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                self._fd = fd
                self._stamp()
                return None
            os.close(fd)

    def _holder(self) -> str:
        try:
            return self.path.read_text().strip() or "unknown"
        except OSError:
            return "unknown"

    def _stamp(self) -> None:
        assert self._fd is not None
        os.ftruncate(self._fd, 0)
        os.write(self._fd, f"{os.getpid()} {platform.node()}\n".encode())

    def release(self) -> None:
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.path)
            os.close(self._fd)
            self._fd = None


def lock_folder(folder: Path | str, option: str = "--out") -> _Lock:
    """Take the writer's lock of ``folder`` (``.<name>.lock`` beside it, in an existing
    parent); release it with ``.release()``. :class:`OutputError` (exit 2) naming the holder's
    process if another writer holds it."""
    folder = Path(folder)
    real = Path(os.path.realpath(folder))
    lock = _Lock(real.parent / f".{real.name}.lock")
    try:
        holder = lock.acquire()
    except OSError as exc:
        raise OutputError(str(folder), option, f"cannot lock it: {exc}") from None
    if holder is not None:
        raise OutputError(
            str(folder),
            option,
            f"is being written by another hydrocosim run (process {holder}); wait for it "
            "to finish or choose another folder",
        )
    return lock


# -- swapping a folder in --------------------------------------------------------------------
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_renameat2: Any = None


def _exchange(a: Path, b: Path) -> bool:
    """Swap the two paths in one atomic step (Linux ``renameat2``); False where unsupported."""
    global _renameat2
    if _renameat2 is None:
        _renameat2 = False
        with contextlib.suppress(OSError, AttributeError, TypeError):
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            fn = libc.renameat2
            char_p, c_int = ctypes.c_char_p, ctypes.c_int
            fn.argtypes = [c_int, char_p, c_int, char_p, ctypes.c_uint]
            fn.restype = ctypes.c_int
            _renameat2 = fn
    if not _renameat2:
        return False
    rc = _renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _set_complete(folder: Path) -> bool:
    """Whether the result set in ``folder`` is marked complete (unknown counts as complete:
    it is kept rather than lost)."""
    for name in ("results.json", "summary.json"):
        with contextlib.suppress(OSError, ValueError):
            data = json.loads((folder / name).read_text())
            if isinstance(data, dict) and "complete" in data:
                return bool(data["complete"])
    return True


def result_owner(folder: Path) -> dict[str, Any] | None:
    """What a run's output folder holds: ``{"scenario": its name, "case": case, "sha256":
    digest of its content}`` from its ``results.json`` (or ``summary.json``); the digest is
    ``None`` for a folder of an earlier version, None if neither file says."""
    with contextlib.suppress(OSError, ValueError):
        meta = json.loads((folder / "results.json").read_text())
        if isinstance(meta, dict):
            owner = meta.get("result_set")
            if isinstance(owner, dict):
                return owner
            sc = meta.get("scenario") or {}
            case = sc.get("scenario", {}).get("case") if isinstance(sc, dict) else None
            file = meta.get("scenario_file") or meta.get("ssp")
            return {"scenario": file, "case": case, "sha256": None}
    with contextlib.suppress(OSError, ValueError):
        summary = json.loads((folder / "summary.json").read_text())
        if isinstance(summary, dict) and "case" in summary:
            file = summary.get("scenario") or summary.get("ssp")
            return {"scenario": file, "case": summary.get("case"), "sha256": None}
    return None


def _same_owner(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """Whether two owners are one scenario: the same name (its path below the scenarios
    root, never just the file name), the same case, and, where both know it, the same content
    digest (an edited file, or another file of the same name elsewhere, is another
    scenario)."""
    if a.get("scenario") != b.get("scenario") or a.get("case") != b.get("case"):
        return False
    return not (a.get("sha256") and b.get("sha256")) or a["sha256"] == b["sha256"]


def _describe(owner: Mapping[str, Any]) -> str:
    parts = []
    if owner.get("case") is not None:
        parts.append(f"case {owner['case']!r}")
    if owner.get("scenario"):
        parts.append(f"from {owner['scenario']}")
    text = " ".join(parts) or "an unnamed scenario"
    if owner.get("sha256"):
        text += f", content {str(owner['sha256'])[:12]}"
    return text


class ResultFolder:
    """A result set written into ``folder`` as a whole or not at all (module docstring).

    ``with ResultFolder(out, owner=...) as rf:`` checks the folder and takes its lock (exit 2
    if another writer holds it, if it holds another scenario's results and ``force`` is not
    set, or if it holds files hydrocosim did not write); files are then written under
    :attr:`staging` and put in place by :meth:`commit`. Leaving the block without a commit
    (an exception, Ctrl-C) removes the staging folder and leaves ``folder`` as it was.

    ``owner`` identifies what the set holds (``{"scenario": name, "case": case, "sha256":
    digest}``, :func:`~hydrocosim.unit.runner.run_owner`) and is compared with the folder's
    (:func:`_same_owner`); ``None`` skips the comparison (steps, suite tables). ``files``
    and ``suffixes`` are what such a set may hold.
    """

    def __init__(
        self,
        folder: Path | str,
        *,
        owner: Mapping[str, Any] | None = None,
        force: bool = False,
        option: str = "--out",
        files: Iterable[str] = RUN_FILES,
        suffixes: Iterable[str] = (".png",),
        inputs: Iterable[Path] = (),
    ) -> None:
        self.folder = Path(folder)
        """The output folder as given."""
        self.owner = dict(owner) if owner is not None else None
        self.force = force
        self.option = option
        self.files = frozenset(files)
        self.suffixes = tuple(suffixes)
        self.inputs = list(inputs)
        self.staging: Path = Path()
        """Where the new set is written until :meth:`commit`."""
        self.previous: Path | None = None
        """``<out>.previous`` if the commit moved the replaced set there."""
        self._real = self.folder
        self._lock: _Lock | None = None
        self._created: list[Path] = []
        self._committed = False

    # -- opening -----------------------------------------------------------------------
    def __enter__(self) -> ResultFolder:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def check(self) -> None:
        """The checks of :meth:`open` without taking the lock (e.g. every folder of a suite
        before its first run)."""
        check_output_folder(self.folder, self.option, inputs=self.inputs)
        self._real = Path(os.path.realpath(self.folder))
        self._check_contents()

    def open(self) -> None:
        """Check the folder, take its lock and create the staging folder."""
        check_output_folder(self.folder, self.option, inputs=self.inputs)
        self._real = Path(os.path.realpath(self.folder))
        parent = self._real.parent
        missing = []
        p = parent
        while not p.exists():
            missing.append(p)
            p = p.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(
                str(self.folder), self.option, f"cannot create {parent}: {exc}"
            ) from None
        self._created = missing
        try:
            self._lock = lock_folder(self.folder, self.option)
        except OutputError:
            self._remove_created()
            raise
        try:
            self._recover()
            self._check_contents()
            self.staging = make_temp_dir(parent, f".{self._real.name}.partial-")
        except BaseException:
            self.close()
            raise

    def _siblings(self, tag: str) -> list[Path]:
        parent = self._real.parent
        return sorted(parent.glob(f".{self._real.name}.{tag}-*"))

    def _recover(self) -> None:
        """Finish what a killed writer left (we hold the lock, so it is dead): a folder moved
        aside but not replaced is put back; staging folders are removed."""
        for old in self._siblings("old"):
            if not os.path.lexists(self._real):
                os.rename(old, self._real)
            else:
                shutil.rmtree(old, ignore_errors=True)
        for partial in self._siblings("partial"):
            shutil.rmtree(partial, ignore_errors=True)

    def _known(self, name: str) -> bool:
        if name in self.files or name.endswith(self.suffixes):
            return True
        # temporaries of an atomic write killed by SIGKILL (earlier versions)
        return name.startswith(".") and name.endswith(".tmp")

    def _check_contents(self) -> None:
        folder = self._real
        if not folder.is_dir():
            return
        names = sorted(os.listdir(folder))
        if not names:
            return
        foreign = [n for n in names if not self._known(n) or (folder / n).is_dir()]
        if foreign:
            shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
            raise OutputError(
                str(self.folder),
                self.option,
                f"holds files that are not hydrocosim results ({shown}); the folder is replaced "
                "as a whole, so expected an empty or new folder, or one of earlier results",
            )
        if self.owner is None or self.force:
            return
        there = result_owner(folder)
        if there is None:
            raise OutputError(
                str(self.folder),
                self.option,
                "holds results of an unknown scenario (no results.json or summary.json); "
                f"use {self._force_hint()} to replace them",
            )
        if not _same_owner(there, self.owner):
            edited = there.get("scenario") == self.owner.get("scenario") and there.get(
                "case"
            ) == self.owner.get("case")
            what = (
                f"an earlier content of {there.get('scenario')} (the file has changed since, "
                "or another file of that name ran)"
                if edited
                else f"another scenario ({_describe(there)}), not of {_describe(self.owner)}"
            )
            raise OutputError(
                str(self.folder),
                self.option,
                f"holds the results of {what}; use {self._force_hint()} to replace them",
            )

    def _force_hint(self) -> str:
        return "--force" if self.option.startswith("-") else "force=True"

    # -- writing -------------------------------------------------------------------------
    def path(self, name: str) -> Path:
        """Where to write the file ``name`` of the new set."""
        return self.staging / name

    def final(self, path: Path) -> Path:
        """The place a staged file will have once committed."""
        return self.folder / Path(path).relative_to(self.staging)

    def commit(self, complete: bool = True) -> Path:
        """Put the new set in place of the folder (see the module docstring for what becomes
        of the previous one); returns the folder."""
        from .signals import deferred_interrupts

        real, staging = self._real, self.staging
        previous = real.with_name(real.name + PREVIOUS_SUFFIX)
        with deferred_interrupts() as pending:
            old: Path | None = None
            if not os.path.lexists(real):
                os.rename(staging, real)
            elif _exchange(staging, real):
                old = staging
            else:
                old = real.with_name(f".{real.name}.old-{os.getpid()}-{secrets.token_hex(4)}")
                os.rename(real, old)
                os.rename(staging, real)
            self._committed = True
            if old is not None:
                if complete:
                    shutil.rmtree(old, ignore_errors=True)
                    shutil.rmtree(previous, ignore_errors=True)
                elif _set_complete(old) or not os.path.lexists(previous):
                    shutil.rmtree(previous, ignore_errors=True)
                    os.rename(old, previous)
                    self.previous = previous
                else:
                    shutil.rmtree(old, ignore_errors=True)
            elif complete:
                shutil.rmtree(previous, ignore_errors=True)
        pending.reraise()
        return self.folder

    def close(self) -> None:
        """Remove the staging folder if nothing was committed, release the lock."""
        if not self._committed and self.staging != Path() and self.staging.exists():
            shutil.rmtree(self.staging, ignore_errors=True)
        if self._lock is not None:
            self._lock.release()
            self._lock = None
        if not self._committed:
            self._remove_created()

    def _remove_created(self) -> None:
        for p in self._created:  # innermost first
            with contextlib.suppress(OSError):
                p.rmdir()
        self._created = []
