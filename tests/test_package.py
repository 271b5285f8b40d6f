import subprocess
import sys

from tests.conftest import ROOT


def test_import_al5d_is_light():
    code = (
        "import sys, al5d, al5d.driver, al5d.robot, al5d.jog, al5d.trajectory; "
        "print([m for m in ('torch', 'lerobot', 'cv2') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_datasets_folder_is_not_a_package():
    assert not (ROOT / "datasets" / "__init__.py").exists()
    import datasets

    assert "site-packages" in datasets.__file__  # Hugging Face's, which lerobot needs


def test_profiles_ship_in_hardware_and_in_the_package():
    for name in ("al5d-ucf.yaml", "al5d-default.yaml"):
        assert (ROOT / "hardware" / name).read_text() == (ROOT / "al5d" / "profiles" / name).read_text()
