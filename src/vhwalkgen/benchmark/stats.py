"""Summary statistics of timings, and the fitted growth of a cost with a size."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Summary", "summarise", "Growth", "fit_growth"]


class Summary(NamedTuple):
    """Median, 99th percentile, worst and mean of a sample (``nan`` when empty)."""

    median: float
    p99: float
    worst: float
    mean: float
    size: int

    def as_dict(self, prefix: str = "") -> dict[str, float]:
        """``{prefix + "median": .., "p99", "worst", "mean", "size"}``."""
        return {f"{prefix}{k}": float(v) for k, v in self._asdict().items()}


def summarise(values: ArrayLike) -> Summary:
    """Statistics of ``values`` (non-finite entries are ignored)."""
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        nan = float("nan")
        return Summary(nan, nan, nan, nan, 0)
    return Summary(
        float(np.median(x)), float(np.percentile(x, 99)), float(x.max()), float(x.mean()), int(x.size)
    )


class Growth(NamedTuple):
    """``cost ~ scale * size ** exponent``, fitted in log-log by least squares."""

    exponent: float
    scale: float

    def __call__(self, size: float) -> float:
        """The fitted cost at ``size``."""
        return self.scale * size**self.exponent


def fit_growth(sizes: Sequence[float], costs: Sequence[float]) -> Growth:
    """Least-squares power law through ``(size, cost)`` pairs with positive finite cost."""
    s, c = np.asarray(sizes, dtype=float), np.asarray(costs, dtype=float)
    keep = np.isfinite(c) & (c > 0) & (s > 0)
    if keep.sum() < 2:
        return Growth(float("nan"), float("nan"))
    slope, intercept = np.polyfit(np.log(s[keep]), np.log(c[keep]), 1)
    return Growth(float(slope), float(np.exp(intercept)))
