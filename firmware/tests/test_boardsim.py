"""The release firmware ELF in the board simulator (`pacflyer-boardsim`), talked to with
pymavlink over the simulated telemetry port (USART0 as a TCP server), with the plant running.

Run: python3 -m pytest firmware/tests/test_boardsim.py (needs libsimavr-dev: tests/setup.sh).
PACFLYER_BOARDSIM overrides the simulator binary, PACFLYER_FW_ELF the firmware.
"""
import math
import socket
import subprocess
import time

import pytest
from conftest import EmulatedBoard, booted, free_port, needs_simavr, require_fit
from pymavlink import mavutil
from test_firmware_qemu import (
    fetch_all_params,
    param_table,
    pick_param,
    read_param,
    read_param_values,
)

mav = mavutil.mavlink

pytestmark = needs_simavr


class BoardSim(EmulatedBoard):
    """One pacflyer-boardsim process (and its plant child) and a pymavlink link to USART0."""

    RECV_TIMEOUT_S = 20.0
    STOP_TIMEOUT_S = 10.0

    def __init__(self, exe, elf, tmp, *extra, wipe=True):
        self.tcp = free_port()
        self.rc = free_port(socket.SOCK_DGRAM)
        self.log = open(tmp / "boardsim.log", "w+b")
        self.proc = subprocess.Popen(
            [str(exe), "--elf", str(elf), "--tcp", f"127.0.0.1:{self.tcp}",
             "--rc-udp", f"127.0.0.1:{self.rc}", "--state-dir", str(tmp), "--no-tlog",
             "--stats-interval", "0", *(["--wipe"] if wipe else []), *extra],
            stdin=subprocess.DEVNULL, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True,
        )
        deadline = time.monotonic() + 30
        while self.mav is None:
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"boardsim did not open its TCP port:\n{self.output()}")
            try:
                socket.create_connection(("127.0.0.1", self.tcp), timeout=1).close()
                self.connect(self.tcp)
            except OSError:
                time.sleep(0.2)

    def output(self):
        self.log.flush()
        self.log.seek(0)
        return self.log.read().decode("utf-8", "replace")


# The first HEARTBEAT, wall seconds: the simulator runs below real time (0.2-0.4x on two busy
# cores) and the firmware's first one comes after its sensor set-up.
FIRST_HEARTBEAT_S = 60.0


def from_autopilot(m):
    """The firmware's own messages (component 1)."""
    return m.get_srcComponent() == 1


@pytest.fixture
def boardsim(boardsim_exe, firmware_elf, tmp_path):
    require_fit(firmware_elf)
    with booted(BoardSim(boardsim_exe, firmware_elf, tmp_path), FIRST_HEARTBEAT_S, from_autopilot) as b:
        yield b


def test_heartbeat_through_the_simulated_telemetry_port(boardsim):
    hb = boardsim.recv("HEARTBEAT", cond=from_autopilot)
    assert hb is not None
    assert hb.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert boardsim.target == (1, 1)
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    # Paced at 1x (or slower, on a busy machine), the firmware's 1 Hz heartbeat cannot come
    # faster than once a wall-clock second.
    t0 = time.monotonic()
    for _ in range(3):
        assert boardsim.recv("HEARTBEAT", cond=from_autopilot) is not None
    assert time.monotonic() - t0 > 1.5


def test_param_list_through_the_simulated_telemetry_port(boardsim):
    table = param_table()
    count, values = fetch_all_params(boardsim, timeout=120.0)
    assert count == len(table), f"param_count {count}, table has {len(table)}"
    assert sorted(values) == list(range(count)), f"missing: {set(range(count)) - set(values)}"
    for index, (name, default, _, _) in enumerate(table):
        got_name, got_value, _ = values[index]
        assert got_name == name
        if name == "ARSPD_OFFSET":
            # Measured at boot from the airspeed sensor's zero (2.5 V on the simulated ADC0).
            assert got_value == pytest.approx(2.5, abs=2 * 5 / 1024), name
            continue
        assert got_value == pytest.approx(default, rel=1e-6, abs=1e-6), name


def test_parameter_set_survives_a_restart_in_the_eeprom_file(boardsim_exe, firmware_elf, tmp_path):
    """PARAM_SET over the port lands in the simulated EEPROM; the EEPROM file keeps it for the
    next run, as a real board keeps it over a power cycle."""
    name, default, _, _, new = pick_param(param_table())
    with booted(BoardSim(boardsim_exe, firmware_elf, tmp_path), FIRST_HEARTBEAT_S, from_autopilot) as b:
        b.mav.mav.param_set_send(*b.target, name.encode(), new, mav.MAV_PARAM_TYPE_REAL32)
        ack = b.recv("PARAM_VALUE", cond=lambda m: m.param_id == name)
        assert ack is not None and ack.param_value == pytest.approx(new, rel=1e-6), b.output()
        time.sleep(3.0)  # the EEPROM image is written through every simulated second
    restarted = BoardSim(boardsim_exe, firmware_elf, tmp_path, wipe=False)
    with booted(restarted, FIRST_HEARTBEAT_S, from_autopilot) as b:
        got = read_param(b, name)
        assert got is not None, b.output()
        assert got.param_value == pytest.approx(new, rel=1e-6) != pytest.approx(default)


