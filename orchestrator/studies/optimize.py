"""Closure-law optimisation: NSGA-II (pymoo) over a law's break points and closing time.

A two-stage law is ``(0, 1) → (t1, y1) → (T_c, 0)``; a three-stage law
``(0, 1) → (t1, y1) → (t2, y2) → (T_c, 0)`` (y2 > y1 is a re-opening, as the paper's CRC laws).
The decision variables are the break times as stage durations (so that times always increase)
and the break openings. Objectives are summary keys, minimised (``-KEY`` maximises); the
guarantee is the constraint: speed rise and head rise within the scenario's ``[guarantee]``
limits at its resolution (a rise that rounds to the limit passes, as in ``guarantee_pass``).
Each generation is one batch of runs on the cluster; every evaluation is a row of the study's
dataset, so an interrupted optimisation resumed with the same seed recomputes nothing.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import ScenarioError
from ..unit.scenario import Scenario, ScenarioLike, load_scenario, validate_scenario
from .dataset import RunStore
from .engine import DEFAULT_WORKER_TIMEOUT, Engine
from .inputs import run_id as make_id
from .inputs import scenario_digest
from .metrics import check_metrics
from .study import columns_of, load_base, make_tasks, metric_list, prepare_fmus, run_missing

DEFAULT_OBJECTIVES = ("speed_rise", "head_rise", "rotor_amplitude_max")
"""Minimised by default: speed rise, head rise (fractions of rated), rotor amplitude [mm]."""
PENALTY = 1e3
"""Objective and constraint value of an evaluation that gave no metric (failed run)."""
END_MARGIN = 2.0
"""A run lasts at least until the closing time plus this [s] (the maxima are over
[0, T_c]); runs usually end before, at standstill."""


@dataclass(frozen=True)
class LawShape:
    """A family of closure laws and its decision variables."""

    name: str
    variables: tuple[str, ...]
    """Decision variables (stage durations ``d*`` [s] and break openings ``y*``)."""
    bounds: Mapping[str, tuple[float, float]]
    """Default bounds of each variable."""

    def points(self, x: Sequence[float]) -> list[tuple[float, float]]:
        """The law's (time, opening) points for decision vector ``x``."""
        v = dict(zip(self.variables, (float(a) for a in x), strict=True))
        t, pts = 0.0, [(0.0, 1.0)]
        k = 1
        while f"d{k}" in v:
            t += v[f"d{k}"]
            pts.append((t, v.get(f"y{k}", 0.0)))
            k += 1
        return pts

    def inputs(self, x: Sequence[float]) -> dict[str, float]:
        """The law as study inputs ``law.K.time``/``law.K.opening``."""
        out: dict[str, float] = {}
        for k, (t, y) in enumerate(self.points(x)[1:], start=1):
            out[f"law.{k}.time"] = t
            if k < len(self.variables) // 2 + 1:
                out[f"law.{k}.opening"] = y
        return out


LAWS: dict[str, LawShape] = {
    "two-stage": LawShape(
        "two-stage",
        ("d1", "y1", "d2"),
        {"d1": (1.0, 16.0), "y1": (0.2, 0.9), "d2": (2.0, 24.0)},
    ),
    "three-stage": LawShape(
        "three-stage",
        ("d1", "y1", "d2", "y2", "d3"),
        {
            "d1": (1.0, 8.0),
            "y1": (0.3, 0.9),
            "d2": (0.5, 8.0),
            "y2": (0.2, 0.9),
            "d3": (2.0, 24.0),
        },
    ),
}
"""The law families of ``--law``: bounds cover the paper's laws (1.x, 2.x two-stage:
d1 = 4 or 16 s, y1 = 0.3–0.7, T_c = 20 s; 3.x, 4.x three-stage: (3 s, 0.7), (5 s, 0.6–0.8),
T_c = 15–25 s)."""


@dataclass(frozen=True)
class Constraint:
    """``key <= value`` or ``key >= value`` on a summary key."""

    key: str
    op: str
    value: float

    def violation(self, x: float | None) -> float:
        """Amount by which ``x`` violates the constraint (≤ 0: satisfied)."""
        if x is None or not math.isfinite(x):
            return PENALTY
        return x - self.value if self.op == "<=" else self.value - x

    def __str__(self) -> str:
        return f"{self.key} {self.op} {self.value:g}"


