"""Parameter sweeps: a grid or a Latin hypercube sample of inputs over one base scenario."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import ScenarioError
from ..unit.scenario import ScenarioLike
from .dataset import RunStore
from .engine import DEFAULT_WORKER_TIMEOUT, Engine
from .inputs import Range, grid_design, lhs_design, parse_vary, scenario_digest
from .metrics import check_metrics
from .study import columns_of, load_base, make_tasks, metric_list, prepare_fmus, run_missing

VarySpec = str | Sequence[float] | tuple[float, float, int] | tuple[float, float] | Range
"""How one input varies: ``"START:STOP:N"``, ``(start, stop, n)``, ``(start, stop)`` (for
sampling) or a list of values."""


def to_range(name: str, spec: VarySpec, sampling: bool) -> Range:
    """A :class:`Range` from a name and any :data:`VarySpec`."""
    if isinstance(spec, Range):
        return spec
    if isinstance(spec, str):
        return parse_vary(f"{name}={spec}", sampling=sampling)
    values = [float(v) for v in spec]
    if sampling:
        if len(values) != 2:
            raise ScenarioError("vary", name, "with sampling, expected (start, stop)")
        return parse_vary(f"{name}={values[0]!r}:{values[1]!r}", sampling=True)
    if isinstance(spec, tuple) and len(spec) == 3 and float(spec[2]).is_integer():
        return parse_vary(f"{name}={values[0]!r}:{values[1]!r}:{int(spec[2])}")
    return parse_vary(f"{name}=" + ",".join(repr(v) for v in values))


class Sweep:
    """A parameter sweep: one base scenario, inputs varied over a grid or a Latin hypercube.

    Parameters
    ----------
    scenario : str, Path or Scenario
        The base scenario (a file or a :class:`~hydrocosim.unit.scenario.Scenario`).
    vary : mapping
        Input name → how it varies (:data:`VarySpec`): ``{"T_w": (1.5, 2.5, 5), "law.1.opening":
        [0.5, 0.6, 0.7]}``. Names: catalogue parameters, ``step``/``coupling.step``,
        ``law.K.time``, ``law.K.opening``, ``load.change`` and other scalar scenario fields
        (:mod:`hydrocosim.studies.inputs`).
    metrics : sequence of str, optional
        Summary keys to keep besides the defaults (every key of the ``--json`` record and the
        guarantee rises and margins).
    sample : int, optional
        Draw this many points of a Latin hypercube over the ranges instead of the grid
        (each range then ``(start, stop)``).
    seed : int, optional
        Seed of the sample.
    overrides : mapping, optional
        Dotted fields set on the base scenario first (``{"scenario.end_time": 10.0}``).

    Examples
    --------
    >>> study = Sweep("scenarios/closure/fit5/case-1.1.toml",
    ...               vary={"T_w": (1.5, 2.5, 3)})                          # doctest: +SKIP
    >>> frame = study.run(jobs=2)                                           # doctest: +SKIP
    >>> frame[["T_w", "speed_max", "head_max"]]                              # doctest: +SKIP
    """

    kind = "sweep"

    def __init__(
        self,
        scenario: ScenarioLike,
        vary: Mapping[str, VarySpec] | Sequence[Range],
        metrics: Sequence[str] | None = None,
        *,
        sample: int | None = None,
        seed: int | None = None,
        overrides: Mapping[str, Any] | None = None,
    ) -> None:
        self.base, self.scenario_file = load_base(scenario, overrides)
        sampling = sample is not None
        if isinstance(vary, Mapping):
            self.ranges = [to_range(n, s, sampling) for n, s in vary.items()]
        else:
            self.ranges = list(vary)
        if not self.ranges:
            raise ScenarioError("command line", "--vary", "expected at least one NAME=...")
        self.sample = sample
        self.seed = seed
        check_metrics(list(metrics or ()), self.base)
        self.metrics = metric_list(metrics)
        self.points = (
            lhs_design(self.ranges, sample, seed)
            if sample is not None
            else grid_design(self.ranges)
        )
        """The design: one input mapping per run."""
        name = self.scenario_file or "<scenario>"
        self.tasks = make_tasks(self.base, self.points, self.metrics, name=name)
        """One task per distinct point, validated."""
        self.files: dict[str, Path] = {}
        """Files written by the last :meth:`run` with ``out``."""

    @property
    def input_names(self) -> list[str]:
        """Canonical names of the varied inputs, in order."""
        return [r.name for r in self.ranges]

    def manifest(self) -> dict[str, Any]:
        """What the study is (``study.json``)."""
        identity = {
            "ranges": [r.to_json() for r in self.ranges],
            "sample": self.sample,
            "seed": self.seed,
            "metrics": list(self.metrics),
        }
        from ..results import package_versions

        return {
            "kind": self.kind,
            "scenario": self.scenario_file,
            "base_digest": scenario_digest(self.base),
            "identity": identity,
            "runs": len(self.tasks),
            "columns": columns_of(self.input_names, self.metrics),
            "base": self.base.model_dump(mode="json"),
            "versions": package_versions(),
        }

    def store(self, out: Path | str | None, echo: Any = None) -> RunStore:
        """The store of this study's rows (in ``out``, or in memory)."""
        m = self.manifest()
        return RunStore(Path(out) if out is not None else None, m, m["columns"], echo)

    def run(
        self,
        client: Any = None,
        *,
        out: Path | str | None = None,
        resume: bool = False,
        jobs: int | None = None,
        progress: bool = True,
        plots: bool = True,
        timeout: float = 10.0,
        echo: Any = None,
        worker_timeout: float = DEFAULT_WORKER_TIMEOUT,
        debug: bool = False,
    ) -> pd.DataFrame:
        """Run the sweep and return one row per run (design order).

        Parameters
        ----------
        client : distributed.Client or str, optional
            A Dask client or a scheduler address; default a local cluster of ``jobs``
            worker processes.
        out : path, optional
            Study folder: rows are stored there as runs finish (``runs/``), then
            ``results.parquet``, ``results.csv`` and the plots.
        resume : bool
            Continue the study stored in ``out``: run only the rows that are missing.
        jobs : int, optional
            Worker processes of the local cluster (at most one per CPU and per run).
        progress : bool
            Show a progress bar.
        plots : bool
            Write plots into ``out``.
        timeout : float
            Seconds to wait for a scheduler given by address.
        echo : callable, optional
            Where progress lines go (default stderr).
        worker_timeout : float
            Seconds without a worker (or the scheduler) before the study stops
            (:class:`~hydrocosim.studies.engine.StudyStopped`).
        debug : bool
            Show Dask's log messages and tracebacks.

        Returns
        -------
        pandas.DataFrame
            ``run_id``, ``index``, the inputs, the metrics, ``status``, ``error``,
            ``wall_s``, ``worker``, ``session``, ``finished``.
        """
        store = self.store(out, echo)
        engine = Engine(
            client, jobs=jobs, progress=progress, timeout=timeout, echo=echo,
            runs=len(self.tasks), worker_timeout=worker_timeout, debug=debug,
        )  # fmt: skip
        with store.locked(resume):
            prepare_fmus([t.scenario for t in self.tasks])
            with engine as eng:
                store.open(resume)
                frame = run_missing(eng, store, self.tasks, echo=eng.echo)
            if out is not None:
                self.files = store.consolidate()
                if plots:
                    from .plots import sweep_plots

                    self.files.update(sweep_plots(frame, self.input_names, Path(out) / "plots"))
        return frame
