"""Strict JSON text: what the project's JSON files are written as (problem, solution, summary).

Strict JSON has no NaN or infinity: non-finite numbers are written as ``null``. Floats keep all
their digits, so reading the text back gives the same numbers; lists of numbers stay on one line.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from vhwalkgen.io.atomic import write_atomic

__all__ = ["dumps", "finite_or_none", "write_json_atomic"]


def finite_or_none(value: Any) -> Any:
    """Non-finite floats become ``null`` (strict JSON has no NaN); everything else is unchanged."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(x) for k, x in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(x) for x in value]
    if isinstance(value, np.generic):
        return finite_or_none(value.item())
    return value


def _format(value: Any, depth: int) -> str:
    pad, inner = "  " * depth, "  " * (depth + 1)
    if isinstance(value, dict) and value:
        items = (f"{inner}{json.dumps(str(k))}: {_format(x, depth + 1)}" for k, x in value.items())
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list) and any(isinstance(x, (dict, list)) for x in value):
        return "[\n" + ",\n".join(inner + _format(x, depth + 1) for x in value) + "\n" + pad + "]"
    return json.dumps(value, allow_nan=False)


def dumps(data: Any) -> str:
    """Strict JSON text ending in a newline: indented, each list of numbers on one line.

    Non-finite numbers are written as ``null`` (strict JSON has no NaN); floats are written
    with all their digits, so reading the text back gives the same numbers.
    """
    return _format(finite_or_none(data), 0) + "\n"


def write_json_atomic(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as JSON to ``path`` atomically (see :func:`vhwalkgen.io.atomic.write_atomic`).

    Raises:
        ConfigError: The folder is not writable.
    """
    return write_atomic(path, dumps(data))
