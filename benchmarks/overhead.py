"""Master overhead per communication step per FMU, on trivial FMUs (``trivial_fmu``).

Three ways to step N ring-connected copies (y_i -> u_{i+1}) of one trivial FMU:

* ``ours``: the project's master (:class:`~hydrocosim.cosim.execution.Execution`, Jacobi, every
  output recorded by the observer), timed as the difference of a long and a short run so that
  loading and initialisation cancel out;
* ``raw fmpy``: the three calls a master cannot avoid per FMU and step — ``fmi2GetReal``,
  ``fmi2SetReal`` (one value each) and ``fmi2DoStep`` — through fmpy's API, in a bare loop;
  ``raw ctypes`` is the same through fmpy's ctypes functions directly (what our adapter does);
* ``libcosim``: libcosimpy's fixed-step execution (``benchmarks/libcosim_step.py``, in its own
  process), ``step(n)`` in one call, no observer.

The master overhead is ours − raw fmpy, per FMU and step.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import trivial_fmu
from framework import Context, Row, Section, Target, fmt, ratio

STEP = 0.01
HERE = Path(__file__).resolve().parent


def _best(fn: Callable[[], float], repeat: int) -> float:
    return min(fn() for _ in range(repeat))


def ours_us(fmu: Path, n: int, steps: int, repeat: int = 5) -> float:
    """Our master: µs per FMU per step."""
    from hydrocosim.cosim.algorithms import JacobiAlgorithm
    from hydrocosim.cosim.connections import Connection
    from hydrocosim.cosim.execution import Execution
    from hydrocosim.cosim.simulators import FMUSimulator

    def run(nsteps: int) -> float:
        sims = {f"b{i}": FMUSimulator(f"b{i}", fmu) for i in range(n)}
        conns = [Connection.parse(f"b{i}.y", f"b{(i + 1) % n}.u") for i in range(n)]
        ex = Execution(
            sims, conns, JacobiAlgorithm(list(sims)), start=0.0, stop=nsteps * STEP, step=STEP
        )
        t0 = time.perf_counter()
        result = ex.run()
        wall = time.perf_counter() - t0
        if not result.complete:
            raise RuntimeError(f"trivial run failed: {result.message}")
        return wall

    short = max(steps // 10, 1)
    run(short)  # warm-up: the first load of an FMU kind costs more
    return (
        (_best(lambda: run(steps), repeat) - _best(lambda: run(short), repeat))
        / (steps - short)
        / n
        * 1e6
    )


def raw_us(fmu: Path, n: int, steps: int, repeat: int = 5, direct: bool = False) -> float:
    """The unavoidable FMI calls in a bare loop: µs per FMU per step (``direct``: fmpy's
    ctypes functions without fmpy's per-call wrapper)."""
    from hydrocosim.cosim.simulators import FMUSimulator

    sims = [FMUSimulator(f"b{i}", fmu) for i in range(n)]
    try:
        calls = []
        for s in sims:
            s.bind(["u"], ["y"])
            s.setup(0.0, steps * STEP, {})
            s.exit_initialization()
            f = s._fmu
            if direct:
                get, put, step = (
                    f._functions[k] for k in ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")
                )
            else:
                get, put, step = f.fmi2GetReal, f.fmi2SetReal, f.fmi2DoStep
            calls.append((get, put, step, f.component, s._out_vr, s._in_vr, s._out_c, s._in_c))

        def loop() -> float:
            t0 = time.perf_counter()
            for k in range(steps):
                t = k * STEP
                for get, put, step, c, ovr, ivr, oc, ic in calls:
                    get(c, ovr, 1, oc)
                    put(c, ivr, 1, ic)
                    step(c, t, STEP, 1)
            return time.perf_counter() - t0

        return _best(loop, repeat) / steps / n * 1e6
    finally:
        for s in sims:
            s.close()


def _spinners(count: int, seconds: float) -> list[subprocess.Popen]:
    """``count`` processes that keep a core busy for ``seconds``."""
    code = f"import time\nt = time.time()\nwhile time.time() - t < {seconds}: pass"
    return [subprocess.Popen([sys.executable, "-c", code]) for _ in range(count)]


def libcosim_us(
    fmu: Path,
    n: int,
    steps: int,
    repeat: int = 3,
    runs: int = 2,
    python: str = sys.executable,
    timeout: float = 300.0,
) -> tuple[float | None, str | None, dict[str, list[float]]]:
    """libcosimpy: (µs per FMU per step, None, every run's figure), or (None, why not, {}).

    libcosim hands every step to a worker thread; on an idle virtual machine waking that
    thread's core costs several times the step itself, while with the other cores busy the
    hand-over is quick. So ``runs`` processes (each the best of ``repeat``) run on the machine
    as it is and ``runs`` more with the other cores kept busy by spinning processes, and the
    best of all is libcosim's figure (its best case, the conservative one for a comparison).
    """
    cmd = [python, str(HERE / "libcosim_step.py"), str(fmu), str(n), str(steps), str(repeat)]
    figures: dict[str, list[float]] = {"idle": [], "busy": []}
    for mode in ("idle", "busy"):
        spin = _spinners(max((os.cpu_count() or 1) - 1, 0), timeout) if mode == "busy" else []
        try:
            for _ in range(runs):
                try:
                    proc = subprocess.run(
                        cmd, capture_output=True, text=True, timeout=timeout, check=False
                    )
                except (OSError, subprocess.TimeoutExpired) as exc:
                    return None, f"{type(exc).__name__}: {exc}", {}
                if proc.returncode != 0:
                    lines = [
                        ln
                        for ln in proc.stderr.splitlines()
                        if ln.strip() and not ln.startswith("[")
                    ]
                    reason = lines[-1].strip() if lines else f"exit status {proc.returncode}"
                    return None, f"libcosimpy failed ({reason})", {}
                try:
                    figures[mode].append(
                        float(json.loads(proc.stdout.strip().splitlines()[-1])["us_per_fmu_step"])
                    )
                except (ValueError, KeyError, IndexError) as exc:
                    return None, f"unreadable libcosimpy output ({exc})", {}
        finally:
            for p in spin:
                p.kill()
                p.wait()
    return min(figures["idle"] + figures["busy"]), None, figures


def measure(
    fmus: dict[str, Path], n: int, steps: int, repeat: int, with_libcosim: bool = True
) -> dict[str, dict[str, float | str | None]]:
    """Every figure per FMU kind (``c``, ``pythonfmu``)."""
    out: dict[str, dict[str, float | str | None]] = {}
    for kind, fmu in fmus.items():
        row: dict[str, float | str | None] = {
            "raw_fmpy_us": raw_us(fmu, n, steps, repeat),
            "raw_ctypes_us": raw_us(fmu, n, steps, repeat, direct=True),
            "ours_us": ours_us(fmu, n, steps, repeat),
        }
        row["overhead_us"] = row["ours_us"] - row["raw_fmpy_us"]  # type: ignore[operator]
        if with_libcosim:
            lc, why, runs = libcosim_us(fmu, n, steps)
        else:
            lc, why, runs = None, "not measured (--no-libcosim)", {}
        row["libcosim_us"], row["libcosim_note"], row["libcosim_runs_us"] = lc, why, runs
        out[kind] = row
    return out


# -- (a) master overhead on trivial FMUs ---------------------------------------------------------
def measure_overhead(ctx: Context) -> None:
    res, args, tmp = ctx.res, ctx.args, ctx.tmp
    fmus = {"c": None, "pythonfmu": trivial_fmu.build_python_fmu(tmp / "fmus")}
    try:
        fmus["c"] = trivial_fmu.build_c_fmu(tmp / "fmus")
    except RuntimeError as exc:
        print(f"no C trivial FMU: {exc}", file=sys.stderr)
    measured = measure(
        {k: v for k, v in fmus.items() if v is not None},
        args.fmus,
        ctx.steps,
        ctx.repeat,
        not args.no_libcosim,
    )
    empty = {
        k: None for k in ("raw_fmpy_us", "raw_ctypes_us", "ours_us", "overhead_us", "libcosim_us")
    } | {"libcosim_runs_us": {}}
    ov = {
        k: measured.get(k, {**empty, "libcosim_note": "no C compiler"}) for k in ("c", "pythonfmu")
    }
    res["overhead"] = ov
    res["overhead_us_per_fmu_step"] = ov["c"]["overhead_us"]
    res["overhead_us_per_fmu_step_pythonfmu"] = ov["pythonfmu"]["overhead_us"]
    res["libcosim_available"] = (
        ov["c"]["libcosim_us"] is not None or ov["pythonfmu"]["libcosim_us"] is not None
    )
    res["libcosim_reason"] = ov["c"]["libcosim_note"] or ov["pythonfmu"]["libcosim_note"]
    res["libcosim_ratio"] = ratio(ov["c"]["libcosim_us"], ov["c"]["ours_us"])
    res["libcosim_ratio_pythonfmu"] = ratio(
        ov["pythonfmu"]["libcosim_us"], ov["pythonfmu"]["ours_us"]
    )
    # libcosim's own overhead: its total less the FMU's intrinsic cost (~0 for the C FMU; for
    # pythonfmu the host-side cost of its calls, raw pythonfmu - raw C through fmpy)
    intrinsic = (
        None
        if ov["c"]["raw_fmpy_us"] is None
        else ov["pythonfmu"]["raw_fmpy_us"] - ov["c"]["raw_fmpy_us"]
    )
    lc_py = ov["pythonfmu"]["libcosim_us"]
    res["libcosim_overhead_ratio"] = ratio(ov["c"]["libcosim_us"], ov["c"]["overhead_us"])
    res["libcosim_overhead_ratio_pythonfmu"] = ratio(
        None if lc_py is None or intrinsic is None else lc_py - intrinsic,
        ov["pythonfmu"]["overhead_us"],
    )


def rows_overhead(res: dict[str, Any]) -> list[Row]:
    ov = res.get("overhead")
    if not ov:
        return []
    n = res["config"]["fmus"]
    rows: list[Row] = [
        (f"(a) trivial FMUs, {n} in a ring, µs per FMU per step", "C FMU", "pythonfmu")
    ]
    for label, key in (
        ("raw fmpy calls (get+set+doStep)", "raw_fmpy_us"),
        ("raw ctypes calls (same, no fmpy wrapper)", "raw_ctypes_us"),
        ("our master, total", "ours_us"),
        ("our master overhead (total - raw fmpy)", "overhead_us"),
        ("libcosimpy, total (best run)", "libcosim_us"),
    ):
        rows.append((label, fmt(ov["c"][key]), fmt(ov["pythonfmu"][key])))
    for mode, label in (("idle", "other cores idle"), ("busy", "other cores busy")):
        runs = [
            " ".join(f"{v:.3g}" for v in ov[k].get("libcosim_runs_us", {}).get(mode, []))
            for k in ("c", "pythonfmu")
        ]
        rows.append((f"  libcosimpy, {label} (each process)", runs[0], runs[1]))
    rows.append(
        (
            "libcosim / ours, total per step",
            fmt(res["libcosim_ratio"]),
            fmt(res["libcosim_ratio_pythonfmu"]),
        )
    )
    rows.append(
        (
            "libcosim / our overhead",
            fmt(res["libcosim_overhead_ratio"]),
            fmt(res["libcosim_overhead_ratio_pythonfmu"]),
        )
    )
    for kind in ("c", "pythonfmu"):
        if ov[kind]["libcosim_note"]:
            rows.append((f"  libcosim ({kind})", ov[kind]["libcosim_note"], ""))
    return rows


SECTION = Section(
    "overhead",
    "(a) master overhead on trivial FMUs",
    measure_overhead,
    rows_overhead,
    (
        Target(
            "overhead <= 10 µs/FMU/step (C FMU)",
            "overhead_us_per_fmu_step",
            lambda v: v <= 10.0,
        ),
        Target(
            "libcosim overhead >= 5x ours (C FMU)",
            "libcosim_overhead_ratio",
            lambda v: v >= 5.0,
        ),
        Target(
            "libcosim overhead >= 5x ours (pythonfmu)",
            "libcosim_overhead_ratio_pythonfmu",
            lambda v: v >= 5.0,
        ),
    ),
)
