"""Output paths checked before the work that fills them: a long run or sweep must not
fail at its end because its directory or file cannot be written."""

from __future__ import annotations

import os
from pathlib import Path

from hinav.errors import InputError


def _probe(directory: Path) -> None:
    probe = directory / f".hinav-write-test-{os.getpid()}"
    probe.write_bytes(b"")
    probe.unlink()


def writable_dir(path: Path, field: str) -> None:
    """Make the directory ``path`` and check that files can be written into it.

    Raises:
        InputError: ``path`` is a file, or files cannot be written there (naming ``field``,
            the option or key the path came from).
    """
    if path.exists() and not path.is_dir():
        raise InputError("is a file, not a directory", source=path, field=field)
    try:
        path.mkdir(parents=True, exist_ok=True)
        _probe(path)
    except OSError as exc:
        raise InputError(
            f"cannot write into this directory ({exc.strerror or exc})", source=path, field=field
        ) from None


def writable_file(path: Path, field: str) -> None:
    """Check that the file ``path`` can be written: an existing file opened for appending
    (which changes nothing), a new one's folder made and written into.

    Raises:
        InputError: ``path`` is a directory or not a regular file, a folder on its way is a
            file, or it cannot be written (naming ``field``).
    """
    if path.is_dir():
        raise InputError("is a directory, not a file", source=path, field=field)
    if path.exists() and not path.is_file():
        raise InputError("is not a regular file", source=path, field=field)
    blocking = next((p for p in path.parents if p.exists()), None)
    if blocking is not None and not blocking.is_dir():
        raise InputError(f"{blocking} is a file, not a folder", source=path, field=field)
    try:
        if path.exists():
            with path.open("a"):
                pass
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            _probe(path.parent)
    except OSError as exc:
        raise InputError(
            f"cannot write this file ({exc.strerror or exc})", source=path, field=field
        ) from None
