"""The arm's configuration space: six components, physical units, a normalising box."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator

from al5d.errors import OutOfRangeError

COMPONENTS: tuple[str, ...] = (
    "height",
    "distance",
    "heading",
    "wrist_angle",
    "wrist_rotation",
    "gripper",
)
UNITS: dict[str, str] = {
    "height": "in",
    "distance": "in",
    "heading": "°",
    "wrist_angle": "°",
    "wrist_rotation": "°",
    "gripper": "%",
}


class Range(BaseModel):
    model_config = ConfigDict(extra="forbid")
    min: float
    max: float


class WorkspaceBox(BaseModel):
    """Per-component [min, max] in physical units; normalisation maps it onto [0, 1]."""

    model_config = ConfigDict(extra="forbid")
    height: Range = Range(min=1.0, max=5.0)
    distance: Range = Range(min=3.0, max=10.0)
    heading: Range = Range(min=-90.0, max=90.0)
    wrist_angle: Range = Range(min=-90.0, max=0.0)
    wrist_rotation: Range = Range(min=60.0, max=90.0)
    gripper: Range = Range(min=0.0, max=100.0)

    @model_validator(mode="after")
    def _ordered(self) -> WorkspaceBox:
        for name in COMPONENTS:
            r = getattr(self, name)
            if not r.min < r.max:
                raise ValueError(f"workspace {name}: min {r.min:g} must be below max {r.max:g}")
        return self

    @property
    def low(self) -> np.ndarray:
        return np.array([getattr(self, n).min for n in COMPONENTS])

    @property
    def high(self) -> np.ndarray:
        return np.array([getattr(self, n).max for n in COMPONENTS])

    def check(self, physical: Sequence[float], *, clamp: bool = False) -> tuple[np.ndarray, list[str]]:
        """Validate six physical values; with ``clamp`` pull them into the box instead.

        Returns the (possibly clamped) values and the names of clamped components.
        """
        values = as_six(physical)
        clamped: list[str] = []
        for i, name in enumerate(COMPONENTS):
            r = getattr(self, name)
            # A hair of tolerance so values that came through normalise/denormalise pass.
            tol = 1e-9 * (r.max - r.min)
            if values[i] < r.min - tol or values[i] > r.max + tol:
                if not clamp:
                    raise OutOfRangeError(name, float(values[i]), r.min, r.max)
                clamped.append(name)
            values[i] = min(max(values[i], r.min), r.max)
        return values, clamped

    def normalize(self, physical: Sequence[float]) -> np.ndarray:
        return (as_six(physical) - self.low) / (self.high - self.low)

    def denormalize(self, normalized: Sequence[float]) -> np.ndarray:
        return self.low + as_six(normalized) * (self.high - self.low)


def as_six(values: Sequence[float]) -> np.ndarray:
    arr = np.array(values, dtype=float).reshape(-1)
    if arr.shape != (6,):
        raise ValueError(f"expected six values ({', '.join(COMPONENTS)}), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        bad = COMPONENTS[int(np.flatnonzero(~np.isfinite(arr))[0])]
        raise ValueError(f"{bad} is not a finite number")
    return arr
