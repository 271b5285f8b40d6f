"""A byte-level emulator of the SSC-32 / SSC-32U servo controller.

It is a transport-free state machine: bytes go in with the time they arrive, replies
come out with the time they are ready. The servo pulses it outputs are simulated over
time with the board's S/T group-move semantics, so a camera can render the arm where
it is, not where it was told to go. Transports: :mod:`al5d.sim.protocol_ssc32sim`
(a pyserial URL) and :mod:`al5d.sim.pty` (a device path).
"""

from __future__ import annotations

import re
import threading
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Literal

from al5d.sim.clock import Clock, RealClock

NUM_CHANNELS = 32
# Pulses the emulated firmware accepts; the UCF board's base ran to 2540 µs.
FIRMWARE_RANGE = (500, 2550)
VERSIONS = {"ssc32u": b"SSC32-V2.50USB", "ssc32": b"SSC32-V2.03XE"}
_MAX_LINE = 1024  # a line this long is garbage; the board's own queue is 128 bytes
_IGNORED = b" \t\n" + bytes(range(0x80, 0x100))
_TOKEN = re.compile(
    rb"#(\d+)P(O)?(-?\d+)(?:S(\d+))?"  # servo clause, optional offset form and speed
    rb"|T(\d+)"
    rb"|QP(\d+)"
    rb"|VER"
    rb"|STOP(\d+)"
    rb"|Q"
)


@dataclass
class _Servo:
    start: float = 0.0  # pulse at t0 (0 = never commanded since power-up, or off)
    target: float = 0.0
    t0: float = 0.0
    t1: float = 0.0
    offset: int = 0

    def at(self, t: float) -> float:
        if t >= self.t1 or self.t1 <= self.t0:
            return self.target
        if t <= self.t0:
            return self.start
        return self.start + (self.target - self.start) * (t - self.t0) / (self.t1 - self.t0)

    def moving(self, t: float) -> bool:
        return t < self.t1 and self.start != self.target


