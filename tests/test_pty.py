"""The emulator as a device path: al5d-sim --pty in its own process, the driver unchanged."""

import os
import subprocess

import pytest

import al5d
from al5d.driver import SSC32
from al5d.robot import AL5D
from tests.conftest import BIN


def test_driver_over_pty_end_to_end(sim_pty):
    path, transcript, _ = sim_pty
    arm = AL5D(al5d.load_profile("default"), SSC32.open(path, 115200))
    assert arm.connect() == [0] * 6
    assert arm.version == "SSC32-V2.50USB"
    arm.move_to([3, 6, 10, -30, 70, 50], 300)
    assert arm.physical() == pytest.approx([3, 6, 10, -30, 70, 50], abs=1.0)
    arm.close()
    text = transcript.read_text()
    assert "> VER" in text and "< ." in text and "T300" in text


def test_busy_port(sim_pty):
    path, _, _ = sim_pty
    with SSC32.open(path, 115200), pytest.raises(al5d.PortError, match="is busy"):
        SSC32.open(path, 115200)


def test_wrong_baud_over_pty(sim_pty):
    path, _, _ = sim_pty
    with pytest.raises(al5d.BoardError, match="no reply to VER .* at 9600 baud"):
        SSC32.open(path, 9600, timeout=0.3).version()


def test_board_process_dies_mid_run(sim_pty):
    path, _, proc = sim_pty
    arm = AL5D(al5d.load_profile("default"), SSC32.open(path, 115200))
    arm.connect()
    proc.kill()
    proc.wait()
    with pytest.raises((al5d.PortError, al5d.BoardError)) as err:
        for _ in range(3):
            arm.pulses()
    assert "lost connection" in str(err.value) or "no reply" in str(err.value)


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to drop to an unprivileged user")
def test_permission_denied_is_one_line(sim_pty):
    path, _, _ = sim_pty
    os.chmod(path, 0o600)
    proc = subprocess.run(
        [
            "setpriv",
            "--reuid=65534",
            "--regid=65534",
            "--clear-groups",
            str(BIN / "al5d-jog"),
            "--port",
            path,
            "--to",
            "0.5,0.5,0.5,0.5,0.5,0.5",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 1
    assert "permission denied" in proc.stderr and "dialout" in proc.stderr
    assert "Traceback" not in proc.stderr
