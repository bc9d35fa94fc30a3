"""Flights of the release firmware in the board simulator, flown as a ground station and a
pilot fly a real APM 2.5: pymavlink over the simulated telemetry port (the mission protocol,
a GUIDED take-off and landing) and sticks over the simulated RC input (rudder arming, a
QHOVER climb by throttle stick, RC loss).

Every bound on the flight is in the firmware's own (simulated) time, read from the
time_boot_ms of its messages, and is what the autopilot must meet on a real board; the wall
clock only bounds how long the test waits for a simulator that runs below real time.

Run: python3 -m pytest firmware/tests/test_boardsim_flight.py (needs libsimavr-dev).
"""
import math
import pathlib
import socket
import struct
import sys
import threading
import time

import pytest
from conftest import booted, needs_simavr, require_fit
from pymavlink import mavutil
from test_boardsim import FIRST_HEARTBEAT_S, BoardSim, from_autopilot

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "gcs-scripts"))
import gcslib  # noqa: E402

mav = mavutil.mavlink

pytestmark = needs_simavr

# The slowest simulator speed (simulated s per wall s) the waits allow for: 0.2-0.35x was
# measured on two busy cores; below this a wait fails as "simulator too slow", not as a
# flight out of bounds.
MIN_SPEED = 0.08
# ArduPlane mode numbers (pymavlink's table for this vehicle).
QHOVER, QLAND, GUIDED = 18, 20, 15


class Flight:
    """The firmware's telemetry as a ground station follows it: the latest of each message,
    the firmware's clock (the newest time_boot_ms), and every STATUSTEXT."""

    def __init__(self, board):
        self.board = board
        self.m = board.mav
        self.m.target_system, self.m.target_component = board.target
        self.t_ms = 0
        self.last = {}
        self.texts = []
        self.last_hb_sent = 0.0

    def pump(self, wall_s=0.2):
        """Take the messages that arrive within about ``wall_s``; our HEARTBEAT once a second,
        as ground stations send it."""
        if time.monotonic() - self.last_hb_sent > 1.0:
            gcslib.send_heartbeat(self.m)
            self.last_hb_sent = time.monotonic()
        msg = self.m.recv_match(blocking=True, timeout=wall_s)
        while msg is not None:
            if from_autopilot(msg):
                kind = msg.get_type()
                self.last[kind] = msg
                t = getattr(msg, "time_boot_ms", None)
                if t is not None and kind != "SYSTEM_TIME":
                    self.t_ms = max(self.t_ms, t)
                if kind == "STATUSTEXT":
                    self.texts.append((self.t_ms, msg.text))
            msg = self.m.recv_match(blocking=False)

    def sync(self):
        """Wait for the firmware's clock (the first message with a time_boot_ms)."""
        wall_end = time.monotonic() + 30.0
        while self.t_ms == 0:
            assert time.monotonic() < wall_end, f"no time_boot_ms from the firmware\n{self.board.output()[-3000:]}"
            self.pump()

    @property
    def t_s(self):
        return self.t_ms * 1e-3

    def armed(self):
        hb = self.last.get("HEARTBEAT")
        return hb is not None and gcslib.is_armed(hb)

    def mode(self):
        hb = self.last.get("HEARTBEAT")
        return None if hb is None else hb.custom_mode

    def rel_alt_m(self):
        return self.last["GLOBAL_POSITION_INT"].relative_alt * 1e-3

    def wait(self, what, cond, within_s, each=None):
        """Pump until ``cond()`` holds; fail if the firmware's clock passes ``within_s``
        simulated seconds from now first (the flight's bound). ``each`` is called after every
        pump (to record worst errors). Returns the simulated seconds it took."""
        self.sync()
        t0 = self.t_ms
        wall_end = time.monotonic() + within_s / MIN_SPEED + 30.0
        while True:
            self.pump()
            if each is not None:
                each()
            if cond():
                return (self.t_ms - t0) * 1e-3
            if self.t_ms - t0 > within_s * 1000:
                pytest.fail(f"{what}: not within {within_s} s of flight (t={self.t_s:.1f} s); "
                            f"texts {self.texts[-8:]}\n{self.board.output()[-3000:]}")
            if time.monotonic() > wall_end:
                pytest.fail(f"{what}: simulator slower than {MIN_SPEED}x (t={self.t_s:.1f} s)\n"
                            f"{self.board.output()[-3000:]}")

    def fly_for(self, sim_s, each=None):
        """Follow the flight for ``sim_s`` simulated seconds."""
        self.sync()
        end = self.t_ms + sim_s * 1000
        self.wait(f"{sim_s} s of flight", lambda: self.t_ms >= end, sim_s + 1.0, each)

    def command(self, cmd, params=()):
        """COMMAND_LONG, resent until its COMMAND_ACK arrives; the result."""
        p = list(params) + [0.0] * (7 - len(params))
        for _ in range(5):
            self.m.mav.command_long_send(*self.board.target, cmd, 0, *p)
            deadline = time.monotonic() + 1.0 / MIN_SPEED
            while time.monotonic() < deadline:
                self.pump()
                ack = self.last.pop("COMMAND_ACK", None)
                if ack is not None and ack.command == cmd:
                    return ack.result
        pytest.fail(f"no COMMAND_ACK for command {cmd}\n{self.board.output()[-3000:]}")

    def set_param(self, name, value):
        """PARAM_SET, resent until the PARAM_VALUE that echoes it arrives with the value."""
        for _ in range(5):
            self.m.mav.param_set_send(*self.board.target, name.encode(), value, mav.MAV_PARAM_TYPE_REAL32)
            deadline = time.monotonic() + 1.0 / MIN_SPEED
            while time.monotonic() < deadline:
                self.pump()
                echo = self.last.pop("PARAM_VALUE", None)
                if echo is not None and echo.param_id == name:
                    assert echo.param_value == pytest.approx(value), (name, value, echo)
                    return
        pytest.fail(f"no PARAM_VALUE for {name}\n{self.board.output()[-3000:]}")

    def set_mode(self, number, within_s):
        """DO_SET_MODE until accepted (a mode needing the position estimate is refused until
        the estimator has it) and shown in the HEARTBEAT."""
        def accepted():
            r = self.command(mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number])
            assert r in (mav.MAV_RESULT_ACCEPTED, mav.MAV_RESULT_FAILED,
                         mav.MAV_RESULT_TEMPORARILY_REJECTED), f"mode {number}: result {r}"
            return r == mav.MAV_RESULT_ACCEPTED
        self.wait(f"mode {number} accepted", accepted, within_s)
        self.wait(f"mode {number} in the HEARTBEAT", lambda: self.mode() == number, 3.0)

    def request_position(self, rate_hz):
        self.m.mav.request_data_stream_send(*self.board.target, mav.MAV_DATA_STREAM_POSITION, rate_hz, 1)
        self.wait("GLOBAL_POSITION_INT", lambda: "GLOBAL_POSITION_INT" in self.last, 5.0)

    def prearm_ok(self):
        s = self.last.get("SYS_STATUS")
        bit = mav.MAV_SYS_STATUS_PREARM_CHECK
        return s is not None and bool(s.onboard_control_sensors_health & bit)


