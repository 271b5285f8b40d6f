import subprocess
import sys

import cv2
import pytest
from PIL import Image

from collect.markers import sheet
from tests.conftest import ROOT


def test_sheet_markers_detect_at_true_size(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            str(ROOT / "hardware" / "marker_sheet.py"),
            "--ids",
            "0-9",
            "--side-mm",
            "30",
            "--dpi",
            "150",
            "--out",
            str(tmp_path / "m"),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    png = Image.open(tmp_path / "m.png")
    assert round(png.info["dpi"][0]) == 150 and png.size == (round(210 / 25.4 * 150), round(297 / 25.4 * 150))
    assert (tmp_path / "m.pdf").read_bytes().startswith(b"%PDF")
    img = cv2.imread(str(tmp_path / "m.png"), cv2.IMREAD_GRAYSCALE)
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_5X5_100))
    corners, ids, _ = det.detectMarkers(img)
    assert sorted(ids.ravel().tolist()) == list(range(10))
    side_px = cv2.norm(corners[0][0][0] - corners[0][0][1])
    assert side_px == pytest.approx(30 / 25.4 * 150, rel=0.03)


def test_bad_sheet_options():
    with pytest.raises(ValueError, match="not in DICT_5X5_100"):
        sheet([100])
    with pytest.raises(ValueError, match="do not fit"):
        sheet(list(range(100)), side_mm=60)
