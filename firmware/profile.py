#!/usr/bin/env python3
"""Where the firmware's CPU time goes on the simulated board: runs `pacflyer-boardsim
--profile` (every driver and interrupt running, the plant attached) and puts the function
names from the ELF's symbol table on the awake cycles it counted per instruction.

Usage: firmware/profile.py [--seconds S] [--top N] [--tree NAME]... [--boardsim EXE] [--elf ELF]
                           [-- ARGS...]
ARGS go to the simulator (e.g. --mission FILE to profile a flight). Prints the functions with
the largest share of the awake cycles spent in them (self) and in them with what they call
(inclusive, from the simulator's shadow of the call stack), as shares of all cycles (the load);
then, for each --tree NAME (a substring of a function name), its callers and callees; with
--longest, the calls in the longest awake run while armed (the worst main-loop step).
"""
import argparse
import bisect
import re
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


def readable(name):
    """Rust v0 symbols as `path::to::item` (the identifiers only: enough to tell them apart;
    avr-nm does not demangle v0)."""
    if not name.startswith("_R"):
        return name
    idents = []
    i, s = 2, name
    while i < len(s):
        m = re.match(r"(\d+)_?", s[i:])
        if m:
            n = int(m.group(1))
            start = i + m.end()
            ident = s[start:start + n]
            if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ident or "-"):
                idents.append(ident)
                i = start + n
                continue
        i += 1
    return "::".join(idents) or name


def attribute(profile_lines, syms):
    """Self cycles per function, and the call graph's edges (caller, callee) -> [cycles, calls],
    from the simulator's profile lines."""
    addrs = [a for a, _ in syms]

    def name_of(a):
        i = bisect.bisect_right(addrs, a) - 1
        return readable(syms[i][1]) if i >= 0 else "?"

    per, edges, total = {}, {}, 0
    longest = {"start": 0, "span": 0, "lost": 0, "calls": []}
    for line in profile_lines:
        if line.startswith("#"):
            continue
        if line.startswith("span "):
            _, start, span, *lost = line.split()
            longest["start"], longest["span"] = int(start), int(span)
            longest["lost"] = int(lost[0]) if lost else 0
            continue
        if line.startswith("run "):
            _, end, depth, func, c = line.split()
            longest["calls"].append((int(end), int(depth), name_of(int(func, 16)), int(c)))
            continue
        if line.startswith("call "):
            _, caller, callee, c, n = line.split()
            key = (name_of(int(caller, 16)) if caller != "0" else "(stack bottom)", name_of(int(callee, 16)))
            e = edges.setdefault(key, [0, 0])
            e[0] += int(c)
            e[1] += int(n)
            continue
        a, c = line.split()
        name = name_of(int(a, 16))
        per[name] = per.get(name, 0) + int(c)
        total += int(c)
    attribute.longest = longest
    return per, edges, total


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds (default 20)")
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--tree", action="append", default=[], metavar="NAME",
                    help="show the callers and callees of the functions whose name contains NAME")
    ap.add_argument("--boardsim", default=str(REPO / "target/release/pacflyer-boardsim"))
    ap.add_argument("--elf", default=str(HERE / "target/avr-none/release/pacflyer-firmware.elf"))
    ap.add_argument("--save", metavar="FILE", help="keep the simulator's raw profile in FILE")
    ap.add_argument("--load", metavar="FILE",
                    help="analyse a profile kept with --save (same ELF and --seconds) instead of flying")
    ap.add_argument("--longest", type=int, nargs="?", const=3, default=None, metavar="DEPTH",
                    help="list the calls (DEPTH deep or less, default 3) in the longest armed "
                         "awake run, as they returned")
    ap.add_argument("rest", nargs="*", help="more simulator arguments (after --)")
    args = ap.parse_args()
    for p in (args.boardsim, args.elf):
        if not pathlib.Path(p).exists():
            print(f"profile.py: {p} missing (cargo build --release -p pacflyer-boardsim; "
                  "cd firmware && cargo build --release)", file=sys.stderr)
            return 2
    if args.load:
        summary = []
        per, edges, awake = attribute(pathlib.Path(args.load).read_text().splitlines(),
                                      symbols(args.elf))
    else:
        summary, per, edges, awake = fly(args)
    report(args, summary, per, edges, awake)
    return 0


