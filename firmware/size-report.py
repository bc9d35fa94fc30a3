#!/usr/bin/env python3
"""Flash and SRAM use of the firmware against the ATmega2560's 256 KB flash / 8 KB SRAM.

Usage: firmware/size-report.py [--report-only] [ELF]
(builds the release firmware first unless ELF is given)

Prints the section totals (avr-size -A), the largest symbols (avr-nm --size-sort), checks that
the fast avr-libc float routines were linked rather than compiler_builtins' weak ones, and
flags f64 routines. The stack's measured peak comes from bench.py. Exit 1 if something does
not fit.
"""
import os
import pathlib
import re
import subprocess
import sys

FLASH_BYTES = 256 * 1024  # ATmega2560
BOOTLOADER_BYTES = 8 * 1024  # the APM 2.5's stk500v2 bootloader at the top of flash
SRAM_BYTES = 8 * 1024
MIN_STACK_BYTES = 1024  # keep at least this much SRAM free for the stack (peak: bench.py)
# Budgets the firmware is held to: flash <= 240 KB, and the static SRAM plus the
# worst-case stack of the call graph <= 7 KB, which leaves >= 1 KB of the 8 KB spare.
FLASH_BUDGET_BYTES = 240 * 1024
SRAM_BUDGET_BYTES = 7 * 1024
STACK_MARGIN_BYTES = 128  # on top of the call-graph estimate: indirect calls, rounding
HERE = pathlib.Path(__file__).resolve().parent
ELF_NAME = "pacflyer-firmware.elf"

def release_dir():
    """Where cargo puts the release ELFs: `$CARGO_TARGET_DIR` if set (as cargo does; CI may
    set it), else `firmware/target`."""
    base = os.environ.get("CARGO_TARGET_DIR")
    return (pathlib.Path(base).resolve() if base else HERE / "target") / "avr-none" / "release"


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


def frame_alloc(op, args, low):
    """One instruction of a prologue's stack-frame allocation, Y = SP - size (`subi r28, lo`
    then `sbci r29, hi`, or `sbiw r28, size`): the pending low byte, and the frame size if
    this instruction completes it (else None)."""
    if op == "subi" and args.startswith("r28,"):
        return int(args.split(",")[1], 16), None
    if op == "sbci" and args.startswith("r29,") and low is not None:
        return low, (low | int(args.split(",")[1], 16) << 8) & 0xFFFF
    if op == "sbiw" and args.startswith("r28,"):
        return low, int(args.split(",")[1], 16)
    return low, None


def stack_argument_readers(elf):
    """Functions that read stack-passed arguments (Y-relative accesses above their own frame).

    rustc nightly's AVR backend gets those offsets wrong by one byte on the ATmega2560 (3-byte
    return address; firmware/src/bin/abicheck.rs shows it), so any hit is a likely miscompile:
    give the function at most 18 bytes of arguments (they then all travel in registers).

    Scan of the disassembly: the prologue sets Y = SP - frame; within a basic block the
    backend reaches far slots by moving Y (`adiw/sbiw`, `subi+sbci r28/r29`) around one access
    and back, so the offset is tracked and reset to 0 at every branch target and after every
    jump, return and epilogue (`out 0x3d, r28`)."""
    out = subprocess.run(["avr-objdump", "-d", str(elf)], check=True, capture_output=True, text=True)
    functions, current = [], None
    for line in out.stdout.splitlines():
        m = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
        if m:
            current = (m.group(1), [])
            functions.append(current)
            continue
        m = re.match(r"^\s+([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(\w+)\s*([^;]*)(?:;\s*(0x[0-9a-f]+))?", line)
        if m and current:
            current[1].append((int(m.group(1), 16), m.group(2), re.sub(r"\s", "", m.group(3)), m.group(4)))
    hits = {}
    for fn, insns in functions:
        targets = {int(t, 16) for _, op, _, t in insns if t and (op.startswith("br") or op in ("rjmp", "jmp"))}
        i = 0
        while i < len(insns) and insns[i][1] == "push":
            i += 1
        if i >= len(insns) or (insns[i][1], insns[i][2]) != ("in", "r28,0x3d"):
            continue
        frame, pending, i = 0, None, i + 1
        while i < len(insns):  # the frame allocation, up to the write of SP
            _, op, args, _ = insns[i]
            i += 1
            pending, size = frame_alloc(op, args, pending)
            if size is not None:
                frame = size
            elif op == "out" and args == "0x3d,r28":
                break
            elif op in ("ldd", "std") or op.startswith("br") or op in ("rjmp", "ret", "call"):
                i -= 1  # no frame of its own: Y = SP, every Y access is above the frame
                break
        delta, pending = 0, None
        for addr, op, args, _ in insns[i:]:
            if addr in targets:
                delta, pending = 0, None
            if op == "adiw" and args.startswith("r28,"):
                delta += int(args.split(",")[1], 16)
            elif op == "sbiw" and args.startswith("r28,"):
                delta -= int(args.split(",")[1], 16)
            elif op == "subi" and args.startswith("r28,"):
                pending = int(args.split(",")[1], 16)
            elif op == "sbci" and args.startswith("r29,") and pending is not None:
                sub = (pending | int(args.split(",")[1], 16) << 8) & 0xFFFF
                delta = ((delta - sub + 0x8000) & 0xFFFF) - 0x8000
                pending = None
            elif op in ("ldd", "std"):
                q = re.search(r"Y\+(\d+)", args)
                if q and delta + int(q.group(1)) > frame:
                    hits[fn] = max(hits.get(fn, 0), delta + int(q.group(1)) - frame)
            if (op == "out" and args == "0x3d,r28") or op in ("rjmp", "jmp", "ret", "reti"):
                delta, pending = 0, None
    return hits


