"""The run's report: results.json, the table in the paper's layout, bar chart, tracking plots."""

from __future__ import annotations

import csv
import fcntl
import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

import numpy as np

from train import JOINTS
from train.atomic import write_json
from train.errors import TrainError
from train.models import names as registered

RESULTS = "results.json"


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Serialise rebuilds: per-model jobs of one run may finish at the same moment."""
    with (out / ".report.lock").open("w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _order(models: list[str]) -> list[str]:
    known = registered()
    return sorted(models, key=lambda m: (known.index(m) if m in known else len(known), m))


def collect_results(out: Path) -> dict:
    """Every finished model of the run folder, in results.json's shape."""
    run_file = out / "run.json"
    if not run_file.is_file():
        raise TrainError(
            f"{out} is not a run folder (no run.json); train into it with al5d-train --out {out}"
        )
    run = json.loads(run_file.read_text())
    metrics = {}
    for f in sorted(out.glob("*/metrics.json")):
        m = json.loads(f.read_text())
        metrics[m["model"]] = m
    models = {name: metrics[name]["figures"] for name in _order(list(metrics))}
    base = next(iter(metrics.values()))["baseline"] if metrics else {}
    return {
        "camera": run["camera"],
        "data": run["data"],
        "joints": list(JOINTS),
        "baseline": base,
        "models": models,
        "families": {n: metrics[n]["family"] for n in models},
    }


def update_results(out: Path) -> dict:
    """Rewrite ``<out>/results.json`` atomically from every finished model."""
    with _locked(out):
        return _write_results(out)


def _write_results(out: Path) -> dict:
    results = collect_results(out)
    write_json(out / RESULTS, results)
    return results


def _cell(f: dict) -> str:
    return f"{f['mae']:.3f}±{f['mae_std']:.3f} / {f['rmse']:.3f}"


def table_rows(results: dict) -> list[tuple[str, dict]]:
    rows = list(results["models"].items())
    if results["baseline"]:
        rows.append(("baseline (training mean)", results["baseline"]))
    return rows


