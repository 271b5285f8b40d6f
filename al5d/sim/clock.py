"""Clocks the emulator (and the code driving it) run on."""

from __future__ import annotations

import threading
import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float: ...
    def sleep(self, seconds: float) -> None: ...


class RealClock:
    """Monotonic wall time."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)

    def sleep_until(self, t: float) -> None:
        # time.sleep overshoots by ~0.1-0.5 ms; spin the last stretch so simulated
        # wire times (4 ms a command at 115200 baud) stay exact.
        remaining = t - self.now()
        if remaining > _SPIN:
            time.sleep(remaining - _SPIN)
        while self.now() < t:
            pass


_SPIN = 0.0006


class SimClock:
    """Simulated time: ``sleep`` advances it at once, so code runs faster than real time."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = start
        self._lock = threading.Lock()

    def now(self) -> float:
        with self._lock:
            return self._t

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            with self._lock:
                self._t += seconds

    def sleep_until(self, t: float) -> None:
        with self._lock:
            self._t = max(self._t, t)

    advance = sleep
