"""The whole pipeline on a tiny twin-made collection, its report, caching, and al5d-proprio."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from tests.collect_helpers import collect_args
from tests.conftest import BIN, ROOT, run_cli, write_video
from train import JOINTS

MODELS = "conv-vae-128,resnet50-128,aruco-128"  # in the registry's order, as the report lists them


@pytest.fixture(scope="module")
def twin(tmp_path_factory) -> Path:
    """Eight 2 s episodes (two per dataset) from two twin cameras, 160×120 at 10 fps."""
    root = tmp_path_factory.mktemp("twin")
    r = run_cli(
        "al5d-collect",
        *collect_args(8, 2, "--cameras", "side,front"),
        "--root",
        str(root),
        "--name",
        "tiny",
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return root / "tiny"


@pytest.fixture(scope="module")
def torch_home(tmp_path_factory) -> Path:
    """A torch hub cache holding random ResNet-50 weights under torchvision's real file name."""
    import torchvision

    home = tmp_path_factory.mktemp("torch_home")
    (home / "hub" / "checkpoints").mkdir(parents=True)
    torch.manual_seed(0)
    torch.save(
        torchvision.models.resnet50(weights=None).state_dict(), home / "hub/checkpoints/resnet50-0676ba61.pth"
    )
    return home


def train_cli(*args: str, torch_home: Path, timeout: float = 900):
    import os

    env = {**os.environ, "TORCH_HOME": str(torch_home)}
    return run_cli("al5d-train", *args, timeout=timeout, env=env)


def tiny(twin: Path, out: Path, models: str, *extra: str) -> list[str]:
    return ["--data", str(twin), "--models", models, "--out", str(out), "--device", "cpu", *extra]


