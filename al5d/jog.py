"""``al5d-jog``: move the arm from the terminal, or to one target from a script."""

from __future__ import annotations

import argparse
import os
import select
import sys
import termios
import time
import tty
from collections.abc import Sequence

import numpy as np
from rich.console import Console, Group
from rich.live import Live
from rich.panel import Panel
from rich.table import Table

from al5d.cli import fail, friendly_errors
from al5d.config_space import COMPONENTS, UNITS
from al5d.errors import AL5DError
from al5d.profile import Profile, load_profile
from al5d.robot import AL5D

KEYS_HELP = (
    "1-6 pick a component · ↑/↓ or +/- move it · [ ] halve/double the step · h home · q safe stop and quit"
)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="al5d-jog",
        description="Jog the AL5D from the terminal, or move it to one target and exit.",
        epilog=f"Interactive keys: {KEYS_HELP}",
    )
    ap.add_argument("--profile", default="default", help="built-in name (default, ucf) or YAML path")
    ap.add_argument("--port", help="serial port or pyserial URL (default: the profile's)")
    ap.add_argument("--baud", type=int, help="baud (default: the profile's)")
    ap.add_argument("--sim", action="store_true", help="drive the simulated robot (SSC-32 emulator)")
    target = ap.add_mutually_exclusive_group()
    target.add_argument("--to", metavar="N,N,N,N,N,N", help="move to a normalised target and exit")
    target.add_argument(
        "--to-physical",
        metavar="V,V,V,V,V,V",
        help="move to a physical target (in, in, °, °, °, 0-100) and exit",
    )
    target.add_argument(
        "--random",
        metavar="SECONDS",
        type=float,
        help="stream a random smooth trajectory for SECONDS with a live panel",
    )
    ap.add_argument(
        "--dry-run",
        action="store_true",
        help="with --to/--to-physical: print the move as it would go on the wire",
    )
    ap.add_argument("--time-ms", type=int, help="move time T in ms (default: the profile's)")
    ap.add_argument("--step", type=float, help="jog step in normalised units (default: the profile's)")
    ap.add_argument("--rate", type=float, default=20.0, help="--random: control rate in Hz (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="--random: trajectory seed")
    return ap


def parse_six(text: str, flag: str) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 6:
        raise AL5DError(
            f"{flag} needs six comma-separated numbers ({','.join(COMPONENTS)}), got {len(parts)}"
        )
    out = []
    for name, p in zip(COMPONENTS, parts, strict=True):
        try:
            v = float(p)
        except ValueError:
            raise AL5DError(f"{flag}: {name} value {p!r} is not a number") from None
        if not np.isfinite(v):
            raise AL5DError(f"{flag}: {name} value {p!r} is not a finite number")
        out.append(v)
    return out


def parse_normalized(text: str) -> list[float]:
    values = parse_six(text, "--to")
    for name, v in zip(COMPONENTS, values, strict=True):
        if not 0.0 <= v <= 1.0:
            raise AL5DError(f"--to: {name} = {v:g} is outside [0, 1] (normalised units)")
    return values


def sim_url(baud: int, clock: str = "real") -> str:
    return f"ssc32sim://?baud={baud}&clock={clock}&wire=1"


@friendly_errors("al5d-jog")
def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    profile = load_profile(args.profile)
    baud = args.baud or profile.baud
    if args.dry_run and not (args.to or args.to_physical):
        return fail("--dry-run goes with --to or --to-physical", "al5d-jog")

    if args.to or args.to_physical:
        physical = (
            profile.denormalize(parse_normalized(args.to))
            if args.to
            else np.array(parse_six(args.to_physical, "--to-physical"))
        )
        pulses = profile.pulses(physical)  # refuses out-of-range targets before any port opens
        time_ms = args.time_ms or profile.motion.move_time_ms
        if args.dry_run:
            from al5d import protocol

            line = protocol.encode_move(dict(zip(profile.channels, pulses, strict=True)), time_ms)
            print(line.rstrip(b"\r").decode("ascii"))
            return 0
        arm = _open(profile, args, baud, clock="sim")
        try:
            arm.connect()
            arm.move_to(physical, time_ms)
            print(f"at {_fmt_physical(physical)}  pulses {arm.pulses()}")
        finally:
            arm.close()  # the servos keep holding: no P0 is sent
        return 0

    arm = _open(profile, args, baud, clock="real")
    try:
        arm.connect()
        if args.random is not None:
            return _stream_random(arm, args.random, args.rate, args.seed)
        if not sys.stdin.isatty():
            return fail(
                "the interactive jog needs a terminal; use --to or --to-physical in scripts", "al5d-jog"
            )
        return Jogger(arm, args.step or profile.motion.jog_step, args.time_ms).run()
    finally:
        arm.close()


def _open(profile: Profile, args: argparse.Namespace, baud: int, clock: str) -> AL5D:
    port = sim_url(baud, clock) if args.sim and not args.port else (args.port or profile.port)
    return AL5D.open(profile, port, baud)


def _fmt_physical(values: Sequence[float]) -> str:
    return ", ".join(f"{n} {v:.2f}{UNITS[n]}" for n, v in zip(COMPONENTS, values, strict=True))


def state_panel(
    profile: Profile,
    target: np.ndarray,
    readback: list[int] | None,
    selected: int | None = None,
    footer: str = "",
) -> Panel:
    physical = profile.denormalize(target)
    pulses = profile.pulses(physical)
    comp = Table(box=None, expand=False, pad_edge=False)
    for col in ("", "component", "target", "physical"):
        comp.add_column(col, justify="right" if col in ("target", "physical") else "left")
    for i, name in enumerate(COMPONENTS):
        mark = "▶" if i == selected else ""
        comp.add_row(mark, name, f"{target[i]:.3f}", f"{physical[i]:8.2f} {UNITS[name]}")
    servo_tab = Table(box=None, expand=False, pad_edge=False)
    for col in ("ch", "servo", "command µs", "board µs"):
        servo_tab.add_column(col, justify="right" if "µs" in col or col == "ch" else "left")
    order = profile.servo_order()
    for j, ch in enumerate(profile.channels):
        rb = "-" if readback is None else str(readback[j])
        servo_tab.add_row(str(ch), order[j], str(pulses[j]), rb)
    grid = Table.grid(padding=(0, 4))
    grid.add_row(comp, servo_tab)
    return Panel(Group(grid, footer) if footer else grid, title=f"AL5D · profile {profile.name}")


class Jogger:
    """The interactive loop: raw keys in, group moves out, a live panel on screen."""

    def __init__(self, arm: AL5D, step: float, time_ms: int | None) -> None:
        self.arm = arm
        self.profile = arm.profile
        self.step = step
        self.time_ms = time_ms or self.profile.motion.jog_move_ms
        self.selected = 0
        self.target = self.profile.normalize(self.profile.rest.values())
        self.message = ""

    def handle(self, key: str) -> bool:
        """Apply one key; returns False when the user asked to quit."""
        if len(key) == 1 and key in "123456":
            self.selected = int(key) - 1
        elif key in ("+", "=", "\x1b[A", "k"):
            self.nudge(+1)
        elif key in ("-", "_", "\x1b[B", "j"):
            self.nudge(-1)
        elif key == "[":
            self.step = max(0.001, self.step / 2)
        elif key == "]":
            self.step = min(0.5, self.step * 2)
        elif key == "h":
            self.target = self.profile.normalize(self.profile.rest.values())
            self.arm.command(self.profile.rest.values(), self.profile.motion.move_time_ms)
            self.message = "home"
        elif key in ("q", "\x03"):
            return False
        return True  # anything else is ignored

    def nudge(self, sign: int) -> None:
        name = COMPONENTS[self.selected]
        new = self.target.copy()
        new[self.selected] = min(1.0, max(0.0, new[self.selected] + sign * self.step))
        if new[self.selected] == self.target[self.selected]:
            self.message = f"{name} is at the end of its range"
            return
        try:
            self.arm.command(self.profile.denormalize(new), self.time_ms)
        except ValueError as e:
            self.message = f"refused: {e}"
            return
        self.target, self.message = new, ""

    def run(self) -> int:
        console = Console()
        fd = sys.stdin.fileno()
        saved = termios.tcgetattr(fd)
        readback: list[int] | None = None
        try:
            tty.setcbreak(fd)
            with Live(self._panel(readback), console=console, auto_refresh=False) as live:
                running, last_read = True, 0.0
                while running:
                    for key in _read_keys(fd, 0.1):
                        running = running and self.handle(key)
                    if time.monotonic() - last_read > 0.25:
                        readback, last_read = self.arm.pulses(), time.monotonic()
                    live.update(self._panel(readback), refresh=True)
                self.message = "safe stop: returning to rest, then relaxing the servos…"
                live.update(self._panel(readback), refresh=True)
                self.arm.safe_stop()
        finally:
            termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        console.print("stopped safely at the rest pose; servos relaxed")
        return 0

    def _panel(self, readback: list[int] | None) -> Panel:
        footer = f"step {self.step:.3f} · T {self.time_ms} ms · {KEYS_HELP}"
        if self.message:
            footer += f"\n{self.message}"
        return state_panel(self.profile, self.target, readback, self.selected, footer)


def _read_keys(fd: int, timeout: float) -> list[str]:
    ready, _, _ = select.select([fd], [], [], timeout)
    if not ready:
        return []
    data = os.read(fd, 64).decode("utf-8", "replace")
    keys, i = [], 0
    while i < len(data):
        if data.startswith("\x1b[", i) and i + 2 < len(data):
            keys.append(data[i : i + 3])
            i += 3
        else:
            keys.append(data[i])
            i += 1
    return keys


def _stream_random(arm: AL5D, seconds: float, rate: float, seed: int) -> int:
    from al5d.trajectory import RandomTrajectory

    profile, clock = arm.profile, arm.board.clock
    traj = RandomTrajectory(profile, seed=seed)
    period = 1.0 / rate
    period_ms = max(1, round(period * 1000))
    arm.move_to(traj.at(0.0))  # reach the start gently before streaming
    console = Console()
    readback = None
    t0 = clock.now()
    n = round(seconds * rate)
    with Live(console=console, auto_refresh=False) as live:
        for i in range(n):
            target = traj.at(i * period)
            arm.command(target, period_ms)
            if i % max(1, round(rate / 5)) == 0:
                readback = arm.pulses()
                footer = f"streaming a random trajectory · {i * period:5.1f} / {seconds:.0f} s · {rate:g} Hz"
                live.update(
                    state_panel(profile, profile.normalize(target), readback, None, footer), refresh=True
                )
            clock.sleep_until(t0 + (i + 1) * period)  # type: ignore[attr-defined]
    arm.safe_stop()
    console.print(
        f"streamed {n} moves at {rate:g} Hz ({arm.board.bytes_sent} bytes); stopped safely at the rest pose"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
