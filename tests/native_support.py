"""Helpers of the native-FMU tests: the kernel as a test-only shared library (ctypes), the C host
program (tests/native_host/host.c) and a run protocol that the host and fmpy carry out alike."""

from __future__ import annotations

import atexit
import ctypes
import os
import shutil
import subprocess
import zipfile
from dataclasses import astuple, dataclass, field
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from hydrocosim.fmus.physics.turbine import PARAMETER_NAMES as RUNNER_PARAMETERS
from hydrocosim.fmus.physics.turbine import SurfaceCluster

HERE = Path(__file__).resolve().parent
HOST_SOURCE = HERE / "native_host" / "host.c"

SANITIZE = os.environ.get("HYDROCOSIM_TEST_SANITIZE") == "1"
"""``HYDROCOSIM_TEST_SANITIZE=1`` (``.ci/run``): the C host and every FMU binary it runs are
compiled with AddressSanitizer and UndefinedBehaviorSanitizer (the FMU's binary rebuilt from
its own ``sources/``), and any report of theirs fails the test."""
SANITIZE_FLAGS = (
    "-fsanitize=address,undefined",
    "-fno-sanitize-recover=all",
    "-fno-omit-frame-pointer",
    "-g",
)
SANITIZER_ENV = {
    "ASAN_OPTIONS": "detect_leaks=1:exitcode=99",
    "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=98",
}
SANITIZER_REPORTS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:")

D = ctypes.c_double
MOC_MAX_REACHES = 10000
"""HC_MOC_MAX_REACHES of the kernel (limits.moc_reaches; a test holds them equal)."""


class HcError(ctypes.Structure):
    """The kernel's HcError."""

    _fields_ = (("code", ctypes.c_int), ("message", ctypes.c_char * 512))


class HcSurfaceCluster(ctypes.Structure):
    """The kernel's HcSurfaceCluster (turbine.SurfaceCluster, fields in its order)."""

    _fields_ = tuple((name, D) for name in RUNNER_PARAMETERS)

    @classmethod
    def of(cls, runner: SurfaceCluster) -> HcSurfaceCluster:
        """The kernel's struct of a Python runner."""
        return cls(*astuple(runner))


OTHER_RUNNER = SurfaceCluster(
    e_x1=-0.21,
    e_x0=-0.42,
    e_h1=1.4,
    c_y1=1.7,
    c_y2=1.05,
    c_y3=0.52,
    c_yx=0.45,
    y_b1=0.5,
    y_b2=0.8,
    e_qx=-0.12,
    e_qy0=1.52,
    e_qy1=-0.8,
    e_qh0=0.2,
    e_qh1=0.35,
)
"""A runner other than the paper's (every coefficient changed, steady per-unit rated point:
1.52 - 0.8/2 - 0.12 = 1), for the native = Python checks of non-default coefficients."""


class HcTurbine(ctypes.Structure):
    """The kernel's HcTurbine (the rigid block; the elastic one's region state)."""

    _fields_ = (
        ("runner", HcSurfaceCluster),
        ("T_w", D),
        ("per_unit", ctypes.c_int),
        ("flow", D),
        ("offset", D),
        ("region_opening", D),
        ("region_speed", D),
    )


TANK_PARAMETERS = (
    "reservoir_level",
    "tunnel_inertance",
    "tunnel_loss",
    "tank_area",
    "throttle_loss",
    "level_min",
    "level_max",
)
TANK_STATE = ("tunnel_flow", "level", "tank_flow", "junction_head")


class HcTankParameters(ctypes.Structure):
    """The kernel's HcTankParameters (surge_tank.SurgeTankParameters)."""

    _fields_ = tuple((name, D) for name in TANK_PARAMETERS)


class HcTankState(ctypes.Structure):
    """The kernel's HcTankState (surge_tank.SurgeTankState)."""

    _fields_ = tuple((name, D) for name in TANK_STATE)


class HcElastic(ctypes.Structure):
    """The kernel's HcElastic (elastic.ElasticPenstockTurbineModel)."""

    _fields_ = (
        ("T_w", D),
        ("L_p", D),
        ("a_p", D),
        ("f_p", D),
        ("N_p", ctypes.c_int),
        ("H_r", D),
        ("Q_r", D),
        ("surge_tank", ctypes.c_int),
        ("L_t", D),
        ("D_t", D),
        ("f_t", D),
        ("A_s", D),
        ("k_s", D),
        ("z_max", D),
        ("z_min", D),
        ("moc_step", D),
        ("per_unit", ctypes.c_int),
        ("dt", D),
        ("B", D),
        ("R", D),
        ("reservoir_level", D),
        ("tank_params", HcTankParameters),
        ("region", HcTurbine),
        ("start_time", D),
        ("time", D),
        ("level_index", ctypes.c_longlong),
        ("c_plus", D),
        ("tank", HcTankState),
        ("H", D * (MOC_MAX_REACHES + 1)),
        ("Q", D * (MOC_MAX_REACHES + 1)),
        ("H_next", D * (MOC_MAX_REACHES + 1)),
        ("Q_next", D * (MOC_MAX_REACHES + 1)),
    )


