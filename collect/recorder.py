"""The fixed-rate recording loop: target out, pulses back, newest frame of every camera."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from al5d import protocol
from al5d.errors import AL5DError
from al5d.robot import AL5D
from al5d.trajectory import RandomTrajectory
from collect.cameras import Camera
from collect.writer import as_frame

TASK = "Move through a random smooth trajectory"


class RateError(AL5DError):
    pass


def tick_wire_seconds(baud: int, channels: int = 6) -> float:
    """Serial time of one tick: a six-servo move, a QP query, its reply (10 bits a byte)."""
    move = len(protocol.encode_move(dict.fromkeys(range(channels), 1500), 100))
    query = len(protocol.encode_query_pulses(list(range(channels))))
    return 10.0 * (move + query + channels) / baud


def check_rate(fps: int, baud: int) -> None:
    need = tick_wire_seconds(baud) + 0.005  # plus the board's reply delay and USB latency
    if need > 1.0 / fps:
        best = int(1.0 / need)
        hint = " or use 115200 baud (--baud 115200, and set the board to it)" if baud < 115200 else ""
        raise RateError(
            f"--fps {fps} is more than {baud} baud can carry: a move plus a readback takes "
            f"{need * 1000:.0f} ms a tick; use --fps {best} or lower{hint}"
        )


@dataclass
class EpisodeStats:
    frames: int = 0
    late: int = 0
    skew_ms: list[float] = field(default_factory=list)

    @property
    def late_fraction(self) -> float:
        return self.late / self.frames if self.frames else 0.0

    def skew(self, q: float) -> float:
        return float(np.percentile(np.abs(self.skew_ms), q)) if self.skew_ms else 0.0


class Recorder:
    """Records one episode at a time: every tick is stored at its index with its real times."""

    def __init__(self, arm: AL5D, cameras: dict[str, Camera], fps: int) -> None:
        self.arm, self.cameras, self.fps = arm, cameras, fps
        self.clock = arm.board.clock
        self.period_ms = max(1, round(1000 / fps))

    def go_to_start(self, trajectory: RandomTrajectory) -> None:
        """Move gently to the episode's first pose and wait (not recorded)."""
        start = trajectory.at(0.0)
        here = self.arm.physical()
        lim = trajectory.limits.velocity
        seconds = max(abs(a - b) / v for a, b, v in zip(start, here, lim, strict=True))
        self.arm.move_to(start, time_ms=int(min(65535, max(500, seconds * 1000))))

    def record(
        self,
        trajectory: RandomTrajectory,
        n_frames: int,
        add: Callable[[dict], None],
        on_tick: Callable[[int, EpisodeStats], None] | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> EpisodeStats:
        profile, clock = self.arm.profile, self.clock
        stats = EpisodeStats()
        t0 = clock.now()
        for i in range(n_frames):
            if stop is not None and stop():
                break
            target = trajectory.at(i / self.fps)
            self.arm.command(target, self.period_ms)
            pulses = self.arm.pulses()
            t_robot = clock.now()
            frames = {name: cam.read() for name, cam in self.cameras.items()}
            state = profile.normalize(profile.physical_from_pulses(pulses))
            times = {"robot": t_robot - t0, **{n: f.t - t0 for n, f in frames.items()}}
            add(
                as_frame(
                    state,
                    profile.normalize(target),
                    {n: f.image for n, f in frames.items()},
                    TASK,
                    np.array(pulses, float),
                    times,
                )
            )
            stats.frames += 1
            stats.skew_ms += [(f.t - t_robot) * 1000 for f in frames.values()]
            deadline = t0 + (i + 1) / self.fps
            if clock.now() > deadline:
                stats.late += 1  # recorded at its index all the same, with its real times
            else:
                clock.sleep_until(deadline)  # type: ignore[attr-defined]
            if on_tick is not None:
                on_tick(i, stats)
        return stats
