"""The ATmega2560 firmware in qemu-system-avr, talked to with pymavlink over its USART0.

Each test boots a fresh emulator (QEMU's mega2560 has no EEPROM emulation, so every boot starts
from the parameter defaults) with USART0 on a local TCP socket, and drives the MAVLink side of
the real firmware ELF: HEARTBEAT, SYS_STATUS and the parameter protocol. Persistence across a
reset is tested in simavr (test_firmware_simavr.py), which emulates the EEPROM.

Run: python3 -m pytest firmware/tests/test_firmware_qemu.py
Needs qemu-system-avr and the AVR toolchain (tests/setup.sh). PACFLYER_FW_ELF overrides the ELF.
"""
import math
import os
import pathlib
import re
import select
import shutil
import subprocess
import time

import pytest
from conftest import EmulatedBoard, booted, free_port, require_fit
from pymavlink import mavutil

REPO = pathlib.Path(__file__).resolve().parents[2]
PARAMS_RS = REPO / "autopilot" / "src" / "params.rs"
mav = mavutil.mavlink

# QEMU does not pace the UART, but it emulates the CPU at a fraction of real time: be generous.
BOOT_TIMEOUT_S = 20.0
MSG_TIMEOUT_S = 10.0

pytestmark = pytest.mark.skipif(
    shutil.which("qemu-system-avr") is None, reason="qemu-system-avr missing: run tests/setup.sh"
)


# Constants the table may use in its numeric columns (`core::f32::consts::PI`, ...).
RUST_CONSTS = {"PI": math.pi, "FRAC_PI_2": math.pi / 2, "FRAC_PI_4": math.pi / 4, "TAU": math.tau}
# Defaults that differ on the board: `pub const NAME: f32 = if cfg!(target_arch = "avr") { BOARD }
# else { HOST };` in params.rs, BOARD a number or a `pub const BOARD_...: f32 = NUMBER;` beside it;
# the firmware answers the board's.
BOARD_DEFAULT_RE = re.compile(
    r'const (\w+): f32 =\s+if cfg!\(target_arch = "avr"\) \{ ([-\w.]+) \} else \{ [-\w.]+ \};')
PLAIN_CONST_RE = re.compile(r'pub const (\w+): f32 = ([-\d.]+);')
_PLAIN = dict(PLAIN_CONST_RE.findall(PARAMS_RS.read_text()))
RUST_CONSTS.update({name.replace("_", ""): float(_PLAIN.get(board, board))
                    for name, board in BOARD_DEFAULT_RE.findall(PARAMS_RS.read_text())})


def rust_number(expr):
    """Value of a numeric column of the table: a literal or a `core::f32::consts` constant."""
    e = expr.strip().replace("core::f32::consts::", "").replace("_", "")
    sign = -1.0 if e.startswith("-") else 1.0
    e = e.lstrip("-")
    return sign * (RUST_CONSTS[e] if e in RUST_CONSTS else float(e.removesuffix("f32")))


def param_table():
    """(name, default, min, max) of every row of the core's param_table! (the source of truth
    the firmware's answers must match)."""
    text = PARAMS_RS.read_text()
    body = text[text.index("param_table! {") :]
    body = body[: body.index("\n}\n")]
    rows = re.findall(r"^\s*([A-Z][A-Z0-9_]*)\s*:\s*([^,]+),([^,]+),([^,]+),", body, re.M)
    return [(n, rust_number(d), rust_number(lo), rust_number(hi)) for n, d, lo, hi in rows]


