"""Optional dependencies: import one, or say in one line which extra installs it; and ``tomllib``.

``tomllib`` is the standard library's TOML reader, or its backport ``tomli`` before Python 3.11.
"""

from __future__ import annotations

import importlib
import sys
from typing import Any

from vhwalkgen.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["require", "tomllib"]


def require(module: str, extra: str, field: str, detail: str = "") -> Any:
    """The imported ``module``, or a :class:`ConfigError` naming the extra that installs it.

    Args:
        module: What to import (``"plotly.graph_objects"``).
        extra: The extra of vhwalkgen that brings it (``"report"``).
        field: What needs it, as the error's field (a command or option: ``"report"``).
        detail: Appended to the message (the packages the extra installs, say).
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        allowed = f"the {extra} extra: pip install 'vhwalkgen[{extra}]'" + (f" ({detail})" if detail else "")
        raise ConfigError(field, module.split(".")[0], allowed) from None
