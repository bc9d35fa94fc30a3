"""The telemetry ground stations read (docs/platform.md) from the real SITL, decoded by pymavlink:
every message arrives with plausible content, HOME_POSITION follows a DO_SET_HOME at once,
SYSTEM_TIME carries the unix time, SYS_STATUS the loop load, RC_CHANNELS shows the simulated
receiver with RC_CHANNELS_OVERRIDE over it until the override lapses (RC loss: test_rc.py)."""

import time

import pytest

import gcslib
from gcslib import mavlink

STREAMED = ["HEARTBEAT", "SYS_STATUS", "ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED",
            "GPS_RAW_INT", "VFR_HUD", "EXTENDED_SYS_STATE", "SERVO_OUTPUT_RAW", "BATTERY_STATUS",
            "NAV_CONTROLLER_OUTPUT", "MISSION_CURRENT", "SYSTEM_TIME"]


def collect(m, types, wall_s):
    """The last message of each type seen within ``wall_s``."""
    got = {}
    deadline = time.time() + wall_s
    while time.time() < deadline and len(got) < len(types):
        msg = m.recv_match(type=types, blocking=True, timeout=0.5)
        if msg is not None and msg.get_srcSystem() == m.target_system:
            got[msg.get_type()] = msg
    return got


@pytest.mark.timeout(90)
def test_every_message_of_the_set_arrives_with_sane_content(sitl):
    m = sitl.ground_station(10)
    # A position first (the estimator converges in a few simulated seconds).
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60)
    got = collect(m, STREAMED, 20)
    assert sorted(got) == sorted(STREAMED), set(STREAMED) - set(got)

    assert got["HEARTBEAT"].autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert got["GPS_RAW_INT"].fix_type >= 3 and got["GPS_RAW_INT"].satellites_visible > 0
    assert abs(got["GPS_RAW_INT"].lat - g.lat) < 1000
    assert abs(got["ATTITUDE"].roll) < 0.2 and abs(got["ATTITUDE"].pitch) < 0.2
    assert got["EXTENDED_SYS_STATE"].landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
    assert got["EXTENDED_SYS_STATE"].vtol_state == mavlink.MAV_VTOL_STATE_MC
    # OUT1-8 as the board drives them: disarmed, the motors (OUT3-5) at Q_M_PWM_MIN.
    o = got["SERVO_OUTPUT_RAW"]
    assert (o.servo3_raw, o.servo4_raw, o.servo5_raw) == (1000, 1000, 1000), o
    assert 1000 <= o.servo1_raw <= 2000 and 1000 <= o.servo2_raw <= 2000, o
    s = got["SYS_STATUS"]
    assert 0 < s.load < 1000, s.load
    assert s.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_GPS
    assert s.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_GEOFENCE
    # Lockstep at 4x: the vehicle's unix time is wall time at start plus simulated time.
    t = got["SYSTEM_TIME"]
    assert abs(t.time_unix_usec * 1e-6 - time.time()) < 300, t.time_unix_usec
    assert got["MISSION_CURRENT"].seq == 0

    # HOME_POSITION: none before home; right after DO_SET_HOME (here), on this link.
    r = gcslib.command(m, mavlink.MAV_CMD_DO_SET_HOME, [1])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    h = gcslib.wait_msg(m, "HOME_POSITION", 2)
    assert abs(h.latitude - g.lat) < 2000 and abs(h.longitude - g.lon) < 2000

    # RC_CHANNELS from the simulated receiver (ArduPilot SITL's idle channels); RSSI unknown
    # (255). An override of channel 5 shows over the receiver and lapses after
    # RC_OVERRIDE_TIME (3 s simulated): the receiver's channel 5 again, and no RC loss.
    rc = gcslib.wait_msg(m, "RC_CHANNELS", 10)
    assert rc.chancount == 8 and rc.rssi == 255
    assert (rc.chan3_raw, rc.chan5_raw, rc.chan8_raw) == (1000, 1800, 1800)
    m.mav.rc_channels_override_send(m.target_system, m.target_component,
                                    0, 0, 0, 0, 1200, 0, 0, 0)
    gcslib.wait_msg(m, "RC_CHANNELS", 10, cond=lambda c: c.chan5_raw == 1200)
    gcslib.wait_msg(m, "RC_CHANNELS", 10, cond=lambda c: c.chan5_raw == 1800)
    rc_bit = mavlink.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert s.onboard_control_sensors_health & rc_bit

    # AUTOPILOT_VERSION by request; GET_MESSAGE_INTERVAL answered by MESSAGE_INTERVAL.
    assert gcslib.command(m, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, [1]) == \
        mavlink.MAV_RESULT_ACCEPTED
    v = gcslib.wait_msg(m, "AUTOPILOT_VERSION", 5)
    assert v.uid != 0 and v.flight_sw_version >> 24 == 0 and (v.flight_sw_version >> 16) & 255 == 1
    assert gcslib.command(m, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL,
                          [mavlink.MAVLINK_MSG_ID_ATTITUDE]) == mavlink.MAV_RESULT_ACCEPTED
    mi = gcslib.wait_msg(m, "MESSAGE_INTERVAL", 5)
    assert (mi.message_id, mi.interval_us) == (mavlink.MAVLINK_MSG_ID_ATTITUDE, 100_000)