_CONSTRAINT = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=)\s*(\S+)\s*")


def parse_constraint(text: str) -> Constraint:
    """``KEY<=VALUE`` or ``KEY>=VALUE``; :class:`ScenarioError` otherwise."""
    m = _CONSTRAINT.fullmatch(text)
    try:
        if not m:
            raise ValueError
        value = float(m.group(3))
        if not math.isfinite(value):
            raise ValueError
    except ValueError:
        raise ScenarioError(
            "command line", "--constraint", f"expected KEY<=VALUE or KEY>=VALUE, got {text!r}"
        ) from None
    return Constraint(m.group(1), m.group(2), value)


def guarantee_constraints(scenario: Scenario) -> list[Constraint]:
    """The scenario's guarantee as constraints: each rise at most its limit plus half the
    resolution (the rise that rounds to the limit passes, as ``guarantee_pass`` judges)."""
    g = scenario.guarantee
    half = g.resolution / 2.0
    return [
        Constraint("speed_rise", "<=", g.speed_rise_limit + half),
        Constraint("head_rise", "<=", g.head_rise_limit + half),
    ]


def parse_objective(text: str) -> tuple[str, float]:
    """``KEY`` (minimised) or ``-KEY`` (maximised) → (key, sign)."""
    text = text.strip()
    sign = -1.0 if text.startswith("-") else 1.0
    key = text.lstrip("+-")
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", key):
        raise ScenarioError("command line", "--objectives", f"expected summary keys, got {text!r}")
    return key, sign


def paper_laws(folder: Path) -> list[tuple[Path, Scenario]]:
    """The closure-law scenarios of a folder (``case-*.toml`` with ``mode = "law"``)."""
    out = []
    for path in sorted(folder.glob("case-*.toml")):
        s = load_scenario(path)
        if s.is_closure_law:
            out.append((path, s))
    return out


def dominated_by(front: pd.DataFrame, x: str, y: str, px: float, py: float) -> pd.DataFrame:
    """Rows of ``front`` that dominate or equal the point (px, py) (both minimised)."""
    return front[(front[x] <= px) & (front[y] <= py)]


