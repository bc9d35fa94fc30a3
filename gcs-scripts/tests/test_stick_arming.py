"""Rudder-stick arming (ARMING_RUDDER) against the real SITL, the sticks given as
RC_CHANNELS_OVERRIDE: throttle down and full right rudder held 3 s arms in QSTABILIZE, full left
disarms on the ground only with ARMING_RUDDER 2, as on ArduPlane."""

import time

import pytest

import gcslib
from gcslib import mavlink


def sticks(m, yaw_us, throttle_us=1000):
    """Roll, pitch and throttle as given, yaw (rudder) at ``yaw_us``; channels 5-8 released."""
    m.mav.rc_channels_override_send(m.target_system, m.target_component,
                                    1500, 1500, throttle_us, yaw_us, 0, 0, 0, 0)


def hold(m, yaw_us, wall_s, throttle_us=1000):
    """Send the sticks at 10 Hz for ``wall_s``; the last HEARTBEAT seen."""
    hb = None
    deadline = time.time() + wall_s
    while time.time() < deadline:
        sticks(m, yaw_us, throttle_us)
        gcslib.send_heartbeat(m)
        msg = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.1)
        if msg is not None and msg.get_srcSystem() == m.target_system:
            hb = msg
    return hb


def armed_after_gesture(m, yaw_us, tries, throttle_us=1000):
    """Hold the gesture (at 4x, 1.5 s wall = 6 s simulated, twice the hold time), then release
    it (one attempt per hold); the armed state after each hold, until it changes."""
    # The state before the first gesture (the first may already succeed).
    start = gcslib.is_armed(hold(m, 1500, 0.3, throttle_us))
    for _ in range(tries):
        armed = gcslib.is_armed(hold(m, yaw_us, 1.5, throttle_us))
        if armed != start:
            return armed
        hold(m, 1500, 0.3, throttle_us)
    return gcslib.is_armed(hold(m, 1500, 0.3, throttle_us))


@pytest.mark.timeout(150)
def test_rudder_arms_and_disarms(sitl):
    m = sitl.ground_station(4)
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60)
    assert gcslib.mode_name(m) == "QSTABILIZE"
    # No auto-disarm: an armed vehicle staying armed then means the gesture did nothing.
    gcslib.param_set(m, "DISARM_DELAY", 0)
    hb = hold(m, 1500, 1.0)
    assert not gcslib.is_armed(hb)
    # Throttle up: the gesture does nothing.
    assert not gcslib.is_armed(hold(m, 2000, 1.5, throttle_us=1300))
    hold(m, 1500, 0.3)
    # Full right, throttle down: armed (retried while the estimator settles the pre-arm checks).
    assert armed_after_gesture(m, 2000, tries=20), "rudder arming never armed"
    # Full left with the default ARMING_RUDDER 1: stays armed.
    assert gcslib.is_armed(hold(m, 1000, 1.5))
    hold(m, 1500, 0.3)
    gcslib.param_set(m, "ARMING_RUDDER", 2)
    assert not armed_after_gesture(m, 1000, tries=3), "ARMING_RUDDER 2 did not disarm"
