#!/usr/bin/env python3
"""Take off and land with MAVSDK-Python 4 (the ``mavsdk.asyncio`` API over the bundled C++
library; no mavsdk_server). Listens where the SITL's second UDP output sends:

    python3 mavsdk_takeoff.py --alt 20"""

import argparse
import asyncio

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.telemetry import LandedState


async def until(gen, cond):
    async for x in gen:
        if cond(x):
            return x


async def run(url, alt_m, hold_s):
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as m:
        await m.add_any_connection(url)
        system = await m.first_autopilot(timeout_s=30)
        if system is None:
            raise SystemExit(f"no autopilot on {url}")
        tel, act = TelemetryAsync(system), ActionAsync(system)
        print("waiting for GPS, home and the pre-arm checks ...")
        await until(tel.subscribe_health(), lambda h: h.is_global_position_ok and h.is_home_position_ok and h.is_armable)
        await act.set_takeoff_altitude(alt_m)
        await act.arm()
        await act.takeoff()
        p = await until(tel.subscribe_position(), lambda p: p.relative_altitude_m > alt_m - 1.5)
        print(f"at {p.relative_altitude_m:.1f} m; holding {hold_s} s")
        await asyncio.sleep(hold_s)
        await act.land()
        await until(tel.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND)
        await until(tel.subscribe_armed(), lambda a: not a)
        print("landed and disarmed")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="udpin://0.0.0.0:14540")
    ap.add_argument("--alt", type=float, default=20.0)
    ap.add_argument("--hold", type=float, default=5.0, help="wall-clock seconds")
    a = ap.parse_args()
    asyncio.run(run(a.connect, a.alt, a.hold))


if __name__ == "__main__":
    main()
