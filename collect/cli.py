"""``al5d-collect``: record synchronised camera episodes into the four LeRobot datasets."""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
import tempfile
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")  # collection never needs the network

import yaml
from pydantic import ValidationError
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

import al5d
from al5d.cli import fail, friendly_errors
from al5d.config_space import COMPONENTS
from al5d.errors import AL5DError
from al5d.profile import Profile, load_profile
from al5d.robot import AL5D
from al5d.sim import protocol_ssc32sim
from al5d.sim.clock import RealClock, SimClock
from al5d.sim.emulator import SSC32Emulator
from al5d.trajectory import RandomTrajectory
from collect import SPLITS
from collect.cameras import Camera, CameraConfig, OpenCVCamera, TwinCamera
from collect.recorder import EpisodeStats, Recorder, check_rate
from collect.split import Manifest, Settings
from collect.twin import VIEWPOINTS
from collect.writer import SplitWriter, features_for, quiet_libraries

PROG = "al5d-collect"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="Program the AL5D through random smooth trajectories, record every camera in sync "
        "with the robot's state, and write four non-overlapping LeRobot datasets "
        "(unsupervised, finetune, proprio, test) under ROOT/NAME/.",
    )
    ap.add_argument("--episodes", type=int, default=40, help="total over the four datasets (default 40)")
    ap.add_argument("--cameras", default="side,front", help="which cameras record (default side,front)")
    ap.add_argument(
        "--camera",
        action="append",
        default=[],
        metavar="NAME=SOURCE",
        help="a camera's source: V4L2 index, device path or video file (repeatable)",
    )
    ap.add_argument("--camera-config", metavar="YAML", help="name → {source, width, height, fps, fourcc}")
    ap.add_argument("--resolution", default="640x480", help="recorded size WxH (default 640x480)")
    robot = ap.add_mutually_exclusive_group()
    robot.add_argument("--sim", action="store_true", help="the simulated robot and twin cameras")
    robot.add_argument("--port", help="serial port of the SSC-32 (default: the profile's)")
    ap.add_argument("--realtime", action="store_true", help="--sim: run at wall-clock speed")
    ap.add_argument("--baud", type=int, help="serial baud (default: the profile's)")
    ap.add_argument("--profile", default="default", help="built-in name (default, ucf) or YAML path")
    ap.add_argument("--fps", type=int, default=10, help="recording rate (default 10, the paper's)")
    ap.add_argument("--episode-seconds", type=float, default=10.0, help="length of each episode (default 10)")
    ap.add_argument("--root", default="datasets", help="data folder (default datasets)")
    ap.add_argument("--name", help="collection name (default: sim-DATE or al5d-DATE)")
    ap.add_argument("--seed", type=int, default=0, help="episode i depends only on (seed, i)")
    ap.add_argument(
        "--split-ratios", default="1,1,1,1", help="unsupervised,finetune,proprio,test (default 1,1,1,1)"
    )
    ap.add_argument("--resume", action="store_true", help="continue an interrupted collection")
    ap.add_argument(
        "--on-interrupt",
        choices=("discard", "finish"),
        default="discard",
        help="Ctrl-C: discard the episode in progress (default) or finish it first",
    )
    return ap


def parse_resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise AL5DError(f"--resolution {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if w < 16 or h < 16 or w % 2 or h % 2:
        raise AL5DError(f"--resolution {text}: width and height must be even and at least 16")
    return w, h


def parse_ratios(text: str) -> tuple[float, float, float, float]:
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise AL5DError(f"--split-ratios {text!r}: expected four numbers, e.g. 1,1,1,1") from None
    if len(values) != 4:
        raise AL5DError(f"--split-ratios {text!r}: expected four numbers ({','.join(SPLITS)})")
    return values  # type: ignore[return-value]


def camera_configs(args: argparse.Namespace, names: list[str]) -> dict[str, CameraConfig]:
    """Each recording camera's settings: YAML first, then ``--camera NAME=SOURCE``."""
    configs: dict[str, CameraConfig] = {}
    if args.camera_config:
        try:
            raw = yaml.safe_load(Path(args.camera_config).read_text())
            if not isinstance(raw, dict):
                raise AL5DError(f"{args.camera_config}: expected a mapping of camera name → settings")
            for name, body in raw.items():
                try:
                    configs[str(name)] = CameraConfig.model_validate(
                        body if isinstance(body, dict) else {"source": body}
                    )
                except ValidationError as e:
                    err = e.errors()[0]
                    where = ".".join(map(str, (name, *err["loc"])))
                    raise AL5DError(f"--camera-config: {where}: {err['msg']}") from None
        except OSError as e:
            raise AL5DError(f"--camera-config: cannot read {args.camera_config} ({e.strerror})") from None
        except yaml.YAMLError:
            raise AL5DError(f"--camera-config: {args.camera_config} is not valid YAML") from None
    for spec in args.camera:
        name, sep, source = spec.partition("=")
        if not sep or not name or not source:
            raise AL5DError(f"--camera {spec!r}: expected NAME=SOURCE, e.g. side=0 or front=/dev/video2")
        base = configs.get(name, CameraConfig())
        configs[name] = base.model_copy(update={"source": source})
    out = {}
    for name in names:
        cfg = configs.get(name)
        if cfg is None:
            if not args.sim:
                raise AL5DError(
                    f"unknown camera {name!r}: give its source with --camera {name}=SOURCE "
                    "or in --camera-config"
                )
            if name not in VIEWPOINTS:
                raise AL5DError(
                    f"unknown camera {name!r}: the simulated robot has twin cameras "
                    f"{', '.join(VIEWPOINTS)}; give other cameras a source (--camera {name}=SOURCE)"
                )
            cfg = CameraConfig()
        out[name] = cfg
    return out


def check_writable(root: Path) -> None:
    try:
        root.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=root):
            pass
    except OSError as e:
        raise AL5DError(f"cannot write to --root {root}: {e.strerror or e}") from None


