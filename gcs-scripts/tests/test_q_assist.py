"""Q-assist (ArduPlane Q_ASSIST_SPEED) against the real SITL: in FBWA the pilot cuts the
throttle and holds the nose up on the simulated receiver, so the airspeed bleeds off; the
vehicle says "Assist: airspeed low", EXTENDED_SYS_STATE goes TRANSITION_TO_FW (the rotors
tilted up and helping), the height holds, and with the throttle back it returns to FW. With
Q_ASSIST_SPEED -1 set over MAVLink the same glide gets no assistance."""

import math

import pytest

import gcslib
from gcslib import mavlink

FW = mavlink.MAV_VTOL_STATE_FW
TO_FW = mavlink.MAV_VTOL_STATE_TRANSITION_TO_FW
#: The receiver channels: roll, pitch, throttle, yaw; 0 keeps a channel as it is.
GLIDE_NOSE_UP = [1500, 1850, 1000, 1500, 0, 0, 0, 0]
CRUISE = [1500, 1500, 1700, 1500, 0, 0, 0, 0]


def fly_to_fw(sitl):
    m = sitl.ground_station(10)
    gcslib.guided_vtol_takeoff(m, 60)
    gcslib.wait_msg(m, "STATUSTEXT", 90, cond=lambda t: t.text == "Takeoff complete")
    assert gcslib.command(m, mavlink.MAV_CMD_DO_VTOL_TRANSITION, [FW]) == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 60, cond=lambda e: e.vtol_state == FW)
    sitl.send_rc(CRUISE)
    gcslib.set_mode(m, "FBWA")
    return m


def glide(m, sitl, secs):
    """Throttle cut, nose up for ``secs`` of vehicle time: the texts, VTOL states, the lowest
    height (m above home) and the lowest airspeed (VFR_HUD, EAS) seen."""
    sitl.send_rc(GLIDE_NOSE_UP)
    texts, states, low, slowest = [], [], math.inf, math.inf
    t0 = None

    def note(msg):
        nonlocal t0, low, slowest
        t = msg.time_boot_ms / 1000 if hasattr(msg, "time_boot_ms") else None
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg.get_type() == "EXTENDED_SYS_STATE":
            if not states or states[-1] != msg.vtol_state:
                states.append(msg.vtol_state)
        elif msg.get_type() == "VFR_HUD":
            slowest = min(slowest, msg.airspeed)
        elif msg.get_type() == "GLOBAL_POSITION_INT":
            low = min(low, msg.relative_alt / 1000)
            t0 = t if t0 is None else t0
            return t - t0 > secs
        return False

    gcslib.wait_msg(m, ["STATUSTEXT", "EXTENDED_SYS_STATE", "GLOBAL_POSITION_INT", "VFR_HUD"],
                    120, cond=note)
    return texts, states, low, slowest


@pytest.mark.timeout(240)
def test_a_slow_glide_gets_the_rotors_and_returns_to_fw(sitl_factory):
    sitl = sitl_factory(speedup="20").start()
    m = fly_to_fw(sitl)
    gcslib.wait_msg(m, "HEARTBEAT", 10)
    texts, states, low, _ = glide(m, sitl, 25)
    assert "Assist: airspeed low" in texts, texts
    assert TO_FW in states, states
    # Height held by the rotors: the glide without them loses about 24 m (scenario
    # cruise-assist), the assisted one a few.
    assert low > 50.0, f"lowest {low:.1f} m above home"
    sitl.send_rc(CRUISE)
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 60, cond=lambda e: e.vtol_state == FW)
    assert gcslib.mode_name(m) == "FBWA"


@pytest.mark.timeout(240)
def test_no_assistance_with_q_assist_speed_off(sitl_factory):
    sitl = sitl_factory(speedup="20").start()
    m = fly_to_fw(sitl)
    gcslib.param_set(m, "Q_ASSIST_SPEED", -1)
    texts, states, low, slowest = glide(m, sitl, 25)
    assert "Assist: airspeed low" not in texts, texts
    assert states in ([], [FW]), states
    # The glide did get slow enough for the default Q_ASSIST_SPEED (14 m/s) to have acted.
    assert slowest < 13.0, f"slowest {slowest:.1f} m/s"