def bus_faults(output):
    """The simulator's bus-fault counters from its exit summary: name -> count."""
    line = next((l for l in output.splitlines() if l.startswith("boardsim bus faults:")), None)
    assert line is not None, f"no bus-fault summary:\n{output[-2000:]}"
    return {k.strip(): int(v) for k, v in (p.rsplit(" ", 1) for p in line.split(":", 1)[1].split(","))}


def test_vertical_estimate_holds_at_rest_and_the_drivers_keep_the_bus_timing(boardsim):
    """On the ground at rest, the firmware's altitude and climb rate stay put (they come from
    the MS5611 driver's conversions and the MPU-6000's samples through the core's filter), and
    no driver talks to a chip while it is busy (the simulated MS5611 counts what a real one
    would turn into zeros or a wrong result)."""
    boardsim.mav.mav.request_data_stream_send(1, 1, mav.MAV_DATA_STREAM_POSITION, 4, 1)
    first = boardsim.recv("LOCAL_POSITION_NED", timeout=120.0)
    assert first is not None, boardsim.output()
    worst_dz = worst_vz = 0.0
    last = first
    while last.time_boot_ms - first.time_boot_ms < 6000:
        m = boardsim.recv("LOCAL_POSITION_NED", timeout=30.0)
        assert m is not None, boardsim.output()
        worst_dz = max(worst_dz, abs(m.z - first.z))
        worst_vz = max(worst_vz, abs(m.vz))
        last = m
    # The plant's baro noise is decimetres; the filter's job is to hold well inside a metre.
    assert worst_dz < 1.0 and worst_vz < 0.5, (worst_dz, worst_vz)
    boardsim.close()
    faults = bus_faults(boardsim.output())
    assert all(v == 0 for v in faults.values()), faults


def command(board, cmd, params, timeout=30.0):
    """COMMAND_LONG to the firmware, its COMMAND_ACK's result (None without one)."""
    board.mav.mav.command_long_send(*board.target, cmd, 0, *params)
    ack = board.recv("COMMAND_ACK", timeout=timeout, cond=lambda m: m.command == cmd)
    return None if ack is None else ack.result


def attitude_means(board, from_ms, to_ms, fields):
    """The means of the ATTITUDE ``fields`` between `from_ms` and `to_ms` of boot time."""
    rows = []
    while True:
        m = board.recv("ATTITUDE", timeout=30.0)
        assert m is not None, board.output()[-2000:]
        if m.time_boot_ms >= to_ms:
            break
        if m.time_boot_ms >= from_ms:
            rows.append([getattr(m, f) for f in fields])
    assert len(rows) >= 4, rows
    return [sum(r[i] for r in rows) / len(rows) for i in range(len(fields))]


def level_error_deg(board, from_ms, to_ms):
    """max(|mean roll|, |mean pitch|) of the ATTITUDE between `from_ms` and `to_ms` of boot
    time, deg: the attitude's offset from level, the ground's noise averaged out."""
    return math.degrees(max(abs(x) for x in attitude_means(board, from_ms, to_ms, ("roll", "pitch"))))


def mean_rate_deg_s(board, from_ms, to_ms):
    """The largest |mean| of the ATTITUDE body rates between `from_ms` and `to_ms`, deg/s."""
    fields = ("rollspeed", "pitchspeed", "yawspeed")
    return math.degrees(max(abs(x) for x in attitude_means(board, from_ms, to_ms, fields)))


def calibrate_when_still(board, params):
    """PREFLIGHT_CALIBRATION, asked again while the firmware has not 3 s at rest."""
    deadline = time.monotonic() + 120.0
    while True:
        r = command(board, mav.MAV_CMD_PREFLIGHT_CALIBRATION, params)
        if r != mav.MAV_RESULT_TEMPORARILY_REJECTED or time.monotonic() > deadline:
            return r
        time.sleep(1.0)


