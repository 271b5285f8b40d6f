"""The importer for demonstrations in the paper authors' layout."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from collect import SPLITS
from tests.collect_helpers import load
from tests.conftest import run_cli, write_video


def make_demo(folder: Path, frames: int, video_frames: int | None = None, offset: float = 0.0) -> Path:
    folder.mkdir(parents=True)
    (folder / "_metadata.yaml").write_text(
        yaml.safe_dump({"cameras": ["dev2", "dev3"], "maxsteps": frames, "stored_as_video": True})
    )
    actions = [
        {
            "rc-position-target": {
                "height": 2 + offset,
                "distance": 5.0 + 0.01 * k,
                "heading": 10.0,
                "wrist_angle": -45.0,
                "wrist_rotation": 75.0,
                "gripper": 50.0,
            },
            "time": k,
        }
        for k in range(frames)
    ]
    (folder / "_action.yaml").write_text(yaml.safe_dump(actions))
    for cam in ("dev2", "dev3"):
        write_video(
            folder / f"video_{cam}.mp4", video_frames or frames, fps=10, shift=int(100 * offset) + len(cam)
        )
    return folder


@pytest.fixture
def demos(tmp_path: Path) -> Path:
    src = tmp_path / "demos"
    for i in range(5):
        make_demo(src / f"demo-{i + 1:02d}", 6 + i, offset=0.5 * i)
    return src


def test_import_fixture_into_four_datasets(demos: Path, tmp_path: Path):
    r = run_cli(
        "al5d-datasets",
        "import-demos",
        str(demos),
        "--name",
        "u",
        "--root",
        str(tmp_path / "out"),
        "--split",
        "test=demo-05",
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    folder = tmp_path / "out" / "u"
    test = load(folder, "test")
    assert test.num_episodes == 1 and len(test) == 10  # demo-05 has 10 frames
    item = test[0]
    assert tuple(item["observation.images.side"].shape) == (3, 256, 256)
    assert "pulses" not in test.features and "time.robot" not in test.features
    state = item["observation.state"].numpy()
    assert np.allclose(state, item["action"].numpy())
    assert state[0] == pytest.approx((4.0 - 1) / 4) and state[2] == pytest.approx(100 / 180)
    assert sum(load(folder, s).num_episodes for s in SPLITS) == 5
    r = run_cli("al5d-datasets", "verify", str(folder))
    assert r.returncode == 0, r.stdout + r.stderr


def test_frame_counts_that_disagree(tmp_path: Path):
    src = tmp_path / "demos"
    for i in range(4):
        make_demo(src / f"demo-{i}", 5, video_frames=4 if i == 2 else None, offset=0.5 * i)
    r = run_cli("al5d-datasets", "import-demos", str(src), "--name", "u", "--root", str(tmp_path / "out"))
    assert r.returncode == 1
    assert "demo-2: video_dev2.mp4 has 4 frames, the labels 5" in r.stderr
    assert not (tmp_path / "out" / "u").exists()  # checked before anything was written


@pytest.mark.parametrize(
    ("breakage", "message"),
    [
        (lambda d: (d / "_action.yaml").unlink(), "_action.yaml is missing"),
        (lambda d: (d / "video_dev3.mp4").unlink(), "video_dev3.mp4 is missing"),
        (lambda d: (d / "_action.yaml").write_text("- {time: 0}\n" * 5), "lacks rc-position-target"),
        (lambda d: (d / "_metadata.yaml").write_text("cameras: [dev2, dev3]\nmaxsteps: 7\n"), "says 7"),
    ],
)
def test_missing_or_inconsistent_files(tmp_path: Path, breakage, message):
    src = tmp_path / "demos"
    for i in range(4):
        make_demo(src / f"demo-{i}", 5)
    breakage(src / "demo-1")
    r = run_cli("al5d-datasets", "import-demos", str(src), "--name", "u", "--root", str(tmp_path / "out"))
    assert r.returncode == 1 and message in r.stderr and "Traceback" not in r.stderr


def test_too_few_demos_and_bad_split(tmp_path: Path):
    src = tmp_path / "demos"
    for i in range(2):
        make_demo(src / f"demo-{i}", 3)
    r = run_cli("al5d-datasets", "import-demos", str(src), "--name", "u", "--root", str(tmp_path / "o"))
    assert r.returncode == 1 and "needs at least one" in r.stderr
    r = run_cli("al5d-datasets", "import-demos", str(src), "--name", "u", "--split", "train=demo-0")
    assert r.returncode == 1 and "SPLIT one of unsupervised" in r.stderr
    r = run_cli("al5d-datasets", "import-demos", str(src), "--name", "u", "--split", "test=demo-9")
    assert r.returncode == 1 and "'demo-9', which is not among" in r.stderr


@pytest.mark.slow
def test_import_the_real_recordings(real_collection: Path):
    frames = {s: len(load(real_collection, s)) for s in SPLITS}
    assert sum(frames.values()) == 2655
    assert frames["test"] == 490 + 472
