"""ArduPlane's fixed-wing modes over MAVLink against the real SITL: from fixed-wing flight
(VTOL take-off, forward transition in GUIDED) pymavlink switches by name, as MAVProxy's
``mode LOITER`` does, and the HEARTBEAT and the flight show the mode."""

import math

import pytest

from fixed_wing import LOITER_RAD_M, STALL_M_S, fly_fw, fly_fw_in, ne_m, sticks, switch_to
import gcslib
from gcslib import mavlink


def positions(m, secs):
    """GLOBAL_POSITION_INT for ``secs`` of vehicle time: (t_s, lat_e7, lon_e7, rel_alt_m)."""
    out = []
    first = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 10)
    while True:
        g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 10)
        t = (g.time_boot_ms - first.time_boot_ms) / 1000.0
        out.append((t, g.lat, g.lon, g.relative_alt / 1000.0))
        if t >= secs:
            return out


@pytest.mark.timeout(240)
def test_loiter_circles_where_it_was_entered(sitl_factory):
    _, m = fly_fw(sitl_factory)
    entry = gcslib.set_mode_where(m, "LOITER")
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert hb.custom_mode == 12 and gcslib.mode_name(m) == "LOITER", hb
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
    # Out onto the circle, then three turns of 60 m at about 18 m/s.
    positions(m, 30)
    track = positions(m, 65)
    ne = [ne_m(entry.lat, entry.lon, la, lo) for _, la, lo, _ in track]
    # The circle's centre is the mean of whole turns of it: the entry point (the last position
    # streamed before the switch, at most a stream period of flight before it, at 18 m/s).
    cn = sum(n for n, _ in ne) / len(ne)
    ce = sum(e for _, e in ne) / len(ne)
    assert math.hypot(cn, ce) < 15.0, (cn, ce)
    radii = [math.hypot(n - cn, e - ce) for n, e in ne]
    assert all(abs(r - LOITER_RAD_M) < 12.0 for r in radii), (min(radii), max(radii))
    # Turned clockwise, at least twice round.
    swept = 0.0
    for (n0, e0), (n1, e1) in zip(ne, ne[1:]):
        d = math.atan2(e1 - ce, n1 - cn) - math.atan2(e0 - ce, n0 - cn)
        swept += math.degrees((d + math.pi) % (2 * math.pi) - math.pi)
    assert swept > 2 * 360.0, swept
    # The height it had when the mode was entered.
    alt0 = entry.relative_alt / 1000.0
    assert all(abs(a - alt0) < 4.0 for *_, a in track), (alt0, min(a for *_, a in track),
                                                         max(a for *_, a in track))
    # The navigator reports the distance to the loiter centre.
    nav = gcslib.wait_msg(m, "NAV_CONTROLLER_OUTPUT", 5)
    assert abs(nav.wp_dist - LOITER_RAD_M) < 12.0, nav
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == 12


def climb_m_s(track):
    """Mean climb rate over a GLOBAL_POSITION_INT track from ``positions``, m/s."""
    (t0, *_, a0), (t1, *_, a1) = track[0], track[-1]
    return (a1 - a0) / (t1 - t0)


@pytest.mark.timeout(240)
def test_fbwb_pitch_stick_is_a_climb_rate_and_centred_holds_the_height(sitl_factory):
    sitl, m = fly_fw_in(sitl_factory, "FBWB", 6)
    positions(m, 5)
    held = positions(m, 15)
    alt0 = held[0][3]
    assert all(abs(a - alt0) < 3.0 for *_, a in held), (alt0, [a for *_, a in held])
    # Full back: FBWB_CLIMB_RATE (2 m/s) once the climb is established.
    sitl.send_rc(sticks(pitch_us=2000))
    positions(m, 10)
    up = climb_m_s(positions(m, 10))
    assert abs(up - 2.0) < 0.4, up
    # Full forward: 2 m/s down.
    sitl.send_rc(sticks(pitch_us=1000))
    positions(m, 10)
    down = climb_m_s(positions(m, 10))
    assert abs(down + 2.0) < 0.4, down
    # Released: the height it had then, once the sink's overshoot has settled.
    sitl.send_rc(sticks())
    release = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).relative_alt / 1000.0
    positions(m, 12)
    after = positions(m, 15)
    assert all(abs(a - release) < 3.0 for *_, a in after), (release, [a for *_, a in after])
    hud = gcslib.wait_msg(m, "VFR_HUD", 5)
    assert hud.airspeed > STALL_M_S + 2, hud
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == 6


