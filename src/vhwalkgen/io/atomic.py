"""Atomic writes: a reader sees the old file (or folder) or the complete new one, never a partial write."""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, TypeVar

from vhwalkgen.errors import ConfigError

__all__ = ["write_atomic", "replace_folder", "check_replaceable"]

T = TypeVar("T")


def write_atomic(
    path: str | os.PathLike[str],
    body: str | bytes | Callable[[IO[Any]], None],
    *,
    binary: bool = False,
    field: str = "output file",
) -> Path:
    """Write ``body`` to ``path`` through a temporary sibling, ``fsync`` and ``os.replace``.

    Args:
        path: Target file, in an existing folder.
        body: The text (bytes), or a function that writes it to the open file.
        binary: Open the file for bytes (implied by a ``bytes`` body).
        field: What the error names when the location is not writable.

    Raises:
        ConfigError: The location is not writable (named, with the reason).
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, temporary = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as error:
        raise _unwritable(field, target, error) from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes 0600; a result file is as readable as any other
        binary = binary or isinstance(body, bytes)
        text: dict[str, Any] = {} if binary else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, "wb" if binary else "w", **text) as handle:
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
            raise _unwritable(field, target, error) from None
        raise
    return target


def _unwritable(kind: str, path: Path, error: OSError) -> ConfigError:
    return ConfigError(kind, str(path), f"a writable path ({error.strerror or error})")


def _target(path: str | os.PathLike[str]) -> Path:
    """The folder a write to ``path`` replaces: absolute, through a symbolic link to its target."""
    target = Path(os.path.abspath(path))
    return target.resolve() if target.is_symlink() else target


def check_replaceable(
    path: str | os.PathLike[str], foreign: Callable[[Path], str | None], *, force: bool = False
) -> Path:
    """Refuse to write a folder at ``path`` over something that is not an earlier one of its kind.

    Args:
        path: The folder to be written.
        foreign: Given an existing folder, ``None`` when it may be replaced (empty, or written by
            the same command), else why not, in words (``"it holds notes.txt"``).
        force: Replace whatever is there.

    Returns:
        The absolute folder that will be replaced (a symbolic link's target).

    Raises:
        ConfigError: ``path`` holds something else and not ``force``.
    """
    target = _target(path)
    if force or not os.path.lexists(target):
        return target
    if not target.is_dir():
        why = "it is a file"
    else:
        try:
            why = foreign(target) or ""
        except OSError as error:
            raise _unwritable("output folder", target, error) from None
        if not why:
            return target
    raise ConfigError(
        "output folder",
        str(path),
        f"a new or empty folder, or an earlier run's folder, which is replaced whole ({why}; "
        "--force replaces it anyway)",
    )


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux ``renameat2(RENAME_EXCHANGE)``); ``False`` where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    return int(renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)) == 0


def _fsync_tree(folder: Path) -> None:
    """Flush the files of ``folder`` and the folder itself to disk (best effort)."""
    for entry in [*folder.iterdir(), folder]:
        try:
            fd = os.open(entry, os.O_RDONLY)
        except OSError:
            continue
        try:
            os.fsync(fd)
        except OSError:
            pass
        finally:
            os.close(fd)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def replace_folder(
    path: str | os.PathLike[str],
    fill: Callable[[Path], T],
    foreign: Callable[[Path], str | None],
    *,
    force: bool = False,
) -> T:
    """Write a whole folder: fill a temporary sibling, then swap it in for ``path`` by renames.

    The earlier folder at ``path`` (if any) is replaced as a whole, so nothing of it stays beside
    the new files; if ``fill`` fails, the earlier folder is left as it was and the temporary one
    removed. On Linux the swap is one ``renameat2(RENAME_EXCHANGE)``: at every moment ``path``
    holds the old folder or the complete new one. Elsewhere it is two renames (the old folder
    moved to a hidden sibling ``.NAME.*.old``, the new one moved in), and a crash between them
    leaves the old folder in that sibling.

    Args:
        path: The folder to write; its parent is created if need be.
        fill: Writes the folder's files into the folder it is given and returns anything.
        foreign: See :func:`check_replaceable`.
        force: Replace whatever is at ``path``.

    Returns:
        What ``fill`` returned.

    Raises:
        ConfigError: ``path`` holds something else (and not ``force``), or cannot be written.
    """
    target = check_replaceable(path, foreign, force=force)
    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        temporary = Path(tempfile.mkdtemp(dir=parent, prefix=f".{target.name}.", suffix=".tmp"))
    except OSError as error:
        raise _unwritable("output folder", target, error) from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o777 & ~umask)  # mkdtemp makes 0700; a run folder is as readable as any other
        result = fill(temporary)
        _fsync_tree(temporary)
        if not os.path.lexists(target):
            os.rename(temporary, target)
        elif _exchange(temporary, target):
            _remove(temporary)  # now the old folder
        else:
            old = temporary.with_suffix(".old")
            os.rename(target, old)
            try:
                os.rename(temporary, target)
            except BaseException:
                os.rename(old, target)
                raise
            _remove(old)
    except BaseException as error:
        _remove(temporary)
        if isinstance(error, OSError):
            raise _unwritable("output folder", target, error) from None
        raise
    try:
        fd = os.open(parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass
    return result
