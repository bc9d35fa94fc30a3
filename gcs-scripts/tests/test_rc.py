"""The SITL's simulated RC receiver, driven as ArduPilot SITL users drive theirs.

- MAVProxy's ``rc`` command (RC_CHANNELS_OVERRIDE with every other channel 0, "released"):
  ``rc 3 1800`` in QLOITER climbs and ``rc 3 1500`` holds, with no ``rc all 1500`` first,
  because released channels fall back to the receiver's idle sticks.
- The receiver's UDP input (ArduPilot SITL's 8 or 16 x u16 datagrams, the board simulator's
  too) moves the flight-mode switch and the sticks.
- ``--no-rc``: no receiver, RC loss from boot; an override of the four sticks is then the RC
  input, and its end is an RC loss.

Altitudes come from GLOBAL_POSITION_INT on a second (UDP) link. Paced at 4x: MAVProxy
repeats its override at 10 Hz wall, 0.4 s simulated, well within RC_OVERRIDE_TIME (3 s)."""

import threading
import time

import pytest

import gcslib
from clients import mavproxy
from gcslib import mavlink

SPEEDUP = "4"
QSTABILIZE, QHOVER, QLOITER = 17, 18, 19
RC_BIT = mavlink.MAV_SYS_STATUS_SENSOR_RC_RECEIVER


def rel_alt_m(m):
    return gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).relative_alt * 1e-3


def assert_holds(m, sim_s=5.0):
    """The climb stops (vertical speed under 0.2 m/s), then the height stays within 2.5 m for
    ``sim_s`` simulated seconds (timed by the messages' own boot time); still climbing at
    ``rc 3 1800``'s rate would be 7 m. Measured: 0.1 m with the release build; 1.8-3.1 m
    p-p oscillation with the debug build on a loaded machine (cause not found)."""
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 10, cond=lambda g: abs(g.vz) < 20)
    start_m, start_ms = g.relative_alt * 1e-3, g.time_boot_ms
    worst = 0.0
    while g.time_boot_ms < start_ms + sim_s * 1e3:
        g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
        worst = max(worst, abs(g.relative_alt * 1e-3 - start_m))
    assert worst < 2.5, (start_m, worst)


def watch(sitl):
    m = sitl.ground_station(10)
    return m


@pytest.mark.timeout(90)
def test_mavproxy_rc_3_climbs_and_holds_in_qloiter(sitl_factory, tmp_path):
    sitl = sitl_factory(speedup=SPEEDUP).start()
    m = watch(sitl)
    with mavproxy(sitl.tcp, tmp_path, "mode,arm,rc,cmdlong,misc", timeout=30) as (child, log):
        child.expect(r"QSTABILIZE> ")
        child.expect(r"GPS lock")
        # QLOITER needs a position estimate: MAVProxy repeats until it is there.
        for _ in range(20):
            child.sendline("mode QLOITER")
            if child.expect([r"QLOITER> ", r"DO_SET_MODE: FAILED"]) == 0:
                break
            time.sleep(0.5)
        # Armed once the estimates have had 10 simulated seconds (just after the AHRS
        # converges the height hold is not yet steady).
        gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30, cond=lambda g: g.time_boot_ms > 10_000)
        # The receiver's throttle is low: the throttle pre-arm check passes.
        for _ in range(20):
            child.sendline("arm throttle")
            if child.expect([r"COMPONENT_ARM_DISARM: ACCEPTED", r"ARM_DISARM: FAILED"]) == 0:
                break
            time.sleep(0.5)
        child.sendline("rc 3 1800")
        deadline = time.time() + 20
        while rel_alt_m(m) < 6.0:
            assert time.time() < deadline, "rc 3 1800 did not climb:\n" + "".join(log)[-2000:]
        child.sendline("rc 3 1500")
        assert_holds(m)
        hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
        assert gcslib.is_armed(hb) and hb.custom_mode == QLOITER
        # Channels 1, 2 and 4 are the receiver's centred sticks: no drift commanded.
        rc = gcslib.wait_msg(m, "RC_CHANNELS", 5)
        assert (rc.chan1_raw, rc.chan2_raw, rc.chan3_raw, rc.chan4_raw) == (1500, 1500, 1500, 1500)
        # Released: the receiver's low throttle; QLOITER descends.
        child.sendline("rc 3 0")
        top = rel_alt_m(m)
        deadline = time.time() + 10
        while rel_alt_m(m) > top - 2.0:
            assert time.time() < deadline, "rc 3 0 did not give the throttle back"


