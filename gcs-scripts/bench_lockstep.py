#!/usr/bin/env python3
"""Benchmark: lockstep speed-up of a 5-minute hover through the real processes (autopilot +
plant child over the UDP HIL link, a pymavlink ground station on UDP), in simulated seconds
per wall second.

The SITL runs with ``--speedup max``; the script arms in GUIDED, takes off to 20 m
(NAV_VTOL_TAKEOFF), hovers for 300 s of simulated time and lands, timing the hover phase
against the vehicle's clock (SYSTEM_TIME.time_boot_ms).

In the same run it measures the limit: bare UDP loopback ping-pong of HIL-sized datagrams
(`pacflyer-plant bench --udp-ping`, before and after the flight, the faster kept), one round
trip per 100 Hz lockstep step; it prints both figures and their ratio.

    cargo build --release --bin pacflyer-sitl
    python3 gcs-scripts/bench_lockstep.py [--hover-s 300]"""

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "tests"))
import gcslib  # noqa: E402
from gcslib import mavlink  # noqa: E402
from sitl import Sitl  # noqa: E402


ROOT = HERE.parent


def udp_limit_x():
    """Lockstep speed-up the UDP loopback allows at 100 Hz steps (`bench --udp-ping`)."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    out = subprocess.run([str(target / "release" / "pacflyer-plant"), "bench", "--udp-ping",
                          "--seconds", "100"], capture_output=True, text=True, check=True).stdout
    return float(re.search(r"([\d.]+) x realtime", out)[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hover-s", type=float, default=300.0, help="simulated hover time")
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "pacflyer-plant"], cwd=ROOT, check=True)
    limit_before = udp_limit_x()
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
    limit = max(limit_before, udp_limit_x())
    speed = sim_s / wall_s
    print(f"lockstep hover: {sim_s:.0f} s simulated in {wall_s:.1f} s wall = {speed:.1f}x "
          f"real time (altitude held within {worst:.2f} m of 20 m); landed and disarmed")
    print(f"UDP loopback limit (one round trip per 10 ms step): {limit:.0f}x real time; "
          f"lockstep / limit = {speed / limit:.2f}; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
