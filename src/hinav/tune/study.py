"""The study of ``hinav tune``: Optuna proposes parameters, the benchmark workers run them.

Each Optuna trial is one parameter set: the tuned method with the trial's overlay merged in
(method ``trial-NNNN``), run on every tuning world; its objective values are the means of
:mod:`hinav.tune.objectives` over those episodes. Episodes go through the same workers as
``hinav bench`` (:func:`hinav.bench.runner.run_tasks`: loky processes, or a dask cluster)
and every finished episode is written at once to ``DIR/results.sqlite``, the bench store
(suites ``SUITE/tune`` and ``SUITE/held-back``). The Optuna study lives in
``DIR/study.sqlite``; ``DIR/tune.json`` holds the study's definition.

Determinism: trials are asked in batches of ``batch`` (a fixed number, not ``--jobs``),
all the batch's episodes run in parallel, and the batch's results are told in trial order;
the sampler is re-created before every ask with a seed drawn from ``(seed, trial number)``.
TPE runs with the constant liar (a trial asked but not yet told counts as a poor one), so
the trials of a batch spread out. A trial's parameters so depend only on the seed, the batch
size and the results before it, not on the number of workers, the order in which episodes
finish or where a run was interrupted: the same seed gives the same study.

Resume: a run killed at any moment (SIGKILL included) leaves the trials it had told, the
trials it had asked (``RUNNING``, with their parameters) and every finished episode. With
``--resume`` the batch that was being asked is asked to its end, the ``RUNNING`` trials are
evaluated (their stored episodes are not run again) and told, and the study goes on: it
ends with the trials of an uninterrupted study of the same seed. (Going on with a larger
``--trials`` after a study finished continues it exactly when the finished count was a
multiple of the batch; otherwise its last, shorter batch is completed with its first
trials already told, which TPE sees differently.)

Failures: an episode that collides or times out is a result (it counts in the objectives);
a trial whose parameters the models refuse, or one of whose episodes could not run
(``error``), is told ``FAIL`` with the reason in its ``error`` attribute. Nothing is
dropped: the report counts every trial by state.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

from hinav.bench.report import TUNE_DEFINITION
from hinav.bench.runner import run_tasks
from hinav.bench.store import STORE_NAME, Store, TrialRecord
from hinav.bench.suite import Method
from hinav.bench.trials import TrialTask, one_line
from hinav.errors import HinavError, InputError
from hinav.scenario.overlay import Overlay
from hinav.tune.objectives import Objective, chosen_trial
from hinav.tune.space import Param, check_values, overlay
from hinav.tune.split import Part, Split

if TYPE_CHECKING:
    import optuna

STUDY_FILE = "study.sqlite"
DEFINITION_FILE = TUNE_DEFINITION  # "tune.json": hinav report refuses such a directory
STUDY_NAME = "hinav-tune"
SAMPLERS = ("tpe", "cmaes")
DEFAULTS_ATTR = "defaults"
"""User attribute of the trial that runs the method's own parameters (trial 0)."""


@dataclass(frozen=True)
class StudySpec:
    """What a study is (its definition, compared on resume).

    Attributes:
        suite: The suite as given (``barn[0:300:2]``).
        method: The tuned method with its own parameters.
        params: The searched parameters.
        objectives: What is optimised, in order.
        sampler: ``tpe`` or ``cmaes``.
        seed: Base seed of the sampler and of the worlds.
        batch: Trials asked and run together.
        split: The tuning and held-back parts.
    """

    suite: str
    method: Method
    params: tuple[Param, ...]
    objectives: tuple[Objective, ...]
    sampler: str
    seed: int
    batch: int
    split: Split

    def definition(self) -> dict[str, Any]:
        """The JSON-ready definition (``DIR/tune.json``, without the trial count)."""
        return {
            "suite": self.suite,
            "method": {"name": self.method.name, **self.method.config()},
            "params": [
                {
                    "name": p.name,
                    "kind": p.kind,
                    "low": p.low,
                    "high": p.high,
                    "log": p.log,
                    "choices": list(p.choices),
                }
                for p in self.params
            ],
            "objectives": [{"name": o.name, "direction": o.direction} for o in self.objectives],
            "sampler": self.sampler,
            "seed": self.seed,
            "batch": self.batch,
            "tune_worlds": list(self.split.tune.trials),
            "held_back_worlds": list(self.split.held_back.trials),
        }


