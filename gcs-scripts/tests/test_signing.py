"""MAVLink 2 signing against the real SITL: pymavlink sets the key with SETUP_SIGNING, the
key survives a restart, and unsigned, wrongly keyed and replayed frames change nothing;
MAVProxy's ``signing setup`` / ``signing key``; the ``--unsigned-link`` option."""

import hashlib
import socket
import time

import pytest
from pymavlink import mavutil

import gcslib
from gcslib import mavlink
from sitl import REPO, free_port

from clients import mavproxy

MISSIONS = REPO / "gcs-scripts" / "missions"
KEY = hashlib.sha256(b"pacflyer e2e signing").digest()
OTHER_KEY = hashlib.sha256(b"not the vehicle's key").digest()
PARAM = "WP_LOITER_RAD"


def tcp(sitl, key=None, source_system=gcslib.GCS_SYSID):
    """A pymavlink client on the SITL's TCP server, signing with ``key`` if given."""
    return gcslib.connect(f"tcp:127.0.0.1:{sitl.tcp}", source_system=source_system,
                          signing_key=key)


def setup_signing(m, key):
    """SETUP_SIGNING with ``key`` and the wall-clock timestamp (as MAVProxy does), then sign."""
    ts = int((time.time() - 1420070400) * 1e5)
    m.mav.setup_signing_send(m.target_system, m.target_component, list(key), ts)
    gcslib.wait_msg(m, "STATUSTEXT", 10, cond=lambda t: t.text.startswith("Signing: key set"))
    m.setup_signing(key, sign_outgoing=True)


def state(m):
    """(armed, custom mode, mission length, PARAM) as the signed client sees them."""
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
    return (gcslib.is_armed(hb), hb.custom_mode, len(gcslib.mission_download(m)),
            gcslib.param_get(m, PARAM))


def attack(a):
    """Everything an attacker would try, unsigned or with a wrong key: arm (forced), change
    mode (two ways), clear the mission, set a parameter. Returns the COMMAND_ACKs it got."""
    t, c = a.target_system, a.target_component
    a.mav.command_long_send(t, c, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 21196, 0, 0, 0, 0, 0)
    a.mav.command_long_send(t, c, mavlink.MAV_CMD_DO_SET_MODE, 0,
                            mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 2, 0, 0, 0, 0, 0)
    a.mav.set_mode_send(t, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 2)
    a.mav.mission_clear_all_send(t, c)
    a.mav.param_set_send(t, c, PARAM.encode(), 12.5, mavlink.MAV_PARAM_TYPE_REAL32)
    acks = []
    deadline = time.time() + 3
    while time.time() < deadline:
        msg = a.recv_match(type=["COMMAND_ACK", "MISSION_ACK"], blocking=True, timeout=0.3)
        if msg is not None:
            acks.append(msg)
    return acks


def signed_frames(m, n=20):
    """How many of the next ``n`` frames from the vehicle carried a valid signature."""
    good0 = m.mav.signing.goodsig_count
    seen = 0
    while seen < n:
        if m.recv_match(blocking=True, timeout=2) is None:
            break
        seen += 1
    return m.mav.signing.goodsig_count - good0, seen


@pytest.mark.timeout(300)
def test_signing_setup_survives_restart_and_refuses_unsigned_wrong_key_and_replay(sitl):
    m = tcp(sitl)
    gcslib.request_streams(m, 4)
    items = gcslib.load_mission(MISSIONS / "hover-box.plan")
    assert gcslib.mission_upload(m, items) == mavlink.MAV_MISSION_ACCEPTED
    assert gcslib.param_set(m, PARAM, 80.0) == 80.0
    setup_signing(m, KEY)
    good, seen = signed_frames(m)
    assert seen == 20 and good == 20, f"{good} of {seen} frames from the vehicle signed"
    before = state(m)
    assert before[0] is False and before[2] == len(items)

    # An unsigned attacker on the same TCP port, and one with the wrong key (which reads
    # whatever the vehicle sends, so that an answer to it would be seen).
    for key in (None, OTHER_KEY):
        a = tcp(sitl, None, source_system=254)
        if key is not None:
            a.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=lambda mav, i: True)
        acks = attack(a)
        assert acks == [], f"the vehicle answered an attacker: {acks}"
        assert state(m) == before, f"state changed by an attacker with key {key!r}"
        a.close()

    # A replay: a signed PARAM_SET captured on the wire is accepted once, never again. (It
    # goes out before the client signs anything newer: a frame older than the last one of
    # its stream is a replay too.)
    raw = socket.create_connection(("127.0.0.1", sitl.tcp))
    time.sleep(0.5)
    frame = m.mav.param_set_encode(m.target_system, m.target_component, PARAM.encode(), 55.0,
                                   mavlink.MAV_PARAM_TYPE_REAL32).pack(m.mav)
    raw.sendall(frame)
    gcslib.wait_msg(m, "PARAM_VALUE", 5, heartbeat=False,
                    cond=lambda p: p.param_id == PARAM and p.param_value == 55.0)
    assert gcslib.param_set(m, PARAM, 80.0) == 80.0
    raw.sendall(frame)
    time.sleep(1.5)
    assert gcslib.param_get(m, PARAM) == 80.0, "a replayed frame was acted on"

    # The vehicle said why: its STATUSTEXTs (the SITL logs each one it sends) counted every
    # reason, the replay too.
    sitl.wait_log(r"Signing: rejected \d+, unsigned \d+, bad sig \d+, old ts", 15)
    m.close()

    # Restart: the key is in the storage file; a new signed client works, the others do not,
    # and the captured frame is still refused.
    assert sitl.stop() == 130
    sitl.start()
    m = tcp(sitl, KEY)
    gcslib.request_streams(m, 4)
    good, seen = signed_frames(m)
    assert seen == 20 and good == 20, "the vehicle signs after the restart"
    assert state(m) == before
    assert gcslib.param_set(m, PARAM, 81.0) == 81.0, "the signed client is obeyed"
    a = tcp(sitl, None, source_system=254)
    assert attack(a) == []
    raw = socket.create_connection(("127.0.0.1", sitl.tcp))
    raw.sendall(frame)
    time.sleep(1.5)
    assert state(m) == before[:3] + (81.0,)

    # An all-zero key turns signing off again (signed, so accepted).
    m.mav.setup_signing_send(m.target_system, m.target_component, [0] * 32, 0)
    m.disable_signing()  # the vehicle's frames are unsigned from now on
    gcslib.wait_msg(m, "STATUSTEXT", 10, cond=lambda t: t.text.startswith("Signing: disabled"))
    u = tcp(sitl, None, source_system=252)
    assert gcslib.param_set(u, PARAM, 82.0) == 82.0, "unsigned accepted once signing is off"