# From power-up to a vehicle that can be armed (sensors found, attitude and position estimate
# settled, GPS fix): ArduPilot boards are ready within about half a minute outdoors.
READY_S = 30.0


@pytest.fixture
def flight(boardsim_exe, firmware_elf, tmp_path):
    require_fit(firmware_elf)
    with booted(BoardSim(boardsim_exe, firmware_elf, tmp_path), FIRST_HEARTBEAT_S, from_autopilot) as b:
        f = Flight(b)
        f.request_position(5)
        yield f


def test_mission_upload_read_back_and_kept_in_the_eeprom(boardsim_exe, firmware_elf, tmp_path):
    """The MAVLink mission protocol over the telemetry port: the hover-box mission uploaded
    item by item (MISSION_REQUEST_INT), accepted, read back identical, and still there after
    a restart (the simulated EEPROM keeps it, as the board's does over a power cycle)."""
    require_fit(firmware_elf)
    items = gcslib.load_mission(REPO / "gcs-scripts" / "missions" / "hover-box.plan")
    with booted(BoardSim(boardsim_exe, firmware_elf, tmp_path), FIRST_HEARTBEAT_S, from_autopilot) as b:
        b.mav.target_system, b.mav.target_component = b.target
        assert gcslib.mission_upload(b.mav, items, timeout=120.0) == mav.MAV_MISSION_ACCEPTED, b.output()
        got = gcslib.mission_download(b.mav, timeout=120.0, count_timeout=30.0)
        # Item 0 is home (the vehicle's own, as on ArduPilot); the rest comes back as sent.
        assert [i.key() for i in got[1:]] == [i.key() for i in items[1:]]
        # The simulator writes the EEPROM image through every simulated second.
        Flight(b).fly_for(2.0)
    restarted = BoardSim(boardsim_exe, firmware_elf, tmp_path, wipe=False)
    with booted(restarted, FIRST_HEARTBEAT_S, from_autopilot) as b:
        b.mav.target_system, b.mav.target_component = b.target
        again = gcslib.mission_download(b.mav, timeout=120.0, count_timeout=30.0)
        assert [i.key() for i in again[1:]] == [i.key() for i in items[1:]], "mission lost in a restart"


def distance_m(a, b):
    return gcslib.distance_m(a.lat, a.lon, b.lat, b.lon)