def trial_method(spec: StudySpec, number: int, values: Mapping[str, Any]) -> Method:
    """The method of trial ``number``: the tuned method with the trial's values merged in."""
    return spec.method.with_overlay(best_overlay(spec, values), name=f"trial-{number:04d}")


def best_overlay(spec: StudySpec, values: Mapping[str, Any]) -> Overlay:
    """The overlay that sets ``values`` on the tuned method's components."""
    sections = overlay(spec.params, values, spec.method)
    return Overlay(
        planner=sections.get("planner", {}),
        controller=sections.get("controller", {}),
        planner_name=spec.method.planner,
        controller_name=spec.method.controller,
    )


# ============================================================================ episodes


@dataclass
class Evaluator:
    """Runs methods on a part's worlds through the bench workers, into the store.

    Attributes:
        store: The results store (this process writes it, as in ``hinav bench``).
        jobs: Worker processes (ignored with ``scheduler``).
        scheduler: A dask scheduler address, or ``None``.
        on_episode: Called after each stored episode (progress).
        ran: Episodes run (not found in the store) so far.
    """

    store: Store
    jobs: int
    scheduler: str | None = None
    on_episode: Callable[[TrialRecord], None] | None = None
    ran: int = 0

    def run(self, part: Part, methods: Sequence[Method]) -> dict[str, list[TrialRecord]]:
        """Every method on every world of ``part``: its records by method name, in trial
        order (those already stored with the same config are not run again)."""
        done = self.store.done(part.suite.name)
        tasks: list[TrialTask] = []
        for m in methods:
            chash = part.suite.config_hash(m)
            for k in part.trials:
                prev = done.get((m.name, k))
                if prev is not None and prev[0] == chash and prev[1] != "error":
                    continue
                tasks.append(TrialTask(part.suite, m, k, part.seed, chash, keep_log=False))
        for rec in run_tasks(tasks, jobs=self.jobs, scheduler=self.scheduler):
            self.store.write(rec)
            self.ran += 1
            if self.on_episode is not None:
                self.on_episode(rec)
        out: dict[str, list[TrialRecord]] = {}
        for m in methods:
            chash = part.suite.config_hash(m)
            rows = self.store.records(part.suite.name, m.name)
            out[m.name] = [r for r in rows if r.trial in part.trials and r.config_hash == chash]
        return out


def time_limits(part: Part) -> dict[int, float]:
    """The time limit of each world of ``part`` [s] (for the success-weighted time)."""
    from hinav.config import validate
    from hinav.scenario.spec import ScenarioSpec

    return {
        k: float(validate(ScenarioSpec, part.suite.spec(k, part.seed)).sim.max_time)
        for k in part.trials
    }


def episodes_of(
    records: Sequence[TrialRecord], limits: Mapping[int, float]
) -> list[tuple[str, Mapping[str, Any], float]]:
    """``(status, metrics, time limit)`` of each record, for the objectives."""
    return [(r.status, r.metrics, limits[r.trial]) for r in records]


# ============================================================================ the study


def _sampler(spec: StudySpec, number: int) -> optuna.samplers.BaseSampler:
    import optuna

    ss = np.random.SeedSequence(entropy=spec.seed, spawn_key=(number,))
    seed = int(ss.generate_state(1, dtype=np.uint32)[0])
    if spec.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(
            seed=seed,
            independent_sampler=optuna.samplers.RandomSampler(seed=seed),
            warn_independent_sampling=False,
        )
    return optuna.samplers.TPESampler(seed=seed, constant_liar=True, multivariate=True)


def _distributions(params: Sequence[Param]) -> dict[str, Any]:
    from optuna.distributions import (
        CategoricalDistribution,
        FloatDistribution,
        IntDistribution,
    )

    out: dict[str, Any] = {}
    for p in params:
        if p.kind == "choice":
            out[p.name] = CategoricalDistribution(list(p.choices))
        else:
            assert p.low is not None and p.high is not None
            if p.kind == "int":
                out[p.name] = IntDistribution(int(p.low), int(p.high), log=p.log)
            else:
                out[p.name] = FloatDistribution(p.low, p.high, log=p.log)
    return out


