"""Optional dependencies: import one, or say in one line which extra installs it."""

from __future__ import annotations

import importlib
from typing import Any

from vhwalkgen.errors import ConfigError

__all__ = ["require"]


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
