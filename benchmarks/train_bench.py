"""Training benchmarks: encoder latency, regressor training time, whole-pipeline wall time.

    python benchmarks/train_bench.py [--repeats 20] [--pipeline datasets/ucf]

1. Encoder inference latency per frame on this CPU, batch 1, fp32, for every registered
   model (median of --repeats after two warm-up passes; random weights: latency does not
   depend on their values). Includes input preparation from a 256×256 twin frame.
2. Regressor training time (latent → 64 → 64 → 6, early stopping) for every model, from
   the latents cached by a run (--run, default runs/ucf-side) where it has them, else from
   synthetic latents of the same size.
3. With --pipeline DATA: wall time of `al5d-train` on DATA for the CPU-feasible models,
   into a fresh run folder, with the per-stage times it records.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import h5py
import numpy as np
import torch

import al5d
from collect.twin import VIEWPOINTS, TwinRenderer
from train import cache
from train.models import create, names
from train.regress import train_regressor

BIN = Path(sys.executable).parent
CPU_MODELS = "conv-vae-128,conv-vae-256,aruco-128,effnet-lite0-128"


def latency(repeats: int) -> None:
    print(
        f"1. encoder latency, batch 1, {torch.get_num_threads()} torch threads (ms per frame, median of {repeats})"
    )
    # A twin-rendered side view at 256x256 (the real recordings' size), markers on the links.
    profile = al5d.load_profile("default")
    frame = TwinRenderer(profile, VIEWPOINTS["side"], 256, 256, seed=0).render(
        np.array([3.0, 6.0, 10.0, -30.0, 70.0, 50.0])
    )
    for name in names():
        model = create(name, pretrained=False).eval()
        times = []
        for i in range(repeats + 2):
            t0 = time.perf_counter()
            model.encode_batch(model.spec.prepare(frame)[None])
            if i >= 2:
                times.append((time.perf_counter() - t0) * 1e3)
        print(f"   {name:18} {statistics.median(times):8.1f} ms   (min {min(times):.1f})")
        del model


def regressor_times(run: Path) -> None:
    print("2. regressor training from cached latents (s; epochs run)")
    for name in names():
        lat = None
        for f in run.glob(f"{name}/latents.h5"):
            with h5py.File(f) as h:
                lat = cache.load(f, h.attrs["key"])
        source = "cached"
        if lat is None:
            dim = create(name, pretrained=False).latent_dim
            rng = np.random.default_rng(0)
            z = rng.normal(size=(1000, dim)).astype(np.float32)
            # learnable targets (a smooth function of z), so early stopping runs a realistic course
            y = 1 / (1 + np.exp(-z @ rng.normal(size=(dim, 6)) / np.sqrt(dim)))
            lat = {
                "proprio": {
                    "z": z,
                    "y": y.astype(np.float32),
                    "episode": np.repeat(np.arange(10), 100),
                }
            }
            source = "synthetic"
        p = lat["proprio"]
        t0 = time.perf_counter()
        res = train_regressor(p["z"], p["y"], p["episode"])
        dt = time.perf_counter() - t0
        print(
            f"   {name:18} {dt:6.2f} s  {len(res.history.train):5d} epochs  {len(p['z'])} frames ({source})"
        )


def pipeline(data: Path) -> None:
    print(f"3. whole pipeline on {data}: {CPU_MODELS}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        t0 = time.perf_counter()
        r = subprocess.run(
            [
                str(BIN / "al5d-train"),
                "--data",
                str(data),
                "--models",
                CPU_MODELS,
                "--out",
                str(out),
                "--device",
                "cpu",
            ],
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - t0
        if r.returncode:
            print(r.stderr[-2000:])
            raise SystemExit(1)
        print(f"   wall {wall:.0f} s")
        for m in CPU_MODELS.split(","):
            metrics = json.loads((out / m / "metrics.json").read_text())
            mae = np.mean([f["mae"] for f in metrics["figures"].values()])
            print(
                f"   {m:18} "
                + "  ".join(f"{k[:-2]} {v:.1f} s" for k, v in metrics["timing"].items())
                + f"   (mean MAE {mae:.4f})"
            )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--run", type=Path, default=Path("runs/ucf-side"))
    ap.add_argument("--pipeline", type=Path, help="also time the whole pipeline on this collection")
    args = ap.parse_args()
    latency(args.repeats)
    regressor_times(args.run)
    if args.pipeline:
        pipeline(args.pipeline)


if __name__ == "__main__":
    main()
