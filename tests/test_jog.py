"""al5d-jog as a user runs it: scripts, bad input, and a real terminal session."""

import pexpect
import pytest

from tests.conftest import BIN, run_cli


def test_dry_run_prints_the_exact_wire_bytes():
    r = run_cli("al5d-jog", "--profile", "ucf", "--to-physical", "4.9,5.1,-1.5,-43.5,74.5,95", "--dry-run")
    assert r.returncode == 0, r.stderr
    assert r.stdout == "#0P1523#1P1715#2P1577#3P1333#4P1327#5P1075T1000\n"


def test_dry_run_normalised_default_profile():
    r = run_cli("al5d-jog", "--to", "0.5,0.5,0.5,0.5,0.5,0.5", "--dry-run", "--time-ms", "250")
    assert r.returncode == 0
    assert r.stdout.strip().endswith("T250") and r.stdout.count("#") == 6


def test_to_moves_the_simulated_arm_and_holds():
    r = run_cli("al5d-jog", "--sim", "--profile", "ucf", "--to", "0.25,0.5,0.75,0.5,0.5,1")
    assert r.returncode == 0, r.stderr
    assert "height 2.00in" in r.stdout and "pulses [" in r.stdout


def test_to_over_a_pty_leaves_servos_holding(sim_pty):
    path, transcript, _ = sim_pty
    r = run_cli("al5d-jog", "--port", path, "--to", "0.5,0.5,0.5,0.5,0.5,0.5")
    assert r.returncode == 0, r.stderr
    text = transcript.read_text()
    assert "T1000" in text and "< ." in text
    assert "P0#" not in text  # no relax: the arm keeps holding


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--to", "0.5,abc,0.5,0.5,0.5,0.5"], "--to: distance value 'abc' is not a number"),
        (["--to", "0.5,0.5"], "needs six comma-separated numbers"),
        (["--to", "1.5,0.5,0.5,0.5,0.5,0.5"], "--to: height = 1.5 is outside [0, 1] (normalised units)"),
        (["--to-physical", "3,5,0,-45,75,150"], "gripper = 150 is outside its range [0, 100]"),
        (
            ["--profile", "missing.yaml", "--to", "0.5,0.5,0.5,0.5,0.5,0.5"],
            "profile 'missing.yaml' not found",
        ),
        (["--port", "/dev/ttyUSB_none", "--to", "0.5,0.5,0.5,0.5,0.5,0.5"], "does not exist"),
        (["--port", "ssc32sim://?dead=1", "--to", "0.5,0.5,0.5,0.5,0.5,0.5"], "no reply to VER"),
        (
            [
                "--sim",
                "--baud",
                "9600",
                "--port",
                "ssc32sim://?baud=115200",
                "--to",
                "0.5,0.5,0.5,0.5,0.5,0.5",
            ],
            "at 9600 baud",
        ),
        (["--dry-run"], "--dry-run goes with --to"),
    ],
)
def test_bad_input_is_one_line(args, message, tmp_path):
    r = run_cli("al5d-jog", *args, cwd=tmp_path)
    assert r.returncode == 1
    assert message in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_malformed_profile_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("servos: {base: [\n")
    r = run_cli("al5d-jog", "--profile", str(bad), "--to", "0.5,0.5,0.5,0.5,0.5,0.5")
    assert r.returncode == 1 and "is not valid YAML" in r.stderr and "Traceback" not in r.stderr


def test_interactive_needs_a_terminal():
    r = run_cli("al5d-jog", "--sim", stdin=open("/dev/null"))  # noqa: SIM115
    assert r.returncode == 1 and "needs a terminal" in r.stderr


def test_interactive_session_in_a_real_terminal(sim_pty):
    path, transcript, _ = sim_pty
    child = pexpect.spawn(
        str(BIN / "al5d-jog"),
        ["--port", path, "--profile", "ucf"],
        dimensions=(30, 120),
        timeout=20,
        encoding="utf-8",
    )
    child.expect("AL5D · profile ucf")
    child.send("3")  # heading
    for _ in range(5):
        child.send("+")
    child.send("z")  # an unknown key is ignored
    child.send("\x1b[A")  # arrow up: one more step
    child.expect("0.620")  # 0.5 + 6 × 0.02
    child.send("q")
    child.expect("stopped safely at the rest pose")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0
    moves = [ln for ln in transcript.read_text().splitlines() if "> #0P" in ln]
    assert len(moves) >= 7  # power-up positions, six jog steps, the safe-stop move
    assert any("T150" in ln for ln in moves) and any("S400" in ln for ln in moves)


def test_random_stream_runs_and_stops_safely():
    r = run_cli("al5d-jog", "--sim", "--random", "1", "--rate", "20")
    assert r.returncode == 0, r.stderr
    assert "streamed 20 moves at 20 Hz" in r.stdout
