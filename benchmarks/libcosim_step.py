"""libcosimpy stepping N copies of a trivial FMU in a ring (y_i -> u_{i+1}), for
``benchmarks/run.py``: prints one JSON line ``{"us_per_step": ..., "us_per_fmu_step": ...}``.

Run in its own process, so that a libcosimpy that is missing, fails or crashes costs the
benchmark nothing but this figure:

    python benchmarks/libcosim_step.py FMU N STEPS [REPEAT]
"""

from __future__ import annotations

import json
import sys
import time

from libcosimpy.CosimExecution import CosimExecution  # first: its absence is the reason
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimSlave import CosimLocalSlave

STEP_NS = 10_000_000  # 10 ms, libcosim counts time in ns


def step_time(fmu: str, n: int, steps: int) -> float:
    """Seconds libcosim takes for ``steps`` fixed steps of ``n`` ring-connected FMUs."""
    ex = CosimExecution.from_step_size(STEP_NS)
    index = [
        ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name=f"b{i}")) for i in range(n)
    ]
    variables = {v.name.decode(): v.reference for v in ex.slave_variables(index[0])}
    for i in range(n):
        status = ex.connect_real_variables(
            index[i], variables["y"], index[(i + 1) % n], variables["u"]
        )
        if status != 0:  # the C status: 0 is success
            raise RuntimeError("libcosim refused the connection y -> u")
    if not ex.step(1):  # initialisation and the first step, not timed
        raise RuntimeError("libcosim failed the first step")
    t0 = time.perf_counter()
    if not ex.step(steps):
        raise RuntimeError(f"libcosim failed within {steps} steps")
    return time.perf_counter() - t0


def main(argv: list[str]) -> int:
    fmu, n, steps = argv[0], int(argv[1]), int(argv[2])
    repeat = int(argv[3]) if len(argv) > 3 else 3
    log_output_level(CosimLogLevel.ERROR)
    best = min(step_time(fmu, n, steps) for _ in range(repeat))
    print(
        json.dumps({"us_per_step": best / steps * 1e6, "us_per_fmu_step": best / steps / n * 1e6})
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
