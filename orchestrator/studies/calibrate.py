"""Calibration: least squares (scipy.optimize.least_squares) of model parameters to target
metrics over several scenarios.

The residual of scenario i and target key k is relative, (simulated − target)/|target|. Each
parameter is fitted as z = ln(p/p₀) (scale-free; every fitted parameter must be positive),
within bounds: the ones given (``--fit NAME=LO:HI``), else the catalogue's range
(``min``/``max``) when it has one, else p₀/10 … 10·p₀. The Jacobian is a forward difference in z
(step :data:`FD_STEP`) whose runs, all scenarios × all parameters, go to the cluster as one
batch; every run is a row of the study's dataset (so a resumed calibration recomputes nothing).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import ScenarioError
from ..unit.scenario import ScenarioLike
from .dataset import RunStore
from .engine import DEFAULT_WORKER_TIMEOUT, Engine, RunTask
from .inputs import canonical_name, run_id, scenario_digest
from .metrics import check_metrics
from .study import columns_of, load_base, make_tasks, metric_list, prepare_fmus, run_missing

FD_STEP = 0.01
"""Forward-difference step of the Jacobian in z = ln(p/p₀) (1 % of the parameter)."""
DEFAULT_SPAN = 10.0
"""Without a catalogue range, a parameter is fitted within [p₀/10, 10·p₀]."""
FAILED_RESIDUAL = 10.0
"""Residual of a run that gave no value (failed, or the metric does not apply)."""


def parse_fit(text: str) -> tuple[str, tuple[float, float] | None]:
    """``NAME`` or ``NAME=LO:HI`` → (canonical name, bounds or ``None``)."""
    name, sep, spec = text.partition("=")
    try:
        canon = canonical_name(name)
    except ScenarioError as exc:
        raise ScenarioError("command line", f"--fit {name.strip()}", exc.expected) from None
    if not sep:
        return canon, None
    lo, sep2, hi = spec.partition(":")
    try:
        if not sep2:
            raise ValueError
        bounds = (float(lo), float(hi))
        if not (0.0 < bounds[0] < bounds[1] < math.inf):
            raise ValueError
    except ValueError:
        raise ScenarioError(
            "command line", f"--fit {canon}", f"expected NAME=LO:HI with 0 < LO < HI, got {spec!r}"
        ) from None
    return canon, bounds


def parse_target(text: str) -> tuple[str, float | str]:
    """``KEY=VALUE`` (a number for every scenario) or ``KEY=paper`` (each scenario's
    ``[paper]`` value of that key)."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError("command line", "--target", f"expected KEY=VALUE, got {text!r}")
    if value.strip().lower() == "paper":
        return key, "paper"
    try:
        v = float(value)
        if not math.isfinite(v) or v == 0.0:
            raise ValueError
    except ValueError:
        raise ScenarioError(
            "command line",
            f"--target {key}",
            f"expected a non-zero number or 'paper', got {value!r}",
        ) from None
    return key, v


def catalogue_range(name: str) -> tuple[float, float] | None:
    """The catalogue's ``min``/``max`` of a parameter, if it states both."""
    from hydrocosim.fmus.physics.parameters import catalogue

    p = catalogue().get(name)
    lo, hi = getattr(p, "min", None), getattr(p, "max", None)
    if lo is None or hi is None:
        return None
    return float(lo), float(hi)


