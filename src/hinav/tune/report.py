"""The outputs of a study: the held-back check, ``best.yaml``, ``result.json`` and
``report.md`` with its figures.

Held-back check: the method's own parameters (``defaults``) and the recommended trial's
(``best-trial-NNNN``) are run on the held-back worlds (:mod:`hinav.tune.split`), which the
study never saw. Per quantity the report gives both means with their 95 % intervals
(Student t; success rates Wilson, see :mod:`hinav.bench.tables`) and the paired difference
best minus defaults over the same worlds, with its 95 % t interval: the difference is
significant at 5 % when that interval leaves out 0.

``result.json`` (a public contract: keys are added, never renamed) holds the definition,
every trial (number, state, parameters, values, episode statuses, error), the Pareto front,
the recommended trial, the importances and the held-back figures.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import yaml

from hinav import __version__ as HINAV_VERSION
from hinav.bench.tables import fmt_rate, fmt_stat, md_table, mean_ci, wilson
from hinav.tune.objectives import OBJECTIVES, Objective
from hinav.tune.study import DEFAULTS_ATTR, Evaluator, StudySpec, best_overlay, time_limits

if TYPE_CHECKING:
    import optuna

RESULT_FILE = "result.json"
REPORT_FILE = "report.md"
BEST_FILE = "best.yaml"
FIGURES = "figures"


@dataclass(frozen=True)
class HeldBack:
    """The held-back check: per quantity, the stats of the defaults, of the best and of
    their paired difference (JSON-ready dicts)."""

    best_trial: int
    rows: dict[str, dict[str, Any]]


def trial_rows(study: optuna.Study) -> list[dict[str, Any]]:
    """Every trial of the study as a JSON-ready record (none is left out)."""
    out = []
    for t in study.get_trials(deepcopy=False):
        out.append(
            {
                "number": t.number,
                "state": t.state.name,
                "params": dict(t.params),
                "values": list(t.values) if t.values is not None else None,
                "statuses": t.user_attrs.get("statuses", {}),
                "error": t.user_attrs.get("error"),
                "defaults": bool(t.user_attrs.get(DEFAULTS_ATTR, False)),
            }
        )
    return out


def _quantities(spec: StudySpec) -> list[Objective]:
    out = list(spec.objectives)
    extra = ["success", "time"]
    if "barn_score" in spec.split.held_back.suite.metrics:
        extra.append("barn-score")
    out += [OBJECTIVES[n] for n in extra if OBJECTIVES[n] not in out]
    return out


def held_back(spec: StudySpec, best: optuna.trial.FrozenTrial, evaluator: Evaluator) -> HeldBack:
    """Run the defaults and the recommended trial on the held-back worlds (module docstring)."""
    part = spec.split.held_back
    defaults = spec.method.with_overlay(best_overlay(spec, {}), name="defaults")
    tuned = spec.method.with_overlay(
        best_overlay(spec, best.params), name=f"best-trial-{best.number:04d}"
    )
    records = evaluator.run(part, [defaults, tuned])
    limits = time_limits(part)
    rows: dict[str, dict[str, Any]] = {}
    for q in _quantities(spec):
        per: dict[str, dict[int, float]] = {}
        for key, m in (("defaults", defaults), ("best", tuned)):
            per[key] = {
                r.trial: v
                for r in records[m.name]
                if r.status != "error"
                and (v := q.episode(r.status, r.metrics, limits[r.trial])) is not None
            }
        row: dict[str, Any] = {"label": q.label, "direction": q.direction}
        for key in ("defaults", "best"):
            values = list(per[key].values())
            if q.name == "success":
                row[key] = wilson(int(sum(values)), len(values))
            else:
                row[key] = mean_ci(values)
        common = sorted(set(per["defaults"]) & set(per["best"]))
        row["difference"] = mean_ci([per["best"][k] - per["defaults"][k] for k in common])
        rows[q.name] = row
    return HeldBack(best_trial=best.number, rows=rows)


def importances(spec: StudySpec, study: optuna.Study) -> tuple[dict[str, dict[str, float]], str]:
    """PED-ANOVA importances of the parameters for each objective, and a note when they
    could not be computed (too few completed trials)."""
    import optuna

    if len(spec.params) == 1:
        return {o.name: {spec.params[0].name: 1.0} for o in spec.objectives}, ""
    out: dict[str, dict[str, float]] = {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # PED-ANOVA is marked experimental
            evaluator = optuna.importance.PedAnovaImportanceEvaluator()
            for i, o in enumerate(spec.objectives):
                target = (lambda t, i=i: t.values[i]) if len(spec.objectives) > 1 else None
                imp = optuna.importance.get_param_importances(
                    study, evaluator=evaluator, target=target
                )
                out[o.name] = {k: float(v) for k, v in imp.items()}
    except (ValueError, RuntimeError, ZeroDivisionError) as exc:
        return {}, f"importances not computed: {' '.join(str(exc).split())[:120]}"
    return out, ""


def write_best(spec: StudySpec, best: optuna.trial.FrozenTrial, out_dir: FsPath) -> FsPath:
    """``DIR/best.yaml``: the recommended trial's overlay (for ``--params``)."""
    ov = best_overlay(spec, best.params)
    data: dict[str, Any] = {}
    for section, name in (("planner", ov.planner_name), ("controller", ov.controller_name)):
        if ov.params(section):
            data[section] = {"name": name, **ov.params(section)}
    values = ", ".join(
        f"{o.name} {v:.4g}" for o, v in zip(spec.objectives, best.values, strict=True)
    )
    head = (
        f"# hinav tune: trial {best.number} of the study on {spec.suite} ({spec.method.name}), "
        f"tuning worlds: {values}\n# hinav run --params {BEST_FILE} / hinav bench SUITE --params "
        f"{BEST_FILE}\n"
    )
    path = out_dir / BEST_FILE
    path.write_text(head + yaml.safe_dump(data, sort_keys=False))
    return path


