#!/usr/bin/env python3
"""Campaign throughput on this machine: one campaign flown with 1 worker thread, 2 worker
threads, and as 2 worker processes (`--shard 0/2` and `--shard 1/2` side by side), each from
an empty output directory, best of --rounds. Prints wall time, runs per hour, the speed-up over
one worker, CPU time per run, the cores each configuration got (CPU / wall) and the load
average around each round (the machine is shared: compare within one
run of this script only).

    cargo build --release --bin scenario
    python3 tests/bench/campaign_speedup.py [--campaign tests/campaigns/hover-disturbance.toml] [--rounds 3]
"""

import argparse
import os
import pathlib
import resource
import shutil
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]


def count(path):
    with open(path) as f:
        return sum(1 for line in f if line.strip())


def fly(exe, camp, jobs, processes, tmp):
    out = pathlib.Path(tmp) / f"j{jobs}p{processes}"
    shutil.rmtree(out, ignore_errors=True)
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    if processes == 1:
        cmd = [exe, "campaign", camp, "--out", str(out), "--jobs", str(jobs), "--no-report"]
        subprocess.run(cmd, stderr=subprocess.DEVNULL)
        n = count(out / "runs.jsonl")
    else:
        procs = [
            subprocess.Popen(
                [exe, "campaign", camp, "--out", str(out / str(i)), "--shard", f"{i}/{processes}",
                 "--jobs", str(jobs), "--no-report"],
                stderr=subprocess.DEVNULL,
            )
            for i in range(processes)
        ]
        for p in procs:
            p.wait()
        n = sum(count(out / str(i) / "runs.jsonl") for i in range(processes))
    wall = time.monotonic() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    return wall, n, cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--campaign", default=str(ROOT / "tests/campaigns/hover-disturbance.toml"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--exe", default=str(ROOT / "target/release/scenario"))
    a = ap.parse_args()
    configs = [("1 thread", 1, 1), ("2 threads", 2, 1), ("2 processes", 1, 2)]
    best = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.rounds):
            for name, jobs, procs in configs:
                load0 = os.getloadavg()[0]
                wall, n, cpu = fly(a.exe, a.campaign, jobs, procs, tmp)
                load1 = os.getloadavg()[0]
                print(f"round {r + 1} {name:12s} {n} runs in {wall:7.2f} s, CPU {cpu:6.2f} s  load {load0:.1f}-{load1:.1f}")
                if name not in best or wall < best[name][0]:
                    best[name] = (wall, n, cpu, load0, load1)
    base = best["1 thread"][0]
    print("\nbest of", a.rounds)
    for name, _, _ in configs:
        wall, n, cpu, l0, l1 = best[name]
        # CPU / wall: how many cores the configuration actually got.
        print(
            f"{name:12s} {wall:7.2f} s  {n / wall * 3600:9.0f} runs/h  speed-up {base / wall:4.2f}  "
            f"CPU {cpu / n * 1e3:6.1f} ms/run  cores used {cpu / wall:4.2f}  load {l0:.1f}-{l1:.1f}"
        )


if __name__ == "__main__":
    main()
