"""The fixed-wing flight the end-to-end tests of the wing's modes start from, and what they
share to steer and judge it: a SITL flying GUIDED on the wing, mode switches by name, the
sticks, distances on the ground. Used by test_fw_modes.py, test_fw_stick_modes.py,
test_qacro.py, test_sensor_faults.py and test_soaring.py."""

import math

import gcslib
from gcslib import mavlink

#: Stall speed of the plant, m/s (plant/MODEL.md).
STALL_M_S = 13.0
#: WP_LOITER_RAD's default, m (autopilot/src/params.rs).
LOITER_RAD_M = 60.0


def fly_fw(sitl_factory, **sitl_kw):
    """A SITL flying fixed-wing in GUIDED at 40 m, and its connection (``sitl_kw``: more
    arguments for the SITL, e.g. ``extra``)."""
    sitl = sitl_factory(speedup="50", **sitl_kw).start()
    m = sitl.ground_station(10)
    gcslib.guided_vtol_takeoff(m, 40)
    # Take-off complete (within 0.5 m of the height): in the air, so the transition is allowed.
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 90, cond=lambda g: g.relative_alt > 39_000)
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 30,
                    cond=lambda e: e.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR)
    r = gcslib.command(m, mavlink.MAV_CMD_DO_VTOL_TRANSITION, [mavlink.MAV_VTOL_STATE_FW])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 60,
                    cond=lambda e: e.vtol_state == mavlink.MAV_VTOL_STATE_FW)
    # Settled on the wing.
    gcslib.wait_msg(m, "VFR_HUD", 30, cond=lambda h: h.airspeed > STALL_M_S + 3)
    return sitl, m


def switch_to(m, name, number):
    """Switch by name as MAVProxy does; the HEARTBEAT then shows ArduPlane's ``number`` and
    pymavlink names it ``name``. Returns that HEARTBEAT."""
    gcslib.set_mode(m, name, timeout=10)
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert hb.custom_mode == number and gcslib.mode_name(m) == name, hb
    return hb


def sticks(roll_us=1500, pitch_us=1500):
    """RC channels 1-8 with the roll and pitch sticks as given, yaw centred and the throttle at
    its middle (the airspeed between AIRSPEED_MIN and AIRSPEED_MAX); channels 5-8 as they are
    (0: not sent; 8 is the mode switch)."""
    return [roll_us, pitch_us, 1500, 1500, 0, 0, 0, 0]


def fly_fw_in(sitl_factory, name, number):
    """``fly_fw`` with the sticks centred (``sticks()``), then switched to the mode ``name``
    (``switch_to``)."""
    sitl, m = fly_fw(sitl_factory)
    sitl.send_rc(sticks())
    switch_to(m, name, number)
    return sitl, m


def ne_m(lat0, lon0, lat, lon):
    """North, east of (lat, lon) from (lat0, lon0), degE7, m (flat earth: a few hundred m)."""
    r = 6_378_137.0
    n = math.radians((lat - lat0) * 1e-7) * r
    e = math.radians((lon - lon0) * 1e-7) * r * math.cos(math.radians(lat0 * 1e-7))
    return n, e
