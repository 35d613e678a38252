"""Build the FMUs of the three blocks, and the elastic PenstockTurbine, with pythonfmu
(``hydrocosim build``), as FMI 2.0 or, with pythonfmu3, as FMI 3.0 (``hydrocosim build --fmi
3``), and the LoadSchedule helper FMU of SSP exports.

Each FMU carries its slave module and a copy of the ``fmus`` package without the slaves
(physics, parameter catalogue, unit extension). pythonfmu and pythonfmu3 run every FMU in the
host's one interpreter and import by module name, so the copy is renamed
``hcs_<hash>_<fmu>[_fmi3]`` (a hash of its sources, the FMU's name) and the slave module
``<module>_<hash>``: an FMU runs its own code, not the host's installed ``fmus``, another
build's or another FMU's (whose extracted folder a host may delete while the module stays
imported), and two builds never collide. The default folder is a
per-user cache keyed by a hash of the sources, so the orchestrator can find, or rebuild, FMUs
that match the installed code. The native (C) FMUs are built by :mod:`hydrocosim.fmus.native`.

Builds are deterministic: the same sources give byte-identical FMUs (a GUID derived from the
content, no time stamps; :func:`make_deterministic`).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import shutil
import tempfile
import uuid
import zipfile
from collections.abc import Callable, Mapping
from contextlib import AbstractContextManager
from pathlib import Path

from .interface import CHARACTERISTIC_MODELS, CHARACTERISTIC_RESOURCE

BLOCK_SLAVES: dict[str, str] = {
    "PenstockTurbine": "hydrocosim_penstock_turbine.py",
    "GovernorServo": "hydrocosim_governor_servo.py",
    "Shafting": "hydrocosim_shafting.py",
    "ElasticPenstockTurbine": "hydrocosim_elastic_penstock_turbine.py",
    "Waterway": "hydrocosim_waterway.py",
}
"""Slave module per model name: the three blocks, ``ElasticPenstockTurbine``, the
PenstockTurbine block with an elastic waterway (a scenario's ``waterway = "elastic"``), and
``Waterway``, the tunnel, surge tank and manifold of a plant (docs/plant.md)."""

FMI3_BLOCK_SLAVES: dict[str, str] = {
    "PenstockTurbine": "hydrocosim3_penstock_turbine.py",
    "GovernorServo": "hydrocosim3_governor_servo.py",
    "Shafting": "hydrocosim3_shafting.py",
    "ElasticPenstockTurbine": "hydrocosim3_elastic_penstock_turbine.py",
    "Waterway": "hydrocosim3_waterway.py",
}
"""FMI 3.0 shells (pythonfmu3): same block and class names, other module names."""

LOAD_SCHEDULE_SLAVE = "hydrocosim_load_schedule.py"
"""FMI 2.0 source block of the load torque schedule (SSP exports, docs/interop.md)."""

FMI_VERSIONS = (2, 3)

PACKAGE_DIR = Path(__file__).resolve().parent
SLAVE_DIR = PACKAGE_DIR / "slaves"
SLAVE3_DIR = PACKAGE_DIR / "slaves3"
NATIVE_DIR = PACKAGE_DIR / "native"
_BUILD_TOOLING = ("build.py",)


def _shipped_sources() -> list[Path]:
    """Source files that go into every FMU (the package without slaves, the native FMUs'
    sources and build tooling)."""
    files = [
        p
        for p in sorted(PACKAGE_DIR.rglob("*"))
        if p.is_file() and p.suffix in (".py", ".toml") and "__pycache__" not in p.parts
    ]
    return [
        p
        for p in files
        if SLAVE_DIR not in p.parents
        and SLAVE3_DIR not in p.parents
        and NATIVE_DIR not in p.parents
        and p.name not in _BUILD_TOOLING
    ]


def _check_version(fmi_version: int) -> int:
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    return fmi_version


def _slaves(fmi_version: int) -> tuple[Path, dict[str, str]]:
    """Folder and module file per block of the shells of one FMI version."""
    if _check_version(fmi_version) == 3:
        return SLAVE3_DIR, FMI3_BLOCK_SLAVES
    return SLAVE_DIR, BLOCK_SLAVES


def source_hash(fmi_version: int = 2) -> str:
    """Hash of every file an FMU is built from: a stale FMU has another hash."""
    folder, slaves = _slaves(fmi_version)
    digest = hashlib.sha256()
    for path in [*_shipped_sources(), *(folder / s for s in slaves.values())]:
        digest.update(str(path.relative_to(PACKAGE_DIR)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def default_fmu_dir(fmi_version: int = 2) -> Path:
    """Default build folder: ``$HYDROCOSIM_FMU_DIR`` or the user cache, keyed by source hash
    (FMI 3.0 builds go to a sub-folder ``fmi3``)."""
    env = os.environ.get("HYDROCOSIM_FMU_DIR")
    if env:
        base = Path(env)
    else:
        cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
        base = cache / "hydrocosim" / "fmus" / source_hash()
    return base / "fmi3" if _check_version(fmi_version) == 3 else base


def _package_hash() -> str:
    digest = hashlib.sha256()
    for path in _shipped_sources():
        digest.update(str(path.relative_to(PACKAGE_DIR)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def package_name(fmu: str, fmi_version: int = 2) -> str:
    """Name of the ``fmus`` copy inside the FMU ``fmu``: ``hcs_<source hash>_<fmu>``, with
    ``_fmi3`` for FMI 3.0 (an FMI 2.0 and an FMI 3.0 FMU of a block can share a process)."""
    return f"hcs_{_package_hash()}_{fmu.lower()}" + ("_fmi3" if fmi_version == 3 else "")


_FMUS_IMPORT = re.compile(r"\bhydrocosim\.fmus(?=\.|\s+import\b)")


def _rewrite_imports(text: str, name: str) -> str:
    """``hydrocosim.fmus.x`` -> ``<name>.x`` and ``from hydrocosim.fmus import`` -> ``from
    <name> import``."""
    return _FMUS_IMPORT.sub(name, text)


def _stage_package(stage: Path, name: str) -> Path:
    """Copy the shipped part of the ``fmus`` package into ``stage/<name>``, its absolute
    imports renamed."""
    target = stage / name
    for src in _shipped_sources():
        dst = target / src.relative_to(PACKAGE_DIR)
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.suffix == ".py":
            dst.write_text(_rewrite_imports(src.read_text(), name))
        else:
            shutil.copy2(src, dst)
    return target


def _builder(fmi_version: int):
    if fmi_version == 3:
        try:
            from pythonfmu3 import FmuBuilder
        except ImportError:  # named, so that the command line says which extra to install
            raise ModuleNotFoundError(
                "FMI 3.0 FMUs need pythonfmu3: pip install 'hydrocosim[interop]'",
                name="pythonfmu3",
            ) from None
        return FmuBuilder
    from pythonfmu.builder import FmuBuilder

    return FmuBuilder


GUID_NAMESPACE = uuid.UUID("5d0c3d5e-6f0b-4d1e-9a53-68796472636f")
"""Namespace of the content-derived GUIDs (uuid5) of the FMUs hydrocosim builds."""
ZIP_DATE = (1980, 1, 1, 0, 0, 0)
"""Timestamp of every member of a built FMU."""
_TOKEN = re.compile(r'\b(guid|instantiationToken)="[^"]*"')
_GENERATED_AT = re.compile(r'\s+generationDateAndTime="[^"]*"')


def content_guid(model_description: str, members: dict[str, bytes]) -> str:
    """The GUID (FMI 2.0) or instantiation token (FMI 3.0) of an FMU, derived from its
    content: uuid5 of the model description without its GUID and of every other member
    (name and bytes). The same sources give the same GUID; any change gives another."""
    digest = hashlib.sha256(_TOKEN.sub(r'\1=""', model_description).encode("utf-8"))
    for name in sorted(members):
        if name != "modelDescription.xml":
            digest.update(name.encode("utf-8") + b"\0" + hashlib.sha256(members[name]).digest())
    return str(uuid.uuid5(GUID_NAMESPACE, digest.hexdigest()))


def make_deterministic(fmu: Path) -> str:
    """Rewrite the FMU built at ``fmu`` so that the same sources give the same bytes: the
    GUID derived from the content (:func:`content_guid`; pythonfmu writes a time-based uuid1),
    no generation time stamp, members in sorted order with fixed timestamps and modes.
    Returns the GUID."""
    fmu = Path(fmu)
    with zipfile.ZipFile(fmu) as z:
        members = {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}
    md = _GENERATED_AT.sub("", members["modelDescription.xml"].decode("utf-8"))
    guid = content_guid(md, members)
    members["modelDescription.xml"] = _TOKEN.sub(
        lambda m: f'{m.group(1)}="{guid}"', md, count=1
    ).encode("utf-8")
    partial = fmu.with_name(f".{fmu.name}.deterministic")
    with zipfile.ZipFile(partial, "w") as z:
        for name in sorted(members):
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            z.writestr(info, members[name])
    os.replace(partial, fmu)
    return guid


def _build(
    scripts: dict[str, Path],
    out: Path,
    fmi_version: int,
    resources: Mapping[str, bytes] | None = None,
) -> dict[str, Path]:
    """Build one FMU per (name, slave script) into ``out`` (atomic rename of each file), each
    with the ``resources`` (file name -> bytes) in its ``resources/`` folder."""
    builder = _builder(fmi_version)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    with tempfile.TemporaryDirectory(prefix="hydrocosim_build_") as tmp:
        stage = Path(tmp)
        extra = []
        for file_name, data in (resources or {}).items():
            (stage / "resources").mkdir(exist_ok=True)
            extra.append(stage / "resources" / file_name)
            extra[-1].write_bytes(data)
        for name, source in scripts.items():
            pkg = package_name(name, fmi_version)
            _forget_modules(pkg, stage)
            # next to the script: the builders import the slave module from the script's folder
            package = _stage_package(stage, pkg)
            script = stage / f"{source.stem}_{_package_hash()}.py"
            script.write_text(_rewrite_imports(source.read_text(), pkg))
            # pythonfmu3 0.3 writes canHandleVariableCommunicationStepSize="false" by mistake;
            # the shells save and restore their state (shells._Core._get_fmu_state), which
            # error-controlled steps need
            options: dict[str, bool] = (
                {"canHandleVariableCommunicationStepSize": True, "canGetAndSetFMUState": True}
                if fmi_version == 3
                else {"canGetAndSetFMUstate": True}
            )
            built = builder.build_FMU(
                script, dest=stage / "out", project_files=[package, *extra], **options
            )
            make_deterministic(Path(built))
            final = out / f"{name}.fmu"
            partial = out / f".{name}.fmu.partial"
            shutil.copy2(built, partial)
            os.replace(partial, final)
            paths[name] = final
            _forget_modules(pkg, stage, script.stem)
    return paths


def _forget_modules(pkg: str, stage: Path, slave_module: str = "") -> None:
    """Drop what the builders imported from the (temporary) stage: the package copy, the slave
    module, and the stage on ``sys.path`` — an FMU loaded later in this process must import its
    own copy from its resources, not a module whose folder is gone."""
    import sys

    for mod in list(sys.modules):
        if mod in (pkg, slave_module) or mod.startswith(pkg + "."):
            del sys.modules[mod]
    sys.path[:] = [p for p in sys.path if not p.startswith(str(stage))]


def build_fmus(out_dir: Path | str | None = None, fmi_version: int = 2) -> dict[str, Path]:
    """Build PenstockTurbine.fmu, GovernorServo.fmu, Shafting.fmu, ElasticPenstockTurbine.fmu
    and Waterway.fmu into ``out_dir``, as FMI 2.0 (pythonfmu, default) or FMI 3.0
    (``fmi_version=3``, pythonfmu3).

    Returns the paths by model name. The files are written to a temporary name and renamed, so
    a reader never sees a half-written FMU.
    """
    folder, slaves = _slaves(fmi_version)
    out = Path(out_dir) if out_dir is not None else default_fmu_dir(fmi_version)
    paths = _build({block: folder / slave for block, slave in slaves.items()}, out, fmi_version)
    (out / "SOURCE_HASH").write_text(source_hash(fmi_version) + "\n")
    return paths


def ensure_fmus(
    out_dir: Path | str | None = None,
    fmi_version: int = 2,
    building: Callable[[Path], AbstractContextManager[object]] | None = None,
) -> dict[str, Path]:
    """Paths of FMUs built from the current sources, building them first if missing or stale
    (inside the context ``building(folder)`` makes, if given: a caller announces the build)."""
    out = Path(out_dir) if out_dir is not None else default_fmu_dir(fmi_version)
    paths = {block: out / f"{block}.fmu" for block in _slaves(fmi_version)[1]}
    stamp = out / "SOURCE_HASH"
    fresh = stamp.exists() and stamp.read_text().strip() == source_hash(fmi_version)
    if fresh and all(p.exists() for p in paths.values()):
        return paths
    with building(out) if building is not None else contextlib.nullcontext():
        return build_fmus(out, fmi_version)


def build_load_schedule(out_dir: Path | str) -> Path:
    """Build the FMI 2.0 ``LoadSchedule.fmu`` (load torque source of SSP exports) into
    ``out_dir``."""
    return _build({"LoadSchedule": SLAVE_DIR / LOAD_SCHEDULE_SLAVE}, Path(out_dir), 2)[
        "LoadSchedule"
    ]


def ensure_load_schedule(out_dir: Path | str | None = None) -> Path:
    """``LoadSchedule.fmu`` built from the current sources (in the FMU cache by default)."""
    out = Path(out_dir) if out_dir is not None else default_fmu_dir()
    path = out / "LoadSchedule.fmu"
    stamp = out / "LOAD_SCHEDULE_HASH"
    digest = hashlib.sha256(
        source_hash().encode() + (SLAVE_DIR / LOAD_SCHEDULE_SLAVE).read_bytes()
    ).hexdigest()[:16]
    if path.exists() and stamp.exists() and stamp.read_text().strip() == digest:
        return path
    path = build_load_schedule(out)
    stamp.write_text(digest + "\n")
    return path


def characteristic_key(table_text: str) -> str:
    """The key of the FMUs that carry a characteristic table: a hash of its text."""
    return hashlib.sha256(table_text.encode("utf-8")).hexdigest()[:16]


def build_characteristic_fmus(
    table_text: str, out_dir: Path | str, fmi_version: int = 2
) -> dict[str, Path]:
    """Build the models of :data:`~.interface.CHARACTERISTIC_MODELS` (PenstockTurbine,
    ElasticPenstockTurbine) with the characteristic table ``table_text`` in their
    ``resources/`` (as :data:`~.interface.CHARACTERISTIC_RESOURCE`) into ``out_dir``."""
    folder, slaves = _slaves(fmi_version)
    scripts = {model: folder / slaves[model] for model in CHARACTERISTIC_MODELS}
    resources = {CHARACTERISTIC_RESOURCE: table_text.encode("utf-8")}
    return _build(scripts, Path(out_dir), fmi_version, resources)


def ensure_characteristic_fmus(
    table_text: str, fmi_version: int = 2, out_dir: Path | str | None = None
) -> dict[str, Path]:
    """Paths of the pythonfmu FMUs with the characteristic table ``table_text``, built on
    demand: by default into ``characteristic-<key>`` of :func:`default_fmu_dir` (keyed by the
    table's text and, through that folder, by the sources), stamped in ``CHARACTERISTIC_HASH``."""
    key = characteristic_key(table_text)
    base = default_fmu_dir(fmi_version) / f"characteristic-{key}"
    out = Path(out_dir) if out_dir is not None else base
    paths = {model: out / f"{model}.fmu" for model in CHARACTERISTIC_MODELS}
    stamp = out / "CHARACTERISTIC_HASH"
    digest = f"{source_hash(fmi_version)} {key}"
    if (
        stamp.exists()
        and stamp.read_text().strip() == digest
        and all(p.exists() for p in paths.values())
    ):
        return paths
    paths = build_characteristic_fmus(table_text, out, fmi_version)
    stamp.write_text(digest + "\n")
    return paths
