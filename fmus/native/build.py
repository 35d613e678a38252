"""Build the native (C) FMUs: ``hydrocosim build --native [--fmi 3]``.

Each FMU is one C model file of :data:`NATIVE_MODELS` over the shared kernel and FMI glue of
``fmus/native/c``, with a generated ``config.h`` and ``modelDescription.xml``
(:mod:`.generate`), compiled for ``linux64`` with the system compiler and for ``win64`` with
mingw-w64, and zipped with its sources (a source FMU: ``sources/``, and
``sources/buildDescription.xml`` for FMI 3.0). The same sources give a byte-identical FMU.

The compile is ``$CC -shared -fPIC -std=c99 -O2 -ffp-contract=off -fvisibility=hidden *.c
-lm``: no fused multiply-add and no fast-math, so that the C kernel reproduces the Python
reference's floating-point operations (``fmus/native/c/hc_kernel.h``).

A block is added by its model C file and one entry of :data:`NATIVE_MODELS`; its interface
comes from :mod:`hydrocosim.fmus.interface` as for its pythonfmu FMU.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from . import generate

log = logging.getLogger(__name__)

SOURCE_DIR = Path(__file__).resolve().parent / "c"
"""The C sources: kernel, FMI glue, one model file per block."""

KERNEL_SOURCES = (
    "hc_kernel.h",
    "hc_common.c",
    "hc_turbine.c",
    "hc_governor.c",
    "hc_shaft.c",
    "hc_orbit.c",
    "hc_elastic.c",
    "hc_waterway.c",
    "hc_suter.c",
    "hc_characteristic.c",
    "hc_load.c",
    "fmu.h",
    "fmu_instance.c",
)
"""Shared by every native FMU: the physics kernel and the FMI-version-independent instance."""

GLUE = {2: "fmi2_functions.c", 3: "fmi3_functions.c"}
"""The FMI glue of each version."""

FMI_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}
"""The standard's headers (from fmpy's ``c-code``), shipped in ``sources/``."""

CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra")
"""No fused multiply-add contraction, no fast-math: the same operations as the Python
reference, in the same order."""

FMI_VERSIONS = (2, 3)


@dataclass(frozen=True)
class NativeModel:
    """One native FMU: a block of :mod:`hydrocosim.fmus.interface` and its model C file."""

    name: str
    """Model name = modelIdentifier (its interface in :mod:`hydrocosim.fmus.interface`, its
    shell core ``<name>Core``, its pythonfmu FMU ``<name>.fmu``)."""
    source: str
    """Its model file in ``fmus/native/c`` (over :data:`KERNEL_SOURCES`)."""


NATIVE_MODELS: dict[str, NativeModel] = {
    m.name: m
    for m in (
        NativeModel("PenstockTurbine", "penstock_turbine.c"),
        NativeModel("GovernorServo", "governor_servo.c"),
        NativeModel("Shafting", "shafting.c"),
        NativeModel("ElasticPenstockTurbine", "elastic_penstock_turbine.c"),
        NativeModel("LoadSchedule", "load_schedule.c"),
        NativeModel("Waterway", "waterway.c"),
    )
}
"""The native FMUs by name: the three blocks, ``ElasticPenstockTurbine`` (the PenstockTurbine
block with the elastic waterway), ``LoadSchedule`` (the load torque source of SSP packages)
and ``Waterway`` (a plant's tunnel, surge tank and manifold)."""


class NativeBuildError(RuntimeError):
    """A native FMU cannot be built: no compiler, a compiler error, no FMI headers."""


@dataclass(frozen=True)
class Target:
    """A platform the FMU carries a binary for."""

    folder2: str
    """``binaries/`` folder of FMI 2.0."""
    folder3: str
    """``binaries/`` folder of FMI 3.0."""
    suffix: str
    """Shared-library file name suffix."""
    command: tuple[str, ...]
    """Compiler and platform flags (the sources and ``-o`` follow)."""

    def folder(self, fmi_version: int) -> str:
        return self.folder2 if fmi_version == 2 else self.folder3


def _check_version(fmi_version: int) -> int:
    if fmi_version not in FMI_VERSIONS:
        raise NativeBuildError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    return fmi_version


def fmi_header_dir() -> Path:
    """Folder of the FMI 2.0 and 3.0 headers: ``c-code`` of the installed fmpy."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    missing = [h for hs in FMI_HEADERS.values() for h in hs if not (folder / h).is_file()]
    if missing:
        raise NativeBuildError(
            f"the FMI headers {', '.join(missing)} are missing from {folder}; "
            "expected fmpy >= 0.3.20 with its c-code folder"
        )
    return folder


def host_compiler() -> str:
    """The C compiler for this platform's binary: ``$CC``, else ``cc`` or ``gcc`` on the PATH."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    raise NativeBuildError(
        "no C compiler for the linux64 binary: set CC or install gcc (apt-get install gcc)"
    )


