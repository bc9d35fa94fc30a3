"""VTOL transitions over MAVLink against the real SITL (lockstep, as fast as the CPU allows):
arm, VTOL take-off, MAV_CMD_DO_VTOL_TRANSITION to fixed-wing (EXTENDED_SYS_STATE goes
TRANSITION_TO_FW, then FW, at an airspeed above the stall), back to multicopter (TRANSITION_TO_MC,
MC, braked to a hover), land and disarm."""


import pytest

import gcslib
from gcslib import mavlink

#: Stall speed of the plant, m/s (plant/MODEL.md).
STALL_M_S = 13.0
FW = mavlink.MAV_VTOL_STATE_FW
MC = mavlink.MAV_VTOL_STATE_MC
TO_FW = mavlink.MAV_VTOL_STATE_TRANSITION_TO_FW
TO_MC = mavlink.MAV_VTOL_STATE_TRANSITION_TO_MC


def transition(m, state):
    return gcslib.command(m, mavlink.MAV_CMD_DO_VTOL_TRANSITION, [state])


def vtol_states_until(m, final, timeout):
    """The EXTENDED_SYS_STATE vtol_state sequence (changes only) until ``final``."""
    seen = []

    def note(e):
        if not seen or seen[-1] != e.vtol_state:
            seen.append(e.vtol_state)
        return e.vtol_state == final

    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", timeout, cond=note)
    return seen


@pytest.mark.timeout(120)
def test_forward_and_back_transition_then_land(sitl_factory):
    sitl = sitl_factory(speedup="50").start()
    m = sitl.ground_station(10)
    assert gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 10).vtol_state == MC
    # Disarmed on the ground: refused, not ignored.
    assert transition(m, FW) == mavlink.MAV_RESULT_DENIED
    gcslib.guided_vtol_takeoff(m, 30)
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 60,
                    cond=lambda e: e.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR)
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60, cond=lambda g: g.relative_alt > 29_000)

    assert transition(m, FW) == mavlink.MAV_RESULT_ACCEPTED
    seen = vtol_states_until(m, FW, 60)
    assert seen[0] in (MC, TO_FW) and TO_FW in seen and seen[-1] == FW, seen
    # Cruise: above the stall, altitude kept (GUIDED loiters in FW).
    hud = gcslib.wait_msg(m, "VFR_HUD", 10)
    for _ in range(50):
        hud = gcslib.wait_msg(m, "VFR_HUD", 10)
        assert hud.airspeed > STALL_M_S, hud
        assert hud.alt > 0 and gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).relative_alt > 20_000
    assert hud.groundspeed > STALL_M_S - 5

    assert transition(m, MC) == mavlink.MAV_RESULT_ACCEPTED
    seen = vtol_states_until(m, MC, 60)
    assert seen[0] in (FW, TO_MC) and TO_MC in seen and seen[-1] == MC, seen
    # Braked to a hover.
    gcslib.wait_msg(m, "VFR_HUD", 60, cond=lambda h: h.groundspeed < 1.0)
    assert transition(m, MC) == mavlink.MAV_RESULT_ACCEPTED, "already MC: nothing to do"

    assert gcslib.command(m, mavlink.MAV_CMD_NAV_VTOL_LAND) == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "HEARTBEAT", 90, cond=lambda hb: not gcslib.is_armed(hb))
    e = gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 10)
    assert e.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND and e.vtol_state == MC
