"""The study on the analytic toy suite: a known optimum, determinism, failures kept, the
held-back check and the outputs; the split of BARN's worlds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

pytest.importorskip("optuna")

from hinav.bench.store import Store
from hinav.bench.suites import SUITES, resolve_suites
from hinav.bench.suites.tune_toy import MU_OPT, SHIFT, T_MIN, W_OPT
from hinav.tune.objectives import parse_objectives
from hinav.tune.report import held_back, write_report
from hinav.tune.space import resolve
from hinav.tune.split import held_back_seed, split_suite
from hinav.tune.study import Evaluator, StudySpec, recommended, run_study

TOY_PARAMS = "planner.dwa.params.obstacle.weight,controller.horizon_ratio"


def _spec(params: str = TOY_PARAMS, objective: str = "time", **kw: object) -> StudySpec:
    (suite,) = resolve_suites("tune-toy")
    method = suite.methods[0]
    seed = int(kw.pop("seed", 0))  # type: ignore[call-overload]
    return StudySpec(
        suite="tune-toy",
        method=method,
        params=tuple(resolve(params, method)),
        objectives=tuple(parse_objectives(objective)),
        sampler=str(kw.pop("sampler", "tpe")),
        seed=seed,
        batch=int(kw.pop("batch", 4)),  # type: ignore[call-overload]
        split=split_suite(suite, seed, tune_worlds=None, held_back_worlds=None),
    )


def _trials(study: object) -> list[tuple[int, str, dict[str, object], object]]:
    return [(t.number, t.state.name, t.params, t.values) for t in study.get_trials()]  # type: ignore[attr-defined]


def test_the_toy_is_tuned_to_its_known_optimum_within_30_trials(tmp_path: Path) -> None:
    spec = _spec()
    run = run_study(spec, trials=30, out_dir=tmp_path, jobs=1)
    assert (run.asked, run.told, run.episodes) == (30, 30, 30 * 4)
    best = recommended(spec, run.study)
    assert best is not None
    w, mu = (
        best.params["planner.dwa.params.obstacle.weight"],
        best.params["controller.horizon_ratio"],
    )
    # the optimum of each world is within SHIFT of (W_OPT, MU_OPT); the ranges are 1 and 0.9 wide
    assert abs(w - W_OPT) < 0.05 + SHIFT and abs(mu - MU_OPT) < 0.05 + SHIFT
    assert best.values[0] < T_MIN + 0.2  # T_MIN at the optimum, 18.1 s at the defaults
    first = run.study.trials[0]
    assert first.user_attrs["defaults"] and first.params == {
        "planner.dwa.params.obstacle.weight": 0.4,
        "controller.horizon_ratio": 0.4,
    }
    # failures are results: some trials time out on some worlds, none is dropped
    statuses = [t.user_attrs["statuses"] for t in run.study.trials]
    assert any("timeout" in s for s in statuses) and all(sum(s.values()) == 4 for s in statuses)


def test_the_same_seed_gives_the_same_study_and_another_seed_another(tmp_path: Path) -> None:
    a = run_study(_spec(), trials=12, out_dir=tmp_path / "a", jobs=1)
    b = run_study(_spec(), trials=12, out_dir=tmp_path / "b", jobs=1)
    c = run_study(_spec(seed=1), trials=12, out_dir=tmp_path / "c", jobs=1)
    assert _trials(a.study) == _trials(b.study)
    assert _trials(a.study)[1:] != _trials(c.study)[1:]  # trial 0 is the defaults in both


def test_a_resumed_study_goes_on_to_the_trials_of_an_uninterrupted_one(tmp_path: Path) -> None:
    from hinav.tune.study import _ask, _distributions, open_study

    spec = _spec()
    whole = run_study(spec, trials=20, out_dir=tmp_path / "whole", jobs=1)
    part = tmp_path / "part"
    run_study(spec, trials=12, out_dir=part, jobs=1)  # past TPE's 10 random startup trials
    # what a kill inside the next batch leaves: two of its four trials asked, none told
    study = open_study(spec, part, resume=True)
    assert _ask(spec, study, _distributions(spec.params), 12, 14) == 2
    resumed = run_study(spec, trials=20, out_dir=part, jobs=1, resume=True)
    assert (resumed.asked, resumed.told) == (6, 8)  # the batch's other two, then 16..19
    assert _trials(resumed.study) == _trials(whole.study)


def test_another_definition_is_refused_on_resume(tmp_path: Path) -> None:
    from hinav.errors import InputError

    run_study(_spec(), trials=4, out_dir=tmp_path, jobs=1)
    with pytest.raises(InputError, match="already holds a study"):
        run_study(_spec(), trials=4, out_dir=tmp_path, jobs=1)
    with pytest.raises(InputError, match="another batch"):
        run_study(_spec(batch=2), trials=4, out_dir=tmp_path, jobs=1, resume=True)


def test_a_damaged_study_file_is_an_input_error(tmp_path: Path) -> None:
    from hinav.errors import InputError

    (tmp_path / "study.sqlite").write_bytes(b"not a database " * 100)
    with pytest.raises(InputError, match="is not a study of hinav tune"):
        run_study(_spec(), trials=4, out_dir=tmp_path, jobs=1, resume=True)


def test_refused_parameters_fail_their_trial_with_the_reason_and_are_kept(tmp_path: Path) -> None:
    # lookahead_min above the default lookahead_max (0.6) is refused by the model
    spec = _spec(TOY_PARAMS + ",controller.lookahead_min=0.3:0.9")
    run = run_study(spec, trials=12, out_dir=tmp_path, jobs=1)
    failed = [t for t in run.study.trials if t.state.name == "FAIL"]
    assert failed and len(run.study.trials) == 12
    assert all("lookahead_max must be >= lookahead_min" in t.user_attrs["error"] for t in failed)
    written = write_report(spec, run.study, tmp_path, held=None, trials_wanted=12, figures=False)
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["states"]["FAIL"] == len(failed) and len(result["trials"]) == 12
    assert "## Failed trials" in (tmp_path / "report.md").read_text()
    assert tmp_path / "best.yaml" in written


def test_the_held_back_check_and_the_outputs(tmp_path: Path) -> None:
    spec = _spec(objective="time,success")
    run = run_study(spec, trials=12, out_dir=tmp_path, jobs=1)
    best = recommended(spec, run.study)
    assert best is not None and best.number in [t.number for t in run.study.best_trials]
    with Store(tmp_path / "results.sqlite") as store:
        held = held_back(spec, best, Evaluator(store, 1))
        assert {r.suite for r in store.records()} == {"tune-toy/tune", "tune-toy/held-back"}
        seeds = {r.seed for r in store.records("tune-toy/held-back")}
    assert seeds == {held_back_seed(0)}  # other worlds than the tuning ones
    time_row = held.rows["time"]
    assert time_row["defaults"]["n"] == 4 and time_row["best"]["n"] == 4
    diff = time_row["difference"]
    assert diff["mean"] == pytest.approx(time_row["best"]["mean"] - time_row["defaults"]["mean"])
    assert held.rows["success"]["defaults"]["ci95"] is not None  # a Wilson interval
    write_report(spec, run.study, tmp_path, held=held, trials_wanted=12)
    for name in ("history", "importances", "pareto"):
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 1000
    text = (tmp_path / "report.md").read_text()
    assert "## Held-back worlds: best beside the defaults" in text and "Pareto front" in text
    data = yaml.safe_load((tmp_path / "best.yaml").read_text())
    assert data["planner"]["name"] == "improved-dwa"
    w = data["planner"]["dwa"]["params"]["obstacle"]["weight"]
    assert w == best.params["planner.dwa.params.obstacle.weight"]
    assert data["controller"]["horizon_ratio"] == best.params["controller.horizon_ratio"]


def test_cmaes_tunes_the_toy_too(tmp_path: Path) -> None:
    pytest.importorskip("cmaes")
    spec = _spec(sampler="cmaes")
    run = run_study(spec, trials=24, out_dir=tmp_path, jobs=1)
    best = recommended(spec, run.study)
    assert best is not None and best.values[0] < 12.0  # 18.1 s at the defaults


def test_barn_holds_back_the_challenge_s_50_test_worlds() -> None:
    barn = SUITES.get("barn")
    split = split_suite(barn, 0, tune_worlds=None, held_back_worlds=None)
    gen_t, gen_h = split.tune.suite.generator, split.held_back.suite.generator
    held = set(gen_h.worlds)  # type: ignore[attr-defined]
    assert held == set(range(0, 300, 6)) and len(split.held_back.trials) == 50
    assert set(gen_t.worlds).isdisjoint(held) and len(gen_t.worlds) == 250  # type: ignore[attr-defined]
    # a subset is spread over the part, and still never a test world
    few = split_suite(barn, 0, tune_worlds=5, held_back_worlds=3)
    picked = [gen_t.worlds[k] for k in few.tune.trials]  # type: ignore[attr-defined]
    assert len(picked) == 5 and picked[0] == 1 and picked[-1] == 299 and not set(picked) & held
    assert few.held_back.trials == (0, 24, 49)
    # a selection of the suite is split the same way
    sel = split_suite(resolve_suites("barn[0:30]")[0], 0, tune_worlds=None, held_back_worlds=None)
    assert set(sel.held_back.suite.generator.worlds) == {0, 6, 12, 18, 24}  # type: ignore[attr-defined]


@pytest.mark.slow  # a local cluster takes most of a minute to start on a loaded 2-core machine
def test_a_dask_cluster_gives_the_same_study(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    local = run_study(_spec(), trials=8, out_dir=tmp_path / "local", jobs=1)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        remote = run_study(
            _spec(),
            trials=8,
            out_dir=tmp_path / "dask",
            jobs=1,
            scheduler=cluster.scheduler_address,
        )
    assert remote.episodes == 8 * 4 and _trials(remote.study) == _trials(local.study)
    with Store(tmp_path / "dask" / "results.sqlite") as store:
        assert len({r.worker for r in store.records()}) >= 1
