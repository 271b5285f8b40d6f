"""al5d-collect end to end on the simulated robot, and every way it can be fed bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from collect import SPLITS
from tests.collect_helpers import SMALL, collect_args, episodes_on_disk, load, numeric
from tests.conftest import BIN, run_cli


@pytest.fixture(scope="module")
def collection(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("collect")
    r = run_cli("al5d-collect", *SMALL, "--root", str(root), "--name", "c", timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return root / "c"


def test_four_datasets_load_with_lerobot(collection: Path):
    manifest = json.loads((collection / "manifest.json").read_text())
    assert [e["episode"] for e in manifest["episodes"]] == list(range(5))
    total = 0
    for split in SPLITS:
        ds = load(collection, split)
        planned = [e for e in manifest["episodes"] if e["split"] == split]
        assert ds.num_episodes == len(planned) >= 1
        assert len(ds) == 10 * ds.num_episodes  # fps × episode-seconds frames each
        item = ds[len(ds) - 1]
        for cam in ("side", "front"):
            img = item[f"observation.images.{cam}"]
            assert tuple(img.shape) == (3, 120, 160) and float(img.std()) > 0.01
        for key in ("pulses", "time.robot", "time.side", "time.front"):
            assert key in ds.features
        state = np.asarray(ds.hf_dataset.with_format("numpy")["observation.state"])
        assert np.all((state > -0.05) & (state < 1.05))
        total += ds.num_episodes
    assert total == 5
    assert manifest["settings"]["fps"] == 10 and manifest["tool_version"]


def test_state_follows_action(collection: Path):
    # The state is FK of the pulses read back: it trails the command by about a tick.
    d = numeric(collection, "proprio")
    err = np.abs(d["observation.state"] - d["action"]).mean(axis=0)
    assert np.all(err < 0.05), err


def test_verify_and_info(collection: Path):
    r = run_cli("al5d-datasets", "verify", str(collection))
    assert r.returncode == 0, r.stderr
    assert "no episode or frame in two of them" in r.stdout
    r = run_cli("al5d-datasets", "info", str(collection))
    assert r.returncode == 0 and "unsupervised" in r.stdout


def test_verify_detects_overlap(collection: Path, tmp_path: Path):
    import shutil

    copy = tmp_path / "c"
    shutil.copytree(collection, copy, symlinks=True)
    test_target = (copy / "test").resolve()
    (copy / "test").unlink()
    os.symlink(os.path.relpath((copy / "proprio").resolve(), copy), copy / "test")
    del test_target
    r = run_cli("al5d-datasets", "verify", str(copy))
    assert r.returncode == 1
    assert "also appears in" in r.stdout and "problem(s) found" in r.stderr


def test_kill_9_then_resume_equals_uninterrupted(collection: Path, tmp_path: Path):
    root = tmp_path / "k"
    proc = subprocess.Popen(
        [str(BIN / "al5d-collect"), *SMALL, "--root", str(root), "--name", "c"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 300
    while episodes_on_disk(root / "c") < 2 and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)  # into the next episode
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    saved = episodes_on_disk(root / "c")
    assert 2 <= saved < 5
    for split in SPLITS:  # every split with an episode opens as it is, no repair step
        if (root / "c" / split).exists():
            assert load(root / "c", split).num_episodes >= 1
    r = run_cli("al5d-collect", *SMALL, "--root", str(root), "--name", "c", "--resume", timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"{saved} of 5 episodes on disk" in r.stdout
    assert not any(
        p.name.endswith(str(proc.pid))
        for p in (root / "c" / ".versions").rglob("v*-*")
        if p.parent.parent.name == ".versions"
        and p.resolve() not in {(root / "c" / s).resolve() for s in SPLITS}
    )
    for split in SPLITS:
        a, b = numeric(collection, split), numeric(root / "c", split)
        for key in a:
            assert np.array_equal(a[key], b[key]), (split, key)


def test_resume_with_other_settings_is_refused(collection: Path):
    args = [a if a != "10" else "5" for a in SMALL]  # --fps 5
    r = run_cli("al5d-collect", *args, "--root", str(collection.parent), "--name", "c", "--resume")
    assert r.returncode == 1
    assert "collected with other settings (fps was 10, now 5)" in r.stderr


def test_existing_output_without_resume(collection: Path):
    r = run_cli("al5d-collect", *SMALL, "--root", str(collection.parent), "--name", "c")
    assert r.returncode == 1 and "already exists: use --resume" in r.stderr
    assert load(collection, "test").num_episodes >= 1  # untouched


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--cameras", "side,top"], "unknown camera 'top'"),
        (["--episodes", "3"], "need at least one episode each"),
        (["--baud", "9600", "--fps", "30"], "more than 9600 baud can carry"),
        (["--resolution", "big"], "expected WIDTHxHEIGHT"),
        (["--split-ratios", "1,1,1"], "expected four numbers"),
        (["--camera", "side=/nonexistent/video.mp4"], "camera side: /nonexistent/video.mp4 does not exist"),
        (["--camera", "sideways"], "expected NAME=SOURCE"),
    ],
)
def test_bad_input(tmp_path: Path, extra: list[str], message: str):
    r = run_cli("al5d-collect", *SMALL, *extra, "--root", str(tmp_path), "--name", "x")
    assert r.returncode == 1, r.stdout
    assert message in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("side: {source: [unclosed\n", "is not valid YAML"),
        ("side: {source: 0, colour: red}\n", "--camera-config: side.colour: Extra inputs are not permitted"),
        ("- side\n", "expected a mapping of camera name"),
    ],
)
def test_bad_camera_config(tmp_path: Path, text: str, message: str):
    cfg = tmp_path / "cams.yaml"
    cfg.write_text(text)
    r = run_cli("al5d-collect", *SMALL, "--camera-config", str(cfg), "--root", str(tmp_path), "--name", "x")
    assert r.returncode == 1 and message in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x").exists()


def test_missing_port_suggests_sim(tmp_path: Path):
    r = run_cli(
        "al5d-collect",
        "--port",
        "/dev/ttyUSB_none",
        "--episodes",
        "4",
        "--root",
        str(tmp_path),
        "--camera",
        "side=0",
        "--cameras",
        "side",
    )
    assert r.returncode == 1 and "does not exist" in r.stderr and "--sim" in r.stderr


def test_unwritable_root(tmp_path: Path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    r = run_cli("al5d-collect", *SMALL, "--root", str(blocker / "sub"))
    assert r.returncode == 1 and "cannot write to --root" in r.stderr


def test_camera_that_stops_delivering_keeps_earlier_episodes(tmp_path: Path, short_video: Path):
    cfg = tmp_path / "cams.yaml"
    cfg.write_text(f"side: {{source: {short_video}, loop: false, fps: 30}}\n")
    args = collect_args(
        4, 1, "--cameras", "side", "--camera-config", str(cfg), "--root", str(tmp_path), "--name", "v"
    )
    r = run_cli("al5d-collect", *args, timeout=300)
    assert r.returncode == 1, r.stdout
    assert "camera side stopped delivering frames" in r.stderr and "Traceback" not in r.stderr
    saved = episodes_on_disk(tmp_path / "v")
    assert saved >= 1  # the first episode ended before the video did, and is intact
    for split in SPLITS:
        if (tmp_path / "v" / split).exists():
            assert len(load(tmp_path / "v", split)) == 10 * load(tmp_path / "v", split).num_episodes


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs to fill up needs root")
def test_disk_full_mid_collection(tmp_path: Path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=40m", "tmpfs", str(mnt)]).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        proc = subprocess.Popen(
            [str(BIN / "al5d-collect"), *SMALL, "--root", str(mnt), "--name", "d"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        while episodes_on_disk(mnt / "d") < 1 and proc.poll() is None:
            time.sleep(0.02)
        # Fill the disk: the next episode cannot be written.
        subprocess.run(["dd", "if=/dev/zero", f"of={mnt}/filler", "bs=1M", "count=100"], capture_output=True)
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 1, out
        assert "the disk is full" in err and "--resume" in err and "Traceback" not in err
        saved = episodes_on_disk(mnt / "d")
        assert saved >= 1
        for split in SPLITS:
            if (mnt / "d" / split).exists():
                assert load(mnt / "d", split).num_episodes >= 1
    finally:
        subprocess.run(["umount", "-l", str(mnt)])


@pytest.mark.parametrize(("mode", "kept"), [("discard", 1), ("finish", 2)])
def test_ctrl_c_follows_on_interrupt_and_stops_safely(tmp_path: Path, mode: str, kept: int):
    args = collect_args(4, 2, "--realtime", "--on-interrupt", mode, "--root", str(tmp_path), "--name", "i")
    proc = subprocess.Popen(
        [str(BIN / "al5d-collect"), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    while episodes_on_disk(tmp_path / "i") < 1 and proc.poll() is None:
        time.sleep(0.02)
    time.sleep(0.5)  # into the second episode (its move to the start pose, or its first ticks)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "every finished episode is saved" in out and "--resume" in out
    # discard: the second episode is dropped; finish: it is completed first.
    assert episodes_on_disk(tmp_path / "i") == kept
    assert not any(p.name.startswith(f"v{kept + 1:06d}") for p in (tmp_path / "i" / ".versions").rglob("v*"))
    for split in SPLITS:
        if (tmp_path / "i" / split).exists():
            assert len(load(tmp_path / "i", split)) == 20 * load(tmp_path / "i", split).num_episodes


@pytest.mark.slow
def test_lerobot_train_runs_on_a_collected_split(collection: Path, tmp_path: Path):
    out = tmp_path / "train"
    r = run_cli(
        "lerobot-train",
        "--dataset.repo_id=local/c_proprio",
        f"--dataset.root={collection / 'proprio'}",
        "--policy.type=act",
        "--policy.push_to_hub=false",
        "--policy.device=cpu",
        "--policy.pretrained_backbone_weights=null",
        "--wandb.enable=false",
        f"--output_dir={out}",
        "--dataset.video_backend=pyav",
        "--steps=3",
        "--batch_size=2",
        "--num_workers=0",
        timeout=600,
        env={**os.environ, "HF_HUB_OFFLINE": "1"},
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert list(out.rglob("model.safetensors"))  # a checkpoint was written


def test_push_offline_refuses_before_touching_anything(collection: Path):
    before = sorted(p.name for p in collection.rglob("*"))
    r = run_cli(
        "al5d-datasets",
        "push",
        str(collection),
        "--repo-id",
        "someone/sim",
        env={**os.environ, "HF_HUB_OFFLINE": "1"},
    )
    assert r.returncode == 1 and "offline" in r.stderr and "nothing was pushed" in r.stderr
    assert "Traceback" not in r.stderr
    r = run_cli("al5d-datasets", "push", str(collection), "--repo-id", "no-slash")
    assert r.returncode == 1 and "expected USER/NAME" in r.stderr
    assert sorted(p.name for p in collection.rglob("*")) == before
