"""Compiling the package's hot loops with Numba, where Numba is installed: one loader for every kernel set.

The constraint kernels (:mod:`vhwalkgen.mpc.kernels`), the foot elimination
(:mod:`vhwalkgen.mpc.elimination`) and the footstep plan's window sampling
(:mod:`vhwalkgen.footsteps.kernels`) each hand their plain-Python loops to a :class:`KernelSet`,
which jits them on first use. Numba is optional (the ``fast`` extra); nothing imports it until a
set is loaded, so ``import vhwalkgen`` stays cheap. Every compiled loop has a NumPy counterpart
that is taken without Numba, or when the environment variable ``VHWALKGEN_NUMBA`` is ``0``
(:func:`default`).
"""

from __future__ import annotations

import functools
import importlib.util
import os
import threading
import warnings
from types import SimpleNamespace
from typing import Any

__all__ = ["available", "default", "KernelSet"]

_ENV = "VHWALKGEN_NUMBA"


@functools.cache
def available() -> bool:
    """Whether Numba can be imported (without importing it; looked up once per process)."""
    return importlib.util.find_spec("numba") is not None


def default() -> bool:
    """The path taken when not told: compiled if Numba is there and not switched off."""
    return os.environ.get(_ENV, "1") != "0" and available()


class KernelSet:
    """Plain-Python functions jitted by Numba on first use, once per process and thread-safe.

    Compiled with ``cache=True`` (kept beside the module, or in the user's cache directory when
    that is not writable), or per process where no cache location is writable; Numba's warnings
    about caching never reach the user. Any other failure gives ``None`` from :meth:`load` and one
    ``RuntimeWarning`` ("vhwalkgen: <what> unavailable (...)<consequence>").

    Args:
        functions: Name -> function, written for Numba's nopython mode.
        what: What the set is, for the warning.
        consequence: What callers do without it, for the warning.
        warm_up: Called with the jitted set to compile (or load) every function at once.
    """

    def __init__(
        self,
        functions: dict[str, Any],
        what: str,
        consequence: str,
        warm_up: Any = None,
    ) -> None:
        self._functions, self._what, self._consequence, self._warm_up = functions, what, consequence, warm_up
        self._lock = threading.Lock()
        self._loaded: SimpleNamespace | None = None
        self._failed = False

    def load(self) -> SimpleNamespace | None:
        """The jitted functions, or ``None`` when Numba cannot be imported or compiling fails."""
        if self._loaded is not None or self._failed:
            return self._loaded
        with self._lock:
            if self._loaded is None and not self._failed:
                try:
                    self._loaded = self._compile()
                except Exception as error:  # noqa: BLE001 - any failure: the fallback, said once
                    self._failed = True
                    warnings.warn(
                        f"vhwalkgen: {self._what} unavailable ({type(error).__name__}: {error})"
                        f"{self._consequence}",
                        RuntimeWarning,
                        stacklevel=3,
                    )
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
        jitted = SimpleNamespace(**{name: numba.njit(cache=cache)(f) for name, f in self._functions.items()})
        if self._warm_up is not None:
            self._warm_up(jitted)
        return jitted
