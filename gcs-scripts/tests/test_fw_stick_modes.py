"""ArduPlane's pilot attitude modes and TAKEOFF over MAVLink against the real SITL: FBWA (the
roll stick is a bank angle), STABILIZE (the stick is aileron, the levelling added) and ACRO
(the stick is a roll rate, the bank held with it centred) flown on the same stick, switched by
name as MAVProxy's ``mode ACRO`` does; TAKEOFF from the ground to its loiter."""

import math

import pytest

from fixed_wing import LOITER_RAD_M, STALL_M_S, fly_fw, ne_m, switch_to
import gcslib
from gcslib import mavlink

#: The roll stick of the attitude phases, us, and the core's stick value for it (RC_DEADZONE
#: 0.05 taken out of the travel: autopilot/src/flight/rc.rs).
ROLL_US = 1650
STICK = (0.3 - 0.05) / 0.95
#: ROLL_LIMIT_DEG, ACRO_ROLL_RATE defaults (autopilot/src/params.rs).
ROLL_LIMIT_DEG = 30.0
ACRO_ROLL_RATE = 180.0
#: Throttle stick for the attitude modes, us (a little above the cruise trim, 0.38, so the
#: turns at 40 m do not sink far).
THROTTLE_US = 1600


def rolls(m, secs):
    """ATTITUDE roll (deg) for ``secs`` of vehicle time."""
    return [math.degrees(a.roll) for a in gcslib.messages_over(m, "ATTITUDE", secs)]


def sticks(sitl, roll_us):
    sitl.send_rc([roll_us, 1500, THROTTLE_US, 1500, 0, 0, 0, 0])


@pytest.mark.timeout(240)
def test_fbwa_stabilize_and_acro_fly_the_roll_stick_as_arduplane(sitl_factory):
    sitl, m = fly_fw(sitl_factory)
    sticks(sitl, 1500)
    switch_to(m, "FBWA", 5)
    rolls(m, 3)
    # FBWA: the stick is a bank angle, stick x ROLL_LIMIT_DEG (7.9 deg).
    sticks(sitl, ROLL_US)
    rolls(m, 5)
    held = rolls(m, 2)
    fbwa = sum(held) / len(held)
    assert abs(fbwa - STICK * ROLL_LIMIT_DEG) < 2.5, fbwa
    sticks(sitl, 1500)
    rolls(m, 6)
    assert abs(rolls(m, 1)[-1]) < 3.0
    # STABILIZE: the same stick is aileron; only the fading levelling holds the bank back.
    switch_to(m, "STABILIZE", 2)
    sticks(sitl, ROLL_US)
    rolls(m, 5)
    held = rolls(m, 2)
    stab = sum(held) / len(held)
    assert stab > fbwa + 5.0, (stab, fbwa)
    sticks(sitl, 1500)
    rolls(m, 6)
    assert abs(rolls(m, 1)[-1]) < 3.0
    # ACRO: the stick rolls at stick x ACRO_ROLL_RATE; released, the bank stays.
    switch_to(m, "ACRO", 4)
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    before = rolls(m, 1)[-1]
    sticks(sitl, ROLL_US)
    turned = rolls(m, 1)
    rate = (turned[-1] - before) / 1.0
    assert 0.4 * STICK * ACRO_ROLL_RATE < rate < 1.3 * STICK * ACRO_ROLL_RATE, rate
    sticks(sitl, 1500)
    rolls(m, 1)
    held = rolls(m, 4)
    assert abs(held[0]) > 15.0, held[0]
    assert max(held) - min(held) < 3.0, [round(r, 1) for r in held[::5]]
    # Back to level on the stick, FBWA again; still flying.
    sticks(sitl, 3000 - ROLL_US)
    rolls(m, 1)
    sticks(sitl, 1500)
    switch_to(m, "FBWA", 5)
    rolls(m, 5)
    assert abs(rolls(m, 1)[-1]) < 3.0
    hud = gcslib.wait_msg(m, "VFR_HUD", 5)
    assert hud.airspeed > STALL_M_S + 2 and hud.alt > 0, hud


@pytest.mark.timeout(240)
def test_takeoff_mode_climbs_transitions_and_loiters_ahead(sitl_factory):
    sitl = sitl_factory(speedup="50").start()
    m = sitl.ground_station(10)
    gcslib.param_set(m, "TKOFF_ALT", 20.0)
    gcslib.set_mode(m, "TAKEOFF")
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == 13
    home = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    yaw = gcslib.wait_msg(m, "ATTITUDE", 5).yaw
    gcslib.arm(m)
    # Straight up in hover (MC) to TKOFF_ALT, then the forward transition.
    climb = []
    e = None
    while True:
        g = gcslib.wait_msg(m, ["GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE"], 60)
        if g.get_type() == "EXTENDED_SYS_STATE":
            if g.vtol_state != mavlink.MAV_VTOL_STATE_MC:
                e = g
                break
        else:
            climb.append(g)
    assert e is not None
    drift = max(math.hypot(*ne_m(home.lat, home.lon, g.lat, g.lon)) for g in climb)
    assert drift < 4.0, drift
    assert abs(climb[-1].relative_alt / 1000.0 - 20.0) < 1.5, climb[-1].relative_alt
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 30,
                    cond=lambda s: s.vtol_state == mavlink.MAV_VTOL_STATE_FW)
    # The loiter about the point TKOFF_DIST (200 m) ahead along the heading it stood at.
    cn, ce = 200.0 * math.cos(yaw), 200.0 * math.sin(yaw)
    # Out to the circle and settled on it (in process: 40 s after the transition).
    first = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60,
                    cond=lambda g: g.time_boot_ms - first.time_boot_ms > 40_000)
    nav = gcslib.wait_msg(m, "NAV_CONTROLLER_OUTPUT", 5)
    assert abs(nav.wp_dist - LOITER_RAD_M) < 15.0, nav
    first = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    while True:
        g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
        n, e_ = ne_m(home.lat, home.lon, g.lat, g.lon)
        assert abs(math.hypot(n - cn, e_ - ce) - LOITER_RAD_M) < 15.0, (n, e_)
        assert abs(g.relative_alt / 1000.0 - 20.0) < 5.0, g.relative_alt
        if g.time_boot_ms - first.time_boot_ms > 20_000:
            break
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == 13
