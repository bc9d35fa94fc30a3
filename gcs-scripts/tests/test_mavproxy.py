"""MAVProxy, scripted and non-interactive, on the SITL's TCP server: connects, shows the
ArduPlane mode names, loads a ``QGC WPL 110`` file with ``wp load`` (checked on the vehicle
afterwards through a second link with pymavlink)."""

import queue
import re
import shutil
import subprocess
import threading
import time

import pytest

import gcslib
from sitl import REPO

WAYPOINTS = REPO / "gcs-scripts" / "missions" / "hover-box.waypoints"


class Output:
    """Collects a process's stdout in a thread; ``expect`` waits for a regex."""

    def __init__(self, proc):
        self.text = ""
        self.q = queue.Queue()
        threading.Thread(target=self._read, args=(proc,), daemon=True).start()

    def _read(self, proc):
        for line in iter(proc.stdout.readline, ""):
            self.q.put(line)

    def expect(self, pattern, timeout):
        deadline = time.time() + timeout
        while True:
            mt = re.search(pattern, self.text)
            if mt:
                return mt
            left = deadline - time.time()
            if left <= 0:
                raise AssertionError(f"{pattern!r} not in MAVProxy's output:\n{self.text[-3000:]}")
            try:
                self.text += self.q.get(timeout=min(left, 0.5))
            except queue.Empty:
                pass


@pytest.mark.timeout(180)
def test_mavproxy_modes_and_wp_load(sitl, tmp_path):
    exe = shutil.which("mavproxy.py")
    assert exe, "mavproxy.py not installed (pip install -r gcs-scripts/requirements.txt)"
    cmds = f"wp load {WAYPOINTS}; mode QLOITER"
    proc = subprocess.Popen(
        [exe, f"--master=tcp:127.0.0.1:{sitl.tcp}", "--non-interactive", "--no-state",
         "--source-system=250", "--cmd", cmds],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True,
        cwd=tmp_path)
    try:
        out = Output(proc)
        # Mode names come from MAVProxy's ArduPlane table: the HEARTBEAT decodes as a plane.
        out.expect(r"Mode (QSTABILIZE|QHOVER|QLOITER|MANUAL|STABILIZE)", 60)
        out.expect(r"Loaded 7 waypoints? from", 60)
        out.expect(r"Sent all 7 waypoints", 60)
        out.expect(r"Mode QLOITER", 60)
        assert "Unknown mode" not in out.text
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
    # The vehicle has the file's mission (item 0 = home is the vehicle's own).
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}")
    got = gcslib.mission_download(m)
    want = gcslib.load_mission(WAYPOINTS)
    assert [i.key() for i in got[1:]] == [i.key() for i in want[1:]]
    assert m.flightmode == "QLOITER"
