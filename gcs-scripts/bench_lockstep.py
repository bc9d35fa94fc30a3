#!/usr/bin/env python3
"""Benchmark: lockstep speed-up of a 5-minute hover through the real processes (autopilot +
plant child, UDP HIL link), as simulated seconds per wall second.

    cargo build --release --bin pacflyer-sitl
    python3 gcs-scripts/bench_lockstep.py            # prints one line, exit 0 on success"""

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "tests"))
from sitl import sitl_binary  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mission", default=str(HERE / "missions" / "hover-5min.plan"))
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.time()
        r = subprocess.run([str(sitl_binary()), "--state-dir", d, "--no-default-links", "--no-tlog",
                            "--mission", a.mission, "--speedup", "max", "--stats-interval", "0"],
                           capture_output=True, text=True)
        wall = time.time() - t0
    mt = re.search(r"simulated ([\d.]+) s in ([\d.]+) s wall \(([\d.]+)x\)", r.stdout)
    if r.returncode != 0 or not mt:
        print(r.stderr[-3000:])
        sys.exit(f"mission failed (exit {r.returncode})")
    sim_s, loop_wall_s, speed = map(float, mt.groups())
    print(f"lockstep hover: {sim_s:.0f} s simulated in {loop_wall_s:.1f} s wall = {speed:.1f}x "
          f"real time ({wall:.1f} s including start-up); {r.stdout.strip()}")


if __name__ == "__main__":
    main()
