"""Ground-link faults between pymavlink and the real SITL (gcs-scripts/faultproxy.py on its UDP
output): a 100-item mission upload and download, the full parameter list, a parameter set and
a mode change, each retried by the client as a ground station would, and checked over a clean
TCP link: every operation completes correctly or fails with a clear error, and the vehicle never
holds a mixed mission or a value nobody sent. Prints completion rates and times per level."""

import os
import time

import pytest

import gcslib
from faultproxy import Faults, FaultProxy
from gcslib import Item, mavlink
from sitl import free_port

HOME = (47.3977, 8.5456)
ATTEMPTS = 4
PARAM = "WP_LOITER_RAD"

LEVELS = {
    "loss30": Faults(loss=0.3),
    "dup_reorder": Faults(dup=0.2, reorder=0.2),
    "delay300": Faults(delay_s=0.3, jitter_s=0.02),
    "outage2s": Faults(outage=(2.0, 3.0)),
}


def mission(n, alt):
    """Home and ``n - 1`` waypoints at ``alt`` (two missions differ in every item)."""
    items = [Item(seq=0, frame=0, command=16, current=0, autocontinue=1, param1=0.0,
                  param2=0.0, param3=0.0, param4=0.0, x=int(HOME[0] * 1e7), y=int(HOME[1] * 1e7),
                  z=0.0)]
    for k in range(1, n):
        items.append(Item(seq=k, frame=3, command=mavlink.MAV_CMD_NAV_WAYPOINT, current=0,
                          autocontinue=1, param1=0.0, param2=0.0, param3=0.0, param4=0.0,
                          x=int((HOME[0] + k * 1e-4) * 1e7), y=int(HOME[1] * 1e7), z=alt))
    return items


def upload(m, items, timeout=60.0):
    """A mission upload that survives loss: MISSION_COUNT again while no request came, answer
    every request (the vehicle re-requests what it misses), and start over after 4.5 s of
    silence (the vehicle gave up, and its MISSION_ACK saying so was lost). The ACK type, or
    GcsError."""
    m.mav.mission_count_send(m.target_system, m.target_component, len(items), 0)
    deadline = time.time() + timeout
    requested = False
    silent = 0
    while time.time() < deadline:
        try:
            msg = gcslib.wait_msg(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 1.5)
            silent = 0
        except gcslib.GcsError:
            silent += 1
            if not requested or silent >= 3:
                requested, silent = False, 0
                m.mav.mission_count_send(m.target_system, m.target_component, len(items), 0)
            continue
        if msg.get_type() == "MISSION_ACK":
            if msg.type == mavlink.MAV_MISSION_ACCEPTED and not requested:
                continue  # the ACK of an earlier transfer, delayed or duplicated
            return msg.type
        requested = True
        if msg.seq >= len(items):
            continue
        it = items[msg.seq]
        m.mav.mission_item_int_send(m.target_system, m.target_component, it.seq, it.frame,
                                    it.command, it.current, it.autocontinue, it.param1,
                                    it.param2, it.param3, it.param4, it.x, it.y, it.z, 0)
    raise gcslib.GcsError("mission upload: no MISSION_ACK")


def keys(items):
    return [i.key() for i in items[1:]]


def attempt(op):
    """Run ``op`` up to ATTEMPTS times: (result or None, attempts used, seconds, errors)."""
    t0 = time.time()
    errors = []
    for n in range(1, ATTEMPTS + 1):
        try:
            return op(), n, time.time() - t0, errors
        except gcslib.GcsError as e:
            errors.append(str(e))
    return None, ATTEMPTS, time.time() - t0, errors


#: The levels besides 30 % loss take about 5 minutes each: run them with
#: PACFLYER_LINK_FAULTS=all.
ALL_LEVELS = os.environ.get("PACFLYER_LINK_FAULTS") == "all"


@pytest.mark.timeout(900)
@pytest.mark.parametrize("level", [
    pytest.param(k, marks=[] if k == "loss30" or ALL_LEVELS else
                 [pytest.mark.skip(reason="PACFLYER_LINK_FAULTS=all runs this level")])
    for k in LEVELS])
def test_ground_operations_through_link_faults(sitl_factory, level):
    s = sitl_factory()
    proxy = FaultProxy(s.udp, free_port(), LEVELS[level], seed=7).start()
    s.start()

    def clean():
        """A new client on the fault-free TCP link (nothing stale in its buffer)."""
        return gcslib.connect(f"tcp:127.0.0.1:{s.tcp}")

    try:
        old = mission(100, 40.0)
        assert upload(clean(), old) == mavlink.MAV_MISSION_ACCEPTED
        new = mission(100, 60.0)

        m = gcslib.connect(f"udpout:127.0.0.1:{proxy.client_sock.getsockname()[1]}", timeout=60)
        gcslib.request_streams(m, 4)
        report = {}

        def check_mission():
            got = keys(gcslib.mission_download(clean(), timeout=60))
            assert got in (keys(old), keys(new)), "a mixed or foreign mission on the vehicle"
            return got

        def do_upload():
            r = upload(m, new, timeout=150)
            if r != mavlink.MAV_MISSION_ACCEPTED:
                raise gcslib.GcsError(f"upload refused: {r}")
            return r

        r, n, t, errs = attempt(do_upload)
        report["upload"] = (r is not None, n, t)
        on_vehicle = check_mission()
        if r is not None:
            assert on_vehicle == keys(new)

        # Re-requests after 0.3 s (a round trip here is far shorter; with 300 ms of delay each
        # way some answers arrive after their re-request, and are taken then).
        item_s = 0.3 + 2 * LEVELS[level].delay_s
        r, n, t, errs = attempt(lambda: gcslib.mission_download(
            m, timeout=150, count_timeout=3, item_timeout=item_s))
        report["download"] = (r is not None, n, t)
        if r is not None:
            assert keys(r) == on_vehicle, "the download differs from the stored mission"

        want = gcslib.param_list(clean())
        r, n, t, errs = attempt(lambda: gcslib.param_list(m, timeout=60))
        report["param_list"] = (r is not None, n, t)
        if r is not None:
            assert r == want

        r, n, t, errs = attempt(lambda: gcslib.param_set(m, PARAM, 77.5))
        report["param_set"] = (r == 77.5, n, t)
        assert gcslib.param_get(clean(), PARAM) in (want[PARAM], 77.5)

        def mode():
            gcslib.set_mode(m, "QHOVER", timeout=10)
            return True
        r, n, t, errs = attempt(mode)
        report["mode"] = (r is not None, n, t)
        c = clean()
        hb = gcslib.wait_msg(c, "HEARTBEAT", 5)
        assert hb.custom_mode in (gcslib.mode_number(c, "QHOVER"),
                                  gcslib.mode_number(c, "QSTABILIZE"))
        if r is not None:
            assert hb.custom_mode == gcslib.mode_number(c, "QHOVER")

        done = sum(ok for ok, _, _ in report.values())
        print(f"\n{level} ({LEVELS[level]}): {done}/{len(report)} completed; " + ", ".join(
            f"{k} {'ok' if ok else 'FAILED'} in {n} attempt(s) {t:.1f} s"
            for k, (ok, n, t) in report.items()) + f"; proxy {proxy.counters}")
        # At 30 % loss a ground station must still get everything done with a few retries.
        assert done == len(report), report
    finally:
        proxy.stop()
