"""Shared fixtures of the firmware tests: the release build (once per session) and the size
report's verdict, so that a test needing the core to fit the 8 KB SRAM fails with the measured
numbers (static SRAM, stack estimate) rather than with a board that hangs silently; and what
the emulator tests (QEMU, the board simulator) share: a process with a pymavlink link to the
firmware's USART0, started, waited for and stopped the same way."""
import contextlib
import importlib.util
import os
import pathlib
import socket
import subprocess
import time

import pytest
from pymavlink import mavutil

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


# The board-simulator tests' `pytestmark`: pacflyer-boardsim links simavr.
needs_simavr = pytest.mark.skipif(
    not pathlib.Path("/usr/include/simavr/sim_avr.h").exists(),
    reason="libsimavr-dev missing: run tests/setup.sh",
)


@pytest.fixture(scope="session")
def boardsim_exe():
    """The simulator binary: built as `cargo test` builds it (test profile, target/debug)."""
    env = os.environ.get("PACFLYER_BOARDSIM")
    if env:
        return pathlib.Path(env)
    subprocess.run(
        ["cargo", "test", "-p", "pacflyer-boardsim", "--no-run", "-q"], cwd=FIRMWARE.parent, check=True, timeout=1800
    )
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", FIRMWARE.parent / "target"))
    return target / "debug" / "pacflyer-boardsim"


@pytest.fixture(scope="session")
def firmware_elf(built):
    """The release firmware, or PACFLYER_FW_ELF."""
    env_elf = os.environ.get("PACFLYER_FW_ELF")
    return pathlib.Path(env_elf) if env_elf else built / "pacflyer-firmware.elf"


def free_port(kind=socket.SOCK_STREAM):
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def recv_until(mav, mtype, timeout, cond=None):
    """The first message of ``mtype`` (and ``cond``) within ``timeout`` seconds, or None."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = mav.recv_match(type=mtype, blocking=True, timeout=0.2)
        if m is not None and (cond is None or cond(m)):
            return m
    return None


class EmulatedBoard:
    """An emulator process running the firmware (in a session of its own, so that its
    children go with it) and, once `connect` is called, a pymavlink link to its USART0 on a
    local TCP port. Subclasses start the process."""

    RECV_TIMEOUT_S = 10.0
    STOP_TIMEOUT_S = 5.0
    proc = None
    mav = None

    def connect(self, port):
        self.mav = mavutil.mavlink_connection(
            f"tcp:127.0.0.1:{port}", source_system=255, source_component=190
        )

    def output(self):
        """What the process said, for failure messages (nothing unless a subclass keeps it)."""
        return ""

    def recv(self, mtype, timeout=None, cond=None):
        return recv_until(self.mav, mtype, self.RECV_TIMEOUT_S if timeout is None else timeout, cond)

    def close(self):
        try:
            if self.mav is not None:
                self.mav.close()
        finally:
            if self.proc is not None and self.proc.poll() is None:
                self.proc.terminate()
                try:
                    self.proc.wait(timeout=self.STOP_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(timeout=5)


@contextlib.contextmanager
def booted(board, timeout, cond=None):
    """`board` once the firmware's first HEARTBEAT (matching `cond`) came, with `board.target`
    its (system, component); the board is closed at the end of the block."""
    try:
        hb = board.recv("HEARTBEAT", timeout=timeout, cond=cond)
        assert hb is not None, f"no HEARTBEAT from the firmware\n{board.output()}"
        board.target = (hb.get_srcSystem(), hb.get_srcComponent())
        yield board
    finally:
        board.close()
