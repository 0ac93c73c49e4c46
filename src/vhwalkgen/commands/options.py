"""Arguments and options that several commands share, each written once."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

F = TypeVar("F", bound=Callable[..., Any])

#: An existing folder (a run folder to read).
FOLDER = click.Path(exists=True, file_okay=False, path_type=Path)
#: A folder to write.
NEW_FOLDER = click.Path(file_okay=False, path_type=Path)
#: A file to write.
NEW_FILE = click.Path(dir_okay=False, path_type=Path)

#: ``RUN_DIR``: a run folder written by ``vhwalkgen simulate``.
run_dir = click.argument("run_dir", type=FOLDER)
quiet = click.option("--quiet", is_flag=True, help="No progress bar.")
unsafe = click.option(
    "--unsafe",
    is_flag=True,
    help="Run values beyond the plausible ranges of docs/scenarios.md (research runs).",
)


def force(what: str) -> Callable[[F], F]:
    """``--force``: replace ``--out`` even if it is not ``what``'s folder (``"an earlier run"``)."""
    return click.option("--force", is_flag=True, help=f"Replace --out even if it is not {what}'s folder.")


def compare(help_text: str) -> Callable[[F], F]:
    """``--compare OTHER_RUN``: a second run folder."""
    return click.option("--compare", type=FOLDER, default=None, help=help_text)


_ENGINE = click.option(
    "--engine",
    type=click.Choice(["auto", "ray", "serial"]),
    default="auto",
    show_default=True,
    help="auto: Ray when installed (pip install 'vhwalkgen[sweep]'), else serial.",
)
_ADDRESS = click.option("--address", default=None, help="A Ray cluster's address (default: a local Ray).")
_JOBS = click.option(
    "--jobs", type=click.IntRange(min=1), default=None, help="Workers of a local Ray (default: CPU count)."
)


def ray(function: F) -> F:
    """``--engine``, ``--address`` and ``--jobs``: where the walks of a sweep or a push map run."""
    return _ENGINE(_ADDRESS(_JOBS(function)))
