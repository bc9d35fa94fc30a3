"""Start and stop the real ``pacflyer-sitl`` process (with its plant child) for the tests."""

import os
import re
import signal
import socket
import struct
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def sitl_binary():
    """PACFLYER_SITL, else the release build in CARGO_TARGET_DIR or the workspace target/."""
    if os.environ.get("PACFLYER_SITL"):
        return Path(os.environ["PACFLYER_SITL"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "pacflyer-sitl"


def free_port(kind=socket.SOCK_DGRAM):
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie is dead for our purposes.
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False
    return True


class Sitl:
    """One ``pacflyer-sitl`` process: its ports, state directory and log file.

    ``udp`` is the port the SITL sends to (listen with ``udpin:127.0.0.1:PORT``), ``tcp``
    its TCP server. The storage file lives in ``state_dir`` so a restart keeps parameters
    and the mission."""

    def __init__(self, state_dir, speedup="4", udp=None, tcp=None, extra=(), mavsdk_port=None,
                 tlog=True, rc=True):
        self.state_dir = Path(state_dir)
        self.state_dir.mkdir(parents=True, exist_ok=True)
        self.speedup = speedup
        self.udp = udp or free_port()
        self.tcp = tcp or free_port(socket.SOCK_STREAM)
        self.mavsdk_port = mavsdk_port
        # The simulated receiver's UDP input on a free port (two SITLs cannot share 5501);
        # rc=False: no receiver (--no-rc).
        self.rc = free_port() if rc else None
        self.extra = list(extra)
        self.proc = None
        self.log_path = self.state_dir / "sitl.log"
        self.tlog = self.state_dir / "flight.tlog" if tlog else None
        self.starts = 0

    def args(self):
        a = [str(sitl_binary()), "--state-dir", str(self.state_dir), "--no-default-links",
             "--udp-out", f"127.0.0.1:{self.udp}", "--tcp", f"127.0.0.1:{self.tcp}",
             "--speedup", str(self.speedup), "--stats-interval", "2"]
        a += ["--tlog", str(self.tlog)] if self.tlog else ["--no-tlog"]
        if self.mavsdk_port:
            a += ["--udp-out", f"127.0.0.1:{self.mavsdk_port}"]
        a += ["--rc-udp", f"127.0.0.1:{self.rc}"] if self.rc else ["--no-rc"]
        return a + self.extra

    def send_rc(self, channels_us):
        """One datagram to the simulated receiver (ArduPilot SITL's format: 8 or 16
        little-endian u16 pulse widths, 0 = channel unchanged); the receiver holds them."""
        assert len(channels_us) in (8, 16)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.sendto(struct.pack(f"<{len(channels_us)}H", *channels_us), ("127.0.0.1", self.rc))

    def ground_station(self, rate_hz=10):
        """A pymavlink connection on the vehicle's UDP port with every stream at ``rate_hz``."""
        import gcslib

        m = gcslib.connect(f"udpin:127.0.0.1:{self.udp}")
        gcslib.request_streams(m, rate_hz)
        return m

    def start(self):
        assert self.proc is None or self.proc.poll() is not None, "already running"
        self.starts += 1
        log = open(self.log_path, "ab")
        env = dict(os.environ, RUST_LOG=os.environ.get("RUST_LOG", "info"), NO_COLOR="1")
        self.proc = subprocess.Popen(self.args(), stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env)
        log.close()
        return self

    def log(self):
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""

    def plant_pid(self, timeout=10.0):
        """The plant child's pid, from the SITL's 'plant started' log line."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            pids = re.findall(r"plant started pid=(\d+)", self.log())
            if len(pids) >= self.starts:
                return int(pids[-1])
            time.sleep(0.1)
        raise AssertionError("no 'plant started' line in the log:\n" + self.log()[-3000:])

    def wait_log(self, pattern, timeout=30.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            mt = re.search(pattern, self.log())
            if mt:
                return mt
            if self.proc.poll() is not None:
                break
            time.sleep(0.1)
        raise AssertionError(f"{pattern!r} not in the log:\n" + self.log()[-3000:])

    def stop(self, sig=signal.SIGINT, timeout=15.0):
        """Signal the process and wait; SIGKILL if it does not exit. Returns the exit code."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        return self.proc.returncode

    def loop_stats(self):
        """Every 'loop' statistics line as a dict of floats."""
        out = []
        for line in self.log().splitlines():
            if " loop: " in line and "speed=" in line:
                out.append({k: float(v) for k, v in re.findall(r"(\w+)=([-\d.]+)", line)})
        return out
