#!/usr/bin/env python3
"""Printable ArUco marker sheet: ``python hardware/marker_sheet.py --side-mm 25 --out markers``.

Writes markers.png (with its DPI) and markers.pdf at true size. See docs/markers.md.
"""

import sys

from collect.markers import main

if __name__ == "__main__":
    sys.exit(main())