def open_study(spec: StudySpec, out_dir: FsPath, *, resume: bool) -> optuna.Study:
    """The study in ``out_dir/study.sqlite`` (created, or loaded with ``resume``), its
    definition written to or checked against ``out_dir/tune.json``.

    Raises:
        InputError: A stored study without ``resume``; a definition that differs from the
            stored one (naming the first key that does).
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    definition = spec.definition()
    out_dir.mkdir(parents=True, exist_ok=True)
    def_path = out_dir / DEFINITION_FILE
    study_path = out_dir / STUDY_FILE
    if study_path.exists() and not resume:
        raise InputError(
            "already holds a study; pass --resume to go on with it or choose another --out",
            source=out_dir,
        )
    if study_path.exists() and def_path.is_file():
        stored = json.loads(def_path.read_text(encoding="utf-8"))
        for key, value in definition.items():
            if stored.get(key) != json.loads(json.dumps(value)):
                raise InputError(
                    f"holds a study with another {key} ({DEFINITION_FILE}); resume it with "
                    "the options that started it or choose another --out",
                    source=out_dir,
                )
    try:
        study = optuna.create_study(
            storage=f"sqlite:///{study_path.resolve()}",
            study_name=STUDY_NAME,
            directions=[o.direction for o in spec.objectives],
            load_if_exists=True,
            sampler=_sampler(spec, 0),
        )
    except Exception as exc:  # sqlalchemy's and optuna's own errors: a damaged file
        raise InputError(
            f"{STUDY_FILE} is not a study of hinav tune ({one_line(exc)[:100]}); choose "
            "another --out",
            source=out_dir,
        ) from None
    def_path.write_text(json.dumps(definition, indent=2, sort_keys=True) + "\n")
    return study


def _defaults(spec: StudySpec) -> dict[str, Any] | None:
    """The method's own values, if every one is a point of the search space."""
    values = {p.name: p.default for p in spec.params}
    return values if all(p.contains(values[p.name]) for p in spec.params) else None


@dataclass
class StudyRun:
    """What :func:`run_study` did.

    Attributes:
        study: The Optuna study.
        asked: Trials asked in this run.
        told: Trials told in this run.
        episodes: Episodes run in this run (not found in the store).
    """

    study: optuna.Study
    asked: int = 0
    told: int = 0
    episodes: int = 0


