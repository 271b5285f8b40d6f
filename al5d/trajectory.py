"""Random smooth trajectories through the configuration space.

Waypoints are uniform in normalised space (reachable ones only); between two waypoints
every component follows the same minimum-jerk (quintic) time scaling, with the segment's
duration the shortest that keeps each component within its velocity and acceleration
limits. Seeded: the same seed gives the same trajectory at any control rate.
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from al5d.config_space import COMPONENTS, WorkspaceBox
from al5d.profile import Profile

# Peak velocity and acceleration of s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ for a unit move in unit time.
_PEAK_V = 1.875
_PEAK_A = 5.7735


class MotionLimits(BaseModel):
    """Per-component limits in physical units per second (defaults: the real data's rates)."""

    model_config = ConfigDict(extra="forbid")
    velocity: tuple[float, float, float, float, float, float] = (1.0, 1.0, 15.0, 15.0, 5.0, 50.0)
    acceleration: tuple[float, float, float, float, float, float] = (2.0, 2.0, 30.0, 30.0, 10.0, 100.0)
    dwell_s: float = Field(0.0, ge=0, description="pause at each waypoint")


class RandomTrajectory:
    """An endless seeded trajectory; :meth:`sample` takes a stretch of it at some rate."""

    def __init__(
        self,
        profile: Profile | WorkspaceBox,
        *,
        seed: int | tuple[int, ...] = 0,
        limits: MotionLimits | None = None,
        start: np.ndarray | None = None,
    ) -> None:
        self.profile = profile if isinstance(profile, Profile) else None
        self.box = profile.workspace if isinstance(profile, Profile) else profile
        self.limits = limits or MotionLimits()
        self.rng = np.random.default_rng(np.random.SeedSequence(seed))
        self._v = np.array(self.limits.velocity)
        self._a = np.array(self.limits.acceleration)
        first = self._waypoint() if start is None else np.asarray(start, dtype=float)
        self._segments: list[tuple[float, float, np.ndarray, np.ndarray]] = []
        self._end_time = 0.0
        self._last = first

    @property
    def start(self) -> np.ndarray:
        return self._segments[0][2] if self._segments else self._last

    def _waypoint(self) -> np.ndarray:
        for _ in range(1000):
            p = self.box.denormalize(self.rng.random(6))
            if self.profile is None or self.profile.reachable(p):
                return p
        raise ValueError("could not find a reachable waypoint in 1000 tries: check the workspace box")

    def _extend(self) -> None:
        a, b = self._last, self._waypoint()
        d = np.abs(b - a)
        duration = float(max(0.1, np.max(np.maximum(_PEAK_V * d / self._v, np.sqrt(_PEAK_A * d / self._a)))))
        t0 = self._end_time
        self._segments.append((t0, t0 + duration, a, b))
        self._end_time = t0 + duration + self.limits.dwell_s
        self._last = b

    def at(self, t: float) -> np.ndarray:
        """Physical configuration at time ``t`` seconds (t ≥ 0)."""
        while self._end_time <= t or not self._segments:
            self._extend()
        # Segments are few and sorted; walk back from the newest.
        for t0, t1, a, b in reversed(self._segments):
            if t >= t0:
                tau = min(1.0, (t - t0) / (t1 - t0))
                s = tau**3 * (10 - 15 * tau + 6 * tau**2)
                return a + (b - a) * s
        return self._segments[0][2].copy()

    def sample(self, seconds: float, rate_hz: float) -> np.ndarray:
        """``round(seconds × rate)`` configurations (N × 6, physical) at ``rate_hz``."""
        n = round(seconds * rate_hz)
        return np.stack([self.at(i / rate_hz) for i in range(n)]) if n else np.zeros((0, 6))


def coverage(normalized: np.ndarray, bins: int = 10) -> dict[str, list[int]]:
    """Per-component histogram of normalised samples over ``bins`` equal bins of [0, 1]."""
    normalized = np.asarray(normalized).reshape(-1, 6)
    return {
        name: np.histogram(np.clip(normalized[:, i], 0, 1), bins=bins, range=(0, 1))[0].tolist()
        for i, name in enumerate(COMPONENTS)
    }


def format_coverage(hist: dict[str, list[int]]) -> str:
    """A text table: one row per component, one cell per bin, plus bins touched."""
    rows = []
    for name, counts in hist.items():
        total = max(1, sum(counts))
        cells = " ".join(f"{100 * c / total:3.0f}" for c in counts)
        rows.append(f"{name:15s} {cells}   {sum(1 for c in counts if c)}/{len(counts)} bins")
    return "\n".join(["component       % of samples per tenth of the range", *rows])
