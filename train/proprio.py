"""``al5d-proprio predict``: a trained proprioceptor on an image, a video or a live camera."""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

os.environ.setdefault("HF_HUB_OFFLINE", "1")
# FFmpeg inside OpenCV would print its own lines about a bad file; our one-line errors say it.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

import numpy as np
from rich.console import Console
from rich.table import Table

from al5d.cli import console_entry, fail, friendly_errors
from al5d.config_space import UNITS
from train import JOINTS
from train.errors import TrainError

if TYPE_CHECKING:
    from train.artifact import Loaded

PROG = "al5d-proprio"
IMAGE_EXT = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm", ".pgm"}
VIDEO_EXT = {".mp4", ".avi", ".mkv", ".mov", ".webm", ".m4v"}


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG, description="Estimate the arm's configuration from camera images."
    )
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("predict", help="estimate from an image, a video or a live camera")
    p.add_argument("--model", type=Path, required=True, help="a trained model folder (runs/NAME/MODEL)")
    p.add_argument("source", nargs="?", type=Path, help="an image or a video file")
    p.add_argument("--camera", help="live: a V4L2 index, device path or video file read as a camera")
    p.add_argument("--frames", type=int, help="live: stop after this many frames (default: until Ctrl-C)")
    p.add_argument(
        "--rerun", action="store_true", help="live: stream image and estimates to the rerun viewer"
    )
    p.add_argument("--rerun-save", type=Path, help="live: write the rerun stream to this .rrd file instead")
    p.add_argument(
        "--out", type=Path, help="video: folder for the CSV and tracking plot (default: beside the video)"
    )
    return ap


def read_image(path: Path) -> np.ndarray:
    """An RGB uint8 image from disk, or a one-line error naming what is wrong with it."""
    import cv2

    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if raw is None:
        raise TrainError(f"{path} is not an image OpenCV can read")
    if raw.dtype != np.uint8:
        raise TrainError(f"{path} is a {raw.dtype} image; the model takes 8-bit colour camera frames")
    if raw.ndim == 2 or raw.shape[2] == 1:
        raise TrainError(f"{path} is a greyscale image; the model takes 8-bit colour camera frames")
    code = cv2.COLOR_BGRA2RGB if raw.shape[2] == 4 else cv2.COLOR_BGR2RGB
    return cv2.cvtColor(raw, code)


def estimate_table(model: Loaded, est: np.ndarray, title: str) -> Table:
    phys = model.physical(est[None])[0]
    t = Table(title=title)
    t.add_column("joint")
    t.add_column("normalised", justify="right")
    t.add_column("physical", justify="right")
    for j, n, p in zip(JOINTS, est, phys, strict=True):
        t.add_row(j, f"{n:.3f}", f"{p:.2f} {UNITS[j]}")
    return t


def predict_video(model: Loaded, path: Path, out: Path, console: Console) -> int:
    import cv2

    from train.report import tracking_plot

    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise TrainError(f"{path} is not a video OpenCV can read")
    fps = cap.get(cv2.CAP_PROP_FPS) or 0.0
    estimates: list[np.ndarray] = []
    batch: list[np.ndarray] = []
    while True:
        ok, bgr = cap.read()
        if ok:
            batch.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        if batch and (len(batch) == 32 or not ok):
            estimates.extend(model.predict(batch))
            batch = []
        if not ok:
            break
    cap.release()
    if not estimates:
        raise TrainError(f"{path} holds no frame OpenCV can decode")
    est = np.stack(estimates)
    phys = model.physical(est)
    out.mkdir(parents=True, exist_ok=True)
    csv_path, png_path = out / f"{path.stem}-proprio.csv", out / f"{path.stem}-proprio.png"
    with csv_path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "time_s", *JOINTS, *(f"{j}_{UNITS[j]}" for j in JOINTS)])
        for i, (n, p) in enumerate(zip(est, phys, strict=True)):
            w.writerow(
                [i, f"{i / fps:.4f}" if fps else "", *(f"{v:.5f}" for v in n), *(f"{v:.4f}" for v in p)]
            )
    tracking_plot(None, {model.encoder.name: est}, f"{path.name}: {model.encoder.name}", png_path)
    console.print(f"{len(est)} frames: {csv_path}, {png_path}")
    return 0


def live(
    model: Loaded, source: str, frames: int | None, rerun: bool, rerun_save: Path | None, console: Console
) -> int:
    from collect.cameras import CameraConfig, OpenCVCamera

    camera = OpenCVCamera("live", CameraConfig(source=source, loop=False))
    rr = None
    if rerun or rerun_save:
        import rerun as rr

        rr.init("al5d-proprio", spawn=rerun and not rerun_save)
        if rerun_save:
            rr.save(str(rerun_save))
    camera.connect()
    try:
        last, n = -1, 0
        while frames is None or n < frames:
            frame = camera.read()
            if frame.index == last:
                time.sleep(0.002)
                continue
            last = frame.index
            est = model.predict([frame.image])[0]
            phys = model.physical(est[None])[0]
            if rr is not None:
                rr.set_time("frame", sequence=n)
                rr.log("camera", rr.Image(frame.image))
                for j, v in zip(JOINTS, est, strict=True):
                    rr.log(f"estimate/{j}", rr.Scalars(float(v)))
            console.print(
                f"{n:6d} "
                + "  ".join(
                    f"{j} {v:.3f} ({p:.1f} {UNITS[j]})" for j, v, p in zip(JOINTS, est, phys, strict=True)
                )
            )
            n += 1
    finally:
        camera.disconnect()
    return 0


@friendly_errors(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    console = Console(highlight=False)
    if (args.source is None) == (args.camera is None):
        return fail("give an image or video file, or --camera SOURCE (one of them)", PROG)
    from train.artifact import load

    model = load(args.model)
    if args.camera is not None:
        return live(model, args.camera, args.frames, args.rerun, args.rerun_save, console)
    src: Path = args.source
    if not src.is_file():
        return fail(f"{src} does not exist", PROG)
    if src.suffix.lower() in VIDEO_EXT:
        return predict_video(model, src, args.out or src.parent, console)
    if src.suffix.lower() not in IMAGE_EXT:
        return fail(
            f"{src}: unknown kind of file (images: {', '.join(sorted(IMAGE_EXT))}; "
            f"videos: {', '.join(sorted(VIDEO_EXT))})",
            PROG,
        )
    est = model.predict([read_image(src)])[0]
    console.print(estimate_table(model, est, f"{src.name}: {model.encoder.name} ({model.camera} camera)"))
    return 0


def run() -> int:
    return console_entry(main, PROG)


if __name__ == "__main__":
    sys.exit(run())