def run_study(
    spec: StudySpec,
    *,
    trials: int,
    out_dir: FsPath,
    jobs: int,
    scheduler: str | None = None,
    resume: bool = False,
    on_trial: Callable[[optuna.trial.FrozenTrial], None] | None = None,
    on_episode: Callable[[TrialRecord], None] | None = None,
) -> StudyRun:
    """Run (or finish) the study to ``trials`` trials (module docstring).

    Raises:
        InputError: See :func:`open_study`; an unreachable scheduler.
    """
    from optuna.trial import TrialState

    study = open_study(spec, out_dir, resume=resume)
    run = StudyRun(study)
    distributions = _distributions(spec.params)
    limits = time_limits(spec.split.tune)
    if not study.trials and (defaults := _defaults(spec)) is not None:
        study.enqueue_trial(defaults, user_attrs={DEFAULTS_ATTR: True})
    with Store(out_dir / STORE_NAME) as store:
        evaluator = Evaluator(store, jobs, scheduler, on_episode)
        while True:
            # the defaults' trial waits in the queue until asked: it is not yet a trial
            existing = [
                t for t in study.get_trials(deepcopy=False) if t.state != TrialState.WAITING
            ]
            n = len(existing)
            running = [t for t in existing if t.state == TrialState.RUNNING]
            batch_end = min(trials, -(-n // spec.batch) * spec.batch)
            if n < batch_end:  # a batch asked in part (a killed run): ask it to its end
                run.asked += _ask(spec, study, distributions, n, batch_end)
            elif running:
                _evaluate(spec, study, running, evaluator, limits, run, on_trial)
            elif n < trials:
                run.asked += _ask(spec, study, distributions, n, min(trials, n + spec.batch))
            else:
                break
        run.episodes = evaluator.ran
    return run


class PoolFailed(HinavError):
    """The worker pool broke down: the batch's trials stay asked (``--resume`` runs them)."""


def _ask(
    spec: StudySpec, study: optuna.Study, distributions: dict[str, Any], start: int, stop: int
) -> int:
    """Ask trials ``start .. stop - 1``, each with the sampler seeded by its number."""
    for number in range(start, stop):
        study.sampler = _sampler(spec, number)
        study.ask(distributions)
    return stop - start


def _set_attr(study: optuna.Study, trial: optuna.trial.FrozenTrial, key: str, value: Any) -> None:
    # a trial asked by a killed run has no live Trial object: set it through the storage
    study._storage.set_trial_user_attr(trial._trial_id, key, value)


def _evaluate(
    spec: StudySpec,
    study: optuna.Study,
    running: Sequence[optuna.trial.FrozenTrial],
    evaluator: Evaluator,
    limits: Mapping[int, float],
    run: StudyRun,
    on_trial: Callable[[optuna.trial.FrozenTrial], None] | None,
) -> None:
    """Run the episodes of ``running`` trials together, then tell them in trial order.

    Raises:
        PoolFailed: The worker pool broke down (the trials stay asked).
    """
    from optuna.trial import TrialState

    methods: dict[int, Method] = {}
    refused: dict[int, str] = {}
    for t in running:
        m = trial_method(spec, t.number, t.params)
        try:
            check_values(m)
        except InputError as exc:
            refused[t.number] = f"parameters refused: {exc}"
            continue
        methods[t.number] = m
    try:
        records = evaluator.run(spec.split.tune, list(methods.values()))
    except InputError:
        raise
    except Exception as exc:  # the pool itself broke (a worker killed by the OS, ...)
        raise PoolFailed(
            f"the worker pool failed ({one_line(exc)}); run again with --resume to finish"
        ) from None
    n_worlds = len(spec.split.tune.trials)
    for t in sorted(running, key=lambda t: t.number):
        reason = refused.get(t.number)
        recs = records.get(methods[t.number].name, []) if t.number in methods else []
        statuses: dict[str, int] = {}
        for r in recs:
            statuses[r.status] = statuses.get(r.status, 0) + 1
        _set_attr(study, t, "statuses", statuses)
        errors = [r.error for r in recs if r.status == "error"]
        values = [o.value(episodes_of(recs, limits)) for o in spec.objectives]
        if reason is None and errors:
            reason = f"{len(errors)} of {n_worlds} episodes could not run: {errors[0]}"
        elif reason is None and len(recs) < n_worlds:
            reason = f"only {len(recs)} of {n_worlds} episodes ran"
        elif reason is None and not all(np.isfinite(values)):
            reason = "no objective value (no episode has the metric)"
        if reason is not None:
            _set_attr(study, t, "error", reason)
            study.tell(t.number, state=TrialState.FAIL)
        else:
            study.tell(t.number, values if len(values) > 1 else values[0])
        run.told += 1
        if on_trial is not None:
            on_trial(study._storage.get_trial(t._trial_id))


def recommended(spec: StudySpec, study: optuna.Study) -> optuna.trial.FrozenTrial | None:
    """The trial the study recommends (:func:`~hinav.tune.objectives.chosen_trial` over the
    best trial, or the Pareto front), or ``None`` before any trial completed."""
    from optuna.trial import TrialState

    if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        return None
    front = study.best_trials
    number = chosen_trial(spec.objectives, [(t.number, t.values) for t in front])
    return next(t for t in front if t.number == number)


__all__ = [
    "DEFAULTS_ATTR",
    "DEFINITION_FILE",
    "SAMPLERS",
    "STUDY_FILE",
    "Evaluator",
    "PoolFailed",
    "StudyRun",
    "StudySpec",
    "best_overlay",
    "episodes_of",
    "open_study",
    "recommended",
    "run_study",
    "time_limits",
    "trial_method",
]
