"""The real driver against the emulator through pyserial's URL mechanism."""

import time

import pytest
import serial

import al5d
from al5d.driver import SSC32
from al5d.robot import AL5D
from al5d.sim import protocol_ssc32sim
from al5d.sim.clock import SimClock
from al5d.sim.emulator import SSC32Emulator

UCF = al5d.load_profile("ucf")


def sim_arm(url: str = "ssc32sim://?clock=sim", profile=UCF) -> AL5D:
    return AL5D(profile, SSC32.open(url, 115200))


def test_serial_for_url_reaches_the_emulator():
    port = serial.serial_for_url("ssc32sim://?clock=sim", baudrate=115200, timeout=0.1)
    port.write(b"VER\r")
    assert port.read(15) == b"SSC32-V2.50USB\r"


def test_connect_positions_never_commanded_channels_plainly():
    arm = sim_arm()
    before = arm.connect()
    assert before == [0] * 6
    arm.board.flush()
    emu = arm.board.port.emulator
    assert emu.pulses() == [float(p) for p in UCF.rest_pulses()]
    # A second connect finds every channel positioned and sends no plain positioning.
    sent = arm.board.bytes_sent
    assert arm.connect() != [0] * 6
    assert arm.board.bytes_sent - sent == len(b"VER\r") + len(b"QP0QP1QP2QP3QP4QP5\r")


def test_group_move_in_minimal_form(tmp_path):
    log = tmp_path / "t.log"
    arm = sim_arm(f"ssc32sim://?clock=sim&transcript={log}")
    arm.connect()
    data = arm.command([4.9, 5.1, -1.5, -43.5, 74.5, 95], 100)
    assert data == b"#0P1523#1P1715#2P1577#3P1333#4P1327#5P1075T100\r"
    assert len(data) == 47
    arm.close()
    arm.board.port.emulator.close()
    assert "> #0P1523#1P1715#2P1577#3P1333#4P1327#5P1075T100" in log.read_text()


def test_q_means_plus_moving_dot_done():
    arm = sim_arm()
    arm.connect()
    clock = arm.board.clock
    arm.command([2, 8, 40, -60, 65, 10], 1000)
    t0 = clock.now()
    assert arm.board.is_moving() is True
    clock.sleep(0.5)
    assert arm.board.is_moving() is True
    clock.sleep_until(t0 + 1.05)
    assert arm.board.is_moving() is False


def test_readback_falls_back_to_one_query_per_channel():
    arm = sim_arm("ssc32sim://?clock=sim&qp=single")
    arm.connect()
    assert arm.board.qp_multi is False
    assert arm.pulses() == [p // 10 * 10 for p in UCF.rest_pulses()]


def test_physical_from_readback_is_near_the_target():
    arm = sim_arm()
    arm.connect()
    target = [3.3, 6.2, 20.0, -30.0, 80.0, 40.0]
    arm.move_to(target, 500)
    assert arm.physical() == pytest.approx(target, abs=1.5)  # QP reports pulse / 10


def test_pulse_outside_limits_never_reaches_the_wire():
    tight = UCF.model_copy(
        update={
            "servos": UCF.servos.model_copy(update={"base": UCF.servos.base.model_copy(update={"max": 1700})})
        }
    )
    arm = sim_arm(profile=tight)
    arm.connect()
    sent = arm.board.bytes_sent
    with pytest.raises(al5d.PulseLimitError, match="base"):
        arm.command([3, 5, 60, -45, 75, 50], 500)
    assert arm.board.bytes_sent == sent


def test_dead_board_errors_within_bounded_time():
    t0 = time.monotonic()
    with pytest.raises(al5d.BoardError, match="no reply to VER .* at 115200 baud"):
        SSC32.open("ssc32sim://?dead=1", 115200, timeout=0.3).version()
    assert time.monotonic() - t0 < 2.0  # real clock: the read timeout bounds it


def test_wrong_baud_gets_no_reply():
    with pytest.raises(al5d.BoardError, match="at 9600 baud"):
        SSC32.open("ssc32sim://?baud=115200&clock=sim", 9600).version()


def test_board_that_stops_answering_mid_run():
    arm = sim_arm()
    arm.connect()
    arm.board.port.emulator.power_off()
    with pytest.raises(al5d.BoardError, match="no reply to QP"):
        arm.pulses()


def test_unplugged_port_mid_run():
    arm = sim_arm()
    arm.connect()
    arm.board.port.unplug()
    with pytest.raises(al5d.PortError, match="lost connection to ssc32sim://"):
        arm.command([3, 5, 0, -45, 75, 50], 100)


def test_missing_port():
    with pytest.raises(al5d.PortError, match="does not exist .* --sim"):
        SSC32.open("/dev/ttyUSB_nothing_here", 115200)


def test_safe_stop_reaches_rest_before_relaxing(tmp_path):
    log = tmp_path / "t.log"
    arm = sim_arm(f"ssc32sim://?clock=sim&transcript={log}")
    arm.connect()
    emu = arm.board.port.emulator
    arm.move_to([2, 9, 60, -80, 62, 5], 500)
    arm.safe_stop()
    lines = log.read_text().splitlines()
    off = next(i for i, ln in enumerate(lines) if "P0#" in ln)
    # The move to rest carried a speed; it was complete ('.') before the servos went limp.
    rest_move = next(ln for ln in lines if "S400" in ln)
    assert all(f"#{ch}P{p}S400" in rest_move for ch, p in zip(range(6), UCF.rest_pulses(), strict=True))
    assert lines[off - 1].endswith("< .")
    assert emu.pulses() == [0.0] * 6


def test_named_emulator_is_shared():
    clock = SimClock()
    emu = SSC32Emulator(clock)
    url = protocol_ssc32sim.register("shared-test", emu)
    try:
        arm = AL5D(UCF, SSC32.open(url, 115200))
        arm.connect()
        arm.board.flush()
        assert emu.pulses() == [float(p) for p in UCF.rest_pulses()]
        assert arm.board.clock is clock
    finally:
        protocol_ssc32sim.unregister("shared-test")
    with pytest.raises(al5d.PortError, match="no emulator named"):
        SSC32.open(url, 115200)


def test_unknown_url_option_is_refused():
    with pytest.raises(al5d.PortError, match="unknown option"):
        SSC32.open("ssc32sim://?bad=1", 115200)
