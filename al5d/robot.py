"""The AL5D: a profile plus an SSC-32 driver, moved in configuration space."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from al5d.driver import SSC32
from al5d.profile import Profile, load_profile


class AL5D:
    """An arm on a board. ``connect`` handles the power-up quirk; ``safe_stop`` never drops it."""

    def __init__(self, profile: Profile, board: SSC32) -> None:
        self.profile = profile
        self.board = board
        self.channels = profile.channels
        self.version = ""
        self.last_target: np.ndarray | None = None

    @classmethod
    def open(
        cls, profile: str | Profile = "default", port: str | None = None, baud: int | None = None
    ) -> AL5D:
        prof = profile if isinstance(profile, Profile) else load_profile(profile)
        return cls(prof, SSC32.open(port or prof.port, baud or prof.baud))

    def connect(self) -> list[int]:
        """Check the board answers, then give every never-commanded channel a plain position.

        A channel reading 0 has had no pulse since power-up; the board does not know
        where that servo is, so a plain ``#chPpw`` (rest pose) is sent first and the servo
        moves there at full speed. Start sessions with the arm near its rest pose.
        Returns the pulses read back before anything was sent.
        """
        self.version = self.board.version()
        before = self.board.read_pulses(self.channels)
        rest = dict(zip(self.channels, self.profile.rest_pulses(), strict=True))
        fresh = {ch: rest[ch] for ch, pw in zip(self.channels, before, strict=True) if pw == 0}
        if fresh:
            self.board.move(fresh)
        return before

    # -- moving ------------------------------------------------------------------------
    def command(
        self, physical: Sequence[float], time_ms: int | None = None, speed: int | None = None
    ) -> bytes:
        """Send a group move to ``physical`` (six values); returns the bytes sent."""
        pulses = self.profile.pulses(physical)
        chans = dict(zip(self.channels, pulses, strict=True))
        speeds = dict.fromkeys(self.channels, speed) if speed else None
        data = self.board.move(chans, time_ms, speeds)
        self.last_target = np.asarray(physical, dtype=float)
        return data

    def command_normalized(self, normalized: Sequence[float], time_ms: int | None = None) -> bytes:
        return self.command(self.profile.denormalize(normalized), time_ms)

    def move_to(
        self, physical: Sequence[float], time_ms: int | None = None, timeout: float | None = None
    ) -> None:
        """Move and wait until the board reports the move complete."""
        t = time_ms or self.profile.motion.move_time_ms
        self.command(physical, t)
        self.board.wait_until_done(timeout or t / 1000.0 + 5.0)

    def home(self) -> None:
        self.move_to(self.profile.rest.values())

    def safe_stop(self) -> None:
        """Go to the rest pose at a gentle speed, wait for completion, then relax."""
        speed = self.profile.motion.safe_stop_speed
        rest = self.profile.rest_pulses()
        current = self.pulses()
        self.command(self.profile.rest.values(), speed=speed)
        # A channel reading 0 is relaxed: the board jumps it, so it adds no travel time.
        travel = max((abs(a - b) for a, b in zip(rest, current, strict=True) if b), default=0)
        self.board.wait_until_done(travel / speed + 5.0)
        self.board.servos_off(self.channels)
        self.board.flush()

    # -- reading -----------------------------------------------------------------------
    def pulses(self) -> list[int]:
        return self.board.read_pulses(self.channels)

    def physical(self) -> np.ndarray:
        """Configuration computed by forward kinematics from the pulses read back."""
        return self.profile.physical_from_pulses(self.pulses())

    def close(self) -> None:
        self.board.close()