class Board(EmulatedBoard):
    """One qemu-system-avr process with the firmware, and a pymavlink connection to USART0."""

    RECV_TIMEOUT_S = MSG_TIMEOUT_S

    def __init__(self, elf):
        self.port = free_port()
        # wait=on: the CPU starts only when we connect, so no byte of the boot is missed.
        self.proc = subprocess.Popen(
            [
                "qemu-system-avr", "-machine", "mega2560", "-bios", str(elf),
                "-nographic", "-monitor", "none",
                "-serial", f"tcp:127.0.0.1:{self.port},server=on,wait=on",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        # QEMU says on stderr when it listens; connecting earlier would be refused.
        deadline = time.monotonic() + 10
        said = b""
        while b"waiting for connection" not in said:
            ready, _, _ = select.select([self.proc.stderr], [], [], 0.2)
            if ready:
                said += os.read(self.proc.stderr.fileno(), 4096)
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"qemu did not start listening: {said!r}")
        self.connect(self.port)


@pytest.fixture
def board(firmware_elf):
    require_fit(firmware_elf)
    with booted(Board(firmware_elf), BOOT_TIMEOUT_S) as b:
        yield b


def test_heartbeat_identifies_as_arduplane_vtol(board):
    hb = board.recv("HEARTBEAT")
    assert hb is not None
    assert hb.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    # A type that pymavlink decodes with the ArduPlane mode table (as MAVProxy and MAVSDK do).
    assert hb.type in (mav.MAV_TYPE_FIXED_WING, mav.MAV_TYPE_VTOL_TILTROTOR)
    assert mavutil.mode_mapping_bynumber(hb.type)[hb.custom_mode] is not None
    assert board.target == (1, 1)
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    # Heartbeats keep coming (1 Hz on the firmware's clock).
    t0 = time.monotonic()
    assert board.recv("HEARTBEAT") is not None
    assert board.recv("HEARTBEAT") is not None
    assert time.monotonic() - t0 < 2 * MSG_TIMEOUT_S


def test_sys_status_reports_missing_sensors(board):
    st = board.recv("SYS_STATUS")
    assert st is not None, "no SYS_STATUS"
    # QEMU's mega2560 has no SPI, TWI or ADC parts: the core must not claim healthy sensors,
    # and the pre-arm check (which needs them) must not pass.
    for bit in (
        mav.MAV_SYS_STATUS_SENSOR_3D_GYRO,
        mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
        mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
        mav.MAV_SYS_STATUS_SENSOR_GPS,
    ):
        assert not st.onboard_control_sensors_health & bit, f"sensor bit {bit:#x} claims healthy"
    assert not st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK


def test_missing_sensors_are_named_in_prearm_texts(firmware_elf):
    """Each part that fails its check at boot (here all three: QEMU has no SPI or TWI device)
    is named in a CRITICAL STATUSTEXT right after boot, the whole text (flash-kept, lpm-read)."""
    require_fit(firmware_elf)
    b = Board(firmware_elf)
    try:
        want = {
            "PreArm: MPU6000 missing: no SPI answer",
            "PreArm: MS5611 missing: no SPI answer",
            "PreArm: HMC5883L missing: I2C timeout",
        }
        seen = set()
        deadline = time.monotonic() + BOOT_TIMEOUT_S
        while time.monotonic() < deadline and not want <= seen:
            m = b.mav.recv_match(type="STATUSTEXT", blocking=True, timeout=0.2)
            if m is not None:
                assert m.severity == mav.MAV_SEVERITY_CRITICAL or m.text not in want
                seen.add(m.text)
        assert want <= seen, f"STATUSTEXTs seen: {sorted(seen)}"
    finally:
        b.close()


def fetch_all_params(board, timeout=120.0):
    board.mav.mav.param_request_list_send(*board.target)
    values, count = {}, None
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and (count is None or len(values) < count):
        m = board.mav.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if m is None:
            continue
        if count is None:
            count = m.param_count
        assert m.param_count == count, "param_count changed during the list"
        assert m.param_index not in values or values[m.param_index][0] == m.param_id
        values[m.param_index] = (m.param_id, m.param_value, m.param_type)
    return count, values


def test_param_list_returns_the_whole_table(board):
    table = param_table()
    assert len(table) > 10, "could not parse the parameter table"
    count, values = fetch_all_params(board)
    assert count == len(table), f"param_count {count}, table has {len(table)}"
    assert sorted(values) == list(range(count)), f"missing indices: {set(range(count)) - set(values)}"
    for index, (name, default, _, _) in enumerate(table):
        got_name, got_value, got_type = values[index]
        assert got_name == name, f"index {index}: {got_name} != {name}"
        assert got_type == mav.MAV_PARAM_TYPE_REAL32
        # Fresh boot without EEPROM: every value is the table default (as f32).
        assert got_value == pytest.approx(default, rel=1e-6, abs=1e-6), name


def pick_param(table):
    """A parameter with room to move inside its range, and a new in-range value for it."""
    for name, default, lo, hi in table:
        if hi > lo and not name.startswith("SYSID"):
            new = default + 0.25 * (hi - default) if hi > default else default - 0.25 * (default - lo)
            return name, default, lo, hi, new
    raise AssertionError("no settable parameter")


def read_param(board, name):
    board.mav.mav.param_request_read_send(*board.target, name.encode(), -1)
    return board.recv("PARAM_VALUE", cond=lambda m: m.param_id == name)


def read_param_values(board, names):
    """The values of the parameters `names`, read one by one; each must answer."""
    values = []
    for name in names:
        m = read_param(board, name)
        assert m is not None, name
        values.append(m.param_value)
    return values


def test_param_set_changes_the_value_and_it_reads_back(board):
    name, default, lo, hi, new = pick_param(param_table())
    board.mav.mav.param_set_send(*board.target, name.encode(), new, mav.MAV_PARAM_TYPE_REAL32)
    ack = board.recv("PARAM_VALUE", cond=lambda m: m.param_id == name)
    assert ack is not None, "no PARAM_VALUE after PARAM_SET"
    assert ack.param_value == pytest.approx(new, rel=1e-6)
    back = read_param(board, name)
    assert back is not None and back.param_value == pytest.approx(new, rel=1e-6)
    # Also by index, and in a full list.
    count, values = fetch_all_params(board)
    assert values[ack.param_index][1] == pytest.approx(new, rel=1e-6)


def test_param_set_out_of_range_is_rejected(board):
    name, default, lo, hi, _ = pick_param(param_table())
    too_big = hi + max(1.0, abs(hi))
    board.mav.mav.param_set_send(*board.target, name.encode(), too_big, mav.MAV_PARAM_TYPE_REAL32)
    # ArduPilot answers a refused PARAM_SET with the unchanged value and a STATUSTEXT.
    got = {}
    deadline = time.monotonic() + MSG_TIMEOUT_S
    while len(got) < 2 and time.monotonic() < deadline:
        m = board.mav.recv_match(type=["PARAM_VALUE", "STATUSTEXT"], blocking=True, timeout=0.2)
        if m is not None and name in (getattr(m, "param_id", ""), getattr(m, "text", "").split(" ")[0]):
            got[m.get_type()] = m
    reply, text = got.get("PARAM_VALUE"), got.get("STATUSTEXT")
    assert reply is not None, "no answer to an out-of-range PARAM_SET"
    assert reply.param_value == pytest.approx(default, rel=1e-6)
    assert text is not None, "no STATUSTEXT for the refused PARAM_SET"
    assert text.text == f"{name} out of range" and text.severity == mav.MAV_SEVERITY_WARNING
    back = read_param(board, name)
    assert back is not None and back.param_value == pytest.approx(default, rel=1e-6)
    # An unknown name changes nothing and does not crash the board.
    board.mav.mav.param_set_send(*board.target, b"NO_SUCH_PARAM", 1.0, mav.MAV_PARAM_TYPE_REAL32)
    assert board.recv("HEARTBEAT") is not None
