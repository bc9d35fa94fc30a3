#!/usr/bin/env python3
"""Benchmark: ground-link messages per second through the real SITL (1x real time).

1. telemetry out: every stream group requested at 50 Hz, messages received per second;
2. request/answer: PARAM_REQUEST_READ kept 16 deep in flight, PARAM_VALUE answers per second.

    python3 gcs-scripts/bench_link.py"""

import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "tests"))
import gcslib  # noqa: E402
from sitl import Sitl  # noqa: E402
import tempfile  # noqa: E402


def telemetry_rate(m, seconds):
    gcslib.request_streams(m, 50)
    time.sleep(1.0)
    while m.recv_match(blocking=False):
        pass
    n, t0 = 0, time.time()
    while time.time() - t0 < seconds:
        if m.recv_match(blocking=True, timeout=0.2) is not None:
            n += 1
    return n / (time.time() - t0)


def param_rate(m, seconds, depth=16):
    gcslib.request_streams(m, 0)
    count = len(gcslib.param_list(m))
    n, i, t0 = 0, 0, time.time()
    inflight = 0
    while time.time() - t0 < seconds:
        while inflight < depth:
            m.mav.param_request_read_send(m.target_system, m.target_component, b"", i % count)
            i += 1
            inflight += 1
        msg = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if msg is None:
            inflight = 0  # lost answers: refill the window
        else:
            n += 1
            inflight -= 1
    return n / (time.time() - t0)


def main():
    with tempfile.TemporaryDirectory() as d:
        s = Sitl(d, speedup="1").start()
        try:
            m = gcslib.connect(f"udpin:127.0.0.1:{s.udp}")
            tel = telemetry_rate(m, 5.0)
            par = param_rate(m, 5.0)
        finally:
            s.stop()
    print(f"ground link: telemetry {tel:.0f} msgs/s out (all streams at 50 Hz); "
          f"PARAM_REQUEST_READ -> PARAM_VALUE {par:.0f} answers/s")


if __name__ == "__main__":
    main()
