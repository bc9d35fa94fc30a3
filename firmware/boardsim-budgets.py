#!/usr/bin/env python3
"""The firmware's budgets, measured in the board simulator with every driver and interrupt
running: flies a mission (default gcs-scripts/missions/hover-box.plan) with
`pacflyer-boardsim --mission` and checks what the simulator measured while armed, plus the
ELF's size:

- worst main-loop step (longest run of CPU cycles without sleeping, interrupts included)
  <= 80 % of the 10 ms fast-loop period;
- average load (awake cycles / all cycles) <= 60 %;
- SRAM: static + worst-case stack (size-report.py's call-graph estimate) <= 7 KB;
- flash <= 240 KB.

Usage: firmware/boardsim-budgets.py [--mission FILE] [--boardsim EXE] [--elf ELF]
Prints a table; exit 1 if a budget is exceeded or the mission failed, 2 on a bad setup.
"""
import argparse
import importlib.util
import os
import pathlib
import re
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent
PERIOD_CYCLES = 160_000  # 10 ms at 16 MHz
STEP_BUDGET = 0.80
LOAD_BUDGET = 0.60
SRAM_BUDGET = 7 * 1024
FLASH_BUDGET = 240 * 1024

LOAD_RE = re.compile(
    r"boardsim load (\w+): ([\d.]+) s, average ([\d.]+) %, longest awake run (\d+) cycles"
)


def size_report():
    spec = importlib.util.spec_from_file_location("size_report", HERE / "size-report.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mission", default=str(REPO / "gcs-scripts" / "missions" / "hover-box.plan"))
    ap.add_argument("--boardsim", default=os.environ.get("PACFLYER_BOARDSIM",
                                                          str(REPO / "target" / "debug" / "pacflyer-boardsim")))
    ap.add_argument("--elf", default=None)
    args = ap.parse_args()
    sr = size_report()
    elf = pathlib.Path(args.elf) if args.elf else sr.release_dir() / sr.ELF_NAME
    if not elf.is_file() or not pathlib.Path(args.boardsim).is_file():
        print(f"missing {elf} or {args.boardsim}: build the firmware (cd firmware && cargo build "
              "--release) and the simulator (cargo test -p pacflyer-boardsim --no-run)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run(
            [args.boardsim, "--elf", str(elf), "--mission", args.mission, "--state-dir", tmp, "--wipe",
             "--no-tlog", "--stats-interval", "0", "--tcp", "127.0.0.1:0", "--rc-udp", "127.0.0.1:0"],
            capture_output=True, text=True, timeout=3600,
        )
    out = proc.stdout
    loads = {m[0]: (float(m[1]), float(m[2]) / 100, int(m[3])) for m in LOAD_RE.findall(out)}
    print(out.strip())
    rows, ok = [], proc.returncode == 0
    if not ok:
        print(proc.stderr[-4000:], file=sys.stderr)
        rows.append(("mission", f"exit code {proc.returncode}", "0", False))
    armed = loads.get("armed")
    if armed is None:
        rows.append(("armed flight measured", "no", "yes", False))
    else:
        secs, load, span = armed
        rows.append(("worst main-loop step (armed)", f"{span} cycles = {100 * span / PERIOD_CYCLES:.1f} %",
                     f"<= {100 * STEP_BUDGET:.0f} % of 10 ms", span <= STEP_BUDGET * PERIOD_CYCLES))
        rows.append(("average load (armed)", f"{100 * load:.1f} % over {secs:.0f} s",
                     f"<= {100 * LOAD_BUDGET:.0f} %", load <= LOAD_BUDGET))
    for phase in ("disarmed", "boot"):
        if phase in loads:
            secs, load, span = loads[phase]
            rows.append((f"({phase}: step, load)", f"{100 * span / PERIOD_CYCLES:.1f} %, {100 * load:.1f} %",
                         "reported only", True))
    s = sr.sections(elf)
    flash = s.get(".text", 0) + s.get(".text_high", 0) + s.get(".data", 0)
    static, _ = sr.sram(elf)
    main_depth, isr, _, _ = sr.stack_estimate(elf)
    sram = static + main_depth + isr
    rows.append(("SRAM static + worst stack", f"{sram} B ({static} + {main_depth} + {isr} ISR)",
                 f"<= {SRAM_BUDGET} B", sram <= SRAM_BUDGET))
    rows.append(("flash", f"{flash} B", f"<= {FLASH_BUDGET} B", flash <= FLASH_BUDGET))
    width = max(len(r[0]) for r in rows)
    print()
    for name, got, limit, good in rows:
        print(f"{name:<{width}}  {got:<36} {limit:<22} {'ok' if good else 'OVER BUDGET'}")
        ok &= good
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