class Optimize:
    """NSGA-II over a closure law (see the module docstring).

    Parameters
    ----------
    scenario : str, Path or Scenario
        The base scenario: a closure-law case (its law is replaced by each candidate).
    law : {"two-stage", "three-stage"}
        The family of laws searched.
    objectives : sequence of str, optional
        Summary keys minimised (``-KEY``: maximised); default speed rise, head rise, rotor
        amplitude.
    constraints : sequence of str or Constraint, optional
        ``KEY<=VALUE`` / ``KEY>=VALUE``; default the scenario's guarantee
        (:func:`guarantee_constraints`). An empty list: none.
    pop, gen : int
        Population size and number of generations.
    seed : int
        Seed of the search (same seed, same evaluations, same Pareto set).
    bounds : mapping, optional
        Bounds of decision variables to replace the defaults (``{"d1": (2.0, 8.0)}``).
    metrics : sequence of str, optional
        Further summary keys to keep.
    extend_end : bool
        Make each run last at least until the law's closing time + 2 s.
    overrides : mapping, optional
        Dotted fields set on the base scenario first.
    paper : path, optional
        Folder of the paper's law scenarios to compare with (default: the base scenario's
        folder if it holds ``case-*.toml`` laws).
    """

    kind = "optimize"

    def __init__(
        self,
        scenario: ScenarioLike,
        law: str = "two-stage",
        objectives: Sequence[str] | None = None,
        constraints: Sequence[str | Constraint] | None = None,
        *,
        pop: int = 24,
        gen: int = 10,
        seed: int = 1,
        bounds: Mapping[str, tuple[float, float]] | None = None,
        metrics: Sequence[str] | None = None,
        extend_end: bool = True,
        overrides: Mapping[str, Any] | None = None,
        paper: Path | str | None = None,
    ) -> None:
        if law not in LAWS:
            raise ScenarioError(
                "command line", "--law", f"expected one of {', '.join(LAWS)}, got {law!r}"
            )
        self.shape = LAWS[law]
        self.base, self.scenario_file = load_base(scenario, overrides)
        if not self.base.is_closure_law:
            raise ScenarioError(
                self.scenario_file or "<scenario>",
                "governor.mode",
                "expected a closure-law scenario (mode = 'law') to optimise",
            )
        self.objectives = [parse_objective(o) for o in (objectives or DEFAULT_OBJECTIVES)]
        if constraints is None:
            self.constraints = guarantee_constraints(self.base)
        else:
            self.constraints = [
                c if isinstance(c, Constraint) else parse_constraint(c) for c in constraints
            ]
        if pop < 2 or gen < 1:
            raise ScenarioError("command line", "--pop/--gen", "expected pop >= 2 and gen >= 1")
        self.pop, self.gen, self.seed = pop, gen, seed
        self.bounds = dict(self.shape.bounds)
        for name, (lo, hi) in (bounds or {}).items():
            if name not in self.bounds:
                raise ScenarioError(
                    "command line",
                    f"--bounds {name}",
                    f"expected one of {', '.join(self.shape.variables)}",
                )
            if not lo < hi:
                raise ScenarioError("command line", f"--bounds {name}", "expected LO < HI")
            self.bounds[name] = (float(lo), float(hi))
        keys = [k for k, _ in self.objectives] + [c.key for c in self.constraints]
        # every key is one that a run gives, before anything runs
        check_metrics([k for k, _ in self.objectives], self.base, "--objectives", numeric=True)
        check_metrics([c.key for c in self.constraints], self.base, "--constraint", numeric=True)
        check_metrics(list(metrics or ()), self.base)
        self.metrics = metric_list([*(metrics or ()), *keys])
        self.extend_end = extend_end
        # the base with a law of the searched shape, so that law.K.* inputs apply to it
        template = self.shape.points(self._mid())
        data = self.base.model_dump(exclude_unset=True)
        data["governor"] = {"mode": "law", "law": [list(p) for p in template]}
        data.pop("paper", None)
        self.template = validate_scenario(data, self.scenario_file or "<scenario>")
        self.input_names = list(self.shape.inputs(self._mid()))
        if paper is not None:
            self.paper_folder: Path | None = Path(paper)
        elif self.scenario_file is not None and any(
            Path(self.scenario_file).parent.glob("case-*.toml")
        ):
            self.paper_folder = Path(self.scenario_file).parent
        else:
            self.paper_folder = None
        self.files: dict[str, Path] = {}
        """Files written by the last :meth:`run` with ``out``."""
        self.pareto: pd.DataFrame | None = None
        """The Pareto set of the last :meth:`run`."""
        self.comparison: pd.DataFrame | None = None
        """The paper's laws (printed and simulated values) and whether the Pareto set
        dominates or equals each, after :meth:`run`."""

    def _mid(self) -> list[float]:
        return [float(np.mean(self.bounds[v])) for v in self.shape.variables]

    def _adjust(self, scenario: Scenario, point: Mapping[str, float]) -> Scenario:
        if not self.extend_end:
            return scenario
        t_close = scenario.governor.closure_law().closing_time()
        step = scenario.coupling.step
        end = max(scenario.scenario.end_time, t_close + END_MARGIN)
        end = math.ceil(end / step - 1e-9) * step
        if end == scenario.scenario.end_time:
            return scenario
        data = scenario.model_dump(exclude_unset=True)
        data["scenario"] = {**data["scenario"], "end_time": round(end, 9)}
        return validate_scenario(data)

    def manifest(self) -> dict[str, Any]:
        """What the study is (``study.json``)."""
        from ..results import package_versions

        identity = {
            "law": self.shape.name,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "objectives": [[k, s] for k, s in self.objectives],
            "constraints": [str(c) for c in self.constraints],
            "pop": self.pop,
            "gen": self.gen,
            "seed": self.seed,
            "extend_end": self.extend_end,
        }
        return {
            "kind": self.kind,
            "scenario": self.scenario_file,
            "base_digest": scenario_digest(self.template),
            "identity": identity,
            "columns": columns_of(self.input_names, self.metrics, [("generation", "int64")]),
            "base": self.template.model_dump(mode="json"),
            "versions": package_versions(),
        }

    def _values(self, rows: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
        """Objective and constraint matrices of evaluated rows (failed: penalties)."""
        n = len(rows)
        F = np.full((n, len(self.objectives)), PENALTY)
        G = np.full((n, max(len(self.constraints), 0)), PENALTY)
        for i, (_, r) in enumerate(rows.iterrows()):
            ok = r["status"] == "complete"
            for j, (key, sign) in enumerate(self.objectives):
                v = r.get(key)
                if ok and v is not None and not pd.isna(v):
                    F[i, j] = sign * float(v)
            for j, c in enumerate(self.constraints):
                v = r.get(c.key)
                G[i, j] = (
                    c.violation(float(v)) if ok and v is not None and not pd.isna(v) else PENALTY
                )
        return F, G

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
        echo: Callable[[str], None] | None = None,
        worker_timeout: float = DEFAULT_WORKER_TIMEOUT,
        debug: bool = False,
    ) -> pd.DataFrame:
        """Run the search and return the Pareto set: the non-dominated feasible laws among
        every evaluation, with the law (``law.K.*``), the objectives, the metrics and the
        run's ``run_id``, one row per law (sorted by the first objective).

        ``out`` stores every evaluation (``runs/``, ``results.*``), the Pareto set
        (``pareto.parquet``, ``pareto.csv``), the paper's laws beside it (``paper.csv``),
        the plot ``pareto.png`` and the best law per objective as a ready scenario
        (``best-<objective>.toml``). Arguments as for :meth:`hydrocosim.studies.Sweep.run`.
        """
        m = self.manifest()
        store = RunStore(Path(out) if out is not None else None, m, m["columns"], echo)
        engine = Engine(
            client, jobs=jobs, progress=progress, timeout=timeout, echo=echo, runs=self.pop,
            worker_timeout=worker_timeout, debug=debug,
        )  # fmt: skip
        with store.locked(resume):
            return self._search(engine, store, out, resume, plots)

    def _search(
        self, engine: Engine, store: RunStore, out: Path | str | None, resume: bool, plots: bool
    ) -> pd.DataFrame:
        """:meth:`run` with the study folder locked."""
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.evaluator import Evaluator
        from pymoo.core.problem import Problem
        from pymoo.operators.sampling.lhs import LHS
        from pymoo.problems.static import StaticProblem

        prepare_fmus([self.template])
        variables = self.shape.variables
        problem = Problem(
            n_var=len(variables),
            n_obj=len(self.objectives),
            n_ieq_constr=len(self.constraints),
            xl=np.array([self.bounds[v][0] for v in variables]),
            xu=np.array([self.bounds[v][1] for v in variables]),
        )
        algorithm = NSGA2(pop_size=self.pop, sampling=LHS(), eliminate_duplicates=True)
        algorithm.setup(problem, termination=("n_gen", self.gen), seed=self.seed, verbose=False)
        name = self.scenario_file or "<scenario>"
        all_ids: list[str] = []
        with engine as eng:
            store.open(resume)
            eng.echo(
                f"NSGA-II over the {self.shape.name} law ({', '.join(variables)}): population "
                f"{self.pop}, {self.gen} generations, seed {self.seed}; minimising "
                + ", ".join(("-" if s < 0 else "") + k for k, s in self.objectives)
                + "; subject to "
                + (", ".join(map(str, self.constraints)) or "nothing")
            )
            generation = 0
            while algorithm.has_next():
                population = algorithm.ask()
                X = population.get("X")
                points = [self.shape.inputs(x) for x in X]
                tasks = make_tasks(
                    self.template,
                    points,
                    self.metrics,
                    name=name,
                    start_index=len(all_ids),
                    extra={"generation": generation},
                    adjust=self._adjust,
                    strict=False,
                )
                rows = run_missing(
                    eng,
                    store,
                    tasks,
                    label=f"generation {generation + 1}/{self.gen}",
                    echo=eng.echo,
                )
                by_id = rows.set_index("run_id")
                digest = scenario_digest(self.template)
                ids = [make_id(digest, p) for p in points]
                all_ids += [i for i in ids if i not in all_ids]
                F, G = self._values(by_id.loc[ids].reset_index())
                static = (
                    StaticProblem(problem, F=F, G=G)
                    if len(self.constraints)
                    else (StaticProblem(problem, F=F))
                )
                Evaluator().eval(static, population)
                algorithm.tell(infills=population)
                generation += 1
            evaluated = store.rows(all_ids)
            comparison = self._paper_runs(eng, store) if self.paper_folder else None
        pareto = self._pareto_frame(evaluated)
        if comparison is not None and len(comparison):
            comparison = self.compare(comparison, pareto)
        self.pareto, self.comparison = pareto, comparison
        if out is not None:
            self._write(Path(out), store, pareto, evaluated, comparison, plots)
        return pareto

    def _pareto_frame(self, evaluated: pd.DataFrame) -> pd.DataFrame:
        """The non-dominated feasible laws among every evaluation of the search (the archive,
        not only NSGA-II's last population, which can drop a non-dominated law for spread)."""
        from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

        rows = evaluated[evaluated["generation"] >= 0].reset_index(drop=True)
        if rows.empty:
            return rows
        F, G = self._values(rows)
        feasible = np.flatnonzero((G <= 0.0).all(axis=1) & (F < PENALTY).all(axis=1))
        if feasible.size == 0:
            return rows.iloc[:0].copy()
        front = NonDominatedSorting().do(F[feasible], only_non_dominated_front=True)
        frame = rows.iloc[np.sort(feasible[front])]
        key = self.objectives[0][0]
        return frame.sort_values(key, kind="stable").reset_index(drop=True)

    def _paper_runs(self, eng: Engine, store: RunStore) -> pd.DataFrame:
        """The paper's laws run with the base's settings, beside their printed values."""
        assert self.paper_folder is not None
        laws = paper_laws(self.paper_folder)
        if not laws:
            return pd.DataFrame()
        rows = []
        points = []
        for _path, s in laws:
            data = self.template.model_dump(exclude_unset=True)
            data["governor"] = {"mode": "law", "law": [list(p) for p in s.governor.law or []]}
            rows.append((s, validate_scenario(data)))
        tasks = []
        for i, (s, scen) in enumerate(rows):
            t = make_tasks(
                scen, [{}], self.metrics, start_index=100_000 + i,
                extra={"generation": -1}, adjust=self._adjust,
            )[0]  # fmt: skip
            tasks.append(t)
            points.append(s)
        got = run_missing(eng, store, tasks, label="paper's laws").set_index("run_id")
        out = []
        for s, t in zip(points, tasks, strict=True):
            r = got.loc[t.run_id]
            p = s.paper
            out.append(
                {
                    "case": s.scenario.case,
                    "law": s.governor.law,
                    "stages": len(s.governor.law or []) - 1,
                    "paper_speed_rise": None if p.speed_max is None else p.speed_max - 1.0,
                    "paper_head_rise": None if p.head_max is None else p.head_max - 1.0,
                    "speed_rise": r.get("speed_rise"),
                    "head_rise": r.get("head_rise"),
                    "rotor_amplitude_max": r.get("rotor_amplitude_max"),
                    "run_id": t.run_id,
                }
            )
        return pd.DataFrame(out)

    @staticmethod
    def compare(paper: pd.DataFrame, pareto: pd.DataFrame) -> pd.DataFrame:
        """Add, per paper law, whether some Pareto law dominates or equals it in (speed
        rise, head rise): against the printed values and against the same law run here."""
        paper = paper.copy()
        for src, (px, py) in (
            ("printed", ("paper_speed_rise", "paper_head_rise")),
            ("simulated", ("speed_rise", "head_rise")),
        ):
            paper[f"dominated_{src}"] = [
                None
                if pd.isna(r[px]) or pd.isna(r[py])
                else bool(len(dominated_by(pareto, "speed_rise", "head_rise", r[px], r[py])))
                for _, r in paper.iterrows()
            ]
        return paper

    def _write(
        self,
        out: Path,
        store: RunStore,
        pareto: pd.DataFrame,
        evaluated: pd.DataFrame,
        comparison: pd.DataFrame | None,
        plots: bool,
    ) -> None:
        from ..results import atomic_write

        self.files = store.consolidate()
        self.files["pareto.parquet"] = atomic_write(
            out / "pareto.parquet", lambda p: pareto.to_parquet(p, index=False)
        )
        self.files["pareto.csv"] = atomic_write(
            out / "pareto.csv", lambda p: pareto.to_csv(p, index=False)
        )
        if comparison is not None and len(comparison):
            self.files["paper.csv"] = atomic_write(
                out / "paper.csv", lambda p: comparison.to_csv(p, index=False)
            )
        for key, sign in self.objectives:
            if key in pareto and pareto[key].notna().any():
                best = pareto.loc[(sign * pareto[key]).idxmin()]
                path = out / f"best-{key}.toml"
                what = f"the {'least' if sign > 0 else 'most'} {key}"
                self.files[path.name] = write_law_scenario(self, best, what, path)
        margins = ["speed_rise_margin", "head_rise_margin"]
        if set(margins) <= set(pareto.columns) and pareto[margins].notna().all(axis=1).any():
            least = pareto[margins].min(axis=1)
            if (least >= 0).any():
                best = pareto.loc[least.idxmax()]
                path = out / "best-guarantee-margin.toml"
                self.files[path.name] = write_law_scenario(
                    self,
                    best,
                    "the largest guarantee margin (the smaller of the speed and head margins)",
                    path,
                )
        if plots and {"speed_rise", "head_rise"} <= set(pareto.columns):
            from .plots import pareto_plot

            paper_pts = pd.DataFrame()
            if comparison is not None and len(comparison):
                printed = comparison.assign(
                    source="paper",
                    speed_rise=comparison["paper_speed_rise"],
                    head_rise=comparison["paper_head_rise"],
                )
                simulated = comparison.assign(source="simulated")
                paper_pts = pd.concat([printed, simulated], ignore_index=True)
            feasible = evaluated[evaluated["status"] == "complete"]
            g = self.base.guarantee
            self.files["pareto.png"] = pareto_plot(
                pareto,
                feasible,
                paper_pts,
                out / "pareto.png",
                limits=(g.speed_rise_limit, g.head_rise_limit),
                title=f"{self.shape.name} laws, NSGA-II pop {self.pop} x {self.gen} gen, "
                f"seed {self.seed}",
            )


