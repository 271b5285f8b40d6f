"""The SSC-32 emulator as a state machine: bytes in at a time, replies and pulses out."""

import pytest

from al5d.sim.clock import SimClock
from al5d.sim.emulator import SSC32Emulator


def board(**kw) -> tuple[SSC32Emulator, SimClock]:
    clock = SimClock()
    return SSC32Emulator(clock, reply_delay=0.0, **kw), clock


def ask(emu: SSC32Emulator, line: bytes, t: float | None = None) -> bytes:
    emu.feed(line, t)
    return emu.take(t)


def test_version_per_model():
    assert ask(board()[0], b"VER\r") == b"SSC32-V2.50USB\r"
    assert ask(board(model="ssc32")[0], b"ver\r") == b"SSC32-V2.03XE\r"


def test_case_whitespace_and_garbage_are_ignored():
    emu, _ = board()
    emu.feed(b"#0P1500#1P1500\r")  # power-up positioning
    emu.feed(b" # 0 p 1 6 0 0\t#1p1400 \n t 10 \r")
    emu.feed(b"!!\xff\xfe@@\r")  # garbage: no effect, no reply
    assert emu.take() == b""
    assert emu.pulses(10.0)[:2] == [1600.0, 1400.0]


def test_nothing_happens_before_cr_and_esc_cancels():
    emu, _ = board()
    emu.feed(b"#0P1500\r")
    emu.feed(b"#0P2000")
    assert emu.pulses()[0] == 1500.0
    emu.feed(b"\x1b\r")  # ESC drops the line, the CR then executes nothing
    assert emu.pulses(5.0)[0] == 1500.0


def test_timed_group_move_reports_moving_then_done():
    emu, _ = board()
    emu.feed(b"#0P1000#1P1000\r")
    emu.feed(b"#0P2000#1P1500T1000\r", 0.0)
    assert ask(emu, b"Q\r", 0.5) == b"+"
    mid = emu.pulses(0.5)
    assert 1000 < mid[0] < 2000 and 1000 < mid[1] < 1500
    assert mid[0] == pytest.approx(1500) and mid[1] == pytest.approx(1250)  # synchronised
    assert ask(emu, b"Q\r", 0.999) == b"+"
    assert ask(emu, b"Q\r", 1.001) == b"."
    assert emu.pulses(1.5)[:2] == [2000.0, 1500.0]


def test_speed_caps_stretch_the_whole_group():
    emu, _ = board()
    emu.feed(b"#0P1000#1P1000\r", 0.0)
    # Channel 0 at 500 µs/s needs 2 s for 1000 µs; T100 is a minimum, so the group takes 2 s.
    emu.feed(b"#0P2000S500#1P1200T100\r", 0.0)
    assert emu.pulses(1.0)[:2] == [pytest.approx(1500), pytest.approx(1100)]
    assert ask(emu, b"Q\r", 1.9) == b"+" and ask(emu, b"Q\r", 2.01) == b"."


def test_qp_mid_move_is_between_start_and_end():
    emu, _ = board()
    emu.feed(b"#3P1000\r", 0.0)
    emu.feed(b"#3P2000T1000\r", 0.0)
    (b,) = ask(emu, b"QP3\r", 0.3)
    assert 100 < b < 200 and b == 130
    assert list(ask(emu, b"QP 3 QP4\r", 2.0)) == [200, 0]  # channel 4 never commanded


def test_qp_single_board_answers_only_first():
    emu, _ = board(qp_multi=False)
    emu.feed(b"#0P1500#1P1600\r")
    assert list(ask(emu, b"QP0QP1\r")) == [150]


def test_power_up_quirk_ssc32u_jumps_ssc32_sweeps_from_500():
    u, _ = board(model="ssc32u")
    u.feed(b"#0P1500T1000\r", 0.0)
    assert u.pulses(0.0)[0] == 1500.0  # S/T ignored on the first command
    old, _ = board(model="ssc32")
    old.feed(b"#0P1500T1000\r", 0.0)
    assert old.pulses(0.5)[0] == pytest.approx(1000.0)  # from 500 µs, over the given T


def test_p0_relaxes_and_offset_shifts_output():
    emu, _ = board()
    emu.feed(b"#2P1500\r")
    emu.feed(b"#2PO-50\r")
    assert emu.pulses()[2] == 1450.0
    emu.feed(b"#2P0\r")
    assert emu.pulses()[2] == 0.0


def test_stop_freezes_a_servo():
    emu, _ = board()
    emu.feed(b"#0P1000\r", 0.0)
    emu.feed(b"#0P2000T1000\r", 0.0)
    emu.feed(b"STOP 0\r", 0.5)
    assert emu.pulses(2.0)[0] == pytest.approx(1500)


def test_wire_time_delays_replies():
    emu, _ = board(baud=9600, wire_time=True)
    emu.feed(b"VER\r", 0.0)
    reply = b"SSC32-V2.50USB\r"
    assert emu.take(len(reply) * 10 / 9600 - 1e-6) != reply
    assert emu.take(1.0).endswith(b"\r")


def test_powered_off_board_says_nothing():
    emu, _ = board()
    emu.power_off()
    assert ask(emu, b"VER\r") == b""


def test_transcript_has_time_direction_and_text(tmp_path):
    path = tmp_path / "t.log"
    emu, _ = board(transcript=path)
    ask(emu, b"#0P1500T100\r", 0.25)
    ask(emu, b"QP0\r", 0.5)
    emu.close()
    lines = path.read_text().splitlines()
    assert lines[0] == "0.250000 > #0P1500T100"
    assert lines[1] == "0.500000 > QP0"
    assert lines[2] == "0.500000 < [150]"
