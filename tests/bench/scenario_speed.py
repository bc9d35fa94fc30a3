#!/usr/bin/env python3
"""Every in-process scenario's speed: simulated seconds per CPU second of the flying thread
(`sim_s_per_cpu_s` in the JSON line of `scenario run NAME`), the best of `--rounds` runs each,
then the slowest, the median and the number under the 1000x target. With `--against BIN` a
second runner binary (e.g. one built from another commit) is measured in the same rounds,
each scenario by both back to back (which goes first alternating by round), and each
scenario's ratio of the two is printed: on a shared machine only figures taken side by side
compare.

    python3 tests/bench/scenario_speed.py [--rounds 3] [--bin PATH] [--against PATH]
        [--only NAME,...]

Without `--bin` it builds and uses target/release/scenario. The load average before and after
is printed with the figures. Not a test: the figures depend on the machine."""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TARGET_X = 1000.0


def run(binary, name):
    """(sim_s_per_cpu_s, simulated_s, pass) of one run; None for a scenario that flies nothing."""
    p = subprocess.run([binary, "run", name], capture_output=True, text=True)
    line = p.stdout.strip().splitlines()[-1] if p.stdout.strip() else "{}"
    d = json.loads(line)
    if not d.get("simulated_s"):
        return None
    return d["sim_s_per_cpu_s"], d["simulated_s"], d["pass"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--bin", help="scenario runner (default: build target/release/scenario)")
    ap.add_argument("--against", help="a second runner, measured alternately")
    ap.add_argument("--only", help="comma-separated scenario names")
    a = ap.parse_args()
    binary = a.bin
    if binary is None:
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "pacflyer-tests", "--bin", "scenario"],
            cwd=ROOT,
            check=True,
        )
        binary = str(ROOT / "target" / "release" / "scenario")
    bins = [binary] + ([a.against] if a.against else [])
    names = subprocess.run([binary, "list"], capture_output=True, text=True, check=True)
    names = names.stdout.split()
    if a.only:
        keep = set(a.only.split(","))
        names = [n for n in names if n in keep]
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    best = [{} for _ in bins]
    info = {}
    for k in range(a.rounds):
        for n in names:
            # The two binaries back to back per scenario, in turns first: a load that changes
            # over the rounds favours neither.
            order = list(range(len(bins)))
            if k % 2:
                order.reverse()
            for i in order:
                r = run(bins[i], n)
                if r is None:
                    continue
                best[i][n] = max(best[i].get(n, 0.0), r[0])
                info.setdefault(n, [r[1], set()])[1].add(r[2])
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    head = f"{'scenario':24} {'sim s':>7} {'x/CPU s':>8}"
    if a.against:
        head += f" {'against':>8} {'ratio':>6}"
    print(head)
    for n in names:
        if n not in best[0]:
            continue
        row = f"{n:24} {info[n][0]:7.1f} {best[0][n]:8.0f}"
        if a.against:
            row += f" {best[1][n]:8.0f} {best[0][n] / best[1][n]:6.3f}"
        if False in info[n][1]:
            row += "  (a run failed its checks)"
        print(row)
    for label, b in zip(["bin", "against"], best):
        v = sorted(b.values())
        slow = min(b, key=b.get)
        under = [n for n in b if b[n] < TARGET_X]
        print(
            f"{label}: slowest {slow} {b[slow]:.0f}x, median {statistics.median(v):.0f}x, "
            f"{len(under)} of {len(v)} under {TARGET_X:.0f}x" + (f": {', '.join(under)}" if under else "")
        )
    if a.against:
        ratios = [best[0][n] / best[1][n] for n in best[0]]
        print(f"ratio bin / against: median {statistics.median(ratios):.3f}, "
              f"range {min(ratios):.3f}-{max(ratios):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