class Interrupts:
    """Ctrl-C once: stop per --on-interrupt. Twice: stop now."""

    def __init__(self, mode: str) -> None:
        self.mode, self.count = mode, 0

    def __enter__(self) -> Interrupts:
        self._old = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        signal.signal(signal.SIGINT, self._old)

    def _handle(self, *_: object) -> None:
        self.count += 1

    def stop_now(self) -> bool:
        return self.count >= (2 if self.mode == "finish" else 1)

    @property
    def requested(self) -> bool:
        return self.count > 0


@friendly_errors(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    console = Console(soft_wrap=True)
    quiet_libraries()
    profile = load_profile(args.profile)
    size = parse_resolution(args.resolution)
    names = [c.strip() for c in args.cameras.split(",") if c.strip()]
    if not names or len(set(names)) != len(names):
        raise AL5DError(f"--cameras {args.cameras!r}: name each camera once, e.g. side,front")
    baud = args.baud or profile.baud
    check_rate(args.fps, baud)
    if args.episode_seconds * args.fps < 1:
        raise AL5DError("--episode-seconds × --fps must give at least one frame")
    configs = camera_configs(args, names)
    settings = Settings(
        episodes=args.episodes,
        fps=args.fps,
        episode_seconds=args.episode_seconds,
        seed=args.seed,
        split_ratios=parse_ratios(args.split_ratios),
        cameras=names,
        resolution=size,
        profile=profile.name,
        source="sim" if args.sim else "robot",
    )
    name = args.name or f"{'sim' if args.sim else 'al5d'}-{datetime.now():%Y%m%d-%H%M%S}"
    root = Path(args.root)
    folder = root / name
    if args.resume:
        manifest = Manifest.load(folder)
        diff = manifest.mismatch(settings)
        if diff:
            raise AL5DError(f"--resume: {folder} was collected with other settings ({diff})")
    else:
        if folder.exists():
            raise AL5DError(f"{folder} already exists: use --resume to continue it, or another --name")
        check_writable(root)
        manifest = Manifest.plan(
            name,
            settings,
            al5d.__version__,
            cameras={n: c.model_dump(mode="json") for n, c in configs.items()},
            baud=baud,
        )
        folder.mkdir(parents=True)
        manifest.save(folder)

    sim_name = f"collect-{os.getpid()}"
    arm, cameras = _connect(args, profile, baud, configs, size, sim_name)
    try:
        return _collect(console, arm, cameras, manifest, folder, args)
    finally:
        for cam in cameras.values():
            cam.disconnect()
        arm.close()
        protocol_ssc32sim.unregister(sim_name)


def _connect(
    args: argparse.Namespace,
    profile: Profile,
    baud: int,
    configs: dict[str, CameraConfig],
    size: tuple[int, int],
    sim_name: str,
) -> tuple[AL5D, dict[str, Camera]]:
    emulator = None
    if args.sim:
        real_cams = any(c.source is not None for c in configs.values())
        clock = RealClock() if args.realtime or real_cams else SimClock()
        emulator = SSC32Emulator(clock, baud=baud, wire_time=True)
        url = protocol_ssc32sim.register(sim_name, emulator)
        arm = AL5D.open(profile, url, baud)
    else:
        port = args.port or profile.port
        if "://" not in port and not Path(port).exists():
            raise AL5DError(
                f"serial port {port} does not exist (from {'--port' if args.port else 'the profile'}); "
                "is the board plugged in? Use --sim for the simulated robot"
            )
        arm = AL5D.open(profile, port, baud)
    try:
        arm.connect()
        cameras: dict[str, Camera] = {}
        for i, (cam_name, cfg) in enumerate(configs.items()):
            if cfg.source is None:
                assert emulator is not None
                twin = cfg.model_copy(update={"width": size[0], "height": size[1]})
                cameras[cam_name] = TwinCamera(cam_name, profile, emulator, emulator.clock, twin, seed=(0, i))
            else:
                cameras[cam_name] = OpenCVCamera(cam_name, cfg, size=size)
            cameras[cam_name].connect()
    except BaseException:
        arm.close()
        raise
    return arm, cameras


def _collect(
    console: Console,
    arm: AL5D,
    cameras: dict[str, Camera],
    manifest: Manifest,
    folder: Path,
    args: argparse.Namespace,
) -> int:
    s = manifest.settings
    w, h = s.resolution
    feats = features_for(list(cameras), h, w, list(COMPONENTS))
    writers = {sp: SplitWriter(folder / sp, f"local/{manifest.name}_{sp}", s.fps, feats) for sp in SPLITS}
    for wr in writers.values():
        wr.clean_stale()
    done = {sp: wr.num_episodes() for sp, wr in writers.items()}
    todo = [e for e in manifest.episodes if e.index >= done[e.split]]
    n_frames = round(s.fps * s.episode_seconds)
    recorder = Recorder(arm, cameras, s.fps)
    if args.resume:
        console.print(
            f"resuming {folder}: {len(manifest.episodes) - len(todo)} of {s.episodes} episodes on disk"
        )
    else:
        console.print(f"collecting {s.episodes} episodes into {folder}")
    late_warnings: list[str] = []
    interrupted = False
    progress = Progress(
        TextColumn("[bold]episode {task.fields[episode]}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} frames"),
        TextColumn("late {task.fields[late]}"),
        TextColumn("skew p50 {task.fields[skew]} ms"),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    )
    try:
        with Interrupts(args.on_interrupt) as ints, progress:
            total = progress.add_task("all", total=len(todo) * n_frames, episode="-", late=0, skew="-")
            for entry in todo:
                if ints.requested:
                    interrupted = True
                    break
                traj = RandomTrajectory(arm.profile, seed=tuple(entry.seed))
                for i, cam in enumerate(cameras.values()):
                    if isinstance(cam, TwinCamera):
                        cam.reseed((*entry.seed, i))
                writer = writers[entry.split]
                label = f"{entry.episode + 1}/{s.episodes} ({entry.split} #{entry.index})"
                progress.update(total, episode=label)

                def tick(i: int, st: EpisodeStats) -> None:
                    progress.update(total, advance=1, late=st.late, skew=f"{st.skew(50):.1f}")

                recorder.go_to_start(traj)
                writer.begin()
                try:
                    stats = recorder.record(traj, n_frames, writer.add, tick, stop=ints.stop_now)
                except BaseException:
                    writer.discard()
                    raise
                if stats.frames < n_frames:
                    writer.discard()
                    interrupted = True
                    break
                writer.commit(n_frames)
                if stats.late_fraction > 0.01:
                    late_warnings.append(
                        f"episode {entry.episode}: {stats.late} of {stats.frames} ticks late "
                        f"({100 * stats.late_fraction:.1f} %)"
                    )
    finally:
        _stop_safely(console, arm)
    _summary(console, writers, manifest, late_warnings)
    if interrupted:
        console.print(
            f"interrupted: every finished episode is saved; continue with: {PROG} --resume "
            f"--name {manifest.name} --root {args.root} (and the same settings)"
        )
        return 130
    return 0


def _stop_safely(console: Console, arm: AL5D) -> None:
    try:
        arm.safe_stop()
    except AL5DError as e:
        console.print(f"[yellow]warning:[/] could not stop the arm safely: {e}")


def _summary(
    console: Console, writers: dict[str, SplitWriter], manifest: Manifest, warnings: list[str]
) -> None:
    table = Table(title=f"{manifest.name}")
    for col in ("split", "episodes", "planned", "path"):
        table.add_column(col)
    for sp, wr in writers.items():
        planned = sum(1 for e in manifest.episodes if e.split == sp)
        table.add_row(sp, str(wr.num_episodes()), str(planned), str(wr.path))
    console.print(table)
    for w in warnings:
        console.print(f"[yellow]warning:[/] {w}")


def run() -> int:
    """Console entry point: disk-full and write faults become one line, never a traceback."""
    try:
        return main()
    except OSError as e:  # WriteError included; our AL5DErrors are handled by main()
        if getattr(e, "errno", None) == errno.ENOSPC or "No space left" in str(e):
            return fail(
                f"the disk is full: {e}; every finished episode is safe, free space and use --resume", PROG
            )
        return fail(str(e), PROG)


if __name__ == "__main__":
    sys.exit(run())