class SSC32Emulator:
    """The board. Feed it bytes with :meth:`receive`; collect replies with :meth:`take`.

    model: ``ssc32u`` ignores S/T on a channel's first command after power-up (it jumps);
    ``ssc32`` assumes 500 µs and sweeps from there. ``qp_multi=False`` emulates a
    board that answers only the first ``QP`` of a line.
    """

    def __init__(
        self,
        clock: Clock | None = None,
        *,
        model: Literal["ssc32u", "ssc32"] = "ssc32u",
        baud: int = 115200,
        wire_time: bool = False,
        reply_delay: float = 0.0002,
        qp_multi: bool = True,
        transcript: str | Path | IO[str] | None = None,
    ) -> None:
        if model not in VERSIONS:
            raise ValueError(f"unknown board model {model!r}: choose ssc32u or ssc32")
        self.clock = clock or RealClock()
        self.model = model
        self.baud = baud
        self.wire_time = wire_time
        self.reply_delay = reply_delay
        self.qp_multi = qp_multi
        self.powered = True
        self._lock = threading.RLock()
        self._servos = [_Servo() for _ in range(NUM_CHANNELS)]
        self._line = bytearray()
        self._inbox: deque[tuple[float, bytes]] = deque()
        self._outbox: deque[tuple[float, int]] = deque()
        self._group_end = 0.0
        self._owns_transcript = isinstance(transcript, str | Path)
        self._transcript: IO[str] | None = (
            open(transcript, "a", encoding="utf-8") if self._owns_transcript else transcript  # noqa: SIM115
        )
        self.lines_executed = 0

    # -- timing ------------------------------------------------------------------------
    @property
    def byte_time(self) -> float:
        """Seconds one byte takes on the wire (8N1: 10 bits)."""
        return 10.0 / self.baud

    # -- input -------------------------------------------------------------------------
    def receive(self, data: bytes, t: float | None = None) -> None:
        """Bytes that arrive (or will arrive) at time ``t``; processed when that time comes."""
        with self._lock:
            t = self.clock.now() if t is None else t
            self._inbox.append((t, bytes(data)))

    def feed(self, data: bytes, t: float | None = None) -> None:
        """Process bytes at once, as having arrived at ``t`` (default now)."""
        self.receive(data, t)
        self.advance(self._inbox[-1][0])

    def advance(self, t: float | None = None) -> None:
        """Process every byte that has arrived by time ``t``."""
        with self._lock:
            t = self.clock.now() if t is None else t
            while self._inbox and self._inbox[0][0] <= t:
                at, chunk = self._inbox.popleft()
                self._chunk(chunk, at)

    def next_event(self) -> float | None:
        """The earliest time at which input is processed or a reply byte becomes ready."""
        with self._lock:
            times = [self._inbox[0][0]] if self._inbox else []
            if self._outbox:
                times.append(self._outbox[0][0])
            return min(times) if times else None

    # -- output ------------------------------------------------------------------------
    def take(self, t: float | None = None, limit: int | None = None) -> bytes:
        """Reply bytes ready by time ``t`` (at most ``limit``)."""
        with self._lock:
            t = self.clock.now() if t is None else t
            self.advance(t)
            out = bytearray()
            while self._outbox and self._outbox[0][0] <= t and (limit is None or len(out) < limit):
                out.append(self._outbox.popleft()[1])
            return bytes(out)

    def pending_output(self, t: float | None = None) -> int:
        with self._lock:
            t = self.clock.now() if t is None else t
            self.advance(t)
            return sum(1 for at, _ in self._outbox if at <= t)

    def discard_output(self) -> None:
        with self._lock:
            self._outbox.clear()

    # -- state -------------------------------------------------------------------------
    def pulses(self, t: float | None = None, channels: range | list[int] = range(6)) -> list[float]:
        """The pulses the board outputs at ``t`` (0 = none since power-up, or off)."""
        with self._lock:
            t = self.clock.now() if t is None else t
            self.advance(t)
            return [self._output(ch, t) for ch in channels]

    def moving(self, t: float | None = None) -> bool:
        with self._lock:
            t = self.clock.now() if t is None else t
            self.advance(t)
            return self._moving_at(t)

    def power_off(self) -> None:
        """The board loses power: it stops answering and forgets every position."""
        with self._lock:
            self.powered = False
            self._inbox.clear()
            self._outbox.clear()

    def power_on(self) -> None:
        with self._lock:
            self.powered = True
            self._servos = [_Servo() for _ in range(NUM_CHANNELS)]
            self._line.clear()
            self._group_end = 0.0

    def close(self) -> None:
        if self._owns_transcript and self._transcript:
            self._transcript.close()
        self._transcript = None

    # -- parsing -----------------------------------------------------------------------
    def _chunk(self, chunk: bytes, t: float) -> None:
        if not self.powered:
            return
        *lines, rest = chunk.split(b"\r")  # CR executes the line before it
        for part in lines:
            line = self._append(part)
            self._line.clear()
            if line:
                self._execute(line, t)
        self._append(rest)

    def _append(self, part: bytes) -> bytes:
        esc = part.rfind(b"\x1b")
        if esc >= 0:  # ESC cancels the line in progress
            self._line.clear()
            part = part[esc + 1 :]
        # Whitespace, line feeds and non-ASCII bytes are ignored; letters are case-blind.
        self._line += part.translate(None, _IGNORED).upper()
        del self._line[_MAX_LINE:]
        return bytes(self._line)

    def _execute(self, line: bytes, t: float) -> None:
        self.lines_executed += 1
        clauses: list[tuple[int, int, int | None]] = []
        group_time: int | None = None
        replies = bytearray()
        queries_answered = 0
        for m in _TOKEN.finditer(line):
            text = m.group(0)
            if text.startswith(b"#"):
                ch, is_offset, value, speed = int(m[1]), m[2], int(m[3]), m[4]
                if ch >= NUM_CHANNELS:
                    continue
                if is_offset:
                    self._servos[ch].offset = max(-100, min(100, value))
                else:
                    clauses.append((ch, value, int(speed) if speed else None))
            elif text.startswith(b"T"):
                group_time = int(m[5])
            elif text.startswith(b"QP"):
                ch = int(m[6])
                if ch < NUM_CHANNELS and (self.qp_multi or queries_answered == 0):
                    replies.append(min(255, int(self._output(ch, t)) // 10))
                queries_answered += 1
            elif text == b"VER":
                replies += VERSIONS[self.model] + b"\r"
            elif text.startswith(b"STOP"):
                self._stop(int(m[7]), t)
            elif text == b"Q":
                replies += b"+" if self._moving_at(t) else b"."
        if clauses:
            self._group_move(clauses, group_time, t)
        self._log(">", line.decode("ascii", "replace"), t)
        if replies:
            self._reply(bytes(replies), t)

    def _group_move(self, clauses: list[tuple[int, int, int | None]], time_ms: int | None, t: float) -> None:
        duration = (time_ms or 0) / 1000.0
        plans = []
        for ch, pw, speed in clauses:
            servo = self._servos[ch]
            if pw == 0:  # P0: pulses stop, the servo goes limp
                self._servos[ch] = _Servo(offset=servo.offset)
                continue
            pw = max(FIRMWARE_RANGE[0], min(FIRMWARE_RANGE[1], pw))
            start = servo.at(t)
            fresh = start == 0.0
            if fresh and self.model == "ssc32u":
                # First command after power-up: S and T are ignored, the servo jumps.
                self._servos[ch] = _Servo(pw, pw, t, t, servo.offset)
                continue
            if fresh:
                start = 500.0  # the SSC-32 assumes 500 µs and sweeps from there
            if speed:
                duration = max(duration, abs(pw - start) / speed)
            plans.append((ch, start, float(pw)))
        for ch, start, pw in plans:
            self._servos[ch] = _Servo(start, pw, t, t + duration, self._servos[ch].offset)
        if plans:
            self._group_end = t + duration

    def _stop(self, ch: int, t: float) -> None:
        if ch < NUM_CHANNELS:
            here = self._servos[ch].at(t)
            self._servos[ch] = _Servo(here, here, t, t, self._servos[ch].offset)

    def _moving_at(self, t: float) -> bool:
        return t < self._group_end or any(s.moving(t) for s in self._servos)

    def _output(self, ch: int, t: float) -> float:
        pw = self._servos[ch].at(t)
        return pw + self._servos[ch].offset if pw else 0.0

    def _reply(self, data: bytes, t: float) -> None:
        ready = t + self.reply_delay
        for i, b in enumerate(data):
            at = ready + (i + 1) * self.byte_time if self.wire_time else ready
            self._outbox.append((at, b))
        self._log("<", _show(data), ready)

    def _log(self, direction: str, text: str, t: float) -> None:
        if self._transcript is not None:
            self._transcript.write(f"{t:.6f} {direction} {text}\n")
            self._transcript.flush()


def _show(data: bytes) -> str:
    if all(32 <= b < 127 or b == 13 for b in data):
        return data.decode("ascii").replace("\r", "\\r")
    return "[" + " ".join(str(b) for b in data) + "]"
