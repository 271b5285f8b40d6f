"""``al5d-train``: train, evaluate and report the paper's models; ``al5d-train report``."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")  # nothing here ever downloads

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from al5d.cli import console_entry, fail, friendly_errors

PROG = "al5d-train"


def train_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="Train the paper's visual-proprioception models on a four-dataset collection, "
        "evaluate them on its test set and write the report. `al5d-train report RUN` rebuilds a report.",
    )
    ap.add_argument("--data", type=Path, help="collection folder (datasets/NAME); required unless --list")
    ap.add_argument("--camera", default="side", help="which camera's images (default side)")
    ap.add_argument("--models", default="all", help="all, paper (the nine), or a comma list of names")
    ap.add_argument("--out", type=Path, help="run folder (default runs/NAME-CAMERA)")
    ap.add_argument("--device", default="auto", help="auto (CUDA when present), cpu or cuda")
    ap.add_argument("--epochs", type=int, help="encoder training epochs (default: each model's own)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--pretrained",
        choices=("imagenet", "none"),
        default="imagenet",
        help="imagenet: backbones load ImageNet weights from disk; none: random (smoke tests)",
    )
    ap.add_argument(
        "--weights-dir", type=Path, help="folder with torchvision weight files (before the torch hub cache)"
    )
    ap.add_argument("--list", action="store_true", help="list the models and exit")
    return ap


def report_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=f"{PROG} report", description="(Re)build a run folder's report.")
    ap.add_argument("run", type=Path, help="run folder (runs/NAME)")
    ap.add_argument(
        "--compare", type=Path, nargs="+", default=[], help="other run folders to set side by side"
    )
    return ap


class RichReporter:
    def __init__(self, progress: Progress, console: Console) -> None:
        self.p, self.console, self.task = progress, console, None

    def stage(self, model: str, stage: str, total: int | None = None) -> None:
        if self.task is not None:
            self.p.remove_task(self.task)
        self.task = self.p.add_task(f"{model} · {stage}", total=total)

    def advance(self, n: int = 1) -> None:
        if self.task is not None:
            self.p.advance(self.task, n)

    def done(self, model: str, stage: str, note: str = "") -> None:
        if self.task is not None:
            self.p.remove_task(self.task)
            self.task = None
        self.console.print(f"  {model} · {stage}: {note}")


def _quiet() -> None:
    warnings.filterwarnings("ignore", module="torchvision")
    warnings.filterwarnings("ignore", message=".*video.*deprecated.*")
    from collect.writer import quiet_libraries

    quiet_libraries()


def train(args: argparse.Namespace, console: Console) -> int:
    from train import models
    from train.data import Collection
    from train.fit import is_main_process, pick_device
    from train.pipeline import Settings, train_models
    from train.report import build
    from train.weights import find as find_weights

    if args.data is None:
        return fail("--data is required: the collection folder to train on (datasets/NAME)", PROG)
    names = models.resolve(args.models)
    if args.epochs is not None and args.epochs < 1:
        return fail("--epochs must be at least 1", PROG)
    if args.weights_dir and not args.weights_dir.is_dir():
        return fail(f"--weights-dir {args.weights_dir} is not a folder", PROG)
    out = args.out or Path("runs") / f"{args.data.resolve().name}-{args.camera}"
    settings = Settings(
        data=args.data,
        camera=args.camera,
        out=out,
        device=pick_device(args.device),
        epochs=args.epochs,
        seed=args.seed,
        pretrained=args.pretrained == "imagenet",
        weights_dir=args.weights_dir,
    )
    collection = Collection.open(args.data, args.camera)
    if settings.pretrained:  # fail before hours of training, not when the model's turn comes
        for n in names:
            wf = models.weights_file(n)
            if wf is not None and not (out / n / "encoder.pt").is_file():
                find_weights(wf, args.weights_dir)
    _quiet()
    console.print(
        f"{PROG}: {len(names)} model(s) on {args.data} ({args.camera} camera), "
        f"device {settings.device}, run folder {out}"
    )
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True) as progress:
        reporter = RichReporter(progress, console)

        def finished(m: dict) -> None:
            from train.report import update_results

            update_results(out)
            mean = sum(v["mae"] for v in m["figures"].values()) / 6
            console.print(f"[green]{m['model']}[/]: mean MAE {mean:.3f} on {m['frames']['test']} test frames")

        train_models(names, settings, reporter, on_model=finished, collection=collection)
    if not is_main_process():  # `accelerate launch`: the main process writes the report
        return 0
    build(out)
    console.print(f"report: {out}/table.md, {out}/results.json, {out}/errors.png, {out}/tracking-*.png")
    return 0


def report(args: argparse.Namespace, console: Console) -> int:
    from train.report import build

    results = build(args.run, args.compare)
    console.print(
        f"{len(results['models'])} model(s): {args.run}/table.md, {args.run}/results.json"
        + (f", {args.run}/compare.md" if args.compare else "")
    )
    return 0


@friendly_errors(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    console = Console(highlight=False)
    if argv[:1] == ["report"]:
        return report(report_parser().parse_args(argv[1:]), console)
    args = train_parser().parse_args(argv)
    if args.list:
        from train import models

        for n in models.names():
            m = models.create(n, pretrained=False)
            console.print(
                f"{n:18} {m.family:13} latent {m.latent_dim:3}  input {m.spec.size or 'native'}  "
                f"trains on {({'vae': 'unsupervised', 'surrogate': 'finetune'}).get(m.stage, '-')}"
            )
        return 0
    return train(args, console)


def run() -> int:
    return console_entry(main, PROG)


if __name__ == "__main__":
    sys.exit(run())