class Calibrate:
    """Least squares of parameters to target metrics (see the module docstring).

    Parameters
    ----------
    scenarios : sequence
        Scenario files or :class:`~hydrocosim.unit.scenario.Scenario` objects.
    fit : sequence or mapping
        Parameter names (``"K_h"``, ``"omega_r=15:25"``), or a mapping name → bounds or
        ``None``.
    targets : mapping
        Summary key → a number (for every scenario) or ``"paper"`` (each scenario's ``[paper]``
        value of the key; a scenario without one has no residual for it).
    max_evaluations : int
        At most this many residual evaluations (least_squares ``max_nfev``).
    sample : int
        First evaluate this many points of a Latin hypercube over the bounds (in z, one
        batch) and start the least squares from the best of them and the start (0: from the
        start). The residuals of amplitude maxima are not smooth in the parameters (a
        resonance passage enters or leaves the window), so a local method alone can stall.
    seed : int, optional
        Seed of the sample.
    overrides : mapping, optional
        Dotted fields set on every scenario first.
    """

    kind = "calibrate"

    def __init__(
        self,
        scenarios: Sequence[ScenarioLike],
        fit: Sequence[str] | Mapping[str, tuple[float, float] | None],
        targets: Mapping[str, float | str],
        *,
        max_evaluations: int = 20,
        sample: int = 0,
        seed: int | None = 1,
        metrics: Sequence[str] | None = None,
        overrides: Mapping[str, Any] | None = None,
    ) -> None:
        from hydrocosim.fmus.physics.parameters import catalogue, parameter_values

        if not scenarios:
            raise ScenarioError("command line", "SCENARIOS", "expected at least one scenario")
        self.bases = [load_base(s, overrides) for s in scenarios]
        if isinstance(fit, Mapping):
            items = [(canonical_name(k), v) for k, v in fit.items()]
        else:
            items = [parse_fit(f) for f in fit]
        if not items:
            raise ScenarioError("command line", "--fit", "expected at least one NAME")
        cat = catalogue()
        self.names = [n for n, _ in items]
        self.start: list[float] = []
        self.bounds: list[tuple[float, float]] = []
        self.bound_source: list[str] = []
        for name, given in items:
            if name not in cat:
                raise ScenarioError(
                    "command line", f"--fit {name}", "expected a catalogue parameter"
                )
            base0 = self.bases[0][0]

            p0 = float(
                base0.parameters.get(name, parameter_values(base0.scenario.parameter_set)[name])
            )
            if not p0 > 0.0:
                raise ScenarioError(
                    "command line", f"--fit {name}", f"expected a positive parameter, it is {p0}"
                )
            rng, source = given, "given"
            if rng is None:
                rng, source = catalogue_range(name), "catalogue"
                if rng is not None and not rng[0] > 0.0:
                    # a range that admits 0 (a force scale that may vanish): fitted in
                    # ln(p/p0), the search needs a positive lower bound, p0/10 at most
                    rng = (p0 / DEFAULT_SPAN, min(rng[1], p0 * DEFAULT_SPAN))
                    source = f"catalogue, from p0/{DEFAULT_SPAN:g}"
            if rng is None:
                rng, source = (p0 / DEFAULT_SPAN, p0 * DEFAULT_SPAN), f"x/÷{DEFAULT_SPAN:g}"
            if not rng[0] <= p0 <= rng[1]:
                raise ScenarioError(
                    "command line", f"--fit {name}", f"expected bounds around the start {p0:g}"
                )
            self.start.append(p0)
            self.bounds.append((float(rng[0]), float(rng[1])))
            self.bound_source.append(source)
        if not targets:
            raise ScenarioError("command line", "--target", "expected at least one KEY=VALUE")
        self.targets = dict(targets)
        base = self.bases[0][0]
        check_metrics(list(self.targets), base, "--target", numeric=True)
        check_metrics(list(metrics or ()), base)
        self.table = self._target_table()
        self.max_evaluations = max_evaluations
        self.sample, self.seed = int(sample), seed
        self.metrics = metric_list([*(metrics or ()), *self.targets])
        self.history: list[dict[str, Any]] = []
        """One entry per residual evaluation: parameters, cost."""
        self.result: Any = None
        """The scipy ``OptimizeResult`` of the last :meth:`run`."""
        self.files: dict[str, Path] = {}

    def _target_table(self) -> list[tuple[int, str, float]]:
        """(scenario index, key, target) of every residual."""
        table = []
        for i, (s, _file) in enumerate(self.bases):
            paper = s.paper.model_dump()
            for key, value in self.targets.items():
                if value == "paper":
                    v = paper.get(key)
                    if v is None or isinstance(v, bool | str):
                        continue
                    table.append((i, key, float(v)))
                else:
                    table.append((i, key, float(value)))
        if not table:
            raise ScenarioError(
                "command line", "--target", "no scenario has a [paper] value for these keys"
            )
        return table

    def label(self, i: int) -> str:
        """How scenario i is named in the rows and tables."""
        s, file = self.bases[i]
        return Path(file).stem if file else s.scenario.case

    def params(self, z: Sequence[float] | np.ndarray) -> dict[str, float]:
        """Parameter values of z = ln(p/p₀)."""
        return {n: p0 * math.exp(zi) for n, p0, zi in zip(self.names, self.start, z, strict=True)}

    def manifest(self) -> dict[str, Any]:
        """What the study is (``study.json``)."""
        from ..results import package_versions

        identity = {
            "scenarios": [scenario_digest(s) for s, _ in self.bases],
            "fit": self.names,
            "bounds": self.bounds,
            "targets": {k: v for k, v in self.targets.items()},
            "sample": self.sample,
            "seed": self.seed,
        }
        return {
            "kind": self.kind,
            "scenario": [f for _, f in self.bases],
            "base_digest": scenario_digest(self.bases[0][0]),
            "identity": identity,
            "columns": columns_of(
                self.names, self.metrics, [("scenario", "string"), ("evaluation", "int64")]
            ),
            "versions": package_versions(),
        }

    def _evaluate(
        self,
        eng: Engine,
        store: RunStore,
        zs: Sequence[Sequence[float] | np.ndarray],
        label: str,
    ) -> list[pd.DataFrame]:
        """Run every scenario at every z (one batch); one frame of rows per z."""
        tasks: list[RunTask] = []
        groups: list[list[str]] = []
        for z in zs:
            point = self.params(z)
            ids = []
            for i, (base, _file) in enumerate(self.bases):
                t = make_tasks(
                    base,
                    [point],
                    self.metrics,
                    start_index=len(self.history) * 1000 + len(tasks),
                    extra={"scenario": self.label(i), "evaluation": len(self.history)},
                    strict=False,
                )[0]
                tasks.append(t)
                ids.append(t.run_id)
            groups.append(ids)
        rows = run_missing(eng, store, tasks, label=label).set_index("run_id")
        return [rows.loc[ids].reset_index() for ids in groups]

    def residuals_of(self, rows: pd.DataFrame) -> np.ndarray:
        """The residual vector of one evaluation's rows (one row per scenario, in order)."""
        out = []
        for i, key, target in self.table:
            r = rows.iloc[i]
            v = r.get(key)
            ok = r["status"] == "complete" and v is not None and not pd.isna(v)
            out.append((float(v) - target) / abs(target) if ok else FAILED_RESIDUAL)
        return np.array(out)

    def residual_table(self, rows: pd.DataFrame) -> pd.DataFrame:
        """Case-by-case residuals of one evaluation."""
        res = self.residuals_of(rows)
        return pd.DataFrame(
            [
                {
                    "scenario": self.label(i),
                    "key": key,
                    "target": target,
                    "simulated": rows.iloc[i].get(key),
                    "residual": r,
                }
                for (i, key, target), r in zip(self.table, res, strict=True)
            ]
        )

    def run(
        self,
        client: Any = None,
        *,
        out: Path | str | None = None,
        resume: bool = False,
        jobs: int | None = None,
        progress: bool = True,
        timeout: float = 10.0,
        echo: Callable[[str], None] | None = None,
        plots: bool = True,
        worker_timeout: float = DEFAULT_WORKER_TIMEOUT,
        debug: bool = False,
    ) -> pd.DataFrame:
        """Fit and return the residuals case by case at the start and at the best fit
        (columns ``scenario``, ``key``, ``target``, ``start``, ``fitted``, ``residual_start``,
        ``residual_fitted``). :attr:`result`, :attr:`best` and :attr:`history` hold the rest;
        ``out`` also gets ``calibration.json``, ``residuals.csv`` and ``residuals.png``."""
        m = self.manifest()
        store = RunStore(Path(out) if out is not None else None, m, m["columns"], echo)
        engine = Engine(
            client, jobs=jobs, progress=progress, timeout=timeout, echo=echo,
            runs=len(self.bases) * (1 + max(len(self.names), self.sample)),
            worker_timeout=worker_timeout, debug=debug,
        )  # fmt: skip
        with store.locked(resume):
            return self._fit(engine, store, out, resume, plots)

    def _fit(
        self, engine: Engine, store: RunStore, out: Path | str | None, resume: bool, plots: bool
    ) -> pd.DataFrame:
        """:meth:`run` with the study folder locked."""
        from scipy.optimize import least_squares

        prepare_fmus([s for s, _ in self.bases])
        lo = np.array([math.log(b[0] / p) for b, p in zip(self.bounds, self.start, strict=True)])
        hi = np.array([math.log(b[1] / p) for b, p in zip(self.bounds, self.start, strict=True)])
        cache: dict[tuple[float, ...], tuple[np.ndarray, pd.DataFrame]] = {}
        with engine as eng:
            store.open(resume)

            def record(z: np.ndarray, rows: pd.DataFrame) -> np.ndarray:
                res = self.residuals_of(rows)
                cache[tuple(z)] = (res, rows)
                self.history.append({**self.params(z), "cost": 0.5 * float(res @ res)})
                return res

            def fun(z: np.ndarray) -> np.ndarray:
                key = tuple(z)
                if key not in cache:
                    label = f"evaluation {len(self.history) + 1}"
                    record(z, self._evaluate(eng, store, [z], label)[0])
                return cache[key][0]

            def jac(z: np.ndarray) -> np.ndarray:
                f0 = fun(z)
                zs, steps = [], []
                for j in range(len(z)):
                    h = FD_STEP if z[j] + FD_STEP <= hi[j] else -FD_STEP
                    zj = np.array(z, dtype=float)
                    zj[j] += h
                    zs.append(zj)
                    steps.append(h)
                frames = self._evaluate(eng, store, zs, f"Jacobian ({len(z)} parameters)")
                J = np.empty((len(f0), len(z)))
                for j, (zj, h, rows) in enumerate(zip(zs, steps, frames, strict=True)):
                    J[:, j] = (record(zj, rows) - f0) / h
                return J

            z0 = np.zeros(len(self.names))
            fun(z0)
            start_key = tuple(z0)
            if self.sample > 0:
                from scipy.stats import qmc

                unit = qmc.LatinHypercube(d=len(z0), seed=self.seed).random(self.sample)
                zs = [np.asarray(z) for z in qmc.scale(unit, lo, hi)]
                frames = self._evaluate(eng, store, zs, f"sample of {self.sample} points")
                for z, rows in zip(zs, frames, strict=True):
                    record(z, rows)
                best = min(cache, key=lambda k: float(cache[k][0] @ cache[k][0]))
                z_ls = np.array(best)
            else:
                z_ls = z0
            self.result = least_squares(
                fun, z_ls, jac=jac, bounds=(lo, hi), max_nfev=self.max_evaluations, x_scale=1.0
            )
        # the best fit: the least cost of every parameter set evaluated (least_squares' own
        # result, or a sample or difference point that came out lower)
        key = min(cache, key=lambda k: float(cache[k][0] @ cache[k][0]))
        best_z = np.array(key)
        best_rows = cache[key][1]
        first_rows = cache[start_key][1]
        self.best = self.params(best_z)
        start_t = self.residual_table(first_rows)
        fit_t = self.residual_table(best_rows)
        table = start_t.rename(columns={"simulated": "start", "residual": "residual_start"})
        table["fitted"] = fit_t["simulated"].to_numpy()
        table["residual_fitted"] = fit_t["residual"].to_numpy()
        self.residuals = table
        if out is not None:
            self._write(Path(out), store, table, plots)
        return table

    def _write(self, out: Path, store: RunStore, table: pd.DataFrame, plots: bool) -> None:
        from ..results import atomic_write, write_json

        self.files = store.consolidate()
        self.files["residuals.csv"] = atomic_write(
            out / "residuals.csv", lambda p: table.to_csv(p, index=False)
        )
        r = self.result
        summary = {
            "parameters": self.names,
            "start": dict(zip(self.names, self.start, strict=True)),
            "bounds": {n: list(b) for n, b in zip(self.names, self.bounds, strict=True)},
            "bounds_from": dict(zip(self.names, self.bound_source, strict=True)),
            "best": self.best,
            "cost_start": float(0.5 * (table["residual_start"] ** 2).sum()),
            "cost_fitted": float(0.5 * (table["residual_fitted"] ** 2).sum()),
            "rms_start": float(np.sqrt((table["residual_start"] ** 2).mean())),
            "rms_fitted": float(np.sqrt((table["residual_fitted"] ** 2).mean())),
            "max_abs_residual_fitted": float(table["residual_fitted"].abs().max()),
            "evaluations": len(self.history),
            "sample": self.sample,
            "status": int(r.status),
            "message": str(r.message),
            "active_bounds": [int(a) for a in r.active_mask],
        }
        self.files["calibration.json"] = write_json(out / "calibration.json", summary)
        if plots:
            from .plots import residual_plot

            self.files["residuals.png"] = residual_plot(table, out / "residuals.png")

    def best_run_id(self, i: int) -> str:
        """Run id of scenario i at the best fit."""
        return run_id(scenario_digest(self.bases[i][0]), self.best)
