#!/usr/bin/env python3
"""Cycle count of the core's loop on the ATmega2560, measured in simavr (cycle accurate).

Usage: firmware/bench.py [--json] [--if-fits] [--features F] [ELF]
(builds the release firmware first unless ELF is given, with the cargo features F if given:
`--features signing` adds the cost of MAVLink 2 signing; --if-fits: say so and exit 0 instead of
running a build whose worst-case stack does not fit the SRAM, see size-report.py)

Runs src/bin/bench.rs under `simavr -m atmega2560 -f 16000000`, which times each loop iteration
with Timer1 (clk/8, so to 8 cycles) and reports on USART0 (simavr prints it as text). Prints the
cycles per iteration and their share of the 10 ms fast-loop budget at 16 MHz, the cost of the
avr-libc math routines the core uses, and the stack's measured peak.
"""
import importlib.util
import json
import pathlib
import re
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
ELF_NAME = "bench.elf"


def _size_report():
    """size-report.py as a module (its name has a dash): the ELF paths and the fit check."""
    spec = importlib.util.spec_from_file_location("size_report", HERE / "size-report.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


size_report = _size_report()
TIMEOUT_S = 60


def run(elf):
    """The bench's `key=value` report as a dict of ints."""
    proc = subprocess.run(
        ["simavr", "-m", "atmega2560", "-f", "16000000", str(elf)],
        capture_output=True,
        timeout=TIMEOUT_S,
    )
    # simavr prints each UART line in colour, ending it with '.' instead of the newline.
    out = re.sub(rb"\x1b\[[0-9;]*m", b"", proc.stdout + proc.stderr).decode("ascii", "replace")
    if "done" not in out:
        raise RuntimeError(f"bench did not finish (simavr exit {proc.returncode}):\n{out}")
    return {k: int(v) for k, v in re.findall(r"^(\w+)=(\d+)\.?$", out, re.M)}


def summary(r):
    budget = r["cpu_hz"] * r["fast_period_us"] // 1_000_000
    pct = lambda c: 100.0 * c / budget  # noqa: E731
    lines = [
        f"loop iteration on the ATmega2560 at {r['cpu_hz'] / 1e6:.0f} MHz, simavr, "
        f"{r['iterations']} iterations of {r['fast_period_us'] / 1000:.0f} ms "
        f"(budget {budget} cycles):",
    ]
    for key, what in (
        ("odd", "fast (100 Hz) task, every 10th also the 10 Hz task"),
        ("even", "fast + outer (50 Hz) task, every 20th also a GPS fix"),
        ("all", "all iterations"),
    ):
        lines.append(
            f"  {what}: mean {r[key + '_mean_cycles']} cycles ({pct(r[key + '_mean_cycles']):.1f} %), "
            f"min {r[key + '_min_cycles']}, max {r[key + '_max_cycles']} "
            f"({pct(r[key + '_max_cycles']):.1f} %)"
        )
    lines.append(f"  average CPU load of the core: {pct(r['all_mean_cycles']):.1f} %")
    lines.append(f"Autopilot::new: {r['new_cycles']} cycles; Autopilot struct {r['autopilot_bytes']} B")

    def optional(key, text, ok=None, failure=""):
        """The line `text()` where this bench build measured `key`; `ok`: the key of its
        self-check, `failure` what a failed one means."""
        if key in r:
            assert ok is None or r[ok] == 1, failure
            lines.append(text())

    optional("idle_slept_us", lambda: (
        f"idle: a sleep to a deadline 12 ms ahead lasted {r['idle_slept_us']} us; a loop busy "
        f"half of each 10 ms reports load {r['idle_load_permille'] / 10:.1f} %"))
    optional("outputs_all_cycles", lambda: (
        f"board outputs after a step: motors {r['outputs_motors_cycles']} cycles, "
        f"motors and servos {r['outputs_all_cycles']} cycles"))
    overhead = r["math_loop_overhead_cycles"]
    lines.append(f"math, cycles per call (loop overhead {overhead} subtracted):")
    # avr-libc's routines, which the core calls on the AVR (the libm crate's: docs/platform.md).
    lines.append("  avr-libc " + ", ".join(
        f"{name} {r[f'math_avrlibc_{name}_cycles'] - overhead}" for name in ("sqrt", "sin", "atan2", "asin")))
    lines.append(
        f"  f32 mul {r['math_mul_cycles'] - overhead}, div {r['math_div_cycles'] - overhead} "
        "(avr-libc)"
    )
    optional("gyro_filter_step_cycles", lambda: (
        f"  gyro low-pass (INS_GYRO_FILTER, three axes): one step "
        f"{r['gyro_filter_step_cycles'] - overhead}, its coefficient check "
        f"{r['gyro_filter_configure_cycles'] - overhead}"))
    optional("mavlink_serialize_cycles", lambda: (
        f"MAVLink 2 framing of {r['mavlink_messages']} messages ({r['mavlink_frame_bytes']} "
        f"bytes of frames): serialize {r['mavlink_serialize_cycles']} cycles, parse "
        f"{r['mavlink_parse_cycles']} cycles"),
        "mavlink_ok", "a serialized frame did not parse back to its message")
    optional("signing_parse_cycles", lambda: (
        f"MAVLink 2 signing: parsing a signed {r['signing_frame_bytes']}-byte COMMAND_LONG "
        f"{r['signing_parse_cycles']} cycles, with its signature checked "
        f"{r['signing_parse_checked_cycles']} (+"
        f"{r['signing_parse_checked_cycles'] - r['signing_parse_cycles']}); one signature "
        f"over a 267-byte frame {r['signing_signature_267_cycles']} cycles"),
        "signing_ok", "the signed frame did not parse or check")
    lines.append(
        f"stack: peak {r['stack_peak_bytes']} B, "
        f"{r['stack_headroom_bytes']} B of SRAM never touched"
    )
    return "\n".join(lines)


def main():
    argv = sys.argv[1:]
    features = []
    if "--features" in argv:
        i = argv.index("--features")
        features = ["--features", argv[i + 1]]
        del argv[i:i + 2]
    args = [a for a in argv if a not in ("--json", "--if-fits")]
    if args:
        elf = pathlib.Path(args[0])
    else:
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "bench", *features],
                       cwd=HERE, check=True)
        elf = size_report.release_dir() / ELF_NAME
    if "--if-fits" in sys.argv:
        ok, why = size_report.fits(elf)
        if not ok:
            print(f"bench not run: {elf.name} does not fit the 8 KB SRAM ({why})")
            return
    r = run(elf)
    print(json.dumps(r) if "--json" in sys.argv else summary(r))


if __name__ == "__main__":
    main()
