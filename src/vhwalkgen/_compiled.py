"""Compiling the package's hot loops with Numba: one loader for every kernel set.

The constraint kernels (:mod:`vhwalkgen.mpc.kernels`), the reach rows
(:mod:`vhwalkgen.mpc.families.reach`), the foot elimination (:mod:`vhwalkgen.mpc.elimination`),
the footstep plan's window sampling (:mod:`vhwalkgen.footsteps.kernels`) and the swing's apex
(:mod:`vhwalkgen.footsteps.swing_kernels`) each hand their
plain-Python loops to a :class:`KernelSet`. Numba is a core dependency and these loops are the
package's one implementation; nothing imports Numba until a set is loaded, so ``import
vhwalkgen`` stays cheap. :func:`compile_all` compiles
every set (or loads it from Numba's cache) when a generator is built, never inside a tick.

To step through the loops as plain Python (a debugger, prints), set Numba's own
``NUMBA_DISABLE_JIT=1``: the same source then runs uncompiled. The independent references that
check these loops (NumPy, CasADi) live in the test suite.
"""

from __future__ import annotations

import importlib
import logging
import threading
import warnings
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from vhwalkgen.errors import WalkingError

__all__ = ["KernelSet", "compile_all", "COMPILING_MESSAGE"]

#: The one line said (logger ``vhwalkgen``, level INFO) before the first compilation on a machine.
COMPILING_MESSAGE = "vhwalkgen: compiling kernels, once per machine"

#: The modules that define the package's kernel sets (imported by :func:`compile_all`).
_KERNEL_MODULES = (
    "vhwalkgen.mpc.kernels",
    "vhwalkgen.mpc.elimination",
    "vhwalkgen.mpc.families.reach",
    "vhwalkgen.footsteps.kernels",
    "vhwalkgen.footsteps.swing_kernels",
)

_log = logging.getLogger("vhwalkgen")
_announced = False


class KernelSet:
    """Plain-Python functions jitted by Numba on first use, once per process and thread-safe.

    Compiled with ``cache=True`` (kept beside the module, or in the user's cache directory when
    that is not writable), or per process where no cache location is writable; Numba's warnings
    about caching never reach the user.

    Args:
        functions: Name -> function, written for Numba's nopython mode.
        what: What the set is, for the error of a broken install.
        warm_up: Called with the jitted set to compile (or load) every function at once, with the
            argument types of the hot path (so that no tick compiles another signature).
    """

    def __init__(self, functions: dict[str, Any], what: str, warm_up: Any) -> None:
        self._functions, self._what, self._warm_up = functions, what, warm_up
        self._lock = threading.Lock()
        self._loaded: SimpleNamespace | None = None
        _SETS.append(self)

    def load(self) -> SimpleNamespace:
        """The jitted functions (compiled, or loaded from the cache, on the first call).

        Raises:
            WalkingError: Numba cannot be imported or the loops do not compile (a broken install).
        """
        if self._loaded is not None:
            return self._loaded
        with self._lock:
            if self._loaded is None:
                try:
                    self._loaded = self._compile()
                except Exception as error:  # noqa: BLE001 - said with what failed, once
                    raise WalkingError(
                        f"{self._what} not available ({type(error).__name__}: {error}); "
                        "vhwalkgen needs a working Numba (pip install numba)"
                    ) from error
        return self._loaded

    def _compile(self) -> SimpleNamespace:
        import numba
        from numba.core.errors import NumbaWarning

        with warnings.catch_warnings():
            # Numba warns when it cannot cache (a read-only install); then it compiles per process.
            warnings.simplefilter("ignore", NumbaWarning)
            try:
                jitted = self._jit(numba, cache=True)
            except Exception:  # noqa: BLE001 - no writable cache location, or saving it failed
                jitted = self._jit(numba, cache=False)
        return jitted

    def _jit(self, numba: Any, cache: bool) -> SimpleNamespace:
        dispatchers = {name: numba.njit(cache=cache)(f) for name, f in self._functions.items()}
        if not cache or not all(_cached(d) for d in dispatchers.values()):
            _announce()
        jitted = SimpleNamespace(**dispatchers)
        self._warm_up(jitted)
        return jitted


_SETS: list[KernelSet] = []


def _cached(dispatcher: Any) -> bool:
    """Whether Numba's cache index of ``dispatcher`` exists (then it loads rather than compiles)."""
    try:
        return Path(dispatcher._cache._cache_file._index_path).is_file()
    except AttributeError:  # another Numba's internals: assume a compilation
        return False


def _announce() -> None:
    global _announced
    if not _announced:
        _announced = True
        _log.info(COMPILING_MESSAGE)


def compile_all() -> None:
    """Compile (or load from Numba's cache) every kernel set of the package, now.

    Called when a generator is built, so that no control tick ever waits for a compilation.
    Before the first compilation on a machine, :data:`COMPILING_MESSAGE` is logged once (logger
    ``vhwalkgen``, level INFO; the command line prints it).
    """
    for module in _KERNEL_MODULES:
        importlib.import_module(module)
    for kernel_set in _SETS:
        kernel_set.load()
