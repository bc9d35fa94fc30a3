"""VTOL flight driven by MAVSDK-Python 4 (``mavsdk.asyncio``) on ``udpin://0.0.0.0:14540``,
against the real SITL in lockstep (``--speedup max``):

1. ``action``: arm, VTOL take-off, ``transition_to_fixedwing()`` (MAVSDK's
   DO_VTOL_TRANSITION; telemetry's ``vtol_state`` goes TRANSITION_TO_FW then FW, the
   ``fixedwing_metrics`` airspeed above the stall), ``transition_to_multicopter()`` (back to
   MC, braked), land, disarmed on the ground.
2. ``mission_raw``: gcs-scripts/missions/vtol-survey.plan imported with MAVSDK's own
   QGroundControl importer, uploaded, read back, started; flown unattended to the landing
   (VTOL take-off, transition, the four FW legs, VTOL landing from FW), every item reached.

MAVSDK listens on 14540, where the SITL's second UDP output sends (as PX4 SITL's does); its
heartbeat is the vehicle's only GCS (FS_GCS_ENABL is 0 by default, so wall-clock heartbeats
against simulated time do not matter)."""

import asyncio

import pytest

from clients import MAVSDK_PORT, first, mavsdk_system
from sitl import REPO

#: Stall speed of the plant, m/s (plant/MODEL.md).
STALL_M_S = 13.0
SURVEY = REPO / "gcs-scripts" / "missions" / "vtol-survey.plan"


async def vtol_states_until(tel, final, timeout):
    """The telemetry vtol_state sequence (changes only) until ``final``."""
    seen = []

    def note(s):
        if not seen or seen[-1] != s:
            seen.append(s)
        return s == final

    await first(tel.subscribe_vtol_state(), note, timeout)
    return seen


async def ready(tel):
    from mavsdk.plugins.telemetry import VtolState

    await first(tel.subscribe_health(), lambda h: h.is_global_position_ok
                and h.is_home_position_ok and h.is_armable, 60)
    assert await first(tel.subscribe_vtol_state(), lambda s: True, 10) == VtolState.MC


async def fly_transitions():
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.telemetry import LandedState, VtolState

    async with mavsdk_system() as system:
        tel, act = TelemetryAsync(system), ActionAsync(system)
        await ready(tel)
        await act.set_takeoff_altitude(30.0)
        await act.arm()
        await first(tel.subscribe_armed(), lambda a: a, 10)
        await act.takeoff()
        await first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 28.0, 60)
        await first(tel.subscribe_landed_state(), lambda s: s == LandedState.IN_AIR, 30)

        await act.transition_to_fixedwing()
        seen = await vtol_states_until(tel, VtolState.FW, 60)
        assert VtolState.TRANSITION_TO_FW in seen and seen[-1] == VtolState.FW, seen
        # Cruise (GUIDED loiters in FW): above the stall for 5 s of samples, height kept.
        fw = await first(tel.subscribe_fixedwing_metrics(), lambda f: True, 10)
        for _ in range(20):
            fw = await first(tel.subscribe_fixedwing_metrics(), lambda f: True, 10)
            assert fw.airspeed_m_s > STALL_M_S, vars(fw)
            pos = await first(tel.subscribe_position(), lambda p: True, 10)
            assert pos.relative_altitude_m > 20.0, vars(pos)
        assert fw.groundspeed_m_s > STALL_M_S - 5, vars(fw)
        # Already FW: MAVSDK's documented "succeeds if already in fixed-wing".
        await act.transition_to_fixedwing()

        await act.transition_to_multicopter()
        seen = await vtol_states_until(tel, VtolState.MC, 60)
        assert VtolState.TRANSITION_TO_MC in seen and seen[-1] == VtolState.MC, seen
        await first(tel.subscribe_fixedwing_metrics(), lambda f: f.groundspeed_m_s < 1.0, 60)

        await act.land()
        await first(tel.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, 120)
        await first(tel.subscribe_armed(), lambda a: not a, 60)
        assert await first(tel.subscribe_vtol_state(), lambda s: True, 10) == VtolState.MC


async def fly_survey():
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.telemetry import FlightMode, VtolState

    async with mavsdk_system() as system:
        tel, act, mis = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        await ready(tel)
        plan = await mis.import_qgroundcontrol_mission(str(SURVEY))
        items = plan.mission_items
        # MAVSDK puts the plan's home first for ArduPilot; the eight items follow.
        commands = [i.command for i in items]
        assert commands[-8:] == [84, 3000, 178, 16, 16, 16, 16, 85], commands
        await mis.upload_mission(items)
        got = await mis.download_mission()
        assert [i.command for i in got][1:] == commands[1:]
        total = len(items)

        await act.arm()
        await mis.start_mission()
        await first(tel.subscribe_flight_mode(), lambda f: f == FlightMode.MISSION, 10)
        # The FW legs: the survey's first waypoint (item 4) is flown in FW above the stall.
        await vtol_states_until(tel, VtolState.FW, 90)
        prog = await first(mis.subscribe_mission_progress(), lambda p: p.current >= 4, 60)
        assert prog.total == total, vars(prog)
        fw = await first(tel.subscribe_fixedwing_metrics(), lambda f: True, 10)
        assert fw.airspeed_m_s > STALL_M_S, vars(fw)
        # Back to hover for the VTOL landing (item 8) and down.
        await vtol_states_until(tel, VtolState.MC, 120)
        await first(tel.subscribe_armed(), lambda a: not a, 120)
        # MAVSDK counts the last item reached (MISSION_ITEM_REACHED 8) as current == total.
        await first(mis.subscribe_mission_progress(), lambda p: p.current == total, 10)
        assert await mis.is_mission_finished()
        pos = await first(tel.subscribe_position(), lambda p: True, 10)
        assert abs(pos.relative_altitude_m) < 1.5, vars(pos)


@pytest.mark.timeout(90)
def test_mavsdk_transitions_to_fixed_wing_and_back(sitl_factory):
    sitl = sitl_factory(speedup="max", mavsdk_port=MAVSDK_PORT).start()
    asyncio.run(fly_transitions())
    assert sitl.proc.poll() is None
    log = sitl.log()
    assert "Transition done" in log and "Back transition done" in log, log[-2000:]


@pytest.mark.timeout(90)
def test_mavsdk_survey_mission_raw_upload_and_flight(sitl_factory):
    sitl = sitl_factory(speedup="max", mavsdk_port=MAVSDK_PORT).start()
    asyncio.run(fly_survey())
    assert sitl.proc.poll() is None