def stack_estimate(elf, parts=()):
    """Worst-case stack depth from the call graph: (bytes from `main`, bytes of the deepest
    interrupt handler, list of the deepest path, notes).

    Each function costs its pushes + its frame (`in r28,0x3d; subi/sbci` or `sbiw`) + 3 bytes
    of return address (ATmega2560); `call`/`rcall` edges give the graph. Indirect calls
    (`icall`/`eicall`) and recursion cannot be bounded this way and are listed in the notes."""
    out = subprocess.run(["avr-objdump", "-d", str(elf)], check=True, capture_output=True, text=True)
    funcs, addr_of, order, cur = {}, {}, [], None
    for line in out.stdout.splitlines():
        m = re.match(r"^([0-9a-f]+) <(.+)>:$", line)
        if m:
            cur = m.group(2)
            addr_of[int(m.group(1), 16)] = cur
            funcs[cur] = {"ops": [], "calls": set(), "indirect": False}
            order.append(cur)
            continue
        m = re.match(
            r"^\s+[0-9a-f]+:\s+(?:[0-9a-f]{2} )+\s*(\w+)\s*([^;]*)(?:;\s*(0x[0-9a-f]+))?", line
        )
        if m and cur:
            op, args = m.group(1), re.sub(r"\s", "", m.group(2))
            f = funcs[cur]
            f["ops"].append((op, args))
            if op in ("call", "rcall"):
                target = args if args.startswith("0x") else m.group(3)
                if target:
                    f["calls"].add(int(target, 16))
            elif op in ("icall", "eicall"):
                f["indirect"] = True
    cost = {}
    for name, f in funcs.items():
        ops, i, pushes, frame = f["ops"], 0, 0, 0
        # Prologue: pushes, interleaved in interrupt handlers with saving SREG (`in r0, 0x3f`)
        # and clearing r1.
        while i < len(ops) and (ops[i][0] == "push" or ops[i] in (("in", "r0,0x3f"), ("eor", "r1,r1"))):
            pushes, i = pushes + (ops[i][0] == "push"), i + 1
        if i < len(ops) and ops[i] == ("in", "r28,0x3d"):
            lo = None
            for op, args in ops[i + 1 : i + 6]:
                lo, size = frame_alloc(op, args, lo)
                if size is not None:
                    frame = size
        cost[name] = pushes + frame + 3
    notes, memo = set(), {}

    def depth(name, seen):
        if name in memo:
            return memo[name]
        if name in seen:
            notes.add(f"recursion through {demangle(name)}")
            return (0, [])
        f = funcs.get(name)
        if f is None:
            return (0, [])
        if f["indirect"]:
            notes.add(f"indirect call in {demangle(name)} (callee not counted)")
        best = (0, [])
        for a in f["calls"]:
            callee = addr_of.get(a)
            if callee:
                d = depth(callee, seen | {name})
                if d[0] > best[0]:
                    best = d
        memo[name] = (cost[name] + best[0], [name] + best[1])
        return memo[name]

    main_depth, path = depth("main", frozenset()) if "main" in funcs else (0, [])
    isr = max((depth(n, frozenset())[0] for n in funcs if re.fullmatch(r"__vector_\d+", n)), default=0)
    if parts:
        # Depth below each function whose demangled name ends with one of `parts`.
        return {
            p: max((depth(n, frozenset())[0] for n in funcs if demangle(n).endswith(p)), default=0)
            for p in parts
        }
    return main_depth, isr, [demangle(n) for n in path], sorted(notes)


def sram(elf):
    """(static SRAM bytes, bytes left for the stack) of `elf`."""
    s = sections(elf)
    static = s.get(".data", 0) + s.get(".bss", 0) + s.get(".noinit", 0)
    return static, SRAM_BYTES - static