def law_of(opt: Optimize, row: Mapping[str, Any]) -> list[list[float]]:
    """The law (points) of a row of the Pareto set."""
    law = [[0.0, 1.0]]
    k = 1
    while f"law.{k}.time" in row:
        y = row.get(f"law.{k}.opening")
        law.append([float(row[f"law.{k}.time"]), 0.0 if y is None or pd.isna(y) else float(y)])
        k += 1
    return law


def write_law_scenario(opt: Optimize, row: Mapping[str, Any], what: str, path: Path) -> Path:
    """The base scenario with the law of ``row`` (the Pareto law with ``what``), as a TOML
    scenario file."""
    import tomli_w

    from ..results import atomic_write

    law = law_of(opt, row)
    scenario = opt._adjust(
        validate_scenario(
            {
                **opt.template.model_dump(exclude_unset=True),
                "governor": {"mode": "law", "law": law},
            }
        ),
        {},
    )
    data = scenario.model_dump(mode="json", exclude_unset=True, exclude_none=True)
    info = dict(data["scenario"])
    info["case"] = f"optimized-{opt.shape.name}-{path.stem.removeprefix('best-')}"
    info["description"] = (
        f"{opt.shape.name} closure law of the Pareto set with {what} "
        f"(hydrocosim optimize, seed {opt.seed}); base {opt.scenario_file or 'in code'}"
    )
    data["scenario"] = info
    data.pop("paper", None)
    head = (
        f"# Written by hydrocosim optimize: the law of the Pareto set with {what} "
        f"({', '.join(f'{k} = {float(row[k]):.6g}' for k, _ in opt.objectives)}).\n"
    )
    text = head + tomli_w.dumps(data)

    def write(p: Path) -> None:
        p.write_text(text)

    return atomic_write(path, write)
