"""pyserial URL handler: ``serial.serial_for_url("ssc32sim://?baud=115200")``.

pyserial finds this module through ``serial.protocol_handler_packages`` (importing
:mod:`al5d.driver` registers it). URL form::

    ssc32sim://[NAME][?option=value&...]

NAME attaches to an emulator registered in this process with :func:`register`
(the collector shares one with its twin cameras); without it a new board is made.
Options for a new board:

    baud=115200      the board's baud; a port opened at another baud gets no answers
    wire=1           take the wire time of each byte at that baud (0: instant)
    model=ssc32u     or ssc32 (power-up behaviour, VER string)
    clock=real       or sim: a simulated clock that waiting advances at once
    qp=multi         or single: answer only the first QP of a line
    dead=1           a board that never answers (unpowered)
    delay_ms=0.2     firmware reply delay
    transcript=PATH  append one line per command and reply
"""

from __future__ import annotations

import threading
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException, to_bytes

from al5d.sim.clock import RealClock, SimClock
from al5d.sim.emulator import SSC32Emulator

_NAMED: dict[str, SSC32Emulator] = {}
_NAMED_LOCK = threading.Lock()
_OUT_BUFFER = 4096  # bytes the OS would buffer before write() blocks


def register(name: str, emulator: SSC32Emulator) -> str:
    """Make ``emulator`` reachable as ``ssc32sim://NAME``; returns that URL."""
    with _NAMED_LOCK:
        _NAMED[name] = emulator
    return f"ssc32sim://{name}"


def unregister(name: str) -> None:
    with _NAMED_LOCK:
        _NAMED.pop(name, None)


class Serial(SerialBase):
    """A serial port whose far end is an :class:`SSC32Emulator`."""

    emulator: SSC32Emulator

    def __init__(self, *args: object, **kwargs: object) -> None:
        self._line_free = 0.0
        self._unplugged = False
        super().__init__(*args, **kwargs)

    # -- lifecycle ---------------------------------------------------------------------
    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        self.emulator = self.from_url(self._port)
        self._line_free = self.clock.now()
        self.is_open = True

    def close(self) -> None:
        self.is_open = False
        super().close()

    @property
    def clock(self) -> RealClock | SimClock:
        return self.emulator.clock  # type: ignore[return-value]

    def from_url(self, url: str) -> SSC32Emulator:
        parts = urllib.parse.urlsplit(url)
        if parts.scheme != "ssc32sim":
            raise SerialException(f"expected ssc32sim://[NAME][?options], got {url!r}")
        opts = {k: v[-1] for k, v in urllib.parse.parse_qs(parts.query, True).items()}
        name = parts.netloc + parts.path.strip("/")
        if name:
            with _NAMED_LOCK:
                emu = _NAMED.get(name)
            if emu is None:
                raise SerialException(
                    f"could not open port {url}: no emulator named {name!r} in this process"
                )
            if opts:
                raise SerialException(f"{url}: options belong to the named emulator, not the URL")
            return emu
        known = {"baud", "wire", "model", "clock", "qp", "dead", "delay_ms", "transcript"}
        unknown = set(opts) - known
        if unknown:
            raise SerialException(
                f"{url}: unknown option(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(known))}"
            )
        try:
            clock = {"real": RealClock, "sim": SimClock}[opts.get("clock", "real")]()
            emu = SSC32Emulator(
                clock,
                model=opts.get("model", "ssc32u"),  # type: ignore[arg-type]
                baud=int(opts.get("baud", 115200)),
                wire_time=opts.get("wire", "1") not in ("0", "false", "no"),
                reply_delay=float(opts.get("delay_ms", 0.2)) / 1000.0,
                qp_multi=opts.get("qp", "multi") != "single",
                transcript=opts.get("transcript"),
            )
        except (KeyError, ValueError, OSError) as e:
            raise SerialException(f"{url}: bad option ({e})") from None
        if opts.get("dead", "0") not in ("0", "false", "no"):
            emu.power_off()
        return emu

    def _reconfigure_port(self) -> None:
        pass  # settings live in SerialBase; the baud is compared on every transfer

    def unplug(self) -> None:
        """Simulate the USB cable being pulled: every later transfer fails."""
        self._unplugged = True

    # -- transfer ----------------------------------------------------------------------
    def _check(self) -> None:
        if not self.is_open:
            raise PortNotOpenError()
        if self._unplugged:
            raise SerialException(
                "device reports readiness to read but returned no data "
                "(device disconnected or multiple access on port?)"
            )

    @property
    def _deaf(self) -> bool:
        # At the wrong baud the board sees framing garbage and answers nothing.
        return self._baudrate != self.emulator.baud

    def write(self, data: bytes) -> int:
        self._check()
        data = to_bytes(data)
        clock, emu = self.clock, self.emulator
        now = clock.now()
        bt = 10.0 / self._baudrate if emu.wire_time else 0.0
        start = max(now, self._line_free)
        if not self._deaf:
            sent = 0
            while sent < len(data):
                cr = data.find(b"\r", sent)
                end = len(data) if cr < 0 else cr + 1
                emu.receive(data[sent:end], start + end * bt)
                sent = end
        self._line_free = start + len(data) * bt
        backlog = self._line_free - _OUT_BUFFER * bt
        if backlog > now:
            clock.sleep_until(backlog)  # type: ignore[union-attr]
        return len(data)

    def flush(self) -> None:
        self._check()
        self.clock.sleep_until(self._line_free)  # type: ignore[union-attr]
        self.emulator.advance(self._line_free)  # the board has now seen every byte

    def read(self, size: int = 1) -> bytes:
        self._check()
        clock, emu = self.clock, self.emulator
        deadline = None if self._timeout is None else clock.now() + self._timeout
        data = bytearray()
        while len(data) < size:
            data += emu.take(clock.now(), size - len(data))
            if len(data) >= size:
                break
            nxt = emu.next_event()
            now = clock.now()
            if deadline is not None and now >= deadline:
                break
            if nxt is None or nxt <= now:
                if nxt is None and deadline is None:
                    raise SerialException("read without timeout from a board that will never answer")
                wake = deadline if nxt is None else now + 1e-4
            else:
                wake = nxt if deadline is None else min(nxt, deadline)
            clock.sleep_until(wake)  # type: ignore[union-attr]
            self._check()
        return bytes(data)

    @property
    def in_waiting(self) -> int:
        self._check()
        return self.emulator.pending_output(self.clock.now())

    @property
    def out_waiting(self) -> int:
        self._check()
        bt = 10.0 / self._baudrate
        return max(0, int((self._line_free - self.clock.now()) / bt)) if self.emulator.wire_time else 0

    def reset_input_buffer(self) -> None:
        self._check()
        self.emulator.take(self.clock.now())

    def reset_output_buffer(self) -> None:
        self._check()

    def _update_break_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        return True

    @property
    def dsr(self) -> bool:
        return True

    @property
    def ri(self) -> bool:
        return False

    @property
    def cd(self) -> bool:
        return True