def _draw(
    spec: StudySpec,
    out_dir: FsPath,
    trials: list[dict[str, Any]],
    imp: Mapping[str, Mapping[str, float]],
    front: Sequence[int],
    chosen: int | None,
) -> dict[str, str]:
    from hinav.tune.figures import history_figure, importance_figure, pareto_figure

    fig_dir = out_dir / FIGURES
    drawn = {"history": history_figure(fig_dir / "history.png", spec.objectives, trials)}
    if imp:
        drawn["importances"] = importance_figure(fig_dir / "importances.png", spec.objectives, imp)
    if len(spec.objectives) > 1:
        drawn["pareto"] = pareto_figure(
            fig_dir / "pareto.png", spec.objectives, trials, front, chosen
        )
    return {k: str(v.relative_to(out_dir)) for k, v in drawn.items()}


def write_report(
    spec: StudySpec,
    study: optuna.Study,
    out_dir: FsPath,
    *,
    held: HeldBack | None,
    trials_wanted: int,
    figures: bool = True,
) -> list[FsPath]:
    """Write ``result.json``, ``report.md``, the figures (and ``best.yaml`` when a trial
    completed); return the paths written."""
    from hinav.tune.study import recommended

    trials = trial_rows(study)
    best = recommended(spec, study)
    front = [t.number for t in study.best_trials] if best is not None else []
    imp, imp_note = importances(spec, study) if best is not None else ({}, "no completed trial")
    drawn = (
        _draw(spec, out_dir, trials, imp, front, best.number if best else None) if figures else {}
    )
    written: list[FsPath] = []
    if best is not None:
        written.append(write_best(spec, best, out_dir))
    result = {
        "hinav_version": HINAV_VERSION,
        "definition": spec.definition(),
        "split_note": spec.split.note,
        "trials_wanted": trials_wanted,
        "trials": trials,
        "states": _states(trials),
        "pareto_front": front,
        "recommended": None if best is None else best.number,
        "importances": imp,
        "importances_note": imp_note,
        "held_back": None if held is None else {"best_trial": held.best_trial, **held.rows},
        "figures": drawn,
    }
    path = out_dir / RESULT_FILE
    path.write_text(json.dumps(_finite(result), indent=2, sort_keys=True) + "\n")
    written.append(path)
    report = out_dir / REPORT_FILE
    report.write_text("\n".join(_markdown(spec, result)) + "\n")
    written.append(report)
    return written