@pytest.mark.timeout(200)
def test_unsigned_link_option_and_rate_limited_reports(sitl_factory):
    bad = sitl_factory(extra=["--unsigned-link", "127.0.0.1:1"])
    # The address names no link: a usage error, not a silently signed port.
    bad.start()
    assert bad.proc.wait(30) == 2
    assert "--unsigned-link 127.0.0.1:1: no ground link has that address" in bad.log()

    # A second TCP server, without signing; the first keeps it.
    local = free_port(socket.SOCK_STREAM)
    # Real time: the report interval is the vehicle's 10 s.
    s = sitl_factory(speedup="1",
                     extra=["--tcp", f"127.0.0.1:{local}", "--unsigned-link", f"127.0.0.1:{local}"])
    s.start()
    s.wait_log("ground link without MAVLink 2 signing")
    m = tcp(s)
    gcslib.request_streams(m, 4)
    setup_signing(m, KEY)
    # An unsigned client on the unsigned link is obeyed, and is sent unsigned frames.
    t = gcslib.connect(f"tcp:127.0.0.1:{local}", source_system=253)
    assert gcslib.param_set(t, PARAM, 70.0) == 70.0
    assert t.mav.signing.sig_count == 0
    # On the signed link the same unsigned PARAM_SET changes nothing, however often it comes;
    # the vehicle reports the rejections at most once per 10 s.
    a = tcp(s, None, source_system=254)
    reports = []
    sent = 0
    stop = time.time() + 25
    while time.time() < stop:
        a.mav.param_set_send(1, 1, PARAM.encode(), 71.0, mavlink.MAV_PARAM_TYPE_REAL32)
        sent += 1
        while (msg := t.recv_match(type="STATUSTEXT", blocking=False)) is not None:
            if msg.text.startswith("Signing: rejected"):
                reports.append(msg.text)
        time.sleep(0.05)
    print(f"flood: {sent} unsigned PARAM_SETs in 25 s, {len(reports)} reports: {reports}")
    assert sent > 300
    assert gcslib.param_get(t, PARAM) == 70.0
    assert 2 <= len(reports) <= 3, reports
    assert any("unsigned" in r for r in reports), reports


@pytest.mark.timeout(200)
def test_mavproxy_signing_setup_and_key(sitl, tmp_path):
    with mavproxy(sitl.tcp, tmp_path, "signing,param,mode") as (child, log):
        child.expect(r"Received \d+ parameters")
        child.sendline("signing setup pacflyer-passphrase")
        child.expect("Sent secret_key")
        child.expect("Setup signing key")
        child.expect("Signing: key set")
        child.sendline(f"param set {PARAM} 66")
        time.sleep(1)
        child.sendline(f"param fetch {PARAM}")
        child.expect(rf"{PARAM} = 66\.0")
    key = hashlib.sha256(b"pacflyer-passphrase").digest()
    # Unsigned: ignored; with MAVProxy's key: obeyed.
    a = tcp(sitl, None, source_system=254)
    assert attack(a) == []
    m = tcp(sitl, key)
    assert gcslib.param_get(m, PARAM) == 66.0
    m.close()
    # A new MAVProxy with only `signing key` (no setup) talks to the keyed vehicle.
    with mavproxy(sitl.tcp, tmp_path, "signing,param") as (child, log):
        child.sendline("signing key pacflyer-passphrase")
        child.expect("Setup signing key")
        # Its parameter download, ignored while unsigned, now completes.
        child.expect(r"Received \d+ parameters")
        child.sendline(f"param set {PARAM} 67")
        time.sleep(1)
        child.sendline(f"param fetch {PARAM}")
        child.expect(rf"{PARAM} = 67\.0", timeout=30)
