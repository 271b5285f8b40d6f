"""``al5d-datasets``: verify, summarise, publish and import collections."""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")  # only ``push`` may go online, and it says so

import numpy as np
from rich.console import Console
from rich.table import Table

from al5d.cli import fail, friendly_errors
from al5d.errors import AL5DError
from collect import SPLITS
from collect.split import Manifest, SplitError

PROG = "al5d-datasets"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description="Work with the four-dataset collections.")
    sub = ap.add_subparsers(dest="command", required=True)
    v = sub.add_parser("verify", help="prove the splits do not overlap; coverage and sync statistics")
    v.add_argument("collection", help="ROOT/NAME")
    i = sub.add_parser("info", help="summarise a collection")
    i.add_argument("collection", help="ROOT/NAME")
    p = sub.add_parser("push", help="publish every split to the Hugging Face Hub (USER/NAME_<split>)")
    p.add_argument("collection", help="ROOT/NAME")
    p.add_argument("--repo-id", required=True, help="USER/NAME")
    p.add_argument("--private", action="store_true")
    m = sub.add_parser("import-demos", help="convert demonstrations in the paper authors' layout")
    m.add_argument("sources", nargs="+", help="a demonstration folder, or a folder of them")
    m.add_argument("--name", required=True)
    m.add_argument("--root", default="datasets")
    m.add_argument(
        "--split",
        action="append",
        default=[],
        metavar="SPLIT=DEMO[,DEMO...]",
        help="put these demonstrations in SPLIT (repeatable); the rest: see docs/collect.md",
    )
    return ap


def open_split(folder: Path, split: str, name: str):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    path = folder / split
    if not path.exists():
        raise AL5DError(f"{folder} has no {split} dataset (expected {path})")
    return LeRobotDataset(f"local/{name}_{split}", root=path, video_backend="pyav")


def _load(folder: Path) -> Manifest:
    if not folder.is_dir():
        raise AL5DError(f"{folder} is not a collection folder")
    return Manifest.load(folder)


def _frame_hashes(ds, table) -> tuple[list[str], dict[int, str]]:
    """Per-row hashes of the numeric features, and per-episode hashes of the first image."""
    keys = [k for k in ("observation.state", "action", "pulses") if k in table.column_names]
    cols = [np.asarray(table[k], np.float32) for k in keys]
    rows = [hashlib.sha1(b"".join(c[r].tobytes() for c in cols)).hexdigest() for r in range(len(table))]
    firsts: dict[int, str] = {}
    starts = ds.meta.episodes["dataset_from_index"]
    for ep, start in enumerate(starts):
        item = ds[int(start)]
        img = np.concatenate([item[k].numpy().ravel() for k in ds.meta.video_keys])
        firsts[ep] = hashlib.sha1(np.round(img * 255).astype(np.uint8).tobytes()).hexdigest()
    return rows, firsts


def verify(folder: Path, console: Console) -> int:
    manifest = _load(folder)
    numbers = [e.episode for e in manifest.episodes]
    problems = []
    if len(numbers) != len(set(numbers)):
        problems.append("the manifest assigns an episode number twice")
    seen_rows: dict[str, str] = {}
    seen_imgs: dict[str, str] = {}
    table = Table(title=f"{manifest.name}: coverage (bins of ten touched per component) and sync")
    for col in (
        "split",
        "episodes",
        "frames",
        "height",
        "distance",
        "heading",
        "wrist_angle",
        "wrist_rot.",
        "gripper",
        "skew p50/p99 ms",
        "late ticks",
    ):
        table.add_column(col, justify="right")
    for split in SPLITS:
        ds = open_split(folder, split, manifest.name)
        planned = [e for e in manifest.episodes if e.split == split]
        if ds.num_episodes > len(planned):
            problems.append(f"{split} holds {ds.num_episodes} episodes, the manifest plans {len(planned)}")
        data = ds.hf_dataset.with_format("numpy")
        rows, firsts = _frame_hashes(ds, data)
        for h in rows:
            if h in seen_rows and seen_rows[h] != split:
                problems.append(f"a frame of {split} also appears in {seen_rows[h]}")
                break
            seen_rows[h] = split
        for ep, h in firsts.items():
            if h in seen_imgs and seen_imgs[h] != split:
                problems.append(f"{split} episode {ep} shows the same images as an episode of {seen_imgs[h]}")
            seen_imgs[h] = split
        state = np.asarray(data["observation.state"])
        bins = [len(np.unique(np.clip((state[:, j] * 10).astype(int), 0, 9))) for j in range(6)]
        skew, late = "-", "-"
        cols = ds.hf_dataset.column_names
        if "time.robot" in cols:
            robot = np.asarray(data["time.robot"]).ravel()
            cams = [np.asarray(data[c]).ravel() for c in cols if c.startswith("time.") and c != "time.robot"]
            d = np.abs(np.concatenate([c - robot for c in cams])) * 1000 if cams else np.zeros(1)
            skew = f"{np.percentile(d, 50):.1f}/{np.percentile(d, 99):.1f}"
            ep_idx = np.asarray(data["episode_index"]).ravel()
            gaps = np.diff(robot)[np.diff(ep_idx) == 0]
            late = f"{int(np.sum(gaps > 1.5 / ds.fps))}/{len(robot)}"
        table.add_row(split, str(ds.num_episodes), str(len(ds)), *[f"{b}/10" for b in bins], skew, late)
    console.print(table)
    if problems:
        for p in problems:
            console.print(f"[red]overlap:[/] {p}")
        return fail(f"{folder}: {len(problems)} problem(s) found", PROG)
    console.print(
        f"[green]ok:[/] {len(seen_rows)} frames in four datasets, no episode or frame in two of them"
    )
    return 0