def fly(args):
    """Run the simulator with profiling on; its summary lines and the attributed profile."""
    with tempfile.TemporaryDirectory() as tmp:
        prof = pathlib.Path(tmp) / "profile.txt"
        cmd = [args.boardsim, "--elf", args.elf, "--tcp", "127.0.0.1:0", "--rc-udp", "127.0.0.1:0",
               "--state-dir", tmp, "--no-tlog", "--wipe", "--speedup", "max",
               "--duration", str(args.seconds), "--stats-interval", "0", "--profile", str(prof),
               *args.rest]
        run = subprocess.run(cmd, capture_output=True, text=True)
        # The load lines and, with --mission, the mission's summary (its result and items).
        summary = [l for l in run.stdout.splitlines() if l.startswith(("boardsim", "mission "))]
        if not prof.exists():
            print(run.stdout + run.stderr, file=sys.stderr)
            sys.exit(1)
        raw = prof.read_text()
        if args.save:
            pathlib.Path(args.save).write_text(raw)
        return (summary, *attribute(raw.splitlines(), symbols(args.elf)))


def report(args, summary, per, edges, awake):
    all_cycles = args.seconds * CPU_HZ
    load = lambda c: 100 * c / all_cycles
    print("\n".join(summary))
    print(f"\nawake {awake} cycles over {args.seconds:g} s: {load(awake):.1f} % load\n")
    print(f"{'% load':>7}  self")
    for name, c in sorted(per.items(), key=lambda kv: -kv[1])[: args.top]:
        print(f"{load(c):7.2f}  {name}")
    inclusive = {}
    for (caller, callee), (c, _) in edges.items():
        if caller != callee:  # a recursive call is inside its caller's time already
            inclusive[callee] = inclusive.get(callee, 0) + c
    print(f"\n{'% load':>7}  inclusive (with what it calls)")
    for name, c in sorted(inclusive.items(), key=lambda kv: -kv[1])[: args.top]:
        print(f"{load(c):7.2f}  {name}")
    run = getattr(attribute, "longest", None)
    if args.longest is not None and run and run["span"]:
        us = lambda c: c / (CPU_HZ / 1e6)
        print(f"\nlongest armed awake run: {us(run['span']):.0f} us at {run['start'] / CPU_HZ:.3f} s "
              f"(cycle {run['start']}); calls up to depth {args.longest} as they returned:")
        print(f"{'end us':>8} {'took us':>8}  function")
        for end, depth, name, c in run["calls"]:
            if depth <= args.longest:
                print(f"{us(end):8.0f} {us(c):8.0f}  {'  ' * depth}{name}")
        if run["lost"]:
            print(f"(the last {run['lost']} calls of the run did not fit in the simulator's trace)")
    for pat in args.tree:
        for fn in sorted({n for pair in edges for n in pair if pat in n}):
            print(f"\n{fn}: self {load(per.get(fn, 0)):.2f} %, inclusive {load(inclusive.get(fn, 0)):.2f} %")
            callers = sorted(((c, n, k) for (k, f), (c, n) in edges.items() if f == fn), reverse=True)
            for c, n, k in callers[:12]:
                print(f"   <- {load(c):6.2f} % in {n:8d} calls from {k}")
            callees = sorted(((c, n, f) for (k, f), (c, n) in edges.items() if k == fn), reverse=True)
            for c, n, f in callees[:20]:
                print(f"   -> {load(c):6.2f} % in {n:8d} calls to {f}")


if __name__ == "__main__":
    sys.exit(main())
