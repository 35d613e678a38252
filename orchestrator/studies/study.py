"""What every study shares: its base scenario, the tasks of a set of input points, the store of
its rows and the batch that runs what is not stored yet."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import ScenarioError
from ..unit.scenario import Scenario, ScenarioLike, resolve_scenario, validate_scenario
from .dataset import RUN_COLUMNS, STATUS_COLUMNS, RunStore
from .engine import Engine, RunTask
from .inputs import apply_inputs, canonical_name, run_id, scenario_digest
from .metrics import default_metrics, metric_type

RERUN_STATUSES = frozenset({"lost"})
"""Stored rows whose run is done again on resume (the run never finished); so are rows marked
``retry`` (a failure whose cause lay in the run's environment)."""


def load_base(
    scenario: ScenarioLike, overrides: Mapping[str, Any] | None = None
) -> tuple[Scenario, str | None]:
    """The scenario (dotted ``overrides`` applied) with its ``[fmus]`` files made absolute (so
    that a worker anywhere finds them), and its file as text (``None`` for one built in
    code)."""
    base, file = resolve_scenario(scenario, overrides)
    files = base.fmus.files()
    if files:
        folder = file.parent if file is not None else Path.cwd()
        data = base.model_dump(exclude_unset=True)
        fmus = dict(data.get("fmus", {}))
        for block, rel in files.items():
            p = Path(rel)
            fmus[block] = str(p if p.is_absolute() else (folder / p).resolve())
        data["fmus"] = fmus
        base = validate_scenario(data, str(file) if file else "<scenario>")
    return base, (str(file) if file is not None else None)


def prepare_fmus(scenarios: Sequence[Scenario]) -> None:
    """Build the FMUs the scenarios need once, here, before the workers ask for them."""
    from ..unit.fmu_sets import prepare

    prepare(scenarios)


def metric_list(metrics: Sequence[str] | None) -> tuple[str, ...]:
    """The metrics to keep: the defaults, then any others asked for (each once)."""
    out = list(default_metrics())
    for m in metrics or ():
        if m not in out:
            out.append(m)
    return tuple(out)


def columns_of(
    inputs: Sequence[str], metrics: Sequence[str], extra: Sequence[tuple[str, str]] = ()
) -> list[tuple[str, str]]:
    """The ``(name, type)`` columns of a study's rows."""
    cols = [*RUN_COLUMNS, *extra]
    cols += [(n, "float64") for n in inputs]
    cols += [(m, metric_type(m)) for m in metrics]
    cols += list(STATUS_COLUMNS)
    names = [c[0] for c in cols]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ScenarioError(
            "command line", ", ".join(sorted(dup)), "expected metrics apart from the inputs"
        )
    return cols


def check_names(names: Sequence[str]) -> list[str]:
    """Canonical input names (:class:`ScenarioError` for an unknown one)."""
    return [canonical_name(n) for n in names]


def make_tasks(
    base: Scenario,
    points: Sequence[Mapping[str, float]],
    metrics: tuple[str, ...],
    *,
    name: str = "<study>",
    start_index: int = 0,
    extra: Mapping[str, Any] | None = None,
    adjust: Callable[[Scenario, Mapping[str, float]], Scenario] | None = None,
    strict: bool = True,
) -> list[RunTask]:
    """One task per point (inputs applied to ``base``; each id once).

    With ``strict`` an invalid point is a :class:`ScenarioError` naming it; otherwise the task
    keeps the base scenario and is marked to fail (``invalid`` in its extra columns)."""
    digest = scenario_digest(base)
    tasks: list[RunTask] = []
    seen: set[str] = set()
    for i, point in enumerate(points):
        rid = run_id(digest, point)
        if rid in seen:
            continue
        seen.add(rid)
        try:
            scenario = apply_inputs(base, point, name)
            if adjust is not None:
                scenario = adjust(scenario, point)
        except ScenarioError as exc:
            if strict:
                shown = ", ".join(f"{k}={v:g}" for k, v in point.items())
                raise ScenarioError(
                    exc.file, f"point {start_index + i} ({shown}): {exc.field}", exc.expected
                ) from None
            scenario = None
            invalid: str | None = str(exc)
        else:
            invalid = None
        tasks.append(
            RunTask(
                rid,
                start_index + i,
                scenario if scenario is not None else base,
                dict(point),
                metrics,
                {**(extra or {}), **({"_invalid": invalid} if invalid else {})},
            )
        )
    return tasks


def run_missing(
    engine: Engine,
    store: RunStore,
    tasks: Sequence[RunTask],
    *,
    label: str = "runs",
    echo: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """Run the tasks whose rows are not stored yet and return the rows of all ``tasks``.

    Tasks marked invalid (:func:`make_tasks` with ``strict=False``) are stored as failed rows
    without running."""
    from .engine import lost_row

    done = store.done_ids()
    stored_ids = set(done)
    if done:
        stored = store.rows([t.run_id for t in tasks])
        again = stored["status"].isin(RERUN_STATUSES)
        if "retry" in stored:
            again |= stored["retry"].fillna(False).astype(bool)
        rerun = set(stored.loc[again, "run_id"])
        done -= rerun
    todo = [t for t in tasks if t.run_id not in done]
    if echo is not None and len(todo) < len(tasks):
        again = sum(1 for t in todo if t.run_id in stored_ids)
        echo(
            f"{len(tasks) - len(todo)} of {len(tasks)} {label} already stored, {len(todo)} to run"
            + (f" ({again} stored as lost or failed by their environment)" if again else "")
        )
    runnable = []
    for t in todo:
        invalid = t.extra.get("_invalid")
        if invalid:
            row = lost_row(t, ValueError(invalid))
            row.pop("_invalid", None)
            row["status"], row["error"], row["retry"] = "failed", invalid, False
            store.write(row)
        else:
            runnable.append(t)
    engine.run(runnable, store.write, label=label)
    return store.rows([t.run_id for t in tasks])