def courses(m, secs):
    """Ground courses (deg, from GLOBAL_POSITION_INT vx, vy) for ``secs`` of vehicle time."""
    return [math.degrees(math.atan2(g.vy, g.vx))
            for g in gcslib.messages_over(m, "GLOBAL_POSITION_INT", secs)]


def spread_deg(cs):
    """Largest difference of the courses ``cs`` from their first, deg."""
    return max(abs((c - cs[0] + 180.0) % 360.0 - 180.0) for c in cs)


@pytest.mark.timeout(240)
def test_cruise_holds_the_ground_course_with_the_roll_stick_centred(sitl_factory):
    sitl, m = fly_fw_in(sitl_factory, "CRUISE", 7)
    # GUIDED was circling when the mode came: once CRUISE's lock has stopped the turn, a
    # straight course.
    courses(m, 15)
    before = courses(m, 15)
    assert spread_deg(before) < 3.0, before
    # Half right stick for 6 s, released: the new course is held. The 6 s count from the
    # bank the stick gave (at 50x a loaded machine can leave older messages queued, and
    # counting through them released the stick early: 13 deg turned once).
    sitl.send_rc(sticks(roll_us=1750))
    gcslib.wait_msg(m, "ATTITUDE", 10, cond=lambda a: a.roll > math.radians(10))
    courses(m, 6)
    sitl.send_rc(sticks())
    courses(m, 10)
    after = courses(m, 20)
    assert spread_deg(after) < 3.0, after
    turned = (after[0] - before[-1]) % 360.0
    assert 20.0 < turned < 120.0, (before[-1], after[0])
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == 7


@pytest.mark.timeout(240)
def test_circle_banks_gently_and_holds_the_height(sitl_factory):
    _, m = fly_fw(sitl_factory)
    switch_to(m, "CIRCLE", 1)
    alt0 = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).relative_alt / 1000.0
    positions(m, 10)
    # ROLL_LIMIT_DEG (30) / 3, right; the height it had at the switch.
    rolls = [math.degrees(a.roll) for a in gcslib.messages_over(m, "ATTITUDE", 30, timeout=5)]
    mean = sum(rolls) / len(rolls)
    assert abs(mean - 10.0) < 1.0 and max(abs(r - mean) for r in rolls) < 3.0, (mean, rolls)
    track = positions(m, 30)
    assert all(abs(a - alt0) < 4.0 for *_, a in track), (alt0, [a for *_, a in track])
    assert gcslib.wait_msg(m, "HEARTBEAT", 5).custom_mode == 1


@pytest.mark.timeout(240)
def test_wind_is_learnt_on_the_wing_and_reported(sitl_factory):
    """WIND (ArduPilot's message, EXTRA3 stream): 6 m/s from the east in the plant, learnt in
    forward flight (autopilot/src/estimation/wind.rs) and reported as ArduPilot does: the
    direction it comes from, its speed."""
    _, m = fly_fw(sitl_factory, extra=["--plant-arg=--wind=0,-6,0"])
    first = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    # Its 5 s of learning and a few seconds of the low-pass.
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30,
                    cond=lambda g: g.time_boot_ms - first.time_boot_ms > 15_000)
    # Then a whole turn of GUIDED's loiter (about 27 s): the reading changes with the heading.
    # (WIND has no timestamp: the positions streamed beside it give the vehicle's time.)
    start, winds = None, []
    while True:
        msg = gcslib.wait_msg(m, ["WIND", "GLOBAL_POSITION_INT"], 10)
        if msg.get_type() == "WIND":
            winds.append(msg)
        elif start is None:
            start = msg.time_boot_ms
        elif msg.time_boot_ms - start >= 30_000:
            break
    assert len(winds) > 30, len(winds)
    speeds = [w.speed for w in winds]
    dirs = [((w.direction - 90.0) + 180.0) % 360.0 - 180.0 for w in winds]
    assert all(w.speed_z == 0.0 for w in winds)
    # Within 1 m/s and 10 deg all round the turn (a single reading at a fixed time would pass
    # or fail by the turn's phase where the reading swings with the heading).
    assert all(abs(v - 6.0) < 1.0 for v in speeds), (min(speeds), max(speeds))
    assert all(abs(d) < 10.0 for d in dirs), (min(dirs), max(dirs))
