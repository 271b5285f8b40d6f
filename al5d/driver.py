"""SSC-32 / SSC-32U driver over pyserial.

Ports are opened with ``serial.serial_for_url``, so a device path, ``spy://...`` and the
emulator's ``ssc32sim://...`` all work. Every read has a timeout; every serial fault
becomes a one-line :class:`PortError` or :class:`BoardError`.
"""

from __future__ import annotations

import errno
from collections.abc import Mapping, Sequence
from types import TracebackType

import serial

from al5d import protocol
from al5d.errors import BoardError, PortError
from al5d.sim.clock import Clock, RealClock

if "al5d.sim" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("al5d.sim")

DEFAULT_TIMEOUT = 0.5  # seconds: the board answers within 5 ms, USB adds up to ~16 ms


def open_port(url: str, baud: int, timeout: float = DEFAULT_TIMEOUT) -> serial.SerialBase:
    """Open ``url`` with an exclusive lock and a read/write timeout, or raise PortError."""
    try:
        return serial.serial_for_url(
            url, baudrate=baud, timeout=timeout, write_timeout=timeout * 4, exclusive=True
        )
    except serial.SerialException as e:
        raise PortError(_explain_open_error(url, e)) from None
    except (OSError, ValueError) as e:
        raise PortError(f"cannot open {url}: {e}") from None


def _explain_open_error(url: str, e: serial.SerialException) -> str:
    code = e.errno if isinstance(e.errno, int) else getattr(e.__context__, "errno", None)
    text = str(e)
    if code == errno.ENOENT or "No such file" in text:
        return (
            f"serial port {url} does not exist (is the board plugged in? try --sim for the simulated robot)"
        )
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in text:
        return (
            f"permission denied on {url}: add yourself to the 'dialout' group "
            "(sudo usermod -aG dialout $USER, then log in again)"
        )
    if code in (errno.EBUSY, errno.EAGAIN) or "exclusively lock" in text or "busy" in text.lower():
        return f"serial port {url} is busy: another program has it open (close it and retry)"
    return f"cannot open {url}: {text}"


class SSC32:
    """One SSC-32 board on one serial port."""

    def __init__(self, port: serial.SerialBase, clock: Clock | None = None) -> None:
        self.port = port
        # The emulator's port carries its clock, so waiting advances simulated time.
        self.clock: Clock = clock or getattr(port, "clock", None) or RealClock()
        self.qp_multi: bool | None = None  # unknown until the first readback
        self.bytes_sent = 0

    @classmethod
    def open(cls, url: str, baud: int = 115200, timeout: float = DEFAULT_TIMEOUT) -> SSC32:
        return cls(open_port(url, baud, timeout))

    @property
    def name(self) -> str:
        return str(self.port.port)

    def flush(self) -> None:
        """Wait until every byte written has left for the board."""
        try:
            self.port.flush()
        except (serial.SerialException, OSError) as e:
            raise PortError(f"lost connection to {self.name}: {_one_line(e)}") from None

    def close(self) -> None:
        """Close the port after the bytes written so far are out (as a tty drains on close)."""
        try:
            if self.port.is_open:
                self.port.flush()
            self.port.close()
        except (serial.SerialException, OSError):
            pass

    def __enter__(self) -> SSC32:
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self.close()

    # -- raw transfer ------------------------------------------------------------------
    def send(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except serial.SerialTimeoutException:
            raise BoardError(f"{self.name}: write timed out (is the board's flow control stuck?)") from None
        except (serial.SerialException, OSError) as e:
            raise PortError(f"lost connection to {self.name}: {_one_line(e)}") from None
        self.bytes_sent += len(data)

    def _read(self, size: int) -> bytes:
        try:
            return self.port.read(size)
        except (serial.SerialException, OSError) as e:
            raise PortError(f"lost connection to {self.name}: {_one_line(e)}") from None

    def _query(self, data: bytes, size: int, what: str) -> bytes:
        self._drain()
        self.send(data)
        reply = self._read(size)
        if not reply:
            raise BoardError(
                f"no reply to {what} from {self.name} at {self.port.baudrate} baud "
                "(is the board powered, and is its baud set to match?)"
            )
        return reply

    def _drain(self) -> None:
        # Stale bytes (a late reply) would shift every answer after them.
        try:
            if self.port.in_waiting:
                self.port.reset_input_buffer()
        except (serial.SerialException, OSError) as e:
            raise PortError(f"lost connection to {self.name}: {_one_line(e)}") from None

    # -- commands ----------------------------------------------------------------------
    def version(self) -> str:
        """``VER``: the firmware string, e.g. ``SSC32-V2.50USB``."""
        self._drain()
        self.send(protocol.QUERY_VERSION)
        out = bytearray()
        while not out.endswith(b"\r"):
            chunk = self._read(1)
            if not chunk:
                break
            out += chunk
        if not out:
            raise BoardError(
                f"no reply to VER from {self.name} at {self.port.baudrate} baud "
                "(is the board powered, and is its baud set to match?)"
            )
        text = out.decode("ascii", "replace").strip()
        if not text.startswith("SSC32"):
            raise BoardError(f"{self.name} answered VER with {text!r}: not an SSC-32, or the wrong baud")
        return text

    def move(
        self, pulses: Mapping[int, int], time_ms: int | None = None, speeds: Mapping[int, int] | None = None
    ) -> bytes:
        """Send one group move; returns the bytes sent. No reply is awaited."""
        data = protocol.encode_move(pulses, time_ms, speeds)
        self.send(data)
        return data

    def is_moving(self) -> bool:
        """``Q``: True while the previous move is still in progress."""
        reply = self._query(protocol.QUERY_MOVING, 1, "Q")
        try:
            return protocol.decode_moving(reply)
        except ValueError as e:
            raise BoardError(f"{self.name}: {e}") from None

    def wait_until_done(self, timeout: float, poll: float = 0.02) -> None:
        """Poll ``Q`` until the move is complete, or raise BoardError after ``timeout``."""
        deadline = self.clock.now() + timeout
        while self.is_moving():
            if self.clock.now() >= deadline:
                raise BoardError(f"{self.name}: move still in progress after {timeout:.1f} s")
            self.clock.sleep(poll)

    def read_pulses(self, channels: Sequence[int]) -> list[int]:
        """``QP``: the pulse each channel outputs, in µs (10 µs resolution; 0 = none)."""
        channels = list(channels)
        if self.qp_multi is not False:
            reply = self._query(protocol.encode_query_pulses(channels), len(channels), "QP")
            if len(reply) == len(channels):
                self.qp_multi = True
                return protocol.decode_pulses(reply)
            if self.qp_multi is None and len(channels) > 1:
                self.qp_multi = False  # this board answers one QP per line
            else:
                raise BoardError(f"{self.name}: QP answered {len(reply)} of {len(channels)} bytes")
        out = []
        for ch in channels:
            out += protocol.decode_pulses(self._query(protocol.encode_query_pulses([ch]), 1, f"QP {ch}"))
        return out

    def servos_off(self, channels: Sequence[int]) -> None:
        """``P0``: stop the pulses; the servos go limp. Use :meth:`AL5D.safe_stop` first."""
        self.send(protocol.encode_off(channels))

    def cancel(self) -> None:
        """ESC: cancel a command line still being typed."""
        self.send(protocol.ESC)


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__
