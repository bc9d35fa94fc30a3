#!/usr/bin/env python3
"""Flash and SRAM use of the firmware against the ATmega2560's 256 KB flash / 8 KB SRAM.

Usage: firmware/size-report.py [ELF]   (builds the release firmware first unless ELF is given)

Prints the section totals (avr-size -A), the largest symbols (avr-nm --size-sort), checks that
the fast avr-libc float routines were linked rather than compiler_builtins' weak ones, and
flags f64 routines. The stack's measured peak comes from bench.py. Exit 1 if something does
not fit.
"""
import pathlib
import re
import subprocess
import sys

FLASH_BYTES = 256 * 1024  # ATmega2560
BOOTLOADER_BYTES = 8 * 1024  # the APM 2.5's stk500v2 bootloader at the top of flash
SRAM_BYTES = 8 * 1024
MIN_STACK_BYTES = 1024  # keep at least this much SRAM free for the stack (peak: bench.py)
HERE = pathlib.Path(__file__).resolve().parent
DEFAULT_ELF = HERE / "target/avr-none/release/pacflyer-firmware.elf"


def sections(elf):
    out = subprocess.run(["avr-size", "-A", str(elf)], check=True, capture_output=True, text=True)
    sizes = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def demangle(name):
    """Readable path of a Rust v0 symbol (`_RNvNtCs..._4core9panicking5panic` ->
    `core::panicking::panic`): the length-prefixed identifiers in order. Good enough to tell
    what a symbol is; old binutils' avr-nm does not demangle v0."""
    if not name.startswith("_R"):
        return name
    # Drop the crate disambiguators (`Cs<base62>_`), whose digits would read as lengths.
    body = re.sub(r"(?<=[NC])s[0-9A-Za-z]*_", "", name[2:])
    body = re.sub(r"C(s[0-9A-Za-z]*_)", "C", body)
    parts, i, after_ident = [], 0, True
    while i < len(body):
        m = re.match(r"\d+", body[i:])
        if m and (after_ident or not body[i - 1].isdigit()):
            n, j = int(m.group()), i + len(m.group())
            ident = body[j : j + n]
            if n and len(ident) == n and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ident):
                parts.append(ident)
                i, after_ident = j + n, True
                continue
        i, after_ident = i + 1, False
    return "::".join(parts) if parts else name


def symbols(elf):
    """(size, type, name) of every sized symbol."""
    out = subprocess.run(
        ["avr-nm", "-S", "--size-sort", str(elf)], check=True, capture_output=True, text=True
    )
    syms = []
    for line in out.stdout.splitlines():
        parts = line.split(maxsplit=3)
        if len(parts) == 4:
            syms.append((int(parts[1], 16), parts[2], demangle(parts[3])))
    return syms


def report(elf):
    s = sections(elf)
    text, data = s.get(".text", 0), s.get(".data", 0)
    bss = s.get(".bss", 0) + s.get(".noinit", 0)
    flash, sram = text + data, data + bss
    flash_avail = FLASH_BYTES - BOOTLOADER_BYTES
    stack_room = SRAM_BYTES - sram
    print(f"firmware: {elf}")
    print(
        f"flash: {flash:7d} B (.text {text} + .data {data}) of {flash_avail} B "
        f"(256 KB - 8 KB bootloader): {100 * flash / flash_avail:.1f} %"
    )
    print(
        f"SRAM:  {sram:7d} B (.data {data} + .bss {bss}) of {SRAM_BYTES} B: "
        f"{100 * sram / SRAM_BYTES:.1f} %; {stack_room} B left for the stack"
    )
    syms = symbols(elf)
    print("largest SRAM symbols (.data/.bss):")
    for size, _, name in sorted((x for x in syms if x[1] in "bBdD"), reverse=True)[:8]:
        print(f"  {size:6d}  {name}")
    print("largest flash symbols:")
    for size, _, name in sorted((x for x in syms if x[1] in "tTwW"), reverse=True)[:12]:
        print(f"  {size:6d}  {name}")

    ok = True
    kinds = {name: kind for _, kind, name in syms}
    # compiler_builtins defines the soft-float routines weak (W); avr-libc's libm.a, linked as
    # a whole archive (.cargo/config.toml), defines them strong (T) and about 5x faster.
    for sym in ("__addsf3", "__mulsf3", "__divsf3"):
        kind = kinds.get(sym)
        if kind is None:
            print(f"float: {sym} not linked")
        elif kind == "T":
            print(f"float: {sym} from avr-libc (strong)")
        else:
            print(f"float: {sym} is '{kind}', compiler_builtins' slow one: check the libm link args")
            ok = False
    f64 = sorted(n for _, _, n in syms if n in ("__adddf3", "__muldf3", "__divdf3"))
    if f64:
        print(f"f64 arithmetic linked (slow and unreliable on AVR): {', '.join(f64)}")
    if flash > flash_avail:
        print("FAIL: flash does not fit")
        ok = False
    if stack_room < MIN_STACK_BYTES:
        print(f"FAIL: less than {MIN_STACK_BYTES} B of SRAM left for the stack")
        ok = False
    return ok


def main():
    if len(sys.argv) > 1:
        elf = pathlib.Path(sys.argv[1])
    else:
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=HERE, check=True)
        elf = DEFAULT_ELF
    sys.exit(0 if report(elf) else 1)


if __name__ == "__main__":
    main()
