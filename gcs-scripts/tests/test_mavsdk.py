"""MAVSDK-Python 4 (the ctypes API over libcmavsdk: ``mavsdk.asyncio``) against the real SITL on
``udpin://0.0.0.0:14540``: connects, reports GPS and home ok and armable, arms, takes off (the
battery under load as MAVSDK reads it), lands.

MAVSDK listens on 14540, where the SITL's second UDP output sends (as PX4 SITL's does)."""

import asyncio

import pytest

from clients import MAVSDK_PORT, first, mavsdk_system

async def fly(sitl):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.telemetry import LandedState

    async with mavsdk_system() as system:
        tel, act = TelemetryAsync(system), ActionAsync(system)
        health = await first(tel.subscribe_health(),
                             lambda h: h.is_global_position_ok and h.is_home_position_ok
                             and h.is_armable, 90)
        assert health.is_local_position_ok
        gps = await first(tel.subscribe_gps_info(), lambda g: g.num_satellites > 0, 10)
        assert gps.num_satellites >= 6
        home = await first(tel.subscribe_home(), lambda h: h.latitude_deg != 0, 10)
        assert abs(home.latitude_deg - 47.3977) < 0.01
        await act.set_takeoff_altitude(20.0)
        await act.arm()
        await first(tel.subscribe_armed(), lambda a: a, 10)
        await act.takeoff()
        pos = await first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 18.0, 120)
        assert pos.relative_altitude_m < 25.0
        # The pack as MAVSDK reads BATTERY_STATUS: 4S under hover load, charge being used.
        bat = await first(tel.subscribe_battery(), lambda b: b.capacity_consumed_ah > 0, 10)
        assert 14.0 < bat.voltage_v < 16.8 and bat.current_battery_a > 5.0, vars(bat)
        assert 90.0 <= bat.remaining_percent <= 100.0, vars(bat)
        await act.land()
        await first(tel.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, 120)
        await first(tel.subscribe_armed(), lambda a: not a, 60)


@pytest.mark.timeout(300)
def test_mavsdk_connects_arms_takes_off_and_lands(sitl_factory):
    sitl = sitl_factory(mavsdk_port=MAVSDK_PORT).start()
    asyncio.run(fly(sitl))
    assert sitl.proc.poll() is None
