"""Exceptions of the robot side. Each message is one line a user can act on."""

from __future__ import annotations


class AL5DError(Exception):
    """Base class of every error this toolkit raises on purpose."""


class OutOfRangeError(AL5DError, ValueError):
    """A configuration value lies outside the workspace box."""

    def __init__(self, component: str, value: float, low: float, high: float) -> None:
        self.component, self.value, self.low, self.high = component, value, low, high
        super().__init__(f"{component} = {value:g} is outside its range [{low:g}, {high:g}]")


class UnreachableError(AL5DError, ValueError):
    """The arm cannot reach a target (the IK has no solution)."""

    def __init__(self, component: str, reason: str) -> None:
        self.component = component
        super().__init__(f"unreachable target ({component}): {reason}")


class PulseLimitError(AL5DError, ValueError):
    """A pulse lies outside the profile's limits for its servo; it never reaches the wire."""

    def __init__(self, servo: str, channel: int, pulse: int, low: int, high: int) -> None:
        self.servo, self.channel, self.pulse = servo, channel, pulse
        super().__init__(
            f"{servo} (channel {channel}) pulse {pulse} µs is outside the profile's limits [{low}, {high}]"
        )


class ProfileError(AL5DError, ValueError):
    """A hardware profile file is missing, malformed or inconsistent."""


class PortError(AL5DError):
    """The serial port cannot be opened or has gone away."""


class BoardError(AL5DError):
    """The SSC-32 does not answer, or answers nonsense."""