def write_tables(results: dict, out: Path) -> None:
    rows = table_rows(results)
    lines = [
        f"Camera: {results['camera']}. MAE ± std / RMSE in normalised units (lower is better); "
        "jitter: mean |Δ estimate| − mean |Δ truth| per frame.",
        "",
        "| model | " + " | ".join(JOINTS) + " | mean MAE |",
        "| --- |" + " --- |" * (len(JOINTS) + 1),
    ]
    for name, figs in rows:
        mean = np.mean([figs[j]["mae"] for j in JOINTS])
        lines.append(f"| {name} | " + " | ".join(_cell(figs[j]) for j in JOINTS) + f" | {mean:.3f} |")
    lines += ["", "| model (jitter) | " + " | ".join(JOINTS) + " |", "| --- |" + " --- |" * len(JOINTS)]
    for name, figs in results["models"].items():
        lines.append(f"| {name} | " + " | ".join(f"{figs[j]['jitter']:+.4f}" for j in JOINTS) + " |")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    with (out / "table.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["model", "joint", "mae", "mae_std", "rmse", "jitter"])
        for name, figs in rows:
            for j in JOINTS:
                w.writerow(
                    [
                        name,
                        j,
                        *(
                            f"{figs[j].get(k, float('nan')):.6f}"
                            for k in ("mae", "mae_std", "rmse", "jitter")
                        ),
                    ]
                )


def _plt() -> ModuleType:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def error_chart(results: dict, path: Path) -> None:
    plt = _plt()
    rows = table_rows(results)
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(JOINTS) * max(1, len(rows)) / 4), 4.5))
    width = 0.8 / max(1, len(rows))
    x = np.arange(len(JOINTS))
    for i, (name, figs) in enumerate(rows):
        mae = [figs[j]["mae"] for j in JOINTS]
        std = [figs[j]["mae_std"] for j in JOINTS]
        colour = "0.6" if name.startswith("baseline") else None
        ax.bar(
            x + (i - (len(rows) - 1) / 2) * width, mae, width, yerr=std, label=name, capsize=2, color=colour
        )
    ax.set_xticks(x, JOINTS)
    ax.set_ylabel("MAE (normalised)")
    ax.set_title(f"Per-joint error, {results['camera']} camera")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def tracking_plot(truth: np.ndarray | None, estimates: dict[str, np.ndarray], title: str, path: Path) -> None:
    """Ground truth in black (where known) and at most two models, one panel per joint."""
    plt = _plt()
    fig, axes = plt.subplots(len(JOINTS), 1, figsize=(9, 10), sharex=True)
    t = np.arange(len(next(iter(estimates.values()))))
    for i, (ax, j) in enumerate(zip(axes, JOINTS, strict=True)):
        if truth is not None:
            ax.plot(t, truth[:, i], color="black", lw=1.6, label="ground truth")
        for name, est in list(estimates.items())[:2]:
            ax.plot(t, est[:, i], lw=1.0, label=name)
        ax.set_ylabel(j, fontsize=8)
        ax.set_ylim(-0.1, 1.1)
    axes[0].legend(fontsize=7, loc="upper right", ncol=3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("frame")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tracking_plots(results: dict, out: Path) -> list[Path]:
    """One plot per encoder family, on the test set's longest (continuous) episode."""
    families: dict[str, list[str]] = {}
    for name, family in results["families"].items():
        families.setdefault(family, []).append(name)
    written = []
    for family, members in families.items():
        estimates, truth = {}, None
        for name in members[:2]:
            npz = np.load(out / name / "predictions.npz")
            eps = npz["episode"]
            longest = max(np.unique(eps), key=lambda e: int((eps == e).sum()))
            rows = eps == longest
            truth = npz["truth"][rows]
            estimates[name] = npz["pred"][rows]
        path = out / f"tracking-{family}.png"
        tracking_plot(
            truth, estimates, f"{family}: test episode {int(longest)}, {results['camera']} camera", path
        )
        written.append(path)
    return written


def compare_table(runs: dict[str, dict]) -> str:
    """Mean-MAE and per-joint MAE of the same models across runs (e.g. side vs front)."""
    labels = list(runs)
    models = _order(sorted({m for r in runs.values() for m in r["models"]}))
    lines = [
        "MAE per joint (normalised); one column group per run: "
        + ", ".join(f"{k} = {r['camera']} camera" for k, r in runs.items()),
        "",
        "| model | run | " + " | ".join(JOINTS) + " | mean |",
        "| --- | --- |" + " --- |" * (len(JOINTS) + 1),
    ]
    for m in [*models, "baseline"]:
        for label in labels:
            r = runs[label]
            figs = r["baseline"] if m == "baseline" else r["models"].get(m)
            if not figs:
                continue
            maes = [figs[j]["mae"] for j in JOINTS]
            lines.append(
                f"| {m} | {label} | " + " | ".join(f"{v:.3f}" for v in maes) + f" | {np.mean(maes):.3f} |"
            )
    return "\n".join(lines) + "\n"


def build(out: Path, compare: list[Path] | None = None) -> dict:
    """(Re)build every report file of ``out``; returns the results."""
    collect_results(out)  # a folder that is not a run is refused before anything is written
    with _locked(out):  # the whole report, so concurrent jobs never interleave its files
        results = _write_results(out)
        if not results["models"]:
            raise TrainError(f"{out} has no finished model yet; nothing to report")
        write_tables(results, out)
        error_chart(results, out / "errors.png")
        tracking_plots(results, out)
    if compare:
        runs = {out.name: results}
        for other in compare:
            label = other.name if other.name not in runs else str(other)
            runs[label] = collect_results(other)
        (out / "compare.md").write_text(compare_table(runs))
    return results
