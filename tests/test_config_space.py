import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import al5d
from al5d.config_space import COMPONENTS, WorkspaceBox

unit = st.floats(0.0, 1.0, allow_nan=False)


def test_components_in_order():
    assert COMPONENTS == ("height", "distance", "heading", "wrist_angle", "wrist_rotation", "gripper")


def test_default_box_is_the_papers():
    box = WorkspaceBox()
    assert box.low.tolist() == [1, 3, -90, -90, 60, 0]
    assert box.high.tolist() == [5, 10, 90, 0, 90, 100]


@given(st.lists(unit, min_size=6, max_size=6))
def test_normalize_denormalize_round_trip(n):
    box = WorkspaceBox()
    phys = box.denormalize(n)
    assert np.allclose(box.normalize(phys), n, atol=1e-12)
    box.check(phys)  # every denormalised point is inside the box


def test_out_of_range_names_component_and_range():
    with pytest.raises(al5d.OutOfRangeError, match=r"wrist_rotation = 95 is outside its range \[60, 90\]"):
        WorkspaceBox().check([3, 5, 0, -45, 95, 50])
    with pytest.raises(ValueError):  # the public contract: a ValueError subclass
        WorkspaceBox().check([0, 5, 0, -45, 75, 50])


def test_clamp_only_when_asked_and_reported():
    values, clamped = WorkspaceBox().check([6, 5, 0, -45, 75, 120], clamp=True)
    assert clamped == ["height", "gripper"]
    assert values[0] == 5 and values[5] == 100


def test_wrong_count_and_nan_refused():
    with pytest.raises(ValueError, match="six values"):
        WorkspaceBox().check([1, 2, 3])
    with pytest.raises(ValueError, match="heading is not a finite"):
        WorkspaceBox().check([3, 5, float("nan"), -45, 75, 50])