def fmi_headers() -> Path:
    """fmpy's folder of the FMI 2.0 and 3.0 headers."""
    from hydrocosim.fmus.native.build import fmi_header_dir

    return fmi_header_dir()


def compile_kernel(folder: Path) -> ctypes.CDLL:
    """The physics kernel alone (fmus/native/c/hc_*.c) as a shared library, built with the
    FMUs' floating-point flags and its functions exported."""
    from hydrocosim.fmus.native import generate
    from hydrocosim.fmus.native.build import CFLAGS, SOURCE_DIR, host_compiler

    sources = sorted(str(p) for p in SOURCE_DIR.glob("hc_*.c"))
    library = folder / "libhc_kernel.so"
    (folder / generate.LIMITS_HEADER).write_text(generate.limits_header())
    command = [host_compiler(), "-shared", "-fPIC", "-DHC_KERNEL_EXPORT", *CFLAGS, f"-I{folder}"]
    subprocess.run([*command, "-o", str(library), *sources, "-lm"], check=True)
    return ctypes.CDLL(str(library))


def compile_host(folder: Path, compiler: str | None = None, exe: str = "host") -> Path:
    """tests/native_host/host.c compiled with ``compiler`` (default: the system's)."""
    from hydrocosim.fmus.native.build import host_compiler

    cc = compiler or host_compiler()
    out = folder / exe
    libs = [] if exe.endswith(".exe") else ["-ldl"]
    command = [cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{fmi_headers()}"]
    if SANITIZE and compiler is None:
        command += SANITIZE_FLAGS
    subprocess.run([*command, "-o", str(out), str(HOST_SOURCE), *libs], check=True)
    return out


@dataclass
class Protocol:
    """What a host does with an FMU: parameters before initialisation, inputs that change at
    given times, the outputs printed after initialisation and after every step."""

    stop: float
    step: float
    reals: dict[str, float] = field(default_factory=dict)
    booleans: dict[str, bool] = field(default_factory=dict)
    strings: dict[str, str] = field(default_factory=dict)
    integers: dict[str, int] = field(default_factory=dict)
    """Integer and Enumeration parameters (a choice by its value: ``mode`` 2 is law)."""
    arrays: dict[str, list[float]] = field(default_factory=dict)
    """Real array parameters: their first elements (the rest keep their start values); FMI
    2.0 sets them element by element, FMI 3.0 whole."""
    inputs: list[tuple[str, float, float]] = field(default_factory=list)
    """(name, time [s], value): the input takes the value at the first point t >= time."""
    outputs: list[str] = field(default_factory=list)
    save: float | None = None
    """Save the FMU state at this time ..."""
    restore: float | None = None
    """... and restore it once at this one."""
    reload: float | None = None
    """Serialise the state at this time, apply ``patches``, deserialise and set it."""
    patches: list[tuple[int, bytes]] = field(default_factory=list)
    """(offset, bytes) written into the serialised state before it is read back."""
    foreign: float | None = None
    """Get the FMU state at this time into a buffer that is not one of the FMU's states."""
    start: float = 0.0
    """The experiment's start time (the grid starts there)."""
    odd_step: tuple[float, float] | None = None
    """(time, step): at that time one doStep of this size instead of ``step``."""


@dataclass
class HostRun:
    """What the host printed."""

    returncode: int
    rows: np.ndarray
    """Time and outputs, one row per communication point."""
    logs: list[str]
    fails: list[str]
    restored: int
    """Row index at which the state was restored (-1: never)."""
    state_size: int = -1
    """Size of the serialised state of a ``reload`` (-1: none)."""
    reloaded: bool = False
    """The patched state was read back and set."""


def extract(fmu: Path, folder: Path) -> Path:
    """Unzip ``fmu`` into ``folder/<stem>`` (once); with :data:`SANITIZE`, its Linux binary
    rebuilt from its ``sources/`` with the sanitizers."""
    out = folder / f"{fmu.stem}-{fmu.parent.name}"
    if not out.exists():
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(out)
        if SANITIZE:
            sanitized_binary(out)
    return out


_SANITIZED: dict[str, Path] = {}
"""Sanitized binaries by the digest of the sources they were compiled from (once a session)."""


def sanitized_binary(unzipped: Path) -> Path:
    """Compile an extracted native FMU's ``sources/`` with :data:`SANITIZE_FLAGS` in place of
    its Linux binary (compiled once per session for the same sources)."""
    import hashlib
    import tempfile

    from hydrocosim.fmus.native.build import CFLAGS, host_compiler

    md = read_model_description(str(unzipped / "modelDescription.xml"))
    fmi3 = md.fmiVersion.startswith("3")
    name = md.coSimulation.modelIdentifier
    library = unzipped / "binaries" / ("x86_64-linux" if fmi3 else "linux64") / f"{name}.so"
    sources = sorted((unzipped / "sources").iterdir())
    digest = hashlib.sha256(b"".join(p.name.encode() + p.read_bytes() for p in sources))
    key = digest.hexdigest()
    if key not in _SANITIZED:
        out = Path(tempfile.mkdtemp(prefix="hydrocosim-sanitized-")) / library.name
        c_files = [str(p) for p in sources if p.suffix == ".c"]
        command = [host_compiler(), "-shared", "-fPIC", "-fvisibility=hidden", *CFLAGS]
        command += [*SANITIZE_FLAGS, f"-DFMI_VERSION={3 if fmi3 else 2}"]
        command += [f"-I{unzipped / 'sources'}", "-o", str(out), *c_files, "-lm"]
        subprocess.run(command, check=True, capture_output=True)
        _SANITIZED[key] = out
        atexit.register(shutil.rmtree, out.parent, ignore_errors=True)
    shutil.copyfile(_SANITIZED[key], library)
    return library


def host_arguments(fmu: Path, unzipped: Path, p: Protocol, platform: str) -> list[str]:
    """The host's command-line arguments (after the executable) for protocol ``p``."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    version = int(md.fmiVersion[0])
    token = md.guid if version == 2 else md.instantiationToken
    suffix = ".dll" if "win" in platform else ".so"
    library = unzipped / "binaries" / platform / f"{md.coSimulation.modelIdentifier}{suffix}"
    args = [str(version), str(library), token, repr(p.stop), repr(p.step)]
    args += [f"r:{vr[n]}={v!r}" for n, v in p.reals.items()]
    args += [f"b:{vr[n]}={int(v)}" for n, v in p.booleans.items()]
    args += [f"s:{vr[n]}={v}" for n, v in p.strings.items()]
    types = {v.name: v.type for v in md.modelVariables}
    args += [
        f"{'e' if types[n] == 'Enumeration' else 'n'}:{vr[n]}={v}" for n, v in p.integers.items()
    ]
    for n, values in p.arrays.items():
        if version == 2:
            args += [f"r:{vr[f'{n}[{i}]']}={x!r}" for i, x in enumerate(values, start=1)]
        else:
            args.append(f"a:{vr[n]}=" + ",".join(repr(float(x)) for x in full_array(md, n, values)))
    args += [f"i:{vr[n]}@{t!r}={v!r}" for n, t, v in p.inputs]
    args += [f"o:{vr[n]}" for n in p.outputs]
    if p.save is not None:
        args.append(f"save@{p.save!r}")
    if p.restore is not None:
        args.append(f"restore@{p.restore!r}")
    if p.reload is not None:
        args.append(f"reload@{p.reload!r}")
    args += [f"patch:{offset}={data.hex()}" for offset, data in p.patches]
    if p.foreign is not None:
        args.append(f"foreign@{p.foreign!r}")
    if p.start != 0.0:
        args.append(f"start={p.start!r}")
    if p.odd_step is not None:
        args.append(f"stepsize@{p.odd_step[0]!r}={p.odd_step[1]!r}")
    return args


def full_array(md, name: str, values) -> list[float]:
    """FMI 3.0 array ``name`` of model description ``md`` with ``values`` as its first
    elements and its start values after them."""
    start = next(v.start for v in md.modelVariables if v.name == name)
    out = [float(x) for x in start.split()]
    out[: len(values)] = [float(x) for x in values]
    return out


def parse_host_output(returncode: int, text: str) -> HostRun:
    rows, logs, fails, restored = [], [], [], -1
    state_size, reloaded = -1, False
    for line in text.splitlines():
        if line.startswith("ROW "):
            rows.append([float(x) for x in line.split()[1:]])
        elif line.startswith("LOG "):
            logs.append(line[4:])
        elif line.startswith("FAIL "):
            fails.append(line[5:])
        elif line == "RESTORED":
            restored = len(rows)
        elif line.startswith("STATE "):
            state_size = int(line.split()[1])
        elif line == "RELOADED":
            reloaded = True
    return HostRun(returncode, np.array(rows), logs, fails, restored, state_size, reloaded)


def run_host(host: Path, fmu: Path, p: Protocol, folder: Path) -> HostRun:
    """Run the C host on ``fmu`` with an empty environment (no Python, no library path)."""
    md = read_model_description(str(fmu))
    platform = "linux64" if md.fmiVersion.startswith("2") else "x86_64-linux"
    args = host_arguments(fmu, extract(fmu, folder), p, platform)
    done = subprocess.run(
        [str(host), *args],
        env=SANITIZER_ENV if SANITIZE else {},
        capture_output=True,
        text=True,
        timeout=600 if SANITIZE else 120,
        check=False,
    )
    assert done.returncode >= 0, f"host crashed (signal {-done.returncode}): {done.stderr}"
    reports = [r for r in SANITIZER_REPORTS if r in done.stderr]
    assert not reports, f"sanitizer report: {done.stderr[-3000:]}"
    return parse_host_output(done.returncode, done.stdout)


def wine() -> str | None:
    """The wine64 loader, if installed (``apt-get install wine64``)."""
    for name in ("wine64", "wine"):
        if shutil.which(name):
            return shutil.which(name)
    path = Path("/usr/lib/wine/wine64")
    return str(path) if path.is_file() else None


@dataclass
class FmpyRun:
    """What fmpy saw."""

    rows: np.ndarray
    """Time and outputs, one row per communication point reached."""
    failure: tuple[float, int] | None
    """(time, status) of the doStep that failed, if one did."""


def run_fmpy(fmu: Path, p: Protocol) -> FmpyRun:
    """The same protocol carried out by fmpy's FMU2Slave/FMU3Slave (the reference run of a
    pythonfmu FMU in this process): the rows the host would print."""
    import contextlib
    import importlib
    import sys

    from fmpy import extract as fmpy_extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(fmu))
    tool = (md.generationTool or "").lower()
    for name in ("pythonfmu3", "pythonfmu"):  # the host's own, not the FMU's copy
        if tool.startswith(name):
            importlib.import_module(name)
            break
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmi3 = md.fmiVersion.startswith("3")
    unzipped = fmpy_extract(str(fmu))
    cls = FMU3Slave if fmi3 else FMU2Slave
    slave = cls(
        guid=md.guid if not fmi3 else md.instantiationToken,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="fmpy",
    )
    set_real = slave.setFloat64 if fmi3 else slave.setReal
    get_real = slave.getFloat64 if fmi3 else slave.getReal
    slave.instantiate()
    if not fmi3:
        slave.setupExperiment(startTime=0.0, stopTime=p.stop)
    for n, v in p.reals.items():
        set_real([vr[n]], [v])
    for n, v in p.booleans.items():
        slave.setBoolean([vr[n]], [v])
    for n, v in p.strings.items():
        slave.setString([vr[n]], [v])
    types = {v.name: v.type for v in md.modelVariables}
    for n, v in p.integers.items():
        if not fmi3:
            slave.setInteger([vr[n]], [v])
        else:
            (slave.setInt64 if types[n] == "Enumeration" else slave.setInt32)([vr[n]], [v])
    for n, values in p.arrays.items():
        if fmi3:
            set_real([vr[n]], full_array(md, n, values))
        else:
            set_real([vr[f"{n}[{i}]"] for i in range(1, len(values) + 1)], list(values))
    if fmi3:
        slave.enterInitializationMode(startTime=0.0, stopTime=p.stop)
    else:
        slave.enterInitializationMode()
    done = [False] * len(p.inputs)
    rows = []
    failure = None
    n_steps = round(p.stop / p.step)
    try:
        for k in range(n_steps + 1):
            t = k * p.step
            for j, (name, time, value) in enumerate(p.inputs):
                if not done[j] and time <= t + 1e-9:
                    set_real([vr[name]], [value])
                    done[j] = True
            if k == 0:
                slave.exitInitializationMode()
            rows.append([t, *get_real([vr[n] for n in p.outputs])])
            if k == n_steps:
                break
            try:
                slave.doStep(t, p.step)
            except FMICallException as exc:
                failure = (t, exc.status)
                break
    finally:
        with contextlib.suppress(Exception):
            slave.terminate()
        with contextlib.suppress(Exception):
            slave.freeInstance()
        sys.path[:] = [x for x in sys.path if not str(x).startswith(str(unzipped))]
        shutil.rmtree(unzipped, ignore_errors=True)
    return FmpyRun(np.array(rows), failure)
