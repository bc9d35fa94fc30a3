#!/usr/bin/env python3
"""Benchmark: lockstep speed-up of a 5-minute hover through the real processes (autopilot +
plant child over the UDP HIL link, a pymavlink ground station on UDP), in simulated seconds
per wall second.

The SITL runs with ``--speedup max``; the script arms in GUIDED, takes off to 20 m
(NAV_VTOL_TAKEOFF), hovers for 300 s of simulated time and lands, timing the hover phase
against the vehicle's clock (SYSTEM_TIME.time_boot_ms).

    cargo build --release --bin pacflyer-sitl
    python3 gcs-scripts/bench_lockstep.py [--hover-s 300]"""

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "tests"))
import gcslib  # noqa: E402
from gcslib import mavlink  # noqa: E402
from sitl import Sitl  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hover-s", type=float, default=300.0, help="simulated hover time")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        s = Sitl(d, speedup="max", tlog=False).start()
        try:
            m = gcslib.connect(f"udpin:127.0.0.1:{s.udp}")
            gcslib.request_streams(m, 2)
            gcslib.set_mode(m, "GUIDED")
            gcslib.arm(m)
            r = gcslib.command(m, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, [0, 0, 0, math.nan, math.nan, math.nan, 20])
            assert r == mavlink.MAV_RESULT_ACCEPTED, r
            g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 120, cond=lambda g: g.relative_alt > 19_000)
            t0_sim, t0_wall = g.time_boot_ms, time.time()
            worst = 0.0
            while True:
                g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60)
                worst = max(worst, abs(g.relative_alt * 1e-3 - 20.0))
                if g.time_boot_ms - t0_sim >= a.hover_s * 1000:
                    break
            sim_s, wall_s = (g.time_boot_ms - t0_sim) * 1e-3, time.time() - t0_wall
            gcslib.command(m, mavlink.MAV_CMD_NAV_VTOL_LAND)
            gcslib.wait_msg(m, "HEARTBEAT", 120, cond=lambda h: not gcslib.is_armed(h))
        finally:
            s.stop()
    print(f"lockstep hover: {sim_s:.0f} s simulated in {wall_s:.1f} s wall = {sim_s / wall_s:.1f}x "
          f"real time (altitude held within {worst:.2f} m of 20 m); landed and disarmed")


if __name__ == "__main__":
    main()