class Transmitter:
    """Sends the receiver's UDP datagrams at 50 Hz wall from a thread, as a joystick script."""

    def __init__(self, sitl):
        self.sitl = sitl
        self.channels = [1500, 1500, 1000, 1500, 1800, 1000, 1000, 1800]
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def run(self):
        while not self.stop.is_set():
            self.sitl.send_rc(self.channels)
            time.sleep(0.02)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join(2)


def wait_mode(m, number, timeout=5):
    return gcslib.wait_msg(m, "HEARTBEAT", timeout, cond=lambda h: h.custom_mode == number)


@pytest.mark.timeout(90)
def test_rc_udp_moves_the_mode_switch_and_the_sticks(sitl_factory):
    sitl = sitl_factory(speedup=SPEEDUP).start()
    m = watch(sitl)
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30)
    # Switch positions 2 and 3 (1231-1360, 1361-1490 us) to QLOITER and QHOVER.
    assert gcslib.param_set(m, "FLTMODE2", QLOITER) == QLOITER
    assert gcslib.param_set(m, "FLTMODE3", QHOVER) == QHOVER
    with Transmitter(sitl) as tx:
        rc = gcslib.wait_msg(m, "RC_CHANNELS", 5, cond=lambda c: c.chan8_raw == 1800)
        # The switch at 1800 since boot: noted, not acted on (the boot mode stays).
        assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == QSTABILIZE
        # QLOITER needs the position estimate: the switch is moved until it is accepted.
        deadline = time.time() + 30
        while True:
            tx.channels[7] = 1295
            try:
                wait_mode(m, QLOITER, 2)
                break
            except gcslib.GcsError:
                assert time.time() < deadline, "the switch never selected QLOITER"
                tx.channels[7] = 1800
                time.sleep(0.5)
        gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30, cond=lambda g: g.time_boot_ms > 10_000)
        gcslib.arm(m)
        tx.channels[2] = 1800
        deadline = time.time() + 20
        while rel_alt_m(m) < 5.0:
            assert time.time() < deadline, "the throttle stick did not climb"
        tx.channels[2] = 1500
        tx.channels[7] = 1425
        wait_mode(m, QHOVER)
        rc = gcslib.wait_msg(m, "RC_CHANNELS", 5)
        assert (rc.chan3_raw, rc.chan8_raw) == (1500, 1425)
    # The transmitter stops; the receiver holds its last values (ArduPilot SITL): no RC loss.
    time.sleep(1.0)
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert s.onboard_control_sensors_health & RC_BIT
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == QHOVER


@pytest.mark.timeout(60)
def test_no_rc_is_rc_loss_from_boot_and_overrides_alone_are_rc(sitl_factory):
    sitl = sitl_factory(speedup=SPEEDUP, rc=False).start()
    m = watch(sitl)
    s = gcslib.wait_msg(m, "SYS_STATUS", 10)
    assert not s.onboard_control_sensors_health & RC_BIT
    # Only the throttle overridden: roll, pitch and yaw go back to a receiver that is not
    # there, so this is no RC input.
    for _ in range(10):
        m.mav.rc_channels_override_send(m.target_system, m.target_component,
                                        0, 0, 1500, 0, 0, 0, 0, 0)
        time.sleep(0.05)
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert not s.onboard_control_sensors_health & RC_BIT
    # All four sticks: RC (MAVProxy after ``rc all 1500``).
    m.mav.rc_channels_override_send(m.target_system, m.target_component,
                                    1500, 1500, 1000, 1500, 1800, 0, 0, 0)
    rc = gcslib.wait_msg(m, "RC_CHANNELS", 5, cond=lambda c: c.chan5_raw == 1800)
    assert rc.chancount == 5 and rc.chan3_raw == 1000
    gcslib.wait_msg(m, "SYS_STATUS", 5, cond=lambda x: x.onboard_control_sensors_health & RC_BIT)
    # The overrides stop: RC loss after FS_SHORT_TIMEOUT (1.5 s simulated).
    lost = gcslib.wait_msg(m, "SYS_STATUS", 10,
                           cond=lambda x: not x.onboard_control_sensors_health & RC_BIT)
    assert lost.onboard_control_sensors_present & RC_BIT
