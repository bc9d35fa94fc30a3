"""QACRO (ArduPlane mode 23) over MAVLink against the real SITL: switched by name as MAVProxy's
``mode QACRO`` does, armed in it, taken off on the pilot's throttle, then flown on the sticks:
the roll stick is a roll rate (stick x Q_A_RATE_R_MAX), and with it centred the roll rate is
zero and the bank stays. QLAND brings it down."""

import math

import pytest

from fixed_wing import switch_to
import gcslib
from gcslib import mavlink

#: Roll stick, us, and the core's stick value for it (RC_DEADZONE 0.05 taken out of the
#: travel: autopilot/src/flight/rc.rs); Q_A_RATE_R_MAX, deg/s (autopilot/src/params.rs).
ROLL_US = 1640
STICK = (0.28 - 0.05) / 0.95
RATE_MAX_DEG_S = 90.0
#: Throttle sticks: Q_THR_MID (hover thrust), and a climb; low for arming.
HOVER_US = 1500
CLIMB_US = 1650
LOW_US = 1000
#: The roll rate against the stick's while it is out, share: the law within 10 % (the
#: in-process vtol-qacro), and the attitude filter's drag while banked, which has the aircraft
#: turn up to 40 % faster than the stick asks (autopilot/OPEN-WORK.md).
RATE_LOW, RATE_HIGH = 0.9, 1.4
#: Stick centred: the roll rate RMS, deg/s, and the bank's spread, deg, over 2 s after 0.5 s
#: (vtol-qacro's bounds).
HOLD_RMS_DEG_S = 5.0
HOLD_SPREAD_DEG = 4.0


def attitudes(m, secs):
    """ATTITUDE messages for ``secs`` of vehicle time."""
    return gcslib.messages_over(m, "ATTITUDE", secs)


def sticks(sitl, m, roll_us, throttle_us):
    """The sticks to the receiver; what is queued from before is dropped, so the vehicle time
    counted from here on starts with them (50 Hz ATTITUDE at 10x can queue up)."""
    sitl.send_rc([roll_us, 1500, throttle_us, 1500, 0, 0, 0, 0])
    while m.recv_match(blocking=False) is not None:
        pass


@pytest.mark.timeout(120)
def test_qacro_arms_flies_the_roll_rate_and_holds_the_bank_centred(sitl_factory):
    sitl = sitl_factory(speedup="10").start()
    m = sitl.ground_station(10)
    gcslib.set_message_interval(m, mavlink.MAVLINK_MSG_ID_ATTITUDE, 50)
    sticks(sitl, m, 1500, LOW_US)
    hb = switch_to(m, "QACRO", 23)
    # ArduPlane's flags for QACRO: manual input, no stabilisation flag.
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
    gcslib.arm(m)
    # The pilot's throttle takes it off; at Q_THR_MID it hovers.
    sticks(sitl, m, 1500, CLIMB_US)
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60, cond=lambda g: g.relative_alt > 15_000)
    sticks(sitl, m, 1500, HOVER_US)
    attitudes(m, 2)
    # Roll stick out: the roll rate follows stick x Q_A_RATE_R_MAX.
    sticks(sitl, m, ROLL_US, HOVER_US)
    attitudes(m, 0.3)
    out = attitudes(m, 0.5)
    rate = sum(math.degrees(a.rollspeed) for a in out) / len(out)
    want = STICK * RATE_MAX_DEG_S
    assert RATE_LOW * want < rate < RATE_HIGH * want, (rate, want)
    # Centred: no roll rate, the bank stays.
    sticks(sitl, m, 1500, HOVER_US)
    attitudes(m, 0.5)
    held = attitudes(m, 2)
    rms = math.sqrt(sum(math.degrees(a.rollspeed) ** 2 for a in held) / len(held))
    banks = [math.degrees(a.roll) for a in held]
    assert abs(banks[0]) > 8.0, banks[0]
    assert rms < HOLD_RMS_DEG_S, rms
    assert max(banks) - min(banks) < HOLD_SPREAD_DEG, [round(b, 1) for b in banks[::10]]
    print(f"QACRO roll rate {rate:.1f} deg/s for {want:.1f}; held bank {banks[0]:.1f} deg, "
          f"spread {max(banks) - min(banks):.1f} deg, rate RMS {rms:.1f} deg/s")
    # The opposite stick back to about level; still in the air in QACRO.
    sticks(sitl, m, 3000 - ROLL_US, HOVER_US)
    attitudes(m, 0.8)
    sticks(sitl, m, 1500, HOVER_US)
    level = attitudes(m, 2)[-1]
    assert abs(math.degrees(level.roll)) < 8.0, math.degrees(level.roll)
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == 23
    assert gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).relative_alt > 5_000
    # QLAND lands it and disarms.
    switch_to(m, "QLAND", 20)
    gcslib.wait_msg(m, "HEARTBEAT", 60, cond=lambda h: not gcslib.is_armed(h))
