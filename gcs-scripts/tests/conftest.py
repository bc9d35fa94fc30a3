"""Fixtures for the end-to-end tests: the real SITL process, always stopped at the end, and a
per-test time limit (``@pytest.mark.timeout(S)``, default 120 s) enforced with SIGALRM so a
hung client can never hang CI."""

import signal
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # gcs-scripts/ (gcslib)
sys.path.insert(0, str(Path(__file__).resolve().parent))  # sitl.py

from sitl import Sitl, pid_alive, sitl_binary  # noqa: E402

DEFAULT_TIMEOUT_S = 120


def pytest_configure(config):
    config.addinivalue_line("markers", "timeout(seconds): fail the test after this long")
    config.addinivalue_line("markers", "bench: a benchmark, not run by default")


class TestTimeout(Exception):
    pass


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    mark = item.get_closest_marker("timeout")
    seconds = int(mark.args[0]) if mark else DEFAULT_TIMEOUT_S

    def expire(signum, frame):
        raise TestTimeout(f"test exceeded {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture(scope="session", autouse=True)
def _binary_exists():
    if not sitl_binary().exists():
        pytest.fail(f"{sitl_binary()} not built: cargo build --release --bin pacflyer-sitl")


@pytest.fixture
def sitl_factory(tmp_path):
    """Make SITL processes; every one is stopped (and its plant checked gone) at the end."""
    made = []

    def make(**kw):
        s = Sitl(kw.pop("state_dir", tmp_path / f"sitl{len(made)}"), **kw)
        made.append(s)
        return s

    yield make
    for s in made:
        pids = []
        try:
            pids = [s.plant_pid(timeout=0)] if s.proc else []
        except AssertionError:
            pass
        s.stop()
        for pid in pids:
            for _ in range(50):
                if not pid_alive(pid):
                    break
                import time
                time.sleep(0.1)
            assert not pid_alive(pid), f"plant {pid} outlived the SITL"


@pytest.fixture
def sitl(sitl_factory):
    """A running SITL at 4x real time."""
    return sitl_factory().start()