def fits(elf):
    """(True if the worst-case stack plus a margin fits the SRAM that `elf` leaves, why)."""
    static, room = sram(elf)
    main_depth, isr, _, _ = stack_estimate(elf)
    need = max(main_depth + isr + STACK_MARGIN_BYTES, MIN_STACK_BYTES)
    return room >= need, f"{static} B static SRAM leaves {room} B; the stack needs {need} B"


def low_flash_end(elf):
    """(end of the `lpm`-read constants, load address of .data's image): `.progmem*` (the
    parameter table, `flash::FlashTable`) must end below 64 KB, which a 16-bit `lpm` reaches;
    the .data image too, for QEMU (avr6-lowdata.x). `None` for a symbol not found."""
    out = subprocess.run(["avr-nm", str(elf)], check=True, capture_output=True, text=True).stdout
    addr = {p[2]: int(p[0], 16) for p in (l.split() for l in out.splitlines()) if len(p) == 3}
    return addr.get("__ctors_start"), addr.get("__data_load_start")


def flash_and_sram(elf):
    """(flash bytes: .text + .text_high + .data, static SRAM bytes: .data + .bss + .noinit)."""
    s = sections(elf)
    data = s.get(".data", 0)
    flash = s.get(".text", 0) + s.get(".text_high", 0) + data
    return flash, data + s.get(".bss", 0) + s.get(".noinit", 0)


def report(elf):
    s = sections(elf)
    # .text_high: the code after .data's image (avr6-lowdata.x); absent in the default layout.
    text, data = s.get(".text", 0) + s.get(".text_high", 0), s.get(".data", 0)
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
    main_depth, isr, path, notes = stack_estimate(elf)
    peak = main_depth + isr
    print(
        f"stack (call graph): main {main_depth} B + deepest interrupt {isr} B = {peak} B; "
        f"headroom {stack_room - peak} B"
    )
    print("  deepest path: " + " > ".join(p.split("::")[-1] for p in path))
    parts = stack_estimate(elf, ("shell::start", "shell::receive", "shell::tasks", "shell::next_frame"))
    if any(parts.values()):
        print("  below: " + ", ".join(f"{p.split('::')[-1]} {d} B" for p, d in parts.items()))
    for n in notes:
        print(f"  note: {n}")
    print(
        f"budgets: flash {flash} B of {FLASH_BUDGET_BYTES}; static SRAM + worst stack "
        f"{sram + peak} B of {SRAM_BUDGET_BYTES} ({SRAM_BYTES - sram - peak} B of the 8 KB spare)"
    )
    if flash > FLASH_BUDGET_BYTES:
        print(f"FAIL: flash {flash} B is over the {FLASH_BUDGET_BYTES} B budget")
        ok = False
    if sram + peak > SRAM_BUDGET_BYTES:
        print(f"FAIL: static SRAM + worst stack {sram + peak} B is over the {SRAM_BUDGET_BYTES} B budget")
        ok = False
    if peak > stack_room:
        print(f"FAIL: the worst-case stack ({peak} B) does not fit the {stack_room} B left")
        ok = False
    readers = stack_argument_readers(elf)
    for fn, depth in sorted(readers.items()):
        print(f"FAIL: {demangle(fn)} reads stack-passed arguments (up to {depth} B above its frame):")
        print("      miscompiled on the ATmega2560 by this toolchain; keep arguments <= 18 B")
        ok = False
    if not readers:
        print("arguments: no function reads stack-passed arguments (toolchain bug avoided)")
    if flash > flash_avail:
        print("FAIL: flash does not fit")
        ok = False
    progmem_end, data_image = low_flash_end(elf)
    if progmem_end is not None:
        print(f"flash constants (.progmem, read with lpm) end at {progmem_end:#x} (limit 0x10000)")
        if progmem_end > 0x10000:
            print("FAIL: .progmem reaches past 64 KB: lpm cannot read all of it")
            ok = False
    if data_image is not None and data_image + data > 0x10000:
        print(f"note: .data's load image at {data_image:#x}, above 64 KB: QEMU 7.2 copies it wrong "
              "(the main firmware links with avr6-lowdata.x)")
    if stack_room < MIN_STACK_BYTES:
        print(f"FAIL: less than {MIN_STACK_BYTES} B of SRAM left for the stack")
        ok = False
    return ok


def main():
    # --report-only: print everything, exit 0 (CI prints the figures; the tests in
    # firmware/tests decide what must pass).
    args = [a for a in sys.argv[1:] if a != "--report-only"]
    if args:
        elf = pathlib.Path(args[0])
    else:
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=HERE, check=True)
        elf = release_dir() / ELF_NAME
    ok = report(elf)
    sys.exit(0 if ok or "--report-only" in sys.argv else 1)


if __name__ == "__main__":
    main()