MINGW = "x86_64-w64-mingw32-gcc"
"""The win64 cross compiler (Debian package gcc-mingw-w64-x86-64)."""


def windows_compiler() -> str | None:
    """The win64 cross compiler: ``$HYDROCOSIM_MINGW_CC``, else ``x86_64-w64-mingw32-gcc``."""
    for name in (os.environ.get("HYDROCOSIM_MINGW_CC"), MINGW):
        if name and shutil.which(name):
            return name
    return None


def targets(windows: bool | None = None) -> list[Target]:
    """The platforms to build for: this one (Linux x86_64) and win64.

    ``windows``: ``True`` requires the cross compiler (:class:`NativeBuildError` without it),
    ``None`` builds win64 where it is installed and logs a warning where not, ``False`` skips
    it.
    """
    if not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")):
        raise NativeBuildError(
            f"native FMUs are built on Linux x86_64 (linux64 and win64 binaries), not on "
            f"{sys.platform} {platform.machine()}; the FMU's sources/ compile anywhere"
        )
    out = [
        Target(
            "linux64",
            "x86_64-linux",
            ".so",
            (host_compiler(), "-shared", "-fPIC", "-fvisibility=hidden", *CFLAGS),
        )
    ]
    if windows is False:
        return out
    mingw = windows_compiler()
    if mingw is None:
        if windows:
            raise NativeBuildError(
                f"no {MINGW} for the win64 binary: install mingw-w64 "
                "(apt-get install gcc-mingw-w64-x86-64) or set HYDROCOSIM_MINGW_CC"
            )
        log.warning("no %s: the native FMUs get no win64 binary", MINGW)
        return out
    # -static-libgcc: no libgcc DLL needed on the target; stripped, no time stamp, a fixed
    # image base (not a hash of the output path): the same sources give the same DLL
    reproducible = ("-Wl,--no-insert-timestamp", "-Wl,--disable-auto-image-base")
    flags = ("-shared", "-static-libgcc", "-s", *reproducible, *CFLAGS)
    out.append(Target("win64", "x86_64-windows", ".dll", (mingw, *flags)))
    return out


GENERATED = ("config.h", generate.LIMITS_HEADER)
"""The generated headers of ``sources/``: the model's ``config.h`` and the kernel's limits."""


def source_files(model: NativeModel, fmi_version: int) -> list[str]:
    """The files of ``sources/`` (C files and headers; :data:`GENERATED` are generated)."""
    return sorted(
        [*KERNEL_SOURCES, GLUE[fmi_version], model.source, *GENERATED, *FMI_HEADERS[fmi_version]]
    )


def _contents(
    model: NativeModel, fmi_version: int, token: str, resources: Mapping[str, bytes] | None = None
) -> dict[str, bytes]:
    """Every file of the FMU but the binaries, with ``token`` as instantiation token and the
    ``resources`` (file name -> bytes) in ``resources/``."""
    headers = fmi_header_dir()
    c_files = [f for f in source_files(model, fmi_version) if f.endswith(".c")]
    files: dict[str, bytes] = {}
    for name in source_files(model, fmi_version):
        if name == "config.h":
            text = generate.config_header(model.name, fmi_version, token)
            files[f"sources/{name}"] = text.encode()
        elif name == generate.LIMITS_HEADER:
            files[f"sources/{name}"] = generate.limits_header().encode()
        elif name in FMI_HEADERS[fmi_version]:
            files[f"sources/{name}"] = (headers / name).read_bytes()
        else:
            files[f"sources/{name}"] = (SOURCE_DIR / name).read_bytes()
    files["modelDescription.xml"] = generate.model_description(
        model.name, fmi_version, token, c_files if fmi_version == 2 else None
    ).encode()
    if fmi_version == 3:
        files["sources/buildDescription.xml"] = generate.build_description(
            model.name, c_files
        ).encode()
    for name, data in (resources or {}).items():
        files[f"resources/{name}"] = data
    return files


