"""Serve an emulator on a pseudo-terminal, so any program can open it as a device path."""

from __future__ import annotations

import os
import select
import termios
import threading
import tty

from al5d.sim.clock import RealClock
from al5d.sim.emulator import SSC32Emulator

# termios speed constants → baud, for the baud the client set on its end.
_SPEEDS = {
    getattr(termios, f"B{b}"): b
    for b in (1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400)
    if hasattr(termios, f"B{b}")
}


class PtyServer:
    """Owns a pty pair; bytes the client writes to the slave reach the emulator.

    The emulator runs on real time here. A client that sets another baud than the
    board's on its end gets no answers, as with a real board.
    """

    def __init__(self, emulator: SSC32Emulator | None = None) -> None:
        self.emulator = emulator or SSC32Emulator(RealClock())
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)  # keep the slave open: closing it would hang up the pty
        self.path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._line_free = 0.0

    def _client_baud(self) -> int | None:
        try:
            return _SPEEDS.get(termios.tcgetattr(self.master)[5])
        except termios.error:
            return None

    def serve_forever(self) -> None:
        emu, clock = self.emulator, self.emulator.clock
        while not self._stop.is_set():
            nxt = emu.next_event()
            wait = 0.05 if nxt is None else max(0.0, min(0.05, nxt - clock.now()))
            ready, _, _ = select.select([self.master], [], [], wait)
            if ready:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    break
                baud = self._client_baud()
                if baud is not None and baud != emu.baud:
                    continue  # framing garbage at the wrong baud: the board hears nothing
                now = clock.now()
                bt = emu.byte_time if emu.wire_time else 0.0
                start = max(now, self._line_free)
                emu.receive(data, start + len(data) * bt)
                self._line_free = start + len(data) * bt
            out = emu.take(clock.now())
            if out:
                os.write(self.master, out)

    def start(self) -> threading.Thread:
        thread = threading.Thread(target=self.serve_forever, name="ssc32-pty", daemon=True)
        thread.start()
        return thread

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        self.stop()
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        self.emulator.close()