def test_guided_takeoff_hold_and_land(flight):
    """As a ground station flies an ArduPlane QuadPlane: GUIDED, arm, NAV_TAKEOFF to 10 m,
    hold, NAV_LAND (QLAND), touch down where it took off and disarm by itself."""
    f = flight
    f.set_mode(GUIDED, READY_S)
    f.wait("armed", lambda: f.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, [1]) == mav.MAV_RESULT_ACCEPTED,
           READY_S)
    f.wait("armed in the HEARTBEAT", f.armed, 3.0)
    start = f.last["GLOBAL_POSITION_INT"]
    assert abs(f.rel_alt_m()) < 1.0, f.rel_alt_m()
    r = f.command(mav.MAV_CMD_NAV_TAKEOFF, [0, 0, 0, math.nan, math.nan, math.nan, 10.0])
    assert r == mav.MAV_RESULT_ACCEPTED, r
    # Q_WP_SPEED_UP 2 m/s: 5 s to 10 m; three times that is the bound.
    f.wait("take-off to 9.5 m", lambda: f.rel_alt_m() > 9.5, 15.0)
    worst = {"alt": 0.0, "drift": 0.0}

    def track():
        g = f.last["GLOBAL_POSITION_INT"]
        worst["alt"] = max(worst["alt"], abs(g.relative_alt * 1e-3 - 10.0))
        worst["drift"] = max(worst["drift"], distance_m(start, g))

    f.fly_for(5.0, track)
    # The SITL's hover bounds (gcs-scripts/tests/test_pymavlink.py): +-2 m, 3 m.
    assert worst["alt"] < 2.0 and worst["drift"] < 3.0, worst
    assert f.armed() and f.mode() == GUIDED
    assert f.command(mav.MAV_CMD_NAV_LAND) == mav.MAV_RESULT_ACCEPTED
    f.wait("QLAND", lambda: f.mode() == QLAND, 2.0)
    # QLAND from 10 m: 4 m at Q_WP_SPEED_DN 1.5 m/s, 6 m at Q_LAND_SPEED 0.5 m/s, LAND_DET_TIME
    # 1.5 s: 17 s; the bound leaves 10 s for the spool-down and the estimate.
    took = f.wait("landed and disarmed", lambda: not f.armed(), 27.0)
    end = f.last["GLOBAL_POSITION_INT"]
    assert abs(f.rel_alt_m()) < 1.0, f.rel_alt_m()
    assert distance_m(start, end) < 3.0, distance_m(start, end)
    said = [t for _, t in f.texts]
    assert "Land complete" in said and "Disarming: landed" in said, said
    print(f"landed in {took:.1f} s, {distance_m(start, end):.2f} m from take-off; hover: {worst}")


class RcTransmitter:
    """The pilot's transmitter on the simulator's RC port: 8 channels as little-endian u16
    microseconds, every 20 ms of wall time from a thread of its own (the simulator's receiver
    times out after 0.5 simulated seconds without a packet), until ``off``. ``layout`` is the
    radio as the pilot set it up: for each stick its channel (1-8), pulse range and whether
    the transmitter reverses it; the sticks are given as ArduPilot reads them after its radio
    calibration (1000 low or left, 1500 centre, 2000 high or right)."""

    PERIOD_S = 0.02
    # ArduPilot's default order (roll, pitch, throttle, yaw on 1-4), 1000-2000 us.
    DEFAULT = {"roll": (1, 1000, 2000, False), "pitch": (2, 1000, 2000, False),
               "throttle": (3, 1000, 2000, False), "yaw": (4, 1000, 2000, False)}

    def __init__(self, port, layout=None):
        self.addr = ("127.0.0.1", port)
        self.layout = layout or self.DEFAULT
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.channels = [1500] * 8
        self.sticks()
        self.on = True
        self.stopped = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        while not self.stopped.wait(self.PERIOD_S):
            if self.on:
                self.sock.sendto(struct.pack("<8H", *self.channels), self.addr)

    def pulse_us(self, stick, value):
        """The pulse the transmitter sends on ``stick``'s channel for a stick at ``value``."""
        _, lo, hi, reversed_ = self.layout[stick]
        x = (value - 1000) / 1000.0
        if reversed_:
            x = 1.0 - x
        return round(lo + x * (hi - lo))

    def sticks(self, roll=1500, pitch=1500, throttle=1000, yaw=1500):
        for stick, value in (("roll", roll), ("pitch", pitch), ("throttle", throttle), ("yaw", yaw)):
            self.channels[self.layout[stick][0] - 1] = self.pulse_us(stick, value)

    def off(self):
        self.on = False

    def close(self):
        self.stopped.set()
        self.thread.join(timeout=2)
        self.sock.close()


