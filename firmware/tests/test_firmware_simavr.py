"""The ATmega2560 firmware's self-tests in simavr (cycle accurate, emulates the EEPROM).

- persistence: firmware/src/bin/persist.rs sets a parameter through the core's PARAM_SET path,
  resets the chip by the watchdog, and checks the value loads back from the EEPROM;
- timing: firmware/src/bin/bench.rs (firmware/bench.py) times the core's loop; every iteration
  must fit the 10 ms fast-loop period with room to spare, and the stack must not reach .bss.

Run: python3 -m pytest firmware/tests/test_firmware_simavr.py (needs simavr: tests/setup.sh).
"""
import importlib.util
import pathlib
import re
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"
RELEASE = FIRMWARE / "target" / "avr-none" / "release"

pytestmark = pytest.mark.skipif(shutil.which("simavr") is None, reason="simavr missing")


@pytest.fixture(scope="module")
def built():
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=FIRMWARE, check=True, timeout=900)
    return RELEASE


def simavr_text(elf, timeout=60):
    proc = subprocess.run(
        ["simavr", "-m", "atmega2560", "-f", "16000000", str(elf)], capture_output=True, timeout=timeout
    )
    return re.sub(rb"\x1b\[[0-9;]*m", b"", proc.stdout + proc.stderr).decode("ascii", "replace")


def test_parameter_survives_a_watchdog_reset(built):
    out = simavr_text(built / "persist.elf")
    boots = re.findall(r"boot reset_flags=(\d+) loaded=(\d+) count=(\d+)", out)
    assert len(boots) == 2, out
    (flags1, loaded1, count), (flags2, loaded2, _) = boots
    assert int(flags1) & 1 and loaded1 == "0", "first boot: power-on, erased EEPROM"
    assert int(flags2) & 8 and loaded2 == count, "second boot: watchdog reset, all parameters loaded"
    assert "PASS" in out and "FAIL" not in out, out


def load_bench():
    spec = importlib.util.spec_from_file_location("bench", FIRMWARE / "bench.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_core_loop_fits_the_fast_period(built):
    bench = load_bench()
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
