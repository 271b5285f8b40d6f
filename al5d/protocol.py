"""SSC-32 wire format, driver side: bytes to send and replies to decode. No I/O here."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

CR = b"\r"
ESC = b"\x1b"
MIN_PULSE, MAX_PULSE = 500, 2500
MAX_TIME_MS = 65535


def encode_move(
    pulses: Mapping[int, int],
    time_ms: int | None = None,
    speeds: Mapping[int, int] | None = None,
) -> bytes:
    """A group move in its minimal form: ``#0P1523#1P1715...T100\\r``.

    Integers only, no spaces: every byte costs wire time.
    """
    if not pulses:
        raise ValueError("a move needs at least one channel")
    speeds = speeds or {}
    parts = []
    for ch, pw in pulses.items():
        _check_int("channel", ch, 0, 31)
        _check_int(f"channel {ch} pulse", pw, 0, 3000)
        part = f"#{ch}P{pw}"
        if ch in speeds:
            _check_int(f"channel {ch} speed", speeds[ch], 1, 65535)
            part += f"S{speeds[ch]}"
        parts.append(part)
    if time_ms is not None:
        _check_int("time", time_ms, 1, MAX_TIME_MS)
        parts.append(f"T{time_ms}")
    return "".join(parts).encode("ascii") + CR


def encode_off(channels: Sequence[int]) -> bytes:
    """Stop the pulses (the servos go limp): ``#0P0#1P0\\r``."""
    return "".join(f"#{ch}P0" for ch in channels).encode("ascii") + CR


def encode_query_pulses(channels: Sequence[int]) -> bytes:
    """``QP0QP1...\\r``: one reply byte per channel (pulse / 10)."""
    return "".join(f"QP{ch}" for ch in channels).encode("ascii") + CR


QUERY_MOVING = b"Q" + CR
QUERY_VERSION = b"VER" + CR


def decode_moving(reply: bytes) -> bool:
    """``Q``'s reply: ``+`` while the previous move runs, ``.`` once it is complete."""
    if reply == b"+":
        return True
    if reply == b".":
        return False
    raise ValueError(f"unexpected reply to Q: {reply!r}")


def decode_pulses(reply: bytes) -> list[int]:
    return [b * 10 for b in reply]


def _check_int(what: str, value: object, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{what} must be an integer, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{what} {value} is outside [{low}, {high}]")
