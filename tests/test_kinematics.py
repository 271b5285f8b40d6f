import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

import al5d
from al5d import kinematics

A, B = 5.75, 7.375


@given(st.floats(1, 5), st.floats(3, 10), st.floats(-90, 0))
def test_forward_inverts_inverse(height, distance, wrist_angle):
    ik = kinematics.inverse(height, distance, wrist_angle, A, B)
    fk = kinematics.forward(*ik, A, B)
    assert fk.height == pytest.approx(height, abs=1e-9)
    assert fk.distance == pytest.approx(distance, abs=1e-9)
    assert fk.wrist_angle == pytest.approx(wrist_angle, abs=1e-9)


def test_known_pose():
    # Straight out along the floor of the shoulder: arm fully stretched, elbow 180°.
    ik = kinematics.inverse(0.0, A + B - 1e-12, 0.0, A, B)
    assert ik.shoulder == pytest.approx(0, abs=1e-4) and ik.elbow == pytest.approx(180, abs=1e-4)


def test_unreachable_says_why():
    with pytest.raises(al5d.UnreachableError, match="beyond the arm's reach of 13.125"):
        kinematics.inverse(10, 10, 0, A, B)
    with pytest.raises(al5d.UnreachableError, match="closer than the arm can fold"):
        kinematics.inverse(0.5, 0.5, 0, A, B)
    with pytest.raises(ValueError):
        kinematics.inverse(10, 10, 0, A, B)


def test_reach_of_box_corners():
    # The paper's box keeps the wrist point within 3.16..11.18 in: inside the reach.
    assert math.hypot(1, 3) > abs(A - B) and math.hypot(5, 10) < A + B
