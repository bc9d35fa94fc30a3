"""Bad input on the ground links: random bytes, truncated frames, bad CRCs, out-of-range
command parameters and mission items, a flood of requests. Expected: no crash, the right
NACKs, and the control loop's timing unaffected, measured two ways at 1x real time:
the vehicle's clock (SYSTEM_TIME.time_boot_ms) against the wall clock, and the SITL's own loop
statistics (how late each control step ran against its deadline)."""

import math
import random
import socket
import threading
import time

import pytest

import gcslib
from gcslib import mavlink


def fresh_system_time(m):
    """The next SYSTEM_TIME after everything already queued on our socket (a stale one from
    the socket buffer would make the vehicle's clock look slow)."""
    while m.recv_match(blocking=False) is not None:
        pass
    msg = gcslib.wait_msg(m, "SYSTEM_TIME", 5)
    return msg.time_boot_ms, time.time()


def clock_ratio(m, wall_s):
    """Vehicle seconds per wall second over ``wall_s``, from SYSTEM_TIME (10 Hz)."""
    a, ta = fresh_system_time(m)
    time.sleep(wall_s)
    b, tb = fresh_system_time(m)
    return (b - a) * 1e-3 / (tb - ta)


def frame(m, msg):
    return msg.pack(m.mav)


def mission_ack_for(m, items, count=None):
    """Upload ``items`` (gcslib.Item) and return the MISSION_ACK type."""
    m.mav.mission_count_send(m.target_system, m.target_component, count or len(items), 0)
    while True:
        msg = gcslib.wait_msg(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 10)
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        it = items[min(msg.seq, len(items) - 1)]
        m.mav.mission_item_int_send(m.target_system, m.target_component, msg.seq, it.frame,
                                    it.command, 0, 1, it.param1, it.param2, it.param3,
                                    it.param4, it.x, it.y, it.z, 0)


def item(seq, command=16, frame=3, x=473977000, y=85456000, z=20.0, p1=0.0):
    return gcslib.Item(seq=seq, frame=frame, command=command, current=0, autocontinue=1,
                       param1=p1, param2=0.0, param3=0.0, param4=0.0, x=x, y=y, z=z)


