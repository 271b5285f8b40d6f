"""Six-servo moves streamed to the emulator with wire-time simulation (real clock).

Prints, per baud, commands per second achieved divided by the wire limit
baud / (10 × bytes per command), and the bytes per command.

    python benchmarks/stream_emulator.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import al5d
from al5d.driver import SSC32
from al5d.robot import AL5D
from al5d.trajectory import RandomTrajectory


def run(baud: int, seconds: float, flush_each: bool) -> tuple[float, int]:
    profile = al5d.load_profile("ucf")
    arm = AL5D(profile, SSC32.open(f"ssc32sim://?baud={baud}&wire=1", baud))
    arm.connect()
    arm.board.flush()
    n = max(20, round(seconds * baud / (10 * 47)))
    targets = RandomTrajectory(profile, seed=0).sample(n / 100, 100)
    sizes = []
    t0 = time.perf_counter()
    for q in targets:
        sizes.append(len(arm.command(q, 100)))  # T100: a three-digit T
        if flush_each:
            arm.board.flush()
    arm.board.flush()
    elapsed = time.perf_counter() - t0
    bytes_per = round(float(np.mean(sizes)))
    limit = baud / (10 * bytes_per)
    arm.close()
    return (n / elapsed) / limit, bytes_per


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=2.0, help="wire seconds per repeat")
    args = ap.parse_args()
    print(f"{'baud':>7} {'mode':>18} {'bytes/cmd':>9} {'ratio (median)':>15} {'min':>6} {'max':>6}")
    for baud in (9600, 115200):
        for flush_each in (False, True):
            results = [run(baud, args.seconds, flush_each) for _ in range(args.repeats)]
            ratios = [r for r, _ in results]
            mode = "flush each command" if flush_each else "back to back"
            print(
                f"{baud:>7} {mode:>18} {results[0][1]:>9} {statistics.median(ratios):>15.3f} "
                f"{min(ratios):>6.3f} {max(ratios):>6.3f}"
            )


if __name__ == "__main__":
    main()