def info(folder: Path, console: Console) -> int:
    manifest = _load(folder)
    s = manifest.settings
    console.print(
        f"[bold]{manifest.name}[/]  source {s.source} · profile {s.profile} · {s.fps} fps · "
        f"{s.resolution[0]}x{s.resolution[1]} · cameras {', '.join(s.cameras)} · "
        f"made {manifest.created} with al5d-proprio {manifest.tool_version}"
    )
    table = Table()
    for col in ("split", "episodes", "planned", "frames", "features"):
        table.add_column(col)
    for split in SPLITS:
        path = folder / split
        planned = sum(1 for e in manifest.episodes if e.split == split)
        if not path.exists():
            table.add_row(split, "0", str(planned), "0", "-")
            continue
        meta = json.loads((path / "meta" / "info.json").read_text())
        feats = ", ".join(
            k
            for k in meta["features"]
            if not k.startswith(("index", "frame_index", "episode_index", "task_index", "timestamp"))
        )
        table.add_row(split, str(meta["total_episodes"]), str(planned), str(meta["total_frames"]), feats)
    console.print(table)
    return 0


def push(folder: Path, repo_id: str, private: bool, console: Console) -> int:
    _load(folder)  # a collection of ours, or a clear error
    if "/" not in repo_id or repo_id.count("/") != 1:
        raise AL5DError(f"--repo-id {repo_id!r}: expected USER/NAME")
    for split in SPLITS:
        if not (folder / split).exists():
            raise AL5DError(f"{folder} has no {split} dataset: nothing was pushed")
    if os.environ.get("HF_HUB_OFFLINE") not in (None, "", "0") and os.environ.get("AL5D_PUSH_ONLINE") != "1":
        raise AL5DError(
            "offline (HF_HUB_OFFLINE is set): nothing was pushed; "
            "run with AL5D_PUSH_ONLINE=1 HF_HUB_OFFLINE=0 on a machine that reaches the Hub"
        )
    import socket

    try:
        socket.create_connection(("huggingface.co", 443), timeout=5).close()
    except OSError:
        raise AL5DError("cannot reach huggingface.co: nothing was pushed (check the network)") from None
    from huggingface_hub import get_token

    if not get_token():
        raise AL5DError("not logged in to the Hugging Face Hub: run `hf auth login`; nothing was pushed")
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    for split in SPLITS:
        ds = LeRobotDataset(f"{repo_id}_{split}", root=folder / split, video_backend="pyav")
        ds.push_to_hub(private=private)
        console.print(f"pushed {split} → {repo_id}_{split}")
    return 0


def import_cmd(args: argparse.Namespace, console: Console) -> int:
    from collect.importer import import_demos

    named: dict[str, str] = {}
    for spec in args.split:
        split, sep, demos = spec.partition("=")
        if not sep or split not in SPLITS or not demos:
            raise AL5DError(
                f"--split {spec!r}: expected SPLIT=DEMO[,DEMO...] with SPLIT one of {', '.join(SPLITS)}"
            )
        for d in demos.split(","):
            if d in named and named[d] != split:
                raise AL5DError(f"--split puts {d} in both {named[d]} and {split}")
            named[d] = split
    manifest = import_demos(
        [Path(s) for s in args.sources],
        Path(args.root),
        args.name,
        named,
        on_demo=lambda d, s, n: console.print(f"{d} → {s} ({n} frames)"),
    )
    console.print(f"imported {len(manifest.episodes)} demonstrations into {Path(args.root) / args.name}")
    return 0


@friendly_errors(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    console = Console(soft_wrap=True)
    from collect.writer import quiet_libraries

    quiet_libraries()
    if args.command == "verify":
        return verify(Path(args.collection), console)
    if args.command == "info":
        return info(Path(args.collection), console)
    if args.command == "push":
        return push(Path(args.collection), args.repo_id, args.private, console)
    return import_cmd(args, console)


def run() -> int:
    try:
        return main()
    except (SplitError, OSError) as e:
        return fail(str(e), PROG)


if __name__ == "__main__":
    sys.exit(run())
