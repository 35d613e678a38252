"""FMUs loaded once per process and instantiated afresh for every run.

:class:`FMUCache` extracts each FMU file and loads its shared library once (keyed by its path
and content hash); :class:`CachedFMUSimulator` makes a new instance on that library for each run
and frees it at the end, keeping the library. :func:`process_fmu_cache` is the cache of the
current process (a study worker reuses its FMUs across runs with it).
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ModelError
from .fmu_library import load_fmu, remove_extracted
from .fmu_simulator import FMUSimulator
from .model import ModelInfo, read_model_info
from .pythonfmu_host import take_off_sys_path


def file_digest(path: Path) -> str:
    """SHA-256 of a file's content (hex)."""
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass
class LoadedFMU:
    """An FMU extracted and its shared library loaded once, for instances made one at a time
    (:class:`FMUCache`)."""

    path: Path
    """The ``.fmu`` file."""
    digest: str
    """SHA-256 of its content when it was loaded."""
    model: ModelInfo
    """Its model description."""
    unzipdir: str
    """Folder it was extracted into (removed by :meth:`FMUCache.clear`)."""
    fmu: Any
    """The fmpy slave object, library loaded."""
    in_use: bool = False
    """An instance of it is alive (between ``setup`` and ``close`` of a simulator)."""
    instances: int = 0
    """Instances made of it so far."""


class FMUCache:
    """Extracted and loaded FMUs of one process, reused across runs.

    Each FMU file is extracted and its shared library loaded once (keyed by its resolved path
    and content hash: a file rebuilt in place is loaded anew); every run makes a fresh
    instance of it (``fmi2Instantiate``/``fmi3Instantiate`` on the loaded library) and frees
    that instance at the end (``fmi2FreeInstance``), keeping the library. A run therefore
    starts from the same state as with a freshly loaded FMU, without the cost of extracting
    and loading it.

    At most one instance of a cached FMU is alive at a time: a second simulator asking for an
    FMU whose instance is still alive gets :class:`ModelError` (an FMU run in the host
    interpreter, such as a pythonfmu FMU, must not have two instances of one model in a
    thread). An FMU whose instance failed with Error or Fatal is dropped from the cache and
    its library kept loaded, as :meth:`FMUSimulator.close` does; the next run loads it anew.

    Use it as the simulator factory of an execution: ``factory = FMUCache(); sim =
    factory(name, path)``. :func:`process_fmu_cache` is the cache of the current process.
    """

    def __init__(self) -> None:
        self._entries: dict[tuple[str, str], LoadedFMU] = {}
        self._digests: dict[str, tuple[tuple[int, int, int], str]] = {}
        self._models: dict[tuple[str, str], ModelInfo] = {}
        self._lock = threading.Lock()
        self.loads = 0
        """FMUs extracted and loaded so far."""
        self.reuses = 0
        """Instances made on an already loaded FMU so far."""

    def __call__(self, name: str, path: Path) -> CachedFMUSimulator:
        """A simulator of block ``name`` over the FMU at ``path`` (a simulator factory)."""
        return CachedFMUSimulator(name, Path(path), self)

    def key(self, path: Path) -> tuple[str, str]:
        """(resolved path, content hash) of an FMU file; the hash is recomputed only when the
        file's size, modification time or inode changed."""
        resolved = str(Path(path).resolve())
        st = os.stat(resolved)
        stamp = (st.st_size, st.st_mtime_ns, st.st_ino)
        known = self._digests.get(resolved)
        if known is None or known[0] != stamp:
            known = (stamp, file_digest(Path(resolved)))
            self._digests[resolved] = known
        return resolved, known[1]

    def model(self, path: Path) -> ModelInfo:
        """The model description of an FMU file (read once per content)."""
        key = self.key(path)
        model = self._models.get(key)
        if model is None:
            model = self._models[key] = read_model_info(Path(key[0]))
        return model

    def acquire(self, path: Path, model: ModelInfo, instance_name: str) -> LoadedFMU:
        """The loaded FMU of ``path`` for a new instance named ``instance_name`` (loaded now
        if it is not yet); :class:`ModelError` if an instance of it is still alive."""
        key = self.key(path)
        with self._lock:
            entry = self._entries.get(key)
            if entry is not None and entry.in_use:
                raise ModelError(
                    f"{path}: an instance of this FMU is still alive in this process; "
                    "expected one instance at a time"
                )
            if entry is None:
                unzipdir, fmu = load_fmu(Path(key[0]), model, instance_name)
                entry = LoadedFMU(Path(key[0]), key[1], model, unzipdir, fmu)
                self._entries[key] = entry
                self.loads += 1
            else:
                self.reuses += 1
            entry.in_use = True
            entry.instances += 1
            entry.fmu.instanceName = instance_name  # fmpy passes it to the next instantiate
            return entry

    def release(self, entry: LoadedFMU, healthy: bool) -> None:
        """The instance of ``entry`` is freed; an unhealthy FMU (its instance failed with
        Error or Fatal) leaves the cache, its library loaded but no longer used."""
        with self._lock:
            entry.in_use = False
            if not healthy:
                key = (str(entry.path), entry.digest)
                if self._entries.get(key) is entry:
                    del self._entries[key]
                remove_extracted(entry.unzipdir)

    def __len__(self) -> int:
        return len(self._entries)

    def clear(self) -> None:
        """Unload every FMU that has no live instance and remove its extracted folder."""
        with self._lock:
            for key, entry in list(self._entries.items()):
                if entry.in_use:
                    continue
                with contextlib.suppress(Exception):
                    entry.fmu.freeLibrary()
                remove_extracted(entry.unzipdir)
                del self._entries[key]


