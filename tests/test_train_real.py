"""Training on the paper's own robot: the six real recordings (skips where they are absent)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import run_cli


@pytest.mark.slow
def test_effnet_lite0_learns_heading_from_the_real_side_camera(real_collection: Path, tmp_path: Path):
    out = tmp_path / "ucf-side"
    r = run_cli(
        "al5d-train",
        "--data",
        str(real_collection),
        "--camera",
        "side",
        "--models",
        "aruco-128,effnet-lite0-128",
        "--out",
        str(out),
        "--device",
        "cpu",
        timeout=1200,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    results = json.loads((out / "results.json").read_text())
    base, effnet = results["baseline"], results["models"]["effnet-lite0-128"]
    metrics = json.loads((out / "effnet-lite0-128" / "metrics.json").read_text())
    assert metrics["frames"] == {
        "proprio_train": 310,
        "proprio_val": 77,
        "test": 962,
    }  # one recording: 80/20 in time
    # heading is what the pretrained features carry on this little data (docs/results.md):
    # well under the training-mean baseline, which a broken encoder or regressor would not reach
    assert effnet["heading"]["mae"] < 0.7 * base["heading"]["mae"]
    assert set(results["models"]) == {"aruco-128", "effnet-lite0-128"}
