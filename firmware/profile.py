#!/usr/bin/env python3
"""Where the firmware's CPU time goes on the simulated board: runs `pacflyer-boardsim
--profile` (every driver and interrupt running, the plant attached) and puts the function
names from the ELF's symbol table on the awake cycles it counted per instruction.

Usage: firmware/profile.py [--seconds S] [--top N] [--boardsim EXE] [--elf ELF] [-- ARGS...]
ARGS go to the simulator (e.g. --mission FILE to profile a flight). Prints the functions with
the largest share of the awake cycles, and the share of all cycles (the load) each costs.
"""
import argparse
import bisect
import pathlib
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent
CPU_HZ = 16_000_000


def symbols(elf):
    """Sorted (address, name) of the ELF's functions (text symbols), names demangled."""
    out = subprocess.run(
        ["avr-nm", "-C", "-n", "--defined-only", str(elf)], capture_output=True, text=True, check=True
    ).stdout
    syms = []
    for line in out.splitlines():
        parts = line.split(" ", 2)
        if len(parts) == 3 and parts[1] in "tTwW":
            addr = int(parts[0], 16)
            if addr < 0x800000:  # flash addresses only (data space is 0x800000 up)
                syms.append((addr, parts[2]))
    return syms


def attribute(profile_lines, syms):
    """Cycles per function name from `ADDRESS CYCLES` lines."""
    addrs = [a for a, _ in syms]
    per = {}
    total = 0
    for line in profile_lines:
        a, c = line.split()
        a, c = int(a, 16), int(c)
        i = bisect.bisect_right(addrs, a) - 1
        name = syms[i][1] if i >= 0 else "?"
        per[name] = per.get(name, 0) + c
        total += c
    return per, total


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds (default 20)")
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--boardsim", default=str(REPO / "target/release/pacflyer-boardsim"))
    ap.add_argument("--elf", default=str(HERE / "target/avr-none/release/pacflyer-firmware.elf"))
    ap.add_argument("rest", nargs="*", help="more simulator arguments (after --)")
    args = ap.parse_args()
    for p in (args.boardsim, args.elf):
        if not pathlib.Path(p).exists():
            print(f"profile.py: {p} missing (cargo build --release -p pacflyer-boardsim; "
                  "cd firmware && cargo build --release)", file=sys.stderr)
            return 2
    with tempfile.TemporaryDirectory() as tmp:
        prof = pathlib.Path(tmp) / "profile.txt"
        cmd = [args.boardsim, "--elf", args.elf, "--tcp", "127.0.0.1:0", "--rc-udp", "127.0.0.1:0",
               "--state-dir", tmp, "--no-tlog", "--wipe", "--speedup", "max",
               "--duration", str(args.seconds), "--stats-interval", "0", "--profile", str(prof),
               *args.rest]
        run = subprocess.run(cmd, capture_output=True, text=True)
        summary = [l for l in run.stdout.splitlines() if l.startswith("boardsim")]
        if not prof.exists():
            print(run.stdout + run.stderr, file=sys.stderr)
            return 1
        per, awake = attribute(prof.read_text().splitlines(), symbols(args.elf))
    all_cycles = args.seconds * CPU_HZ
    print("\n".join(summary))
    print(f"\nawake {awake} cycles over {args.seconds:g} s: {100 * awake / all_cycles:.1f} % load\n")
    print(f"{'% awake':>8} {'% load':>7}  function")
    for name, c in sorted(per.items(), key=lambda kv: -kv[1])[: args.top]:
        print(f"{100 * c / awake:8.2f} {100 * c / all_cycles:7.2f}  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