class CachedFMUSimulator(FMUSimulator):
    """An :class:`FMUSimulator` whose FMU comes from an :class:`FMUCache`: ``setup`` makes a
    new instance on the library loaded once, ``close`` frees the instance and keeps the
    library (after Error or Fatal the FMU leaves the cache, see :meth:`FMUSimulator.close`)."""

    def __init__(self, name: str, path: Path, cache: FMUCache, log_lines: int = 20) -> None:
        super().__init__(name, path, log_lines, model=cache.model(path))
        self.cache = cache
        """The cache the FMU comes from."""
        self._entry: LoadedFMU | None = None

    def _load(self):
        self._entry = self.cache.acquire(self.path, self.model, self.name)
        return self._entry.fmu

    def close(self) -> None:
        """Terminate and free the instance as the FMI state machine allows; keep the library
        loaded for the next instance unless the FMU failed with Error or Fatal."""
        entry, self._entry = self._entry, None
        fmu, self._fmu = self._fmu, None
        if entry is None or fmu is None:
            return
        healthy = self._worst < 3
        if self._instantiated:
            self._end_instance(fmu, unload=False)
        self._instantiated = False
        self._worst = 0
        # the next instance puts the resources folder on sys.path again
        take_off_sys_path(entry.unzipdir)
        self.cache.release(entry, healthy)


_PROCESS_CACHE: dict[tuple[int, int], FMUCache] = {}
_PROCESS_CACHE_LOCK = threading.Lock()


def process_fmu_cache() -> FMUCache:
    """The :class:`FMUCache` of the current process and thread (a new one in a forked child):
    each thread of a multi-threaded worker has FMU copies of its own, extracted and loaded
    apart, so that runs in two threads never share an instance."""
    key = (os.getpid(), threading.get_ident())
    with _PROCESS_CACHE_LOCK:
        cache = _PROCESS_CACHE.get(key)
        if cache is None:
            if any(pid != key[0] for pid, _ in _PROCESS_CACHE):  # forked: the parent's
                _PROCESS_CACHE.clear()
            cache = _PROCESS_CACHE[key] = FMUCache()
            # unload the libraries before the interpreter finalises: a pythonfmu library
            # still loaded then tears down its Python objects after Python (heap corruption)
            atexit.register(cache.clear)
    return cache
