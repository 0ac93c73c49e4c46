"""One function over many tasks, on Ray or serially: the engine behind sweeps and push maps.

:func:`run_tasks` maps a module-level function over a list of tasks: on a local Ray by default
(``pip install 'vhwalkgen[sweep]'``; ``num_cpus`` workers), on a Ray cluster with ``address``, and
serially in this process when Ray is absent (``engine="auto"``) or asked for
(``engine="serial"``). Each result is handed to ``on_result`` as soon as it arrives (for a progress
bar and for writing it out at once), and the results come back in the tasks' order.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

from vhwalkgen.errors import ConfigError

__all__ = ["ENGINES", "ray_available", "run_tasks"]

ENGINES = ("auto", "ray", "serial")


def ray_available() -> bool:
    """Whether Ray can be imported here."""
    import importlib.util

    return importlib.util.find_spec("ray") is not None


def run_tasks(
    function: Callable[[Any], Any],
    tasks: Sequence[Any],
    *,
    engine: str = "auto",
    address: str | None = None,
    num_cpus: int | None = None,
    on_result: Callable[[int, Any], None] | None = None,
) -> list[Any]:
    """``[function(task) for task in tasks]``, on Ray or serially (module docstring).

    Args:
        function: A module-level function (Ray ships it to its workers by reference).
        tasks: Its arguments, one per call (picklable).
        engine: ``"auto"`` (Ray if installed, else serial), ``"ray"`` or ``"serial"``.
        address: A Ray cluster's address (``"auto"``, ``"ray://host:10001"``); ``None`` starts a
            local Ray (or joins the one ``RAY_ADDRESS`` names).
        num_cpus: Workers of a local Ray (default: the CPU count); ignored with ``address``.
        on_result: Called with each task's index and result as soon as it is done.

    Raises:
        ConfigError: An unknown engine, or ``engine="ray"`` (or an ``address``) without Ray.
    """
    if engine not in ENGINES:
        raise ConfigError("engine", engine, f"one of {', '.join(ENGINES)}")
    use_ray = engine == "ray" or (engine == "auto" and (ray_available() or address is not None))
    if use_ray and not ray_available():
        raise ConfigError(
            "engine", engine, "Ray installed (pip install 'vhwalkgen[sweep]'), or --engine serial"
        )
    results: list[Any] = [None] * len(tasks)
    if not tasks:
        return results
    if not use_ray:
        for i, task in enumerate(tasks):
            results[i] = function(task)
            if on_result is not None:
                on_result(i, results[i])
        return results
    import ray

    started = not ray.is_initialized()
    if started:
        options: dict[str, Any] = {
            "include_dashboard": False,
            "log_to_driver": False,
            "configure_logging": False,
        }
        if address is not None:
            ray.init(address=address, **options)
        else:
            ray.init(num_cpus=num_cpus or os.cpu_count() or 1, **options)
    try:
        remote = ray.remote(num_cpus=1, max_retries=1)(function)
        pending = {remote.remote(task): i for i, task in enumerate(tasks)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                i = pending.pop(ref)
                results[i] = ray.get(ref)
                if on_result is not None:
                    on_result(i, results[i])
    finally:
        if started:
            ray.shutdown()
    return results
