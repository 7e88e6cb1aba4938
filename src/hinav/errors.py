"""Error types and the CLI's exit-code contract.

Exit codes (a public contract): 0 the episode or command succeeded, 1 an episode or
benchmark ran but did not succeed, 2 invalid input (a malformed file, field or argument).
"""

from __future__ import annotations

from pathlib import Path

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_INVALID = 2
EXIT_TERMINATED = 143
"""A command stopped by SIGTERM (128 + 15); Ctrl-C gives 130."""


class HinavError(Exception):
    """Base class of hinav's own errors."""


class InputError(HinavError):
    """Invalid user input: a file, a field of a file, or a parameter.

    The message is one line: ``<source>: <field>: <what is wrong>``.
    """

    def __init__(self, message: str, *, source: str | Path | None = None, field: str | None = None):
        self.source = str(source) if source is not None else None
        self.field = field
        self.reason = message
        parts = [p for p in (self.source, field, message) if p]
        super().__init__(": ".join(parts))


class PlanningError(HinavError):
    """A request that cannot be planned: start or goal in collision, no path exists."""


class NumericalError(HinavError):
    """A state or command that is not finite where a finite value is required."""


class Terminated(KeyboardInterrupt):
    """SIGTERM during a long command (a benchmark sweep): stop like Ctrl-C, exit 143."""
