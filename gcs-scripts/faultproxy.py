#!/usr/bin/env python3
"""A UDP proxy that injects ground-link faults between a ground station and a vehicle's UDP
output: loss, duplication, reordering, delay with jitter, and periodic outages, per datagram
and per direction, from a seeded random generator (a run is repeatable).

Usage: faultproxy.py --vehicle-port P --client-port Q [--loss 0.3] [--dup 0.05]
       [--reorder 0.05] [--delay-ms 300] [--jitter-ms 20] [--outage 2,10] [--seed 1]

The vehicle sends to 127.0.0.1:P (the proxy listens there, as a ground station would); a
ground station talks to 127.0.0.1:Q (e.g. pymavlink ``udpout:127.0.0.1:Q``) and is answered
from there. The proxy learns both peers from their first datagram. ``--outage D,T``: the link
is down (both directions) for D seconds out of every T. Reordering holds a datagram back by
50-150 ms so that later ones overtake it. Prints its counters on exit (Ctrl-C).
"""
import argparse
import heapq
import random
import select
import socket
import threading
import time


class Faults:
    def __init__(self, loss=0.0, dup=0.0, reorder=0.0, delay_s=0.0, jitter_s=0.0,
                 outage=None):
        self.loss, self.dup, self.reorder = loss, dup, reorder
        self.delay_s, self.jitter_s = delay_s, jitter_s
        self.outage = outage  # (down_s, period_s) or None

    def __repr__(self):
        return (f"loss {self.loss:.0%}, dup {self.dup:.0%}, reorder {self.reorder:.0%}, "
                f"delay {self.delay_s * 1000:.0f}+-{self.jitter_s * 1000:.0f} ms, outage {self.outage}")


class FaultProxy:
    """The proxy as an object for tests: ``start()`` runs it in a thread, ``stop()`` ends it.
    ``counters`` per direction ("up": ground to vehicle, "down": vehicle to ground)."""

    def __init__(self, vehicle_port, client_port, faults, seed=1, host="127.0.0.1"):
        self.faults = faults
        self.rng = random.Random(seed)
        self.vehicle_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.vehicle_sock.bind((host, vehicle_port))
        self.client_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.client_sock.bind((host, client_port))
        self.vehicle_addr = None
        self.client_addr = None
        self.queue = []  # (due time, order, socket, datagram, "up"/"down")
        self.order = 0
        self.counters = {d: dict(received=0, dropped=0, duplicated=0, reordered=0, sent=0,
                                 outage_dropped=0) for d in ("up", "down")}
        self.t0 = time.monotonic()
        self._stop = threading.Event()
        self._thread = None

    def in_outage(self, now):
        if not self.faults.outage:
            return False
        down, period = self.faults.outage
        # Up first: the first outage starts `period - down` seconds in.
        return (now - self.t0) % period >= period - down

    def _schedule(self, now, sock, data, direction):
        f, c = self.faults, self.counters[direction]
        c["received"] += 1
        if self.in_outage(now):
            c["outage_dropped"] += 1
            return
        if self.rng.random() < f.loss:
            c["dropped"] += 1
            return
        copies = 1
        if self.rng.random() < f.dup:
            copies = 2
            c["duplicated"] += 1
        for _ in range(copies):
            delay = f.delay_s + (self.rng.uniform(-f.jitter_s, f.jitter_s) if f.jitter_s else 0.0)
            if self.rng.random() < f.reorder:
                delay += self.rng.uniform(0.05, 0.15)
                c["reordered"] += 1
            self.order += 1
            heapq.heappush(self.queue, (now + max(delay, 0.0), self.order, sock, data, direction))

    def _flush(self, now):
        while self.queue and self.queue[0][0] <= now:
            _, _, sock, data, direction = heapq.heappop(self.queue)
            dest = self.client_addr if direction == "down" else self.vehicle_addr
            if dest is None:
                continue
            # A datagram due during an outage is lost too (it was "in the air").
            if self.in_outage(now):
                self.counters[direction]["outage_dropped"] += 1
                continue
            try:
                sock.sendto(data, dest)
                self.counters[direction]["sent"] += 1
            except OSError:
                pass

    def run(self):
        socks = [self.vehicle_sock, self.client_sock]
        while not self._stop.is_set():
            now = time.monotonic()
            timeout = 0.05
            if self.queue:
                timeout = min(timeout, max(0.0, self.queue[0][0] - now))
            ready, _, _ = select.select(socks, [], [], timeout)
            now = time.monotonic()
            for s in ready:
                try:
                    data, addr = s.recvfrom(65535)
                except OSError:
                    continue
                if s is self.vehicle_sock:
                    self.vehicle_addr = addr
                    self._schedule(now, self.client_sock, data, "down")
                else:
                    self.client_addr = addr
                    self._schedule(now, self.vehicle_sock, data, "up")
            self._flush(now)

    def start(self):
        self._thread = threading.Thread(target=self.run, daemon=True)
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        if self._thread:
            self._thread.join(2)
        self.vehicle_sock.close()
        self.client_sock.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicle-port", type=int, required=True)
    ap.add_argument("--client-port", type=int, required=True)
    ap.add_argument("--loss", type=float, default=0.0)
    ap.add_argument("--dup", type=float, default=0.0)
    ap.add_argument("--reorder", type=float, default=0.0)
    ap.add_argument("--delay-ms", type=float, default=0.0)
    ap.add_argument("--jitter-ms", type=float, default=0.0)
    ap.add_argument("--outage", help="DOWN_S,PERIOD_S")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    for p in (a.loss, a.dup, a.reorder):
        if not 0.0 <= p <= 1.0:
            ap.error("probabilities are 0..1")
    outage = None
    if a.outage:
        try:
            down, period = (float(x) for x in a.outage.split(","))
        except ValueError:
            ap.error("--outage DOWN_S,PERIOD_S")
        if not 0 < down < period:
            ap.error("--outage: 0 < DOWN_S < PERIOD_S")
        outage = (down, period)
    faults = Faults(a.loss, a.dup, a.reorder, a.delay_ms / 1000, a.jitter_ms / 1000, outage)
    proxy = FaultProxy(a.vehicle_port, a.client_port, faults, a.seed)
    print(f"fault proxy: vehicle -> 127.0.0.1:{a.vehicle_port}, ground -> 127.0.0.1:{a.client_port}; {faults}")
    try:
        proxy.run()
    except KeyboardInterrupt:
        pass
    finally:
        proxy.stop()
        print(proxy.counters)


if __name__ == "__main__":
    main()
