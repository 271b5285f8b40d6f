"""Collection benchmarks: realtime loop, episode durability, twin rendering, simulated speed.

    python benchmarks/collect_bench.py [--seconds 10]

1. Sustained --realtime loop: late ticks and camera-to-robot skew p50/p99
   (a) 30 fps, two 640×480 OpenCV cameras reading video files; (b) 10 fps, two twin cameras.
2. Seconds from the end of an episode to the episode being durable on disk: ours (streaming
   h264, finalize, frame-count check, fsync, atomic switch) versus lerobot's default save path
   (PNG frames, then encoding at save_episode, then finalize), on the same 150 twin frames.
3. Twin renderer, ms per 640×480 frame on one core.
4. Simulated collection: simulated seconds recorded per wall second.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import cv2
import numpy as np

import al5d
from al5d.trajectory import RandomTrajectory
from collect import SPLITS
from collect.twin import VIEWPOINTS, TwinRenderer

BIN = Path(sys.executable).parent


def collect_cmd(root: Path, name: str, seconds: float, *extra: str) -> list[str]:
    """A four-episode simulated collection at 640x480 into ROOT/NAME."""
    return [
        str(BIN / "al5d-collect"),
        "--sim",
        "--episodes",
        "4",
        "--episode-seconds",
        str(seconds),
        "--resolution",
        "640x480",
        "--root",
        str(root),
        "--name",
        name,
        *extra,
    ]


def loop_figures(folder: Path) -> tuple[float, float, float]:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    late = ticks = 0
    skews: list[np.ndarray] = []
    for split in SPLITS:
        if not (folder / split).exists():
            continue
        ds = LeRobotDataset("local/b", root=folder / split, video_backend="pyav")
        d = ds.hf_dataset.with_format("numpy")
        robot = np.asarray(d["time.robot"]).ravel()
        ep = np.asarray(d["episode_index"]).ravel()
        gaps = np.diff(robot)[np.diff(ep) == 0]
        late += int(np.sum(gaps > 1.5 / ds.fps))
        ticks += len(robot)
        for cam in ds.meta.video_keys:
            skews.append(np.abs(np.asarray(d[f"time.{cam.split('.')[-1]}"]).ravel() - robot) * 1000)
    s = np.concatenate(skews)
    return 100 * late / ticks, float(np.percentile(s, 50)), float(np.percentile(s, 99))


def realtime(tmp: Path, seconds: float) -> None:
    print("1. sustained --realtime loop (4 episodes)")
    videos = []
    for i in range(2):
        path = tmp / f"cam{i}.mp4"
        out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30, (640, 480))
        r = TwinRenderer(al5d.load_profile("default"), VIEWPOINTS["side" if i == 0 else "front"], seed=i)
        for q in RandomTrajectory(al5d.load_profile("default"), seed=i).sample(10, 30):
            out.write(cv2.cvtColor(r.render(q), cv2.COLOR_RGB2BGR))
        out.release()
        videos.append(path)
    runs = {
        "(a) 30 fps, 2 OpenCV cameras 640x480 (video files)": [
            "--fps",
            "30",
            "--camera",
            f"side={videos[0]}",
            "--camera",
            f"front={videos[1]}",
        ],
        "(b) 10 fps, 2 twin cameras 640x480": ["--fps", "10", "--realtime"],
    }
    for label, extra in runs.items():
        name = label[1]
        cmd = collect_cmd(tmp, name, seconds, *extra)
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode:
            print(f"   {label}: failed: {r.stderr.strip()[-300:]}")
            continue
        late, p50, p99 = loop_figures(tmp / name)
        print(f"   {label}: late ticks {late:.2f} %, skew p50 {p50:.1f} ms, p99 {p99:.1f} ms")


def durability(tmp: Path, frames: int = 150) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from collect.writer import SplitWriter, as_frame, features_for, quiet_libraries

    quiet_libraries()
    profile = al5d.load_profile("default")
    qs = RandomTrajectory(profile, seed=0).sample(frames / 10, 10)
    cams = {c: TwinRenderer(profile, VIEWPOINTS[c], seed=1) for c in ("side", "front")}
    imgs = [{c: r.render(q) for c, r in cams.items()} for q in qs]
    feats = features_for(list(cams), 480, 640, list(al5d.COMPONENTS), with_robot_extras=False)

    def frame(k: int) -> dict:
        return as_frame(np.zeros(6), np.zeros(6), imgs[k], "bench")

    ours, theirs = [], []
    for rep in range(3):
        w = SplitWriter(tmp / f"ours{rep}" / "test", "local/o", 10, feats)
        w.begin()
        start = time.perf_counter()
        for k in range(frames):  # at 30 fps, as a recording delivers them; the encoder keeps up
            w.add(frame(k))
            time.sleep(max(0.0, start + (k + 1) / 30 - time.perf_counter()))
        t = time.perf_counter()
        w.commit(frames)
        ours.append(time.perf_counter() - t)
        ds = LeRobotDataset.create("local/l", 10, feats, root=tmp / f"lerobot{rep}", use_videos=True)
        for k in range(frames):
            ds.add_frame(frame(k))
        t = time.perf_counter()
        ds.save_episode()
        ds.finalize()
        theirs.append(time.perf_counter() - t)
    o, lr = statistics.median(ours), statistics.median(theirs)
    print(
        f"2. episode end → durable, {frames} frames at 30 fps, 2 cameras 640x480 (median of 3): "
        f"ours {o:.2f} s, lerobot default {lr:.2f} s, ratio {o / lr:.3f}"
    )


def twin_speed() -> None:
    cv2.setNumThreads(1)
    profile = al5d.load_profile("ucf")
    r = TwinRenderer(profile, VIEWPOINTS["side"], 640, 480, seed=0)
    qs = RandomTrajectory(profile, seed=0).sample(20, 10)
    times = []
    for i, q in enumerate(qs):
        t = time.perf_counter()
        r.render(q, qs[i - 1])
        times.append((time.perf_counter() - t) * 1000)
    print(
        f"3. twin renderer 640x480, one OpenCV thread: median {statistics.median(times):.1f} ms, "
        f"p90 {np.percentile(times, 90):.1f} ms per frame ({len(times)} frames, realism on)"
    )
    cv2.setNumThreads(-1)


def sim_speed(tmp: Path, seconds: float) -> None:
    cmd = collect_cmd(tmp, "s", seconds, "--fps", "10")
    t = time.perf_counter()
    subprocess.run(cmd, capture_output=True, check=True)
    wall = time.perf_counter() - t
    print(
        f"4. simulated collection, 4 × {seconds:g} s at 10 fps, 2 twin cameras 640x480: "
        f"{4 * seconds / wall:.2f} simulated s per wall s ({wall:.1f} s wall, start-up included)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0, help="episode length for 1 and 4")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="al5d-bench-"))
    try:
        twin_speed()
        durability(tmp)
        sim_speed(tmp, args.seconds)
        realtime(tmp, args.seconds)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
