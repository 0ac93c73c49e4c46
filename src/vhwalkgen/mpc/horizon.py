"""What changes every control tick: COM state, support sequence, references, committed feet."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vhwalkgen import _validate as v
from vhwalkgen.errors import ConfigError
from vhwalkgen.footsteps.support import Support

__all__ = ["HorizonInput"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class HorizonInput:
    """One horizon's data, as the controller knows it at a tick.

    Arrays are copied and made read-only on construction; the caller's arrays are never changed.

    Attributes:
        com_state: ``(3, 3)`` COM state now; row = axis (x, y, z), column = position [m],
            velocity [m/s], acceleration [m/s^2].
        com_reference: ``(N, 3)`` COM position reference at preview steps 1..N [m].
        support: ``M`` support states, one per phase; ``support[0]`` is the current phase.
        preview_phase: ``(N,)`` index (0-based) into ``support`` of the phase of each preview
            step 1..N; non-decreasing. Trailing phases that no step uses are allowed.
        foot_reference: ``(M, 2, 3)`` reference position of each foot (left, right) in each
            phase [m].
        feet_committed: ``(2, 2)`` x, y of the left and right foot during the current phase [m]
            (eq. 28).
        sample_phase: ``(K,)`` phase of each extra ZMP sample time of the generator
            (``GeneratorConfig.zmp_sample_times``); empty when it has none.
        centre_weights: ``(N + K, 2)`` weights of the left and right foot in the support centre
            at each preview step, then at each extra sample; ``None`` gives the paper's centre
            (the stance foot, or the midpoint in double support). Each row is >= 0 and sums to 1;
            a weight may be non-zero only for a foot in contact.
        feet_pinned: ``(M, 2, 2)`` x, y [m] to hold fixed for each phase and foot (left, right),
            NaN where free; ``None`` pins nothing beyond the committed feet. Use it to freeze a
            landing position late in a swing, or every foothold (no reactive stepping).
        zmp_yaw: ``(N + K,)`` orientation [rad] of the ZMP box at each preview step, then at each
            extra sample (the support foot's yaw; between the feet in double support); ``None``
            for boxes aligned with x and y (the paper).
        foot_yaw: ``(M, 2)`` yaw [rad] of the left and right foot in each phase; the foot-distance
            limits of a phase hold in the frame of the two feet's mean yaw. ``None``: the world
            frame (the paper).
        capture_point: ``(2,)`` target [m] of the DCM at step N for generators with a
            capturability constraint (``GeneratorConfig.capture_height``); ``None`` uses the
            support centre at step N (capturable in the last support of the horizon).
        region_feet: ``(M, 2, 2)`` x, y [m] of the left and right foot in each phase where the
            soles' hull rows are placed (``Bounds.double_support == "hull"``: their normals and
            which foot owns each edge; the controller gives its previous plan's feet); ``None``
            places them at ``foot_reference``. Phase 0 and feet held by no-slide always use the
            committed feet.
    """

    com_state: Array
    com_reference: Array
    support: tuple[Support, ...]
    preview_phase: NDArray[np.int64]
    foot_reference: Array
    feet_committed: Array
    sample_phase: NDArray[np.int64] = ()  # type: ignore[assignment]
    centre_weights: Array | None = None
    capture_point: Array | None = None
    feet_pinned: Array | None = None
    zmp_yaw: Array | None = None
    foot_yaw: Array | None = None
    region_feet: Array | None = None

    def __post_init__(self) -> None:
        support = self.support
        if isinstance(support, (str, Support)) or not isinstance(support, Sequence) or len(support) == 0:
            raise ConfigError("support", support, 'a non-empty list of "left", "right" or "double"')
        parsed = []
        for k, s in enumerate(support):
            try:
                parsed.append(Support(s))
            except ValueError:
                raise ConfigError(f"support[{k}]", s, 'one of "left", "right", "double"') from None
        object.__setattr__(self, "support", tuple(parsed))
        phases = len(parsed)
        try:
            steps = len(self.com_reference)
        except TypeError:
            steps = 0
        if steps < 1:
            raise ConfigError(
                "com_reference", self.com_reference, "one [x, y, z] row per preview step (N >= 1)"
            )
        object.__setattr__(
            self, "com_state", v.array("com_state", self.com_state, (3, 3), limit=v.PHYSICAL_LIMIT)
        )
        object.__setattr__(
            self,
            "com_reference",
            v.array("com_reference", self.com_reference, (steps, 3), limit=v.PHYSICAL_LIMIT),
        )
        object.__setattr__(
            self,
            "foot_reference",
            v.array("foot_reference", self.foot_reference, (phases, 2, 3), limit=v.PHYSICAL_LIMIT),
        )
        object.__setattr__(
            self,
            "feet_committed",
            v.array("feet_committed", self.feet_committed, (2, 2), limit=v.PHYSICAL_LIMIT),
        )
        object.__setattr__(self, "preview_phase", _phase_indices(self.preview_phase, steps, phases))
        try:
            samples = len(self.sample_phase)
        except TypeError:
            samples = -1
        object.__setattr__(
            self,
            "sample_phase",
            _phase_indices(self.sample_phase, samples, phases, "sample_phase", monotone=False),
        )
        if self.centre_weights is not None:
            weights = v.array("centre_weights", self.centre_weights, (steps + samples, 2))
            phase_of = np.concatenate([self.preview_phase, self.sample_phase])
            contact = np.array([s.contact for s in self.support], dtype=bool)[phase_of]
            if (
                np.any(weights < 0)
                or np.any(np.abs(weights.sum(axis=1) - 1.0) > 1e-9)
                or np.any(weights[~contact] != 0)
            ):
                raise ConfigError(
                    "centre_weights",
                    self.centre_weights,
                    "rows >= 0 summing to 1, zero for a foot not in contact",
                )
            object.__setattr__(self, "centre_weights", weights)
        if self.feet_pinned is not None:
            try:
                pins = np.array(self.feet_pinned, dtype=float)
            except (TypeError, ValueError):
                pins = np.zeros(0)
            if pins.shape != (phases, 2, 2) or np.any(np.isinf(pins)):
                raise ConfigError(
                    "feet_pinned", self.feet_pinned, f"numbers shaped ({phases}, 2, 2), NaN where free"
                )
            pins.setflags(write=False)
            object.__setattr__(self, "feet_pinned", pins)
        if self.capture_point is not None:
            object.__setattr__(self, "capture_point", v.array("capture_point", self.capture_point, (2,)))
        if self.zmp_yaw is not None:
            object.__setattr__(
                self, "zmp_yaw", v.array("zmp_yaw", self.zmp_yaw, (steps + samples,), limit=100.0)
            )
        if self.foot_yaw is not None:
            object.__setattr__(self, "foot_yaw", v.array("foot_yaw", self.foot_yaw, (phases, 2), limit=100.0))
        if self.region_feet is not None:
            object.__setattr__(
                self,
                "region_feet",
                v.array("region_feet", self.region_feet, (phases, 2, 2), limit=v.PHYSICAL_LIMIT),
            )

    @classmethod
    def trusted(
        cls,
        com_state: Array,
        com_reference: Array,
        support: tuple[Support, ...],
        preview_phase: NDArray[np.int64],
        foot_reference: Array,
        feet_committed: Array,
        sample_phase: NDArray[np.int64] = (),  # type: ignore[assignment]
        centre_weights: Array | None = None,
        capture_point: Array | None = None,
        feet_pinned: Array | None = None,
        zmp_yaw: Array | None = None,
        foot_yaw: Array | None = None,
        region_feet: Array | None = None,
    ) -> HorizonInput:
        """The same horizon, built without the shape and consistency checks (the control loop's path).

        For data this package computed itself, every tick (:class:`WalkingController`): ``support``
        holds :class:`Support` members and every array is a NumPy array of its documented shape.
        The arrays are handed over, not copied: each one that already has its dtype is made
        read-only in place and kept (others are converted), so the caller must build them for this
        horizon and not write to them afterwards. ``com_state``, the robot's state, is still
        copied. Data that is not finite goes through the checking constructor, which names the
        field.
        """
        floats = (
            com_state,
            com_reference,
            foot_reference,
            feet_committed,
            centre_weights,
            capture_point,
            zmp_yaw,
            foot_yaw,
            region_feet,
        )
        if not np.isfinite(np.concatenate([a.ravel() for a in floats if a is not None])).all():
            return cls(
                com_state,
                com_reference,
                support,
                preview_phase,
                foot_reference,
                feet_committed,
                sample_phase,
                centre_weights,
                capture_point,
                feet_pinned,
                zmp_yaw,
                foot_yaw,
                region_feet,
            )
        out = object.__new__(cls)
        put = object.__setattr__
        put(out, "com_state", _read_only(com_state, float))
        put(out, "com_reference", _handed_over(com_reference, np.float64))
        put(out, "support", tuple(support))
        put(out, "preview_phase", _handed_over(preview_phase, np.int64))
        put(out, "foot_reference", _handed_over(foot_reference, np.float64))
        put(out, "feet_committed", _handed_over(feet_committed, np.float64))
        put(out, "sample_phase", _handed_over(sample_phase, np.int64))
        for name, value in (
            ("centre_weights", centre_weights),
            ("capture_point", capture_point),
            ("feet_pinned", feet_pinned),
            ("zmp_yaw", zmp_yaw),
            ("foot_yaw", foot_yaw),
            ("region_feet", region_feet),
        ):
            put(out, name, None if value is None else _handed_over(value, np.float64))
        return out

    @property
    def steps(self) -> int:
        """Preview steps N."""
        return int(self.com_reference.shape[0])

    @property
    def phases(self) -> int:
        """Support phases M."""
        return len(self.support)


def _read_only(value: Any, dtype: Any) -> Any:
    out = np.array(value, dtype=dtype)
    out.setflags(write=False)
    return out


def _handed_over(value: Any, dtype: Any) -> Any:
    """``value`` itself, made read-only, when it is an array of ``dtype``; else a read-only copy."""
    if type(value) is not np.ndarray or value.dtype != dtype:
        return _read_only(value, dtype)
    value.setflags(write=False)
    return value


def _phase_indices(
    value: Any, steps: int, phases: int, field: str = "preview_phase", monotone: bool = True
) -> NDArray[np.int64]:
    try:
        raw = np.array(value)
    except (TypeError, ValueError):
        raw = np.array([None])
    allowed = f"{max(steps, 0)} whole numbers in 0..{phases - 1}" + (
        ", non-decreasing (one per preview step)" if monotone else ""
    )
    if steps == 0 and raw.size == 0:
        out = np.zeros(0, dtype=np.int64)
        out.setflags(write=False)
        return out
    if (
        raw.shape != (steps,)
        or raw.dtype.kind not in "iu"
        and not (raw.dtype.kind == "f" and np.all(np.isfinite(raw)) and np.all(raw == np.round(raw)))
    ):
        raise ConfigError(field, value, allowed)
    out = raw.astype(np.int64)
    if out.min() < 0 or out.max() >= phases or (monotone and np.any(np.diff(out) < 0)):
        raise ConfigError(field, value, allowed)
    out.setflags(write=False)
    return out