def _states(trials: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for t in trials:
        out[t["state"]] = out.get(t["state"], 0) + 1
    return out


def _finite(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _value(x: Any) -> str:
    if isinstance(x, bool) or not isinstance(x, int | float):
        return str(x)
    return f"{x:.4g}"


def _markdown(spec: StudySpec, result: Mapping[str, Any]) -> list[str]:
    d = result["definition"]
    trials = result["trials"]
    best_no = result["recommended"]
    best = next((t for t in trials if t["number"] == best_no), None)
    lines = [
        f"# hinav tune: {spec.suite}, {spec.method.name}",
        "",
        f"Sampler `{d['sampler']}` (seed {d['seed']}, batches of {d['batch']}), objectives "
        + ", ".join(f"`{o['name']}` ({o['direction']})" for o in d["objectives"])
        + f"; {len(trials)} of {result['trials_wanted']} trials "
        f"({', '.join(f'{k} {v}' for k, v in sorted(result['states'].items()))}); "
        f"{len(d['tune_worlds'])} tuning worlds per trial.",
        "",
        f"Split: {result['split_note']}. The study never ran the held-back episodes.",
        "",
        "## Parameters",
        "",
    ]
    rows = []
    for p in spec.params:
        where = (
            "{" + ", ".join(map(str, p.choices)) + "}"
            if p.kind == "choice"
            else (f"[{p.low:.4g}, {p.high:.4g}]{' log' if p.log else ''}")
        )
        tuned = _value(best["params"].get(p.name)) if best else "–"
        rows.append([f"`{p.name}`", where, _value(p.default), tuned, p.description])
    lines += md_table(["parameter", "range", "default", "best", "description"], rows)
    lines += ["", "## Best trial", ""]
    if best is None:
        lines.append("No trial completed: no best parameters, no held-back check.")
    else:
        values = ", ".join(
            f"{o.label} {v:.4g}" for o, v in zip(spec.objectives, best["values"], strict=True)
        )
        defaults = next((t for t in trials if t["defaults"] and t["values"]), None)
        lines.append(f"Trial {best_no} on the tuning worlds: {values}.")
        if defaults is not None:
            dv = ", ".join(
                f"{o.label} {v:.4g}"
                for o, v in zip(spec.objectives, defaults["values"], strict=True)
            )
            lines.append(f"The defaults (trial {defaults['number']}): {dv}.")
        if len(spec.objectives) > 1:
            lines.append(
                f"Pareto front: trials {', '.join(map(str, result['pareto_front']))}; the "
                "recommended one is the front's best in the first objective."
            )
        lines += ["", f"`{BEST_FILE}` holds its parameters as a `planner:`/`controller:` overlay."]
    lines += _held_back_lines(result.get("held_back"))
    lines += _failures(trials)
    lines += ["", "## Figures", ""]
    if result.get("importances_note"):
        lines += [result["importances_note"], ""]
    for key, rel in result["figures"].items():
        lines += [f"![{key}]({rel})", ""]
    return lines


def _held_back_lines(held: Mapping[str, Any] | None) -> list[str]:
    lines = ["", "## Held-back worlds: best beside the defaults", ""]
    if held is None:
        return [*lines, "Not run (no completed trial, or --no-held-back)."]
    rows = []
    for name, row in held.items():
        if name == "best_trial":
            continue
        fmt = fmt_rate if name == "success" else fmt_stat
        diff = row["difference"]
        ci = diff.get("ci95")
        sig = "–" if ci is None else ("yes" if ci[0] > 0 or ci[1] < 0 else "no")
        scale = 100.0 if name == "success" else 1.0
        d_text = "–" if diff.get("mean") is None else f"{scale * diff['mean']:+.4g}"
        if ci is not None:
            d_text += f" [{scale * ci[0]:+.4g}, {scale * ci[1]:+.4g}]"
        rows.append([row["label"] + (" (pp)" if name == "success" else ""), row["direction"],
                     fmt(row["defaults"]), fmt(row["best"]), d_text, sig])  # fmt: skip
    lines += md_table(
        ["quantity", "better", "defaults", f"best (trial {held['best_trial']})",
         "best − defaults, paired [95 % CI]", "significant"],
        rows,
    )  # fmt: skip
    lines += [
        "",
        "Means ± 95 % t half-widths; success rates with their Wilson intervals. The paired "
        "difference is taken world by world over the held-back worlds.",
    ]
    return lines


def _failures(trials: Sequence[Mapping[str, Any]]) -> list[str]:
    failed = [t for t in trials if t["state"] == "FAIL"]
    lines = ["", "## Failed trials", ""]
    if not failed:
        return [*lines, "None: every trial ran all its episodes."]
    rows = [[str(t["number"]), str(t["error"])] for t in failed[:20]]
    lines += md_table(["trial", "why"], rows)
    if len(failed) > 20:
        lines += ["", f"... and {len(failed) - 20} more (all in {RESULT_FILE})."]
    return lines


__all__ = [
    "BEST_FILE",
    "REPORT_FILE",
    "RESULT_FILE",
    "HeldBack",
    "held_back",
    "importances",
    "trial_rows",
    "write_best",
    "write_report",
]
