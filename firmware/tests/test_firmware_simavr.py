"""The ATmega2560 firmware's self-tests in simavr (cycle accurate, emulates the EEPROM).

- persistence: firmware/src/bin/persist.rs sets a parameter through the core's PARAM_SET path,
  resets the chip by the watchdog, and checks the value loads back from the EEPROM;
- power cuts: firmware/src/bin/powercut.rs resets the chip by the watchdog at 96 points of a
  parameter save (the cut moving 1/96 of 1.25 times the save's time per trial, over the whole
  save and past it), and checks after each reset that the value is the old or the new one,
  never a mix, and that every other parameter kept its value;
- timing: firmware/src/bin/bench.rs (firmware/bench.py) times the core's loop; every iteration
  must fit the 10 ms fast-loop period with room to spare, and the stack must not reach .bss.

Run: python3 -m pytest firmware/tests/test_firmware_simavr.py (needs simavr: tests/setup.sh).
"""
import re
import shutil
import subprocess

import pytest
from conftest import bench, require_fit, size_report

pytestmark = pytest.mark.skipif(shutil.which("simavr") is None, reason="simavr missing")


def simavr_text(elf, timeout=30):
    proc = subprocess.run(
        ["simavr", "-m", "atmega2560", "-f", "16000000", str(elf)], capture_output=True, timeout=timeout
    )
    return re.sub(rb"\x1b\[[0-9;]*m", b"", proc.stdout + proc.stderr).decode("ascii", "replace")


def test_parameter_survives_a_watchdog_reset(built):
    require_fit(built / "persist.elf")
    out = simavr_text(built / "persist.elf")
    boots = re.findall(r"boot reset_flags=(\d+) loaded=(\d+) count=(\d+)", out)
    assert len(boots) == 2, out
    (flags1, loaded1, count), (flags2, loaded2, _) = boots
    assert int(flags1) & 1 and loaded1 == "0", "first boot: power-on, erased EEPROM"
    assert int(flags2) & 8 and loaded2 == count, "second boot: watchdog reset, all parameters loaded"
    assert "PASS" in out and "FAIL" not in out, out


def test_parameter_save_cut_by_watchdog_resets_leaves_old_or_new_value(built):
    require_fit(built / "powercut.elf")
    out = simavr_text(built / "powercut.elf", timeout=240)
    trials = re.findall(r"trial=(\d+) cut_us=(\d+) kept=(old|new)", out)
    print("\n".join(" ".join(t) for t in trials))
    print(re.findall(r"save_us=\d+|cuts=.*", out))
    assert "PASS" in out and "FAIL" not in out, out[-3000:]
    assert len(trials) == 96, out[-3000:]
    kept = [k for _, _, k in trials]
    # Early cuts keep the old value, cuts after the commit the new one: the save was spanned.
    assert kept[0] == "old" and kept[-1] == "new", trials


def test_core_loop_fits_the_fast_period(built):
    require_fit(built / "bench.elf")
    r = bench.run(built / "bench.elf")
    print(bench.summary(r))
    budget = r["cpu_hz"] * r["fast_period_us"] // 1_000_000
    assert r["iterations"] >= 100
    # Every iteration, including the ones that also run the 50 Hz and 10 Hz tasks, leaves at
    # least 10 % of the period for the UART, the MAVLink side and the drivers.
    assert r["all_max_cycles"] < 0.9 * budget, bench.summary(r)
    assert 0 < r["odd_min_cycles"] <= r["odd_mean_cycles"] <= r["odd_max_cycles"]
    # The stack never reached the end of .bss (256 B margin for interrupts at the worst moment).
    assert r["stack_headroom_bytes"] > 256, bench.summary(r)


def test_idle_sleeps_to_the_deadline_and_measures_the_load(built):
    """The main loop's sleep ends at the core's deadline (Timer2's alarm, not a spin), and
    SYS_STATUS's load is the busy share: bench.elf's idle check in simavr."""
    r = bench.run(built / "bench.elf")
    assert 12_000 <= r["idle_slept_us"] <= 12_300, bench.summary(r)
    assert 450 <= r["idle_load_permille"] <= 600, bench.summary(r)


@pytest.mark.xfail(
    strict=True,
    reason="rustc nightly's AVR backend reads stack-passed arguments one byte low on the "
    "ATmega2560; when this passes, the <= 18-byte-arguments rule (size-report.py) can go",
)
def test_toolchain_passes_stack_arguments_right(built):
    out = simavr_text(built / "abicheck.elf")
    assert "many=" in out, out
    assert "PASS" in out, out


def test_firmware_shell_uses_little_sram(built):
    """The board side's own statics (UART rings, clock, frame buffer; the core excluded)."""
    syms = size_report.symbols(built / "pacflyer-firmware.elf")
    own = sum(n for n, kind, name in syms if kind in "bBdD" and name.startswith("pacflyer_firmware")
              and not name.startswith("pacflyer_firmware::shell::CORE"))
    assert 0 < own <= 600, f"{own} B of firmware statics"


def test_firmware_fits_the_budgets(built):
    """Flash <= 240 KB and static SRAM + the call graph's worst stack <= 7 KB (the budgets
    size-report.py checks), with every board driver linked in."""
    elf = built / "pacflyer-firmware.elf"
    flash, sram = size_report.flash_and_sram(elf)
    main_depth, isr, path, _ = size_report.stack_estimate(elf)
    assert flash <= size_report.FLASH_BUDGET_BYTES, f"flash {flash} B"
    worst = sram + main_depth + isr
    assert worst <= size_report.SRAM_BUDGET_BYTES, (
        f"static {sram} B + stack {main_depth + isr} B = {worst} B; deepest: {' > '.join(path)}"
    )


def test_no_function_reads_stack_arguments(built):
    """Stack-passed arguments are miscompiled (test_toolchain_... above): no function of the
    firmware or the core may read any. Fix an offender by giving it at most 18 bytes of
    arguments (a struct by reference, or `#[inline(always)]` over such a function)."""
    readers = size_report.stack_argument_readers(built / "pacflyer-firmware.elf")
    names = sorted(size_report.demangle(f) for f in readers)
    assert not names, f"functions read stack-passed arguments (miscompiled on the board): {names}"


def test_flash_table_reads_back_and_stays_out_of_sram(built):
    """The core's flash::FlashTable (lpm) on the chip: flashcheck.rs puts a 1664-byte table in
    .progmem.data; it must read back exactly and not be in .data (SRAM). And the table-driven
    MAVLink codec on the chip's memory layout decodes and encodes as the generated code."""
    elf = built / "flashcheck.elf"
    out = simavr_text(elf)
    assert "rows=64" in out and "texts=4" in out and "PASS" in out, out
    # The MAVLink codec against the generated code: 52 messages of the board's set, each with
    # a full and a short payload.
    assert "codec_checked=104" in out and "codec_same=104" in out, out
    syms = {name: (size, kind) for size, kind, name in size_report.symbols(elf)}
    rows = [v for k, v in syms.items() if k.endswith("ROWS")]
    assert rows and rows[0] == (1664, "t"), rows  # in .text (flash), not d/D
    assert size_report.sections(elf).get(".data", 0) < 1664
