#!/usr/bin/env python3
"""Upload a mission (QGC .plan or QGC WPL 110), arm, fly it in AUTO, wait until it ends.
A .plan's "geoFence" and "rallyPoints" are uploaded too (when it has any).

    python3 fly_mission.py missions/hover-box.plan                 # SITL on udp 14550
    python3 fly_mission.py --connect tcp:127.0.0.1:5760 missions/hover-box.waypoints

Exit code 0 when every item was reached (and, for a mission that ends by landing, the
vehicle is down and disarmed), 1 otherwise."""

import argparse
import sys
import time

import gcslib
from gcslib import mavlink

LANDING = {mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_VTOL_LAND,
           mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mission")
    ap.add_argument("--connect", default="udpin:0.0.0.0:14550")
    ap.add_argument("--timeout", type=float, default=900, help="wall-clock seconds")
    a = ap.parse_args()

    items = gcslib.load_mission(a.mission)
    m = gcslib.connect(a.connect)
    gcslib.request_streams(m, 4)
    print(f"connected: system {m.target_system}, mode {m.flightmode}")
    r = gcslib.mission_upload(m, items)
    if r != mavlink.MAV_MISSION_ACCEPTED:
        sys.exit(f"mission rejected: {gcslib.MAV_MISSION_RESULT.get(r, r)}")
    print(f"uploaded {len(items) - 1} items")
    if a.mission.endswith(".plan"):
        for name, kind, extra in (("fence", mavlink.MAV_MISSION_TYPE_FENCE, gcslib.load_plan_fence),
                                  ("rally", mavlink.MAV_MISSION_TYPE_RALLY, gcslib.load_plan_rally)):
            lst = extra(a.mission)
            if lst:
                r = gcslib.mission_upload(m, lst, mission_type=kind)
                if r != mavlink.MAV_MISSION_ACCEPTED:
                    sys.exit(f"{name} rejected: {gcslib.MAV_MISSION_RESULT.get(r, r)}")
                print(f"uploaded {len(lst)} {name} items")
    for t in gcslib.arm(m):
        print("  ", t)
    gcslib.set_mode(m, "AUTO")
    last = len(items) - 1
    ends_landed = items[-1].command in LANDING
    reached, seq, alt = -1, 0, 0.0
    deadline = time.time() + a.timeout
    while time.time() < deadline:
        msg = gcslib.wait_msg(m, ["MISSION_CURRENT", "MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT",
                                  "HEARTBEAT", "STATUSTEXT"], 10)
        t = msg.get_type()
        if t == "STATUSTEXT":
            print("vehicle:", msg.text)
        elif t == "MISSION_CURRENT" and msg.seq != seq:
            seq = msg.seq
            print(f"item {seq}/{last}  alt {alt:.1f} m  mode {m.flightmode}")
        elif t == "MISSION_ITEM_REACHED":
            reached = max(reached, msg.seq)
            print(f"reached item {msg.seq}/{last}")
        elif t == "GLOBAL_POSITION_INT":
            alt = msg.relative_alt * 1e-3
        elif t == "HEARTBEAT" and not gcslib.is_armed(msg):
            ok = reached >= last
            print("landed and disarmed" if ok else f"disarmed at item {seq}/{last}")
            sys.exit(0 if ok else 1)
        if reached >= last and not ends_landed:
            print("mission complete")
            sys.exit(0)
    sys.exit("timeout")


if __name__ == "__main__":
    main()
