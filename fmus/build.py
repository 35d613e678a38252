"""Build the three FMUs with pythonfmu (``hydrocosim build``).

Each FMU carries its slave module (names unique across the three, since pythonfmu runs every FMU
in the host's one interpreter) and a copy of the ``fmus`` package without the slaves: physics,
parameter catalogue, unit extension. The default folder is a per-user cache keyed by a hash of
the sources, so the orchestrator can find, or rebuild, FMUs that match the installed code.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path

BLOCK_SLAVES: dict[str, str] = {
    "PenstockTurbine": "hydrocosim_penstock_turbine.py",
    "GovernorServo": "hydrocosim_governor_servo.py",
    "Shafting": "hydrocosim_shafting.py",
}

PACKAGE_DIR = Path(__file__).resolve().parent
SLAVE_DIR = PACKAGE_DIR / "slaves"


def _shipped_sources() -> list[Path]:
    """Source files that go into every FMU (the package without slaves and build tooling)."""
    files = [p for p in sorted(PACKAGE_DIR.rglob("*"))
             if p.is_file() and p.suffix in (".py", ".toml") and "__pycache__" not in p.parts]
    return [p for p in files if SLAVE_DIR not in p.parents and p.name != "build.py"]


def source_hash() -> str:
    """Hash of every file an FMU is built from: a stale FMU has another hash."""
    digest = hashlib.sha256()
    for path in [*_shipped_sources(), *(SLAVE_DIR / s for s in BLOCK_SLAVES.values())]:
        digest.update(str(path.relative_to(PACKAGE_DIR)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def default_fmu_dir() -> Path:
    """Default build folder: ``$HYDROCOSIM_FMU_DIR`` or the user cache, keyed by source hash."""
    env = os.environ.get("HYDROCOSIM_FMU_DIR")
    if env:
        return Path(env)
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "hydrocosim" / "fmus" / source_hash()


def _stage_package(stage: Path) -> Path:
    """Copy the shipped part of the ``fmus`` package into ``stage/fmus``."""
    target = stage / "fmus"
    for src in _shipped_sources():
        dst = target / src.relative_to(PACKAGE_DIR)
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
    return target


def build_fmus(out_dir: Path | str | None = None) -> dict[str, Path]:
    """Build PenstockTurbine.fmu, GovernorServo.fmu and Shafting.fmu into ``out_dir``.

    Returns the paths by block name. The files are written to a temporary name and renamed, so
    a reader never sees a half-written FMU.
    """
    from pythonfmu.builder import FmuBuilder

    out = Path(out_dir) if out_dir is not None else default_fmu_dir()
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    with tempfile.TemporaryDirectory(prefix="hydrocosim_build_") as tmp:
        stage = Path(tmp)
        package = _stage_package(stage / "package")
        for block, slave in BLOCK_SLAVES.items():
            script = stage / slave
            shutil.copy2(SLAVE_DIR / slave, script)
            built = FmuBuilder.build_FMU(script, dest=stage / "out", project_files=[package])
            final = out / f"{block}.fmu"
            partial = out / f".{block}.fmu.partial"
            shutil.copy2(built, partial)
            os.replace(partial, final)
            paths[block] = final
    (out / "SOURCE_HASH").write_text(source_hash() + "\n")
    return paths


def ensure_fmus(out_dir: Path | str | None = None) -> dict[str, Path]:
    """Paths of FMUs built from the current sources, building them first if missing or stale."""
    out = Path(out_dir) if out_dir is not None else default_fmu_dir()
    paths = {block: out / f"{block}.fmu" for block in BLOCK_SLAVES}
    stamp = out / "SOURCE_HASH"
    fresh = stamp.exists() and stamp.read_text().strip() == source_hash()
    if fresh and all(p.exists() for p in paths.values()):
        return paths
    return build_fmus(out)
