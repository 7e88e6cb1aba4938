"""Golden per-cycle logs: the bundled scenarios under the default stacks, bit for bit.

Every behaviour change shows up as a difference against these files. A refactor keeps
them bit for bit; a deliberate behaviour change regenerates them (``make goldens``) in
the same commit and says why in its message.

Run as a script to regenerate (``--write``) or to compare (the default) every case.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hinav.sim.metrics import wall_clock

DATA = Path(__file__).with_name("data")
SEED = 0


@dataclass(frozen=True)
class Case:
    """A built-in scenario (or ``soak-N``: soak episode N, faults included) and a stack."""

    scenario: str
    planner: str
    controller: str

    @property
    def stem(self) -> str:
        return f"{self.scenario}__{self.planner}__{self.controller}"

    @property
    def file(self) -> Path:
        return DATA / f"{self.stem}.npz"


SCENARIOS = ("aisle", "aisle-clear", "depot", "tb3-world")
STACKS = (
    ("improved-dwa", "adaptive-mpc"),  # the default: the paper's full stack
    ("dwa", "mpc"),  # the paper's baselines
    ("improved-dwa", "pid"),  # Table 3's PID row
)
EXTRA = (
    Case("aisle-clear", "none", "adaptive-mpc"),
    Case("aisle-clear", "improved-dwa", "dwa-direct"),
    Case("aisle-clear", "improved-dwa", "mpc"),
)
SOAK = tuple(Case(f"soak-{n}", "improved-dwa", "adaptive-mpc") for n in (1, 3, 4, 6, 8, 10))
"""Soak episodes: MPC failures, actuation, lidar and pose faults, a gap, people."""
CASES = tuple(Case(s, p, c) for s in SCENARIOS for p, c in STACKS) + EXTRA + SOAK


def scenario_of(case: Case) -> Any:
    from hinav.config import validate
    from hinav.scenario.spec import ScenarioSpec, build_scenario, load_scenario

    if not case.scenario.startswith("soak-"):
        return load_scenario(case.scenario)
    from hinav.bench.soak import SoakWorld

    spec = SoakWorld().spec(int(case.scenario.removeprefix("soak-")), SEED)
    return build_scenario(validate(ScenarioSpec, spec, source=case.scenario))


def _metrics_json(metrics: dict[str, Any]) -> str:
    """The deterministic metrics (wall-clock ones dropped), as canonical JSON."""
    kept = {k: v for k, v in metrics.items() if not wall_clock(k)}
    return json.dumps(kept, sort_keys=True, default=str)


def record(case: Case) -> dict[str, np.ndarray]:
    """Run ``case`` and return the arrays of its golden file."""
    from hinav.sim.episode import run_episode

    result = run_episode(
        scenario_of(case), planner=case.planner, controller=case.controller, seed=SEED
    )
    arrays: dict[str, np.ndarray] = {f"col:{k}": v for k, v in result.log.columns.items()}
    arrays["__legends__"] = np.array(json.dumps(result.log.legends, sort_keys=True))
    arrays["__metrics__"] = np.array(_metrics_json(result.metrics))
    arrays["__status__"] = np.array(str(result.status))
    return arrays


def load(case: Case) -> dict[str, np.ndarray]:
    with np.load(case.file, allow_pickle=False) as data:
        return {k: np.asarray(data[k]) for k in data.files}


def differences(expected: dict[str, np.ndarray], actual: dict[str, np.ndarray]) -> list[str]:
    """What differs, bit for bit (NaN payloads and the sign of zero included)."""
    out: list[str] = []
    for key in sorted(set(expected) | set(actual)):
        if key not in actual:
            out.append(f"{key}: missing now")
            continue
        if key not in expected:
            out.append(f"{key}: new")
            continue
        a, b = expected[key], actual[key]
        if a.dtype.kind in "US" or b.dtype.kind in "US":
            if str(a) != str(b):
                out.append(f"{key}: {str(a)[:120]!r} -> {str(b)[:120]!r}")
            continue
        if a.shape != b.shape:
            out.append(f"{key}: shape {a.shape} -> {b.shape}")
            continue
        if a.tobytes() != b.tobytes():
            bad = np.flatnonzero(a.view(np.uint64) != b.view(np.uint64))
            out.append(
                f"{key}: {bad.size} of {a.size} values differ, first at row {int(bad[0])} "
                f"({a.flat[bad[0]]!r} -> {b.flat[bad[0]]!r})"
            )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="regenerate the golden files")
    parser.add_argument("--only", default="", help="substring of the case names to run")
    args = parser.parse_args(argv)
    DATA.mkdir(parents=True, exist_ok=True)
    failed = 0
    for case in CASES:
        if args.only and args.only not in case.stem:
            continue
        arrays = record(case)
        if args.write:
            np.savez_compressed(case.file, **arrays)  # type: ignore[arg-type]
            print(f"wrote {case.file.name}: {arrays['__status__']}, {len(arrays['col:t'])} cycles")
            continue
        diff = differences(load(case), arrays) if case.file.exists() else ["no golden file"]
        print(f"{case.stem}: {'same' if not diff else 'DIFFERS'}")
        for line in diff[:20]:
            print(f"    {line}")
        failed += bool(diff)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