def test_gyro_calibration_and_board_level_trim_on_the_board(boardsim):
    """The gyro calibration (PREFLIGHT_CALIBRATION param1 = 1, MAVProxy's `gyrocal`) and the
    board-level trim (param5 = 2, `ahrstrim`, QGroundControl's "Level Horizon") on the
    firmware at rest on the gear: the ATTITUDE rates, which read what the attitude filter has
    not yet learnt of the plant's gyro bias, read about zero after the first; AHRS_TRIM_X/Y are
    saved by the second and the attitude, which read the plant's accelerometer bias and the
    stance as a tilt, reads level at once (the trim is taken off the published attitude)."""
    boardsim.mav.mav.request_data_stream_send(*boardsim.target, mav.MAV_DATA_STREAM_EXTRA1, 4, 1)
    first = boardsim.recv("ATTITUDE", timeout=60.0)
    assert first is not None
    t0 = first.time_boot_ms
    rate_before = mean_rate_deg_s(boardsim, t0 + 1_000, t0 + 3_000)
    r = calibrate_when_still(boardsim, [1, 0, 0, 0, 0, 0, 0])
    assert r == mav.MAV_RESULT_ACCEPTED, (r, boardsim.output()[-2000:])
    now = boardsim.recv("ATTITUDE", timeout=30.0).time_boot_ms
    rate_after = mean_rate_deg_s(boardsim, now + 500, now + 3_000)
    level_before = level_error_deg(boardsim, now + 3_000, now + 5_000)
    r = calibrate_when_still(boardsim, [0, 0, 0, 0, 2, 0, 0])
    assert r == mav.MAV_RESULT_ACCEPTED, (r, boardsim.output()[-2000:])
    trim = read_param_values(boardsim, ["AHRS_TRIM_X", "AHRS_TRIM_Y"])
    now = boardsim.recv("ATTITUDE", timeout=30.0).time_boot_ms
    level_after = level_error_deg(boardsim, now + 1_000, now + 3_000)
    print(f"body rates at rest {rate_before:.3f} deg/s before the gyro calibration, "
          f"{rate_after:.3f} after; AHRS_TRIM {trim} rad; off level {level_before:.2f} deg "
          f"before the trim, {level_after:.2f} after")
    assert rate_after < 0.05, (rate_before, rate_after)
    assert any(t != 0.0 for t in trim) and all(abs(t) <= 0.1745 for t in trim), trim
    assert level_after < 0.5 and level_after < level_before / 3, (level_before, level_after)


def test_level_accelerometer_calibration_on_the_board(boardsim):
    """The ground station's one-position accelerometer calibration (PREFLIGHT_CALIBRATION
    param5 = 4, Mission Planner's "Simple Accel Cal") on the firmware, at rest on the gear:
    the offsets from the MPU-6000 driver's samples are saved as INS_ACCOFFS_X/Y/Z, and the
    attitude, which read the plant's accelerometer bias and the stance as a tilt before, then
    reads level."""
    level = [0, 0, 0, 0, 4, 0, 0]
    boardsim.mav.mav.request_data_stream_send(*boardsim.target, mav.MAV_DATA_STREAM_EXTRA1, 4, 1)
    first = boardsim.recv("ATTITUDE", timeout=60.0)
    assert first is not None
    t0 = first.time_boot_ms
    before = level_error_deg(boardsim, t0 + 1_000, t0 + 3_000)
    # The mean at rest wants 3 simulated seconds still since boot: asked until it has them.
    deadline = time.monotonic() + 120.0
    while True:
        r = command(boardsim, mav.MAV_CMD_PREFLIGHT_CALIBRATION, level)
        if r != mav.MAV_RESULT_TEMPORARILY_REJECTED or time.monotonic() > deadline:
            break
        time.sleep(1.0)
    assert r == mav.MAV_RESULT_ACCEPTED, (r, boardsim.output()[-2000:])
    offsets = read_param_values(boardsim, [f"INS_ACCOFFS_{axis}" for axis in "XYZ"])
    # The plant's accelerometer bias and the stance on the gear: some offset, within the
    # parameter's +-3.5 m/s/s.
    assert any(o != 0.0 for o in offsets) and all(abs(o) < 3.5 for o in offsets), offsets
    # The attitude filter's tilt correction is slow (0.3 1/s): 15 simulated seconds, then the
    # mean over 5.
    now = boardsim.recv("ATTITUDE", timeout=30.0).time_boot_ms
    after = level_error_deg(boardsim, now + 15_000, now + 20_000)
    print(f"INS_ACCOFFS {offsets}; off level {before:.2f} deg before, {after:.2f} deg after")
    # 2.4 deg before, 0.33 after here (the SITL's test: 0.18): what is left is not traced
    # (autopilot/OPEN-WORK.md, Firmware (3)); first flight asks for about 1 deg.
    assert after < 0.5 and after < before / 3, (offsets, before, after)
