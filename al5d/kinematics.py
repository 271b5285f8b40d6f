"""Lynxmotion's 2-link planar IK for the AL5D and its exact forward counterpart.

Angles are degrees. ``shoulder`` is the humerus' elevation above the horizontal,
``elbow`` the inner angle between humerus and ulna, ``wrist`` the Lynxmotion wrist
term ``|wrist_angle - elbow - shoulder| - 90``. The wrist point sits ``distance``
inches out and ``height`` inches up from the shoulder pivot.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from al5d.errors import UnreachableError


class ArmAngles(NamedTuple):
    shoulder: float
    elbow: float
    wrist: float


class WristPose(NamedTuple):
    height: float
    distance: float
    wrist_angle: float


def inverse(height: float, distance: float, wrist_angle: float, humerus: float, ulna: float) -> ArmAngles:
    """Wrist point and wrist angle → shoulder, elbow and wrist angles (elbow up)."""
    m = math.hypot(distance, height)
    if m > humerus + ulna:
        raise UnreachableError(
            "distance",
            f"wrist point is {m:.3f} in from the shoulder, beyond the arm's reach of "
            f"{humerus + ulna:.3f} in (humerus + ulna)",
        )
    if m < abs(humerus - ulna) or m == 0.0:
        raise UnreachableError(
            "distance",
            f"wrist point is {m:.3f} in from the shoulder, closer than the arm can fold "
            f"({abs(humerus - ulna):.3f} in)",
        )
    a1 = math.degrees(math.atan2(height, distance))
    a2 = math.degrees(math.acos(_clip((humerus**2 - ulna**2 + m**2) / (2 * humerus * m))))
    elbow = math.degrees(math.acos(_clip((humerus**2 + ulna**2 - m**2) / (2 * humerus * ulna))))
    shoulder = a1 + a2
    wrist = abs(wrist_angle - elbow - shoulder) - 90.0
    return ArmAngles(shoulder, elbow, wrist)


def forward(shoulder: float, elbow: float, wrist: float, humerus: float, ulna: float) -> WristPose:
    """Exact inverse of :func:`inverse` on its branch (``elbow + shoulder >= wrist_angle``)."""
    s = math.radians(shoulder)
    # The ulna points back down from the humerus by the elbow's supplement.
    u = s + math.radians(elbow) - math.pi
    distance = humerus * math.cos(s) + ulna * math.cos(u)
    height = humerus * math.sin(s) + ulna * math.sin(u)
    wrist_angle = elbow + shoulder - 90.0 - wrist
    return WristPose(height, distance, wrist_angle)


def _clip(x: float) -> float:
    return min(1.0, max(-1.0, x))
