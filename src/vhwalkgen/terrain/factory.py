"""Terrains built from a dictionary (the ``terrain`` table of problem and scenario files)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vhwalkgen.errors import ConfigError
from vhwalkgen.terrain.base import Terrain
from vhwalkgen.terrain.flat import FlatTerrain
from vhwalkgen.terrain.heightmap import HeightmapTerrain
from vhwalkgen.terrain.sinusoid import SineTerrain
from vhwalkgen.terrain.sinusoid2d import Sine2DTerrain
from vhwalkgen.terrain.slope import SlopeTerrain
from vhwalkgen.terrain.stairs import StairsTerrain

__all__ = ["terrain_from_dict", "TERRAIN_KEYS"]


def _finite(field: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(field, value, "a finite number")
    return float(value)


_KINDS: dict[str, tuple[type[Terrain], dict[str, float]]] = {
    "flat": (FlatTerrain, {"height": 0.0}),
    "sine": (SineTerrain, {"amplitude": 0.3, "wavenumber": 1.0, "offset": 0.0}),
    "slope": (SlopeTerrain, {"grade": 0.1, "direction_deg": 0.0, "offset": 0.0}),
    "sine2d": (
        Sine2DTerrain,
        {
            "amplitude_x": 0.3,
            "wavenumber_x": 1.0,
            "amplitude_y": 0.05,
            "wavenumber_y": 3.0,
            "offset": 0.0,
        },
    ),
}
#: The keys of every terrain kind's table besides ``kind`` (what :func:`terrain_from_dict` accepts).
TERRAIN_KEYS: dict[str, tuple[str, ...]] = {
    **{kind: tuple(defaults) for kind, (_cls, defaults) in _KINDS.items()},
    "stairs": ("edges", "levels", "transition", "base"),
    "heightmap": ("file", "resolution", "origin", "scale"),
}


def terrain_from_dict(spec: Any, field: str = "terrain") -> Terrain:
    """Build a terrain from ``{"kind": "flat", "height": h}`` or ``{"kind": "sine", ...}``.

    Args:
        spec: The mapping read from a file.
        field: Name of the field, for error messages.

    Raises:
        ConfigError: Unknown kind, unknown or non-finite parameters.
    """
    kinds = _KINDS
    if isinstance(spec, dict) and spec.get("kind") == "stairs":
        unknown = sorted(set(spec) - {"kind", *TERRAIN_KEYS["stairs"]})
        if unknown:
            raise ConfigError(
                f"{field}.{unknown[0]}", spec[unknown[0]], "one of edges, levels, transition, base"
            )
        for key in ("edges", "levels"):
            if not isinstance(spec.get(key), list):
                raise ConfigError(f"{field}.{key}", spec.get(key), "a list of numbers [m]")
        return StairsTerrain(
            tuple(spec["edges"]), tuple(spec["levels"]), spec.get("transition", 0.05), spec.get("base", 0.0)
        )
    if isinstance(spec, dict) and spec.get("kind") == "heightmap":
        unknown = sorted(set(spec) - {"kind", *TERRAIN_KEYS["heightmap"]})
        if unknown:
            raise ConfigError(
                f"{field}.{unknown[0]}", spec[unknown[0]], "one of file, resolution, origin, scale"
            )
        source = spec.get("file")
        resolution = _finite(f"{field}.resolution", spec.get("resolution"))
        origin = tuple(spec.get("origin", (0.0, 0.0)))
        scale = _finite(f"{field}.scale", spec.get("scale", 1.0))
        if isinstance(source, list):
            return HeightmapTerrain(np.array(source, dtype=float), resolution, origin)
        if not isinstance(source, str):
            raise ConfigError(f"{field}.file", source, "a path to a .npy or image file")
        return HeightmapTerrain.from_file(source, resolution, origin, scale)
    if not isinstance(spec, dict):
        raise ConfigError(field, spec, 'a table such as {"kind": "flat", "height": 0.0}')
    kind = spec.get("kind")
    if not isinstance(kind, str) or kind not in kinds:
        raise ConfigError(f"{field}.kind", kind, f"one of {sorted(kinds) + ['heightmap', 'stairs']}")
    cls, defaults = kinds[kind]
    unknown = sorted(set(spec) - set(defaults) - {"kind"})
    if unknown:
        raise ConfigError(
            f"{field}.{unknown[0]}", spec[unknown[0]], f"one of the {kind} keys {sorted(defaults)}"
        )
    params = {k: _finite(f"{field}.{k}", spec.get(k, d)) for k, d in defaults.items()}
    return cls(**params)