@pytest.mark.timeout(240)
def test_bad_input_gets_nacks_and_leaves_the_loop_alone(sitl_factory):
    sitl = sitl_factory(speedup="1").start()
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}")
    assert gcslib.set_message_interval(m, mavlink.MAVLINK_MSG_ID_SYSTEM_TIME, 10) == \
        mavlink.MAV_RESULT_ACCEPTED
    baseline = clock_ratio(m, 3.0)
    assert abs(baseline - 1.0) < 0.05, baseline

    # Out-of-range command parameters and unknown commands: the right result, nothing done.
    R = mavlink
    assert gcslib.command(m, R.MAV_CMD_COMPONENT_ARM_DISARM, [2]) == R.MAV_RESULT_DENIED
    assert gcslib.command(m, R.MAV_CMD_DO_SET_MODE, [1, 99]) == R.MAV_RESULT_UNSUPPORTED
    assert gcslib.command(m, R.MAV_CMD_DO_SET_MODE, [1, math.nan]) == R.MAV_RESULT_DENIED
    assert gcslib.command(m, R.MAV_CMD_NAV_TAKEOFF, [0, 0, 0, 0, 0, 0, math.nan]) == R.MAV_RESULT_DENIED
    assert gcslib.command(m, 31337) == R.MAV_RESULT_UNSUPPORTED
    assert gcslib.command(m, R.MAV_CMD_SET_MESSAGE_INTERVAL, [16_777_215, 1000]) == R.MAV_RESULT_DENIED
    assert gcslib.command(m, R.MAV_CMD_DO_CHANGE_SPEED, [0, 1e9]) == R.MAV_RESULT_DENIED

    # Bad mission items: the MAV_MISSION_RESULT that names the problem.
    home = item(0, frame=0)
    assert mission_ack_for(m, [home, item(1, x=950_000_000)]) == R.MAV_MISSION_INVALID_PARAM5_X
    assert mission_ack_for(m, [home, item(1, command=31337)]) == R.MAV_MISSION_UNSUPPORTED
    assert mission_ack_for(m, [home, item(1, frame=R.MAV_FRAME_BODY_NED)]) == \
        R.MAV_MISSION_UNSUPPORTED_FRAME
    assert mission_ack_for(m, [home, item(1, z=1e7)]) == R.MAV_MISSION_INVALID_PARAM7
    assert mission_ack_for(m, [home, item(1)], count=60000) == R.MAV_MISSION_NO_SPACE

    # Garbage on both links while a flood of valid requests runs; measure the clock meanwhile.
    rng = random.Random(4)
    arm = frame(m, m.mav.command_long_encode(1, 1, R.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                             1, 21196, 0, 0, 0, 0, 0))
    bad_crc = arm[:-2] + bytes([arm[-2] ^ 0x55, arm[-1]])
    plist = frame(m, m.mav.param_request_list_encode(1, 1))
    stop = threading.Event()
    sent = {"udp": 0, "tcp": 0}

    def attack_udp():
        # From our own socket: a new source address would (rightly) take over the link's replies.
        s, dest = m.port, next(iter(m.clients))
        while not stop.is_set():
            kind = rng.randrange(4)
            if kind == 0:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
            elif kind == 1:
                data = plist[:rng.randrange(1, len(plist))]  # truncated
            elif kind == 2:
                data = bad_crc  # a forced ARM with a wrong CRC: must be ignored
            else:
                data = plist  # valid requests, as fast as we can
            s.sendto(data, dest)
            sent["udp"] += 1
            if sent["udp"] % 50 == 0:
                time.sleep(0.001)  # leave the GIL to the clock measurement now and then

    def attack_tcp():
        c = socket.create_connection(("127.0.0.1", sitl.tcp))
        c.settimeout(0.1)
        while not stop.is_set():
            junk = bytes(rng.randrange(256) for _ in range(512)) + bad_crc + plist[:7]
            try:
                c.sendall(junk)
                c.recv(65536)
            except (socket.timeout, BlockingIOError):
                pass
            sent["tcp"] += 1
        c.close()

    threads = [threading.Thread(target=attack_udp), threading.Thread(target=attack_tcp)]
    stats_before = len(sitl.loop_stats())
    for t in threads:
        t.start()
    try:
        during = clock_ratio(m, 6.0)
    finally:
        stop.set()
        for t in threads:
            t.join(10)
    print(f"vehicle clock: {baseline:.3f}x real time before, {during:.3f}x under attack; sent {sent}")
    assert sent["udp"] > 1000 and sent["tcp"] > 10, sent
    assert abs(during - 1.0) < 0.05, f"vehicle clock ran at {during:.3f}x real time under attack"
    time.sleep(2.5)
    flood_stats = sitl.loop_stats()[stats_before:]
    assert flood_stats, sitl.log()[-2000:]
    # On time on average; a single step may be late by a scheduling hiccup of a loaded
    # machine (the attacker runs on the same two cores: 50.7 ms was seen once at load
    # average 8), but the loop catches up (speed, no overruns) and never stalls for 25 steps.
    for s in flood_stats:
        print("loop under attack:", s)
        assert s["overruns"] == 0, s
        assert s["late_avg_us"] < 1_000, f"steps ran {s['late_avg_us']} us late on average: {s}"
        assert s["late_max_us"] < 250_000, f"a control step ran {s['late_max_us']} us late: {s}"
        assert 0.95 < s["speed"] < 1.05, s
    assert any(s["deferred"] > 0 for s in flood_stats), "the per-step input budget was exercised"

    # Still alive, still answering, and the bad-CRC ARM never armed it.
    assert sitl.proc.poll() is None
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert not gcslib.is_armed(hb)
    assert gcslib.param_get(m, "SCHED_FAST_HZ") == 100.0
