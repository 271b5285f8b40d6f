"""Printable ArUco marker sheets at true size (PNG with its DPI, and PDF)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

DICTIONARIES = {name: getattr(cv2.aruco, name) for name in dir(cv2.aruco) if name.startswith("DICT_")}
PAGES_MM = {"a4": (210.0, 297.0), "letter": (215.9, 279.4)}


def sheet(
    ids: Sequence[int],
    dictionary: str = "DICT_5X5_100",
    side_mm: float = 25.0,
    dpi: int = 300,
    page: str = "a4",
    margin_mm: float = 12.0,
) -> np.ndarray:
    """A white page with each marker ``side_mm`` wide (black border included), labelled."""
    if dictionary not in DICTIONARIES:
        raise ValueError(f"unknown dictionary {dictionary!r}: e.g. DICT_5X5_100, DICT_4X4_50")
    d = cv2.aruco.getPredefinedDictionary(DICTIONARIES[dictionary])
    bad = [i for i in ids if not 0 <= i < d.bytesList.shape[0]]
    if bad:
        raise ValueError(f"id {bad[0]} is not in {dictionary} (0..{d.bytesList.shape[0] - 1})")
    px = dpi / 25.4
    w, h = (round(x * px) for x in PAGES_MM[page])
    img = np.full((h, w), 255, np.uint8)
    side = round(side_mm * px)
    gap = round(max(8.0, side_mm * 0.4) * px)  # white quiet zone plus room for the label
    margin = round(margin_mm * px)
    cols = max(1, (w - 2 * margin + gap) // (side + gap))
    for n, k in enumerate(ids):
        r, c = divmod(n, cols)
        x, y = margin + c * (side + gap), margin + r * (side + gap)
        if y + side > h - margin:
            raise ValueError(f"{len(ids)} markers of {side_mm:g} mm do not fit on one {page} page")
        img[y : y + side, x : x + side] = cv2.aruco.generateImageMarker(d, k, side)
        cv2.putText(
            img,
            f"{dictionary} id {k} ({side_mm:g} mm)",
            (x, y + side + round(4 * px)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.9 * px / 11.8,
            0,
            max(1, round(px / 8)),
        )
    return img


def save(img: np.ndarray, stem: Path, dpi: int) -> list[Path]:
    from PIL import Image

    png, pdf = stem.with_suffix(".png"), stem.with_suffix(".pdf")
    Image.fromarray(img).save(png, dpi=(dpi, dpi))
    Image.fromarray(img).convert("RGB").save(pdf, resolution=float(dpi))  # page size = pixels / dpi
    return [png, pdf]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="marker_sheet", description="Print ArUco markers at true size.")
    ap.add_argument("--ids", default="0-9", help="e.g. 0-9 or 0,1,4 (default 0-9, as on the robot)")
    ap.add_argument("--dictionary", default="DICT_5X5_100")
    ap.add_argument("--side-mm", type=float, default=25.0, help="marker side incl. black border (default 25)")
    ap.add_argument("--dpi", type=int, default=300)
    ap.add_argument("--page", choices=sorted(PAGES_MM), default="a4")
    ap.add_argument("--out", default="markers", help="output path without suffix (writes .png and .pdf)")
    args = ap.parse_args(argv)
    try:
        ids: list[int] = []
        for part in args.ids.split(","):
            lo, _, hi = part.partition("-")
            ids += list(range(int(lo), int(hi) + 1)) if hi else [int(lo)]
        paths = save(sheet(ids, args.dictionary, args.side_mm, args.dpi, args.page), Path(args.out), args.dpi)
    except ValueError as e:
        print(f"marker_sheet: error: {e}", file=sys.stderr)
        return 1
    print("wrote " + ", ".join(map(str, paths)) + ": print at 100 % (no fit-to-page), then measure one side")
    return 0


if __name__ == "__main__":
    sys.exit(main())
