#!/usr/bin/env python3
"""Benchmark: lockstep speed-up of a 4-minute hover through the real processes (autopilot +
plant child over the UDP HIL link, a pymavlink ground station on UDP), in simulated seconds
per wall second.

The SITL runs with ``--speedup max``; the script arms in GUIDED, takes off to 20 m
(NAV_VTOL_TAKEOFF), hovers for 240 s of simulated time and lands, timing the hover phase
against the vehicle's clock (GLOBAL_POSITION_INT.time_boot_ms).

From the take-off on, the script reads the vehicle's datagrams off its socket and decodes
only GLOBAL_POSITION_INT: pymavlink decoding every telemetry message at 150-300x real time
takes a quarter of a core, which on a small machine is taken from the two processes under
test. The autopilot's telemetry (all streams at 2 Hz of simulated time) is sent as before.

In the same run it measures the limit: bare UDP loopback ping-pong of HIL-sized datagrams
(`pacflyer-plant bench --udp-ping`, before, between and after the flights), one round trip
per 100 Hz lockstep step; it prints both figures, each the best of its rounds (on a shared
machine the worst ones measure the other load), and their ratio.

    cargo build --release --bin pacflyer-sitl
    python3 gcs-scripts/bench_lockstep.py [--hover-s 240] [--rounds 3] [--cpus 1] [--busy-poll-us 50]"""

import argparse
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


GLOBAL_POSITION_INT_ID = 33


def hover_positions(m, timeout_s):
    """The vehicle's GLOBAL_POSITION_INT messages, read off the socket: only their frames are
    decoded (pymavlink, CRC checked). Sends our HEARTBEAT once a wall second meanwhile."""
    sock = m.port
    sock.settimeout(timeout_s)
    last_hb = 0.0
    try:
        while True:
            if time.time() - last_hb > 1.0:
                gcslib.send_heartbeat(m)
                last_hb = time.time()
            data, _ = sock.recvfrom(65535)
            off = 0
            # MAVLink 2 frames, whole, one or more per datagram.
            while off + 12 <= len(data) and data[off] == 0xFD:
                n = 12 + data[off + 1] + (13 if data[off + 2] & 1 else 0)
                frame, off = data[off:off + n], off + n
                if frame[7] | frame[8] << 8 | frame[9] << 16 != GLOBAL_POSITION_INT_ID:
                    continue
                msg = m.mav.decode(bytearray(frame))
                if msg.get_srcSystem() == m.target_system:
                    yield msg
    finally:
        sock.setblocking(False)  # pymavlink's own reads are non-blocking


def flight(hover_s, busy_poll_us=0):
    """One flight: (simulated s, wall s of the timed hover, worst altitude error m)."""
    with tempfile.TemporaryDirectory() as d:
        s = Sitl(d, speedup="max", tlog=False,
                 extra=[f"--busy-poll-us={busy_poll_us}"] if busy_poll_us else []).start()
        try:
            m = gcslib.connect(f"udpin:127.0.0.1:{s.udp}")
            gcslib.request_streams(m, 2)
            gcslib.set_mode(m, "GUIDED")
            # At `max` the 10 s of DISARM_DELAY pass in some 40 ms of wall time: a ground
            # station slowed by other load may send the take-off after the vehicle disarmed
            # itself (refused, MAV_RESULT_FAILED), and then arms again.
            for _ in range(3):
                gcslib.arm(m)
                r = gcslib.vtol_takeoff(m, 20)
                if r == mavlink.MAV_RESULT_ACCEPTED:
                    break
            assert r == mavlink.MAV_RESULT_ACCEPTED, r
            # Both ends of the timed hover through the same reader, which keeps up with the
            # stream (pymavlink, falling behind it, would start the clock late).
            positions = hover_positions(m, 60)
            for g in positions:
                if g.relative_alt > 19_000:
                    break
            t0_sim, t0_wall = g.time_boot_ms, time.time()
            worst = 0.0
            for g in positions:
                worst = max(worst, abs(g.relative_alt * 1e-3 - 20.0))
                if g.time_boot_ms - t0_sim >= hover_s * 1000:
                    break
            sim_s, wall_s = (g.time_boot_ms - t0_sim) * 1e-3, time.time() - t0_wall
            positions.close()
            gcslib.command(m, mavlink.MAV_CMD_NAV_VTOL_LAND)
            gcslib.wait_msg(m, "HEARTBEAT", 120, cond=lambda h: not gcslib.is_armed(h))
        finally:
            s.stop()
    return sim_s, wall_s, worst


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hover-s", type=float, default=240.0,
                    help="simulated hover time (the battery failsafe lands the vehicle after about 280 s)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="flights; the fastest is kept, and the best of the limits measured before, "
                         "between and after them")
    ap.add_argument("--cpus", type=lambda t: {int(c) for c in t.split(",")}, default=None,
                    help="run everything (the processes under test, the ground station and the "
                         "limit's ping-pong) on these CPUs only, e.g. 1: on a machine shared with "
                         "other work one CPU gives steadier figures, but no overlap of the two "
                         "processes")
    ap.add_argument("--busy-poll-us", type=int, default=0,
                    help="the SITL's --busy-poll-us (default 0, off): the two processes poll "
                         "their sockets before each wait; the limit stays the blocking "
                         "ping-pong")
    a = ap.parse_args()
    if a.cpus:
        os.sched_setaffinity(0, a.cpus)  # inherited by every process started below
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "pacflyer-plant"], cwd=ROOT, check=True)
    limits, flights = [udp_limit_x()], []
    for _ in range(max(1, a.rounds)):
        flights.append(flight(a.hover_s, a.busy_poll_us))
        limits.append(udp_limit_x())
    limit = max(limits)
    sim_s, wall_s, worst = max(flights, key=lambda f: f[0] / f[1])
    speed = sim_s / wall_s
    print(f"lockstep hover: {sim_s:.0f} s simulated in {wall_s:.2f} s wall = {speed:.1f}x "
          f"real time (altitude held within {worst:.2f} m of 20 m); landed and disarmed; "
          f"fastest of {len(flights)} flights "
          f"({', '.join(f'{f[0] / f[1]:.0f}x' for f in flights)})")
    print(f"UDP loopback limit (one round trip per 10 ms step): {limit:.0f}x real time "
          f"(best of {', '.join(f'{x:.0f}x' for x in limits)}); "
          f"lockstep / limit = {speed / limit:.2f}; load average {os.getloadavg()[0]:.2f}"
          + (f"; on CPUs {','.join(map(str, sorted(a.cpus)))}" if a.cpus else "")
          + (f"; --busy-poll-us {a.busy_poll_us}" if a.busy_poll_us else ""))


if __name__ == "__main__":
    main()
