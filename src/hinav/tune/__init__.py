"""``hinav tune``: tune a stack's parameters on a benchmark suite and check them on held-back
worlds (issue 20).

* :mod:`.space` — the search space: dotted names and globs resolved against the typed
  config models, bounds from their constraints or tuning ranges;
* :mod:`.objectives` — what is optimised (success-weighted time, BARN's score, success,
  IAE, clearance), one or several at once;
* :mod:`.split` — the tuning / held-back split of a suite's worlds;
* :mod:`.study` — the Optuna study, run through the benchmark's workers and store;
* :mod:`.report` and :mod:`.figures` — ``best.yaml``, ``result.json``, ``report.md``;
* :mod:`.commands` — the command.

Optuna (the ``tune`` extra) is imported only when a study runs: importing hinav, or this
package, does not import it.
"""
