"""``al5d-sim``: the simulated SSC-32 on a pty (a device path any program can open)."""

from __future__ import annotations

import argparse
import signal
import sys

from al5d.sim.clock import RealClock
from al5d.sim.emulator import SSC32Emulator
from al5d.sim.pty import PtyServer


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="al5d-sim",
        description="Serve the SSC-32 emulator on a pseudo-terminal. The first line printed is "
        "the device path; it serves until interrupted.",
    )
    ap.add_argument("--pty", action="store_true", required=True, help="serve on a pty (the only transport)")
    ap.add_argument("--baud", type=int, default=115200, help="the board's baud (default 115200)")
    ap.add_argument("--model", choices=("ssc32u", "ssc32"), default="ssc32u")
    ap.add_argument("--no-wire-time", action="store_true", help="do not simulate the wire time of bytes")
    ap.add_argument("--transcript", metavar="PATH", help="append one line per command and reply")
    args = ap.parse_args(argv)
    emu = SSC32Emulator(
        RealClock(),
        model=args.model,
        baud=args.baud,
        wire_time=not args.no_wire_time,
        transcript=args.transcript,
    )
    server = PtyServer(emu)
    print(server.path, flush=True)
    signal.signal(signal.SIGTERM, lambda *_: server.stop())
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
