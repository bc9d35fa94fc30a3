"""Shared fixtures of the firmware tests: the release build (once per session) and the size
report's verdict, so that a test needing the core to fit the 8 KB SRAM fails with the measured
numbers (static SRAM, stack estimate) rather than with a board that hangs silently."""
import importlib.util
import pathlib
import subprocess

import pytest

FIRMWARE = pathlib.Path(__file__).resolve().parents[1]


def load(name, file):
    spec = importlib.util.spec_from_file_location(name, FIRMWARE / file)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


size_report = load("size_report", "size-report.py")
bench = load("bench", "bench.py")
RELEASE = size_report.release_dir()


@pytest.fixture(scope="session")
def built():
    """Build every firmware binary (release); returns the directory of the ELFs."""
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=FIRMWARE, check=True, timeout=900)
    return RELEASE


def require_fit(elf):
    """Fail the calling test if the worst-case stack of `elf` does not fit its free SRAM
    (size-report.py's call-graph estimate plus a margin): the board would then overwrite its
    statics or hang, and the test's own failure would not say why."""
    ok, why = size_report.fits(elf)
    if not ok:
        pytest.fail(
            f"{elf.name} does not fit the 8 KB SRAM ({why}); `firmware/size-report.py` lists "
            "the largest statics and the deepest stack path",
            pytrace=False,
        )
