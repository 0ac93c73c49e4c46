"""QP backends behind one interface, chosen by name.

==============  ==========================================  ==========================
name            method                                      install
==============  ==========================================  ==========================
``daqp``        dual active set, warm-started (default)     core dependency
``quadprog``    Goldfarb-Idnani, the paper's [13]           core dependency
``proxsuite``   proximal augmented Lagrangian (ProxQP)      ``pip install vhwalkgen[proxsuite]``
==============  ==========================================  ==========================
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from vhwalkgen.errors import SolverError
from vhwalkgen.qp.base import QPBackend, QPResult, QPStatus

__all__ = [
    "QPBackend",
    "QPResult",
    "QPStatus",
    "available_backends",
    "make_backend",
    "BACKENDS",
    "DEFAULT_BACKEND",
]

DEFAULT_BACKEND = "daqp"

#: name -> (module, class, pip extra that installs it)
BACKENDS: dict[str, tuple[str, str, str]] = {
    "daqp": ("vhwalkgen.qp.daqp_", "DaqpBackend", "daqp"),
    "quadprog": ("vhwalkgen.qp.quadprog_", "QuadprogBackend", "quadprog"),
    "proxsuite": ("vhwalkgen.qp.proxsuite_", "ProxsuiteBackend", "vhwalkgen[proxsuite]"),
}


def _factory(name: str) -> Callable[[], QPBackend]:
    module, cls, _ = BACKENDS[name]
    factory: Callable[[], QPBackend] = getattr(importlib.import_module(module), cls)
    return factory


def available_backends() -> list[str]:
    """Names of the backends whose solver imports on this machine."""
    names = []
    for name in BACKENDS:
        try:
            _factory(name)()
        except ImportError:
            continue
        names.append(name)
    return names


def make_backend(name: str) -> QPBackend:
    """A fresh backend instance.

    Raises:
        SolverError: Unknown name (lists the known ones) or solver not installed (names the extra).
    """
    if name not in BACKENDS:
        raise SolverError(f"qp backend {name!r} is unknown; known backends: {', '.join(BACKENDS)}")
    try:
        return _factory(name)()
    except ImportError as error:
        raise SolverError(
            f"qp backend {name!r} is not installed ({error}); "
            f"install it with `pip install {BACKENDS[name][2]}`"
        ) from None
