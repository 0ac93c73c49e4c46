"""Atomic file writes: a reader sees the old file or the complete new one, never a partial write."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from vhwalkgen.errors import ConfigError

__all__ = ["write_atomic"]


def write_atomic(path: str | os.PathLike[str], body: str | Callable[[IO[str]], None]) -> Path:
    """Write text to ``path`` through a temporary sibling, ``fsync`` and ``os.replace``.

    Args:
        path: Target file, in an existing folder.
        body: The text, or a function that writes it to the open file.

    Raises:
        ConfigError: The location is not writable (named, with the reason).
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, temporary = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as error:
        raise ConfigError(
            "output file", str(target), f"a writable path ({error.strerror or error})"
        ) from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes 0600; a result file is as readable as any other
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            if callable(body):
                body(handle)
            else:
                handle.write(body)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, target)
    except BaseException as error:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(error, OSError):
            raise ConfigError(
                "output file", str(target), f"a writable path ({error.strerror or error})"
            ) from None
        raise
    return target
