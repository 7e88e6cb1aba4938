"""The ``hinav`` command line.

Exit codes (a public contract): 0 success, 1 the episode or benchmark did not succeed,
2 invalid input (one line on stderr naming the file or option and the field), 3 an
internal error (a bug in hinav, with a hint to report it).
"""

from __future__ import annotations

import os
import signal
import sys

import typer

# importing a command module registers its commands; `run` first, as `hinav --help` lists
from hinav.cli import run  # noqa: F401  # isort: skip
from hinav.cli import files, tools  # noqa: F401  # isort: skip
from hinav.cli.common import EXIT_INTERNAL, EXIT_INTERRUPTED, app, error_line
from hinav.errors import EXIT_INVALID, EXIT_OK, EXIT_TERMINATED, InputError, Terminated

_ClickException: type[Exception] = next(
    c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException"
)  # click's base of usage errors (typer may vendor click, so found from typer's own)


def _usage_line(exc: Exception) -> str:
    """A click usage error (bad option value, unknown option or command) as one line."""
    message = " ".join(str(getattr(exc, "format_message", lambda: str(exc))()).split())
    hint = getattr(exc, "param_hint", None)
    param = getattr(exc, "param", None)
    if hint is None and param is not None:
        hint = "/".join(getattr(param, "opts", []) or [str(getattr(param, "name", ""))])
    if isinstance(hint, list | tuple):
        hint = "/".join(str(h) for h in hint)
    ctx = getattr(exc, "ctx", None)
    where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
    hint = str(hint).strip("'\"") if hint else ""
    if hint:
        message = message.removeprefix(f"Invalid value for '{hint}': ")
    return f"hinav: error: {hint + ': ' if hint else ''}{message}{where}"


def main() -> None:
    """Console entry point: run the app, turning usage errors and stray errors into one line.

    Exit codes: 0 success, 1 an episode or a benchmark trial did not succeed, 2 invalid
    input (one line naming the file or option and the field), 3 an internal error (a bug in
    hinav: please report it with the command and ``HINAV_DEBUG=1``'s traceback).
    """
    terminated = False

    def on_sigterm(signum: int, frame: object) -> None:
        # SIGTERM (timeout, CI, cluster schedulers) unwinds as Ctrl-C does: a sweep's
        # worker pool is shut down with it and the store keeps every finished trial
        nonlocal terminated
        terminated = True
        raise Terminated

    signal.signal(signal.SIGTERM, on_sigterm)
    try:
        code = app(standalone_mode=False, prog_name="hinav")
    except InputError as exc:  # pragma: no cover - commands handle their own
        error_line(f"hinav: error: {exc}")
        sys.exit(EXIT_INVALID)
    except _ClickException as exc:
        error_line(_usage_line(exc))
        sys.exit(EXIT_INVALID)
    except (KeyboardInterrupt, typer.Abort):  # click turns Ctrl-C into Abort or code 130
        code = EXIT_INTERRUPTED
    except Exception as exc:
        if os.environ.get("HINAV_DEBUG"):
            raise
        error_line(
            f"hinav: internal error: {type(exc).__name__}: {exc} -- this is a bug in hinav: "
            "please report it with the command line and the traceback HINAV_DEBUG=1 prints"
        )
        sys.exit(EXIT_INTERNAL)
    if terminated:
        error_line(
            "hinav: terminated (SIGTERM); a bench sweep or a tune study goes on with --resume"
        )
        sys.exit(EXIT_TERMINATED)
    if code == EXIT_INTERRUPTED:
        error_line("hinav: interrupted; a bench sweep or a tune study goes on with --resume")
    sys.exit(code if isinstance(code, int) else EXIT_OK)


__all__ = ["app", "main"]