@pytest.fixture(scope="module")
def run(twin: Path, torch_home: Path, tmp_path_factory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("runs") / "tiny-side"
    r = train_cli(*tiny(twin, out, MODELS, "--camera", "side", "--epochs", "2"), torch_home=torch_home)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return out, r.stdout


def test_pipeline_writes_the_report(run: tuple[Path, str]):
    out, _ = run
    results = json.loads((out / "results.json").read_text())
    assert results["camera"] == "side" and results["joints"] == list(JOINTS)
    assert list(results["models"]) == MODELS.split(",")
    for j in JOINTS:
        assert set(results["baseline"][j]) == {"mae", "mae_std", "rmse"}
        for m in results["models"].values():
            assert set(m[j]) == {"mae", "mae_std", "rmse", "jitter"}
            assert all(np.isfinite(v) for v in m[j].values())
    table = (out / "table.md").read_text()
    for name in [*MODELS.split(","), "baseline (training mean)"]:
        assert f"| {name} |" in table
    rows = list(csv.DictReader((out / "table.csv").open()))
    assert len(rows) == 4 * 6 and {r["joint"] for r in rows} == set(JOINTS)
    for png in ["errors.png", "tracking-conv-vae.png", "tracking-aruco.png", "tracking-resnet50.png"]:
        assert cv2.imread(str(out / png)) is not None, png
    for name in MODELS.split(","):
        for f in ["encoder.pt", "latents.h5", "regressor.pt", "metrics.json", "proprioceptor.pt"]:
            assert (out / name / f).is_file(), (name, f)


def test_baseline_is_the_mean_of_the_regressors_training_part(run: tuple[Path, str]):
    import h5py

    out, _ = run
    results = json.loads((out / "results.json").read_text())
    with h5py.File(out / "aruco-128" / "latents.h5") as f:
        y_prop, y_test = f["proprio/y"][()], f["test/y"][()]
        eps = f["proprio/episode"][()]
    mask = torch.load(out / "aruco-128" / "regressor.pt", weights_only=True)["train_mask"].numpy()
    assert 0 < mask.sum() < len(mask)
    assert len(np.unique(eps[mask])) == 1 and len(np.unique(eps[~mask])) == 1  # 80/20 by episode
    mean = y_prop[mask].mean(0)
    for i, j in enumerate(JOINTS):
        assert results["baseline"][j]["mae"] == pytest.approx(np.abs(y_test[:, i] - mean[i]).mean(), rel=1e-5)


def test_saved_proprioceptor_reproduces_the_evaluation(run: tuple[Path, str], twin: Path):
    from train.artifact import load
    from train.data import Collection

    out, _ = run
    test = Collection.open(twin, "side")["test"]
    frames = [f for chunk in test.iter_frames("side") for f in chunk]
    for name in ("conv-vae-128", "resnet50-128"):
        model = load(out / name)
        saved = np.load(out / name / "predictions.npz")
        np.testing.assert_allclose(model.predict(frames), saved["pred"], atol=1e-4)


def test_rerun_skips_finished_stages_and_a_changed_encoder_invalidates_its_cache(run, twin, torch_home):
    out, _ = run
    before = json.loads((out / "results.json").read_text())
    r = train_cli(*tiny(twin, out, MODELS, "--epochs", "2"), torch_home=torch_home)
    assert r.returncode == 0, r.stderr[-2000:]
    for name in MODELS.split(","):
        for stage in ("encoder", "latents", "regressor"):
            assert f"{name} · {stage}: cached" in r.stdout, (name, stage, r.stdout)
    assert json.loads((out / "results.json").read_text())["models"] == before["models"]
    r = train_cli(
        "--data",
        str(twin),
        "--models",
        "conv-vae-128",
        "--epochs",
        "3",
        "--out",
        str(out),
        "--device",
        "cpu",
        torch_home=torch_home,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "conv-vae-128 · encoder: trained" in r.stdout
    assert "conv-vae-128 · latents: computed" in r.stdout
    after = json.loads((out / "results.json").read_text())
    assert list(after["models"]) == MODELS.split(",")  # the others are still reported
    assert after["models"]["conv-vae-128"] != before["models"]["conv-vae-128"]
    assert after["models"]["aruco-128"] == before["models"]["aruco-128"]


def test_per_model_jobs_can_share_a_run_folder_at_once(twin, tmp_path):
    out = tmp_path / "shared"
    jobs = [
        subprocess.Popen(
            [str(BIN / "al5d-train"), *tiny(twin, out, m, "--epochs", "1")],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for m in ("aruco-128", "conv-vae-128")
    ]
    for job in jobs:
        _, err = job.communicate(timeout=600)
        assert job.returncode == 0, err[-2000:]
    results = json.loads((out / "results.json").read_text())
    assert list(results["models"]) == ["conv-vae-128", "aruco-128"]
    table = (out / "table.md").read_text()  # the job that finished last reported both
    assert "| conv-vae-128 |" in table and "| aruco-128 |" in table


def test_report_compares_runs(run, twin, torch_home, tmp_path):
    out, _ = run
    front = tmp_path / "tiny-front"
    r = train_cli(*tiny(twin, front, "aruco-128", "--camera", "front"), torch_home=torch_home)
    assert r.returncode == 0, r.stderr[-2000:]
    r = run_cli("al5d-train", "report", str(out), "--compare", str(front))
    assert r.returncode == 0, r.stderr[-2000:]
    compare = (out / "compare.md").read_text()
    assert "| aruco-128 | tiny-side |" in compare and "| aruco-128 | tiny-front |" in compare
    assert "front camera" in compare


def _one_line_error(r, *needles: str) -> None:
    assert r.returncode == 1, r.stdout + r.stderr
    err = r.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, err


def test_a_run_folder_from_another_dataset_is_refused(run, twin, torch_home):
    out, _ = run
    r = train_cli(*tiny(twin, out, "aruco-128", "--camera", "front"), torch_home=torch_home)
    _one_line_error(r, "holds a run on", "another --out")


def test_bad_inputs_are_one_line_errors(twin, tmp_path, torch_home):
    out = str(tmp_path / "out")
    _one_line_error(
        train_cli("--data", str(twin), "--models", "resnet-50", "--out", out, torch_home=torch_home),
        "unknown model 'resnet-50'",
        "conv-vae-128",
        "effnet-lite0-128",
    )
    _one_line_error(
        train_cli(
            "--data",
            str(twin),
            "--camera",
            "top",
            "--models",
            "aruco-128",
            "--out",
            out,
            torch_home=torch_home,
        ),
        "no camera 'top'",
        "side, front",
    )
    partial = tmp_path / "partial"
    shutil.copytree(twin, partial, symlinks=True)
    (partial / "test").unlink()
    _one_line_error(
        train_cli("--data", str(partial), "--models", "aruco-128", "--out", out, torch_home=torch_home),
        "missing the test dataset",
    )
    _one_line_error(
        train_cli("--data", str(tmp_path / "nowhere"), "--out", out, torch_home=torch_home),
        "not a collection folder",
    )
    empty_home = tmp_path / "empty_home"
    _one_line_error(
        train_cli("--data", str(twin), "--models", "vgg19-128", "--out", out, torch_home=empty_home),
        "vgg19-dcbb9e9d.pth",
        str(empty_home / "hub" / "checkpoints"),
        "--pretrained none",
    )
    _one_line_error(
        train_cli(
            "--data", str(twin), "--models", "aruco-128,vit-base-128", "--out", out, torch_home=empty_home
        ),
        "vit_b_16-c867db91.pth",
    )
    assert not Path(out).exists()  # every refusal came before anything was written or trained
    _one_line_error(run_cli("al5d-train", "report", str(tmp_path)), "not a run folder")


def test_pretrained_none_builds_random_backbones(twin, tmp_path):
    r = run_cli(
        "al5d-train",
        "--data",
        str(twin),
        "--models",
        "effnet-lite0-128",
        "--pretrained",
        "none",
        "--epochs",
        "1",
        "--out",
        str(tmp_path / "r"),
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads((tmp_path / "r" / "results.json").read_text())["models"]["effnet-lite0-128"]


# -- al5d-proprio -------------------------------------------------------------------------------


def test_predict_on_an_image_prints_normalised_and_physical(run, twin, tmp_path):
    from train.data import Collection

    out, _ = run
    frame = next(Collection.open(twin, "side")["test"].iter_frames("side"))[0]
    png = tmp_path / "frame.png"
    cv2.imwrite(str(png), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    r = run_cli("al5d-proprio", "predict", "--model", str(out / "resnet50-128"), str(png))
    assert r.returncode == 0, r.stderr
    for j in JOINTS:
        assert j in r.stdout
    assert " in" in r.stdout and "°" in r.stdout


def test_predict_on_a_video_writes_csv_and_plot(run, tmp_path):
    out, _ = run
    video = write_video(tmp_path / "clip.mp4", 12, fps=10)
    r = run_cli(
        "al5d-proprio",
        "predict",
        "--model",
        str(out / "conv-vae-128"),
        str(video),
        "--out",
        str(tmp_path / "o"),
    )
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((tmp_path / "o" / "clip-proprio.csv").open()))
    assert len(rows) == 12 and set(JOINTS) <= set(rows[0])
    assert rows[1]["time_s"] == "0.1000"
    assert cv2.imread(str(tmp_path / "o" / "clip-proprio.png")) is not None


def test_predict_live_from_a_camera_source_and_to_rerun(run, tmp_path):
    out, _ = run
    video = write_video(tmp_path / "cam.mp4", 30, fps=30)
    rrd = tmp_path / "live.rrd"
    r = run_cli(
        "al5d-proprio",
        "predict",
        "--model",
        str(out / "aruco-128"),
        "--camera",
        str(video),
        "--frames",
        "3",
        "--rerun-save",
        str(rrd),
    )
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.strip()[:1].isdigit()]
    assert len(lines) == 3 and all("height" in ln for ln in lines)
    assert rrd.is_file() and rrd.stat().st_size > 0


def test_predict_bad_inputs(run, tmp_path):
    out, _ = run
    model = str(out / "aruco-128")
    grey = tmp_path / "grey.png"
    cv2.imwrite(str(grey), np.zeros((40, 40), np.uint8))
    _one_line_error(run_cli("al5d-proprio", "predict", "--model", model, str(grey)), "greyscale")
    deep = tmp_path / "deep.png"
    cv2.imwrite(str(deep), np.zeros((40, 40, 3), np.uint16))
    _one_line_error(run_cli("al5d-proprio", "predict", "--model", model, str(deep)), "uint16")
    fake = tmp_path / "fake.png"
    fake.write_text("not an image")
    _one_line_error(run_cli("al5d-proprio", "predict", "--model", model, str(fake)), "not an image")
    notes = tmp_path / "notes.txt"
    notes.write_text("x")
    _one_line_error(run_cli("al5d-proprio", "predict", "--model", model, str(notes)), "unknown kind of file")
    _one_line_error(
        run_cli("al5d-proprio", "predict", "--model", str(tmp_path), str(grey)), "no proprioceptor.pt"
    )
    _one_line_error(run_cli("al5d-proprio", "predict", "--model", model), "one of them")
    _one_line_error(
        run_cli("al5d-proprio", "predict", "--model", model, str(tmp_path / "gone.png")), "does not exist"
    )
    fake_video = tmp_path / "fake.mp4"
    fake_video.write_text("not a video")
    _one_line_error(run_cli("al5d-proprio", "predict", "--model", model, str(fake_video)), "OpenCV can")
    junk = tmp_path / "junk" / "proprioceptor.pt"
    junk.parent.mkdir()
    junk.write_bytes(b"not torch")
    _one_line_error(
        run_cli("al5d-proprio", "predict", "--model", str(junk.parent), str(grey)),
        "is not a proprioceptor file",
    )


def test_encoder_training_spreads_over_processes_unchanged(twin, tmp_path):
    """Two processes under torchrun (what `accelerate launch` starts): DDP over gloo on CPU."""
    out = tmp_path / "ddp"
    cmd = [
        str(BIN / "torchrun"),
        "--nproc_per_node",
        "2",
        str(BIN / "al5d-train"),
        "--data",
        str(twin),
        "--models",
        "conv-vae-128",
        "--epochs",
        "2",
        "--out",
        str(out),
        "--device",
        "cpu",
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert r.stdout.count("conv-vae-128 · encoder: trained") == 2  # both processes trained it
    assert r.stdout.count("conv-vae-128: mean MAE") == 1  # one evaluated and reported
    history = torch.load(out / "conv-vae-128" / "encoder.pt", weights_only=True)["history"]
    assert history["epochs_run"] == 2
    assert json.loads((out / "results.json").read_text())["models"]["conv-vae-128"]


def test_physical_units_use_the_collections_own_workspace(run, twin, tmp_path):
    from al5d.profile import load_profile
    from train.artifact import load
    from train.data import Collection

    out, _ = run
    assert load(out / "aruco-128").box == load_profile("default").workspace  # the twin's profile
    # a collection recorded with an edited profile: its box, not the paper's
    text = (ROOT / "al5d" / "profiles" / "al5d-default.yaml").read_text()
    custom = tmp_path / "wide.yaml"
    custom.write_text(text.replace("heading: {min: -90, max: 90}", "heading: {min: -120, max: 120}"))
    folder = tmp_path / "c"
    folder.mkdir()
    manifest = json.loads((twin / "manifest.json").read_text())
    manifest["settings"]["profile"] = str(custom)
    (folder / "manifest.json").write_text(json.dumps(manifest))
    box = Collection(folder, {}).workspace()
    assert (box.heading.min, box.heading.max) == (-120, 120)


def test_bad_options_are_one_line_errors(tmp_path):
    data = str(tmp_path / "nowhere")
    _one_line_error(run_cli("al5d-train", "--data", data, "--epochs", "0"), "--epochs must be at least 1")
    _one_line_error(run_cli("al5d-train", "--data", data, "--weights-dir", data), "is not a folder")
    _one_line_error(run_cli("al5d-train", "--data", data, "--device", "tpu"), "choose auto, cpu or cuda")
    _one_line_error(run_cli("al5d-train", "--models", "aruco-128"), "--data is required")
    if not torch.cuda.is_available():
        _one_line_error(run_cli("al5d-train", "--data", data, "--device", "cuda"), "no CUDA GPU")