# A mode-1 radio (throttle on the right stick, channel 2; pitch on channel 3), its throttle
# range 1100-1900 us as many transmitters give, and the rudder reversed in the transmitter:
# nothing of ArduPilot's defaults, so the sticks read right only through the RCMAP_* and
# RCn_* parameters the ground station's radio calibration writes.
MODE1_LAYOUT = {"roll": (1, 1000, 2000, False), "pitch": (3, 1000, 2000, False),
                "throttle": (2, 1100, 1900, False), "yaw": (4, 1000, 2000, True)}
MODE1_CALIBRATION = {"RCMAP_PITCH": 3, "RCMAP_THROTTLE": 2,
                     "RC2_MIN": 1100, "RC2_MAX": 1900, "RC2_TRIM": 1500, "RC4_REVERSED": 1}


@pytest.fixture
def rc(flight):
    tx = RcTransmitter(flight.board.rc, MODE1_LAYOUT)
    yield tx
    tx.close()


def test_rudder_arming_throttle_climb_and_rc_loss_lands(flight, rc):
    """A pilot's flight on the RC input, through a radio calibration of its own: QHOVER, rudder full right with the throttle down for
    3 s arms, throttle up climbs, centred holds; then the transmitter goes silent and the
    firmware does what the core does in SITL for RC loss in a hover mode
    (`autopilot/src/failsafe/rc.rs`): "RC failsafe" after FS_SHORT_TIMEOUT, QLAND after
    FS_LONG_TIMEOUT, land and disarm. The radio is not ArduPilot's default (``MODE1_LAYOUT``):
    the ground station writes its calibration first, as after a radio calibration."""
    f = flight
    for name, value in MODE1_CALIBRATION.items():
        f.set_param(name, value)
    f.wait("RC_CHANNELS from the transmitter",
           lambda: (c := f.last.get("RC_CHANNELS")) is not None and c.chan2_raw == 1100
           and c.chan4_raw == 1500, 5.0)
    f.set_mode(QHOVER, READY_S)
    f.wait("pre-arm checks pass", f.prearm_ok, READY_S)
    assert not f.armed()
    rc.sticks(yaw=2000)
    took = f.wait("armed by rudder", f.armed, 6.0)
    # ArduPlane's hold is 3 s; the HEARTBEAT comes at 1 Hz and the RC path adds a PPM frame
    # and the 10 Hz tick, so the arm shows 3-4.5 s after the stick went over.
    assert 2.8 <= took <= 4.5, took
    assert f.mode() == QHOVER
    rc.sticks(throttle=1900)
    # Full-stick climb Q_PILOT_SPD_UP 2.5 m/s; the stick at 90 % of its travel (1820 us on
    # this radio) is 79 % of it, 2 m/s: 3 s to 6 m.
    climb_s = f.wait("climb to 6 m by throttle stick", lambda: f.rel_alt_m() > 6.0, 8.0)
    rc.sticks(throttle=1500)
    f.fly_for(1.5)  # the climb stops
    held = f.rel_alt_m()
    worst = {"alt": 0.0}
    f.fly_for(3.0, lambda: worst.update(alt=max(worst["alt"], abs(f.rel_alt_m() - held))))
    assert worst["alt"] < 1.0, (held, worst)
    assert f.mode() == QHOVER and f.armed()

    rc.off()
    lost_at = f.t_ms
    f.wait("RC failsafe warning", lambda: any(t == "RC failsafe" for _, t in f.texts), 4.0)
    # FS_LONG_TIMEOUT 5 s after the last valid frame (the receiver's 0.5 s and the board's
    # 0.2 s timeouts come before the core's clock starts on its own RC timeout: the core
    # counts from the last frame it got).
    f.wait("QLAND on RC loss", lambda: f.mode() == QLAND, 8.0)
    qland_s = (f.t_ms - lost_at) * 1e-3
    assert any(t == "RC failsafe: QLAND" for _, t in f.texts), f.texts
    assert qland_s >= 5.0, "failsafe action before FS_LONG_TIMEOUT"
    top = f.rel_alt_m()
    # QLAND from about 7 m: 1 m at 1.5 m/s, 6 m at 0.5 m/s, LAND_DET_TIME 1.5 s: about 15 s.
    land_s = f.wait("landed and disarmed after RC loss", lambda: not f.armed(), 25.0)
    assert abs(f.rel_alt_m()) < 1.0 and top > 5.0, (top, f.rel_alt_m())
    assert "Disarming: landed" in [t for _, t in f.texts], f.texts
    print(f"armed {took:.1f} s after the rudder, 6 m in {climb_s:.1f} s, hold {worst['alt']:.2f} m, "
          f"QLAND {qland_s:.1f} s after the transmitter went off, landed from {top:.1f} m in {land_s:.1f} s")