def _run(command: list[str], folder: Path) -> None:
    """Run one compiler command in ``folder``; :class:`NativeBuildError` with its errors."""
    try:
        done = subprocess.run(command, cwd=folder, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise NativeBuildError(f"{command[0]} cannot be run: {exc}") from None
    if done.returncode != 0:
        errors = [line for line in done.stderr.splitlines() if "error" in line][:3]
        raise NativeBuildError(
            f"{' '.join(command)} failed in {folder}: "
            + (" | ".join(errors) or done.stderr.strip()[-300:])
        )


def _compile_all(jobs: list[tuple[list[str], Path]]) -> None:
    """Run compiler commands in parallel (one per core), failing with the first error."""
    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
        for future in [pool.submit(_run, command, folder) for command, folder in jobs]:
            future.result()


def _objects(
    target: Target, c_files: list[str], folder: Path, out: Path
) -> list[tuple[list[str], Path]]:
    """Commands compiling ``c_files`` of ``folder`` into objects in ``out`` (relative source
    names: nothing of the path enters the binary)."""
    out.mkdir(parents=True, exist_ok=True)
    link_only = ("-shared", "-s", "-static-libgcc")
    flags = [f for f in target.command[1:] if not f.startswith("-Wl,") and f not in link_only]
    return [
        ([target.command[0], *flags, "-c", c, "-o", str(out / f"{Path(c).stem}.o")], folder)
        for c in c_files
    ]


def _zip(path: Path, files: dict[str, bytes]) -> None:
    """Write ``files`` as a zip with sorted entries and fixed time stamps (reproducible)."""
    partial = path.with_name(f".{path.name}.partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, files[name])
    os.replace(partial, path)


def _build(
    chosen: list[NativeModel],
    out_dir: Path,
    fmi_version: int,
    windows: bool | None,
    resources: Mapping[str, bytes] | None = None,
) -> dict[str, Path]:
    """Build the FMUs of ``chosen``: the kernel is compiled once per platform, each model's
    own files (its model file, the instance and the FMI glue) per model; each FMU carries the
    ``resources`` (which enter its instantiation token)."""
    _check_version(fmi_version)
    platforms = targets(windows)
    contents: dict[str, dict[str, bytes]] = {}
    for model in chosen:
        draft = _contents(model, fmi_version, generate.TOKEN_PLACEHOLDER, resources)
        token = generate.instantiation_token(draft)
        contents[model.name] = _contents(model, fmi_version, token, resources)
    kernel_c = [f for f in KERNEL_SOURCES if f.startswith("hc_") and f.endswith(".c")]
    with tempfile.TemporaryDirectory(prefix="hydrocosim_native_") as tmp:
        stage = Path(tmp)
        kernel_dir = stage / "kernel"
        kernel_dir.mkdir()
        for name in KERNEL_SOURCES:
            shutil.copy2(SOURCE_DIR / name, kernel_dir / name)
        (kernel_dir / generate.LIMITS_HEADER).write_text(generate.limits_header())
        jobs = []
        for target in platforms:
            jobs += _objects(target, kernel_c, kernel_dir, stage / "obj" / target.folder2)
        for model in chosen:
            src = stage / model.name
            src.mkdir()
            for name, data in contents[model.name].items():
                if name.startswith("sources/"):
                    (src / name.removeprefix("sources/")).write_bytes(data)
            own = [f for f in source_files(model, fmi_version) if f.endswith(".c")]
            own = [f for f in own if f not in kernel_c]
            for target in platforms:
                jobs += _objects(target, own, src, stage / model.name / "obj" / target.folder2)
        _compile_all(jobs)
        links = []
        for model in chosen:
            for target in platforms:
                kernel_objects = (stage / "obj" / target.folder2).glob("*.o")
                own_objects = (stage / model.name / "obj" / target.folder2).glob("*.o")
                objects = sorted([*kernel_objects, *own_objects], key=lambda p: p.name)
                library = f"{model.name}/{model.name}{target.suffix}.{target.folder2}"
                relative = [str(o.relative_to(stage)) for o in objects]
                link = [*target.command, "-o", library, *relative]
                links.append((link + (["-lm"] if target.suffix == ".so" else []), stage))
        _compile_all(links)
        paths = {}
        out_dir.mkdir(parents=True, exist_ok=True)
        for model in chosen:
            files = contents[model.name]
            for target in platforms:
                built = stage / model.name / f"{model.name}{target.suffix}.{target.folder2}"
                name = f"binaries/{target.folder(fmi_version)}/{model.name}{target.suffix}"
                files[name] = built.read_bytes()
            path = out_dir / f"{model.name}.fmu"
            _zip(path, files)
            paths[model.name] = path
    return paths


def _models(models: Sequence[str] | None) -> list[NativeModel]:
    names = list(NATIVE_MODELS) if models is None else list(models)
    unknown = [n for n in names if n not in NATIVE_MODELS]
    if unknown:
        raise NativeBuildError(
            f"no native FMU {', '.join(unknown)}; expected one of {', '.join(NATIVE_MODELS)}"
        )
    return [NATIVE_MODELS[n] for n in names]


def source_hash() -> str:
    """Hash of everything a native FMU is built from: the C sources, the generator, the
    interface and the catalogue, the physics whose values become start values, fmpy's
    headers' version, and whether the win64 compiler is there."""
    import fmpy

    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    files = sorted(
        p
        for p in package.rglob("*")
        if p.is_file()
        and p.suffix in (".py", ".toml", ".c", ".h")
        and "__pycache__" not in p.parts
        and not any(part.startswith("slaves") for part in p.relative_to(package).parts)
    )
    for path in files:
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    digest.update(f"fmpy {fmpy.__version__}; mingw {windows_compiler() is not None}".encode())
    return digest.hexdigest()[:16]


def default_native_dir(fmi_version: int = 2, digest: str | None = None) -> Path:
    """Default folder of the native FMUs: ``$HYDROCOSIM_FMU_DIR/native``, else the user cache
    ``~/.cache/hydrocosim/fmus/native-<source hash>`` (FMI 3.0 in a sub-folder ``fmi3``);
    ``digest``: the source hash, if the caller has it already."""
    env = os.environ.get("HYDROCOSIM_FMU_DIR")
    if env:
        base = Path(env) / "native"
    else:
        cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
        base = cache / "hydrocosim" / "fmus" / f"native-{digest or source_hash()}"
    return base / "fmi3" if _check_version(fmi_version) == 3 else base


def build_native_fmus(
    out_dir: Path | str | None = None,
    fmi_version: int = 2,
    models: Sequence[str] | None = None,
    windows: bool | None = None,
) -> dict[str, Path]:
    """Build the native FMUs ``<Model>.fmu`` (default: all of :data:`NATIVE_MODELS`) into
    ``out_dir`` (default :func:`default_native_dir`), as FMI 2.0 or 3.0.

    Each carries ``binaries/linux64`` (``x86_64-linux``) and, with mingw-w64, ``win64``
    (``x86_64-windows``); ``windows`` as in :func:`targets`. Returns the paths by model name.
    Raises :class:`NativeBuildError` (one line) when a compiler or the FMI headers are missing
    or a compile fails.
    """
    chosen = _models(models)
    out = Path(out_dir) if out_dir is not None else default_native_dir(fmi_version)
    paths = _build(chosen, out, fmi_version, windows)
    if models is None:
        (out / "NATIVE_HASH").write_text(source_hash() + "\n")
    return paths


@contextlib.contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (parallel suite workers build once)."""
    folder.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock, the atomic renames still protect readers
        yield
        return
    with (folder / ".lock").open("w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def ensure_native_fmus(
    out_dir: Path | str | None = None,
    fmi_version: int = 2,
    building: Callable[[Path], AbstractContextManager[object]] | None = None,
) -> dict[str, Path]:
    """Paths of native FMUs built from the current sources, building them first if missing
    or stale (keyed by :func:`source_hash`, stamped in ``NATIVE_HASH``; inside the context
    ``building(folder)`` makes, if given: a caller announces the build)."""
    digest = source_hash()
    out = Path(out_dir) if out_dir is not None else default_native_dir(fmi_version, digest)
    paths = {name: out / f"{name}.fmu" for name in NATIVE_MODELS}

    def fresh() -> bool:
        stamp = out / "NATIVE_HASH"
        return (
            stamp.exists()
            and stamp.read_text().strip() == digest
            and all(p.exists() for p in paths.values())
        )

    if fresh():
        return paths
    with _locked(out):
        if fresh():  # built by another process meanwhile
            return paths
        with building(out) if building is not None else contextlib.nullcontext():
            return build_native_fmus(out, fmi_version)


def ensure_characteristic_native_fmus(
    table_text: str,
    fmi_version: int = 2,
    out_dir: Path | str | None = None,
    windows: bool | None = None,
) -> dict[str, Path]:
    """Paths of the native FMUs of :data:`~hydrocosim.fmus.interface.CHARACTERISTIC_MODELS`
    with the characteristic table ``table_text`` in their ``resources/`` (the C reads it at
    instantiation), built on demand: by default into ``characteristic-<key>`` of
    :func:`default_native_dir` (keyed by the table's text and the sources), stamped in
    ``NATIVE_HASH``."""
    from ..build import characteristic_key
    from ..interface import CHARACTERISTIC_MODELS, CHARACTERISTIC_RESOURCE

    key = characteristic_key(table_text)
    base = default_native_dir(fmi_version) / f"characteristic-{key}"
    out = Path(out_dir) if out_dir is not None else base
    paths = {name: out / f"{name}.fmu" for name in CHARACTERISTIC_MODELS}
    digest = f"{source_hash()} {key}"

    def fresh() -> bool:
        stamp = out / "NATIVE_HASH"
        return (
            stamp.exists()
            and stamp.read_text().strip() == digest
            and all(p.exists() for p in paths.values())
        )

    if fresh():
        return paths
    with _locked(out):
        if fresh():
            return paths
        resources = {CHARACTERISTIC_RESOURCE: table_text.encode("utf-8")}
        built = _build(_models(CHARACTERISTIC_MODELS), out, fmi_version, windows, resources)
        (out / "NATIVE_HASH").write_text(digest + "\n")
        return built
