"""Start-up of the real ground clients the end-to-end tests drive, in one place: MAVProxy's own
shell under pexpect (as ArduPilot's autotest drives it) and MAVSDK-Python 4 (``mavsdk.asyncio``)."""

import asyncio
import contextlib
import os
import shutil
import signal
import time

#: MAVSDK listens here; the SITL's second UDP output sends to it (as PX4 SITL's does).
MAVSDK_PORT = 14540


class _Collect:
    """A pexpect log sink that keeps everything MAVProxy printed, for assertion messages."""

    def __init__(self, out):
        self.out = out

    def write(self, s):
        self.out.append(s)

    def flush(self):
        pass


def _kill(child):
    """MAVProxy's threads can outlive SIGHUP/SIGINT; make sure it is gone."""
    if child.isalive():
        os.kill(child.pid, signal.SIGKILL)
        for _ in range(50):
            if not child.isalive():
                break
            time.sleep(0.1)
    try:
        child.close(force=True)
    except Exception:
        pass


@contextlib.contextmanager
def mavproxy(tcp_port, cwd, modules, timeout=60):
    """MAVProxy on the SITL's TCP server with only ``modules`` loaded, as source system 250.

    Yields ``(child, log)``: the pexpect child and the list of everything it printed. A
    pexpect timeout or EOF becomes an AssertionError carrying the last of that output, and
    MAVProxy is killed on the way out whatever happened."""
    import pexpect

    exe = shutil.which("mavproxy.py")
    assert exe, "mavproxy.py not installed (pip install -r gcs-scripts/requirements.txt)"
    child = pexpect.spawn(exe, [f"--master=tcp:127.0.0.1:{tcp_port}", "--no-state",
                                "--source-system=250", f"--default-modules={modules}"],
                          cwd=str(cwd), encoding="utf-8", timeout=timeout)
    log = []
    child.logfile_read = _Collect(log)
    try:
        yield child, log
    except (pexpect.TIMEOUT, pexpect.EOF) as e:
        raise AssertionError(f"MAVProxy: {type(e).__name__}; output:\n{''.join(log)[-3000:]}")
    finally:
        _kill(child)


async def first(gen, cond, timeout):
    """The first item of the async generator ``gen`` for which ``cond`` holds, within
    ``timeout`` seconds (asyncio.TimeoutError otherwise)."""
    async def run():
        async for x in gen:
            if cond(x):
                return x
    return await asyncio.wait_for(run(), timeout)


@contextlib.asynccontextmanager
async def mavsdk_system(port=MAVSDK_PORT):
    """MAVSDK as a ground station on ``udpin://0.0.0.0:port``; yields the first autopilot."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as m:
        await m.add_any_connection(f"udpin://0.0.0.0:{port}")
        system = await m.first_autopilot(timeout_s=30)
        assert system is not None, f"no autopilot seen on {port}"
        yield system
