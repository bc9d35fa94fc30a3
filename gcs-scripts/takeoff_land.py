#!/usr/bin/env python3
"""VTOL take-off to an altitude, hold, land, disarm (GUIDED + NAV_VTOL_TAKEOFF, as ArduPlane).

    python3 takeoff_land.py --alt 20 --hold 10"""

import argparse
import sys
import time

import gcslib
from gcslib import mavlink


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="udpin:0.0.0.0:14550")
    ap.add_argument("--alt", type=float, default=20.0, help="take-off altitude above home, m")
    ap.add_argument("--hold", type=float, default=10.0, help="hover time at altitude, s (vehicle clock)")
    a = ap.parse_args()

    m = gcslib.connect(a.connect)
    gcslib.request_streams(m, 4)
    gcslib.set_mode(m, "GUIDED")
    gcslib.arm(m)
    r = gcslib.vtol_takeoff(m, a.alt)
    if r != mavlink.MAV_RESULT_ACCEPTED:
        sys.exit(f"take-off refused: result {r}")
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 300, cond=lambda g: g.relative_alt > (a.alt - 1) * 1000)
    print(f"at {g.relative_alt * 1e-3:.1f} m; holding {a.hold} s")
    t_end = g.time_boot_ms + a.hold * 1000
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", a.hold * 10 + 30, cond=lambda x: x.time_boot_ms >= t_end)
    gcslib.command(m, mavlink.MAV_CMD_NAV_VTOL_LAND)
    print("landing")
    gcslib.wait_msg(m, "HEARTBEAT", 300, cond=lambda h: not gcslib.is_armed(h))
    print("landed and disarmed")
    time.sleep(0.1)


if __name__ == "__main__":
    main()
