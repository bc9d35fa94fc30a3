"""Crash consistency of the storage through the real SITL: the process is SIGKILLed at random
moments of parameter saves (PARAM_SET with pymavlink) and of mission uploads, restarted on the
same storage file, and must come back with the complete old or the complete new state: every
parameter at its value before or after the interrupted set, the mission the old or the new one
as a whole, and whatever the vehicle acknowledged stored.

The SITL writes its storage file a byte at a time here (``--storage-byte-us``, as the board's
EEPROM does), so a kill lands inside a record, not only between whole writes. The kill points
come from a seeded random generator; the seed is printed, and ``PACFLYER_CRASH_SEED=N`` replays
a run."""

import os
import random
import struct
import time

import pytest

import gcslib
from gcslib import GcsError, Item, mavlink

SEED = int(os.environ.get("PACFLYER_CRASH_SEED", "20261224"))
#: Microseconds per storage byte: a parameter save (21 bytes through the journal) takes about
#: 7 ms, long enough for a kill to land inside it often, short enough to keep the test quick.
BYTE_US = 300
PARAM_CYCLES = 28
PARAM_SETS = 200
MISSION_CYCLES = 8

#: Parameters the stream sets (rate-loop gains and limits: harmless on the ground), with their
#: ranges from the parameter table.
PARAMS = {
    "Q_A_RAT_RLL_P": (0.0, 100.0), "Q_A_RAT_RLL_I": (0.0, 200.0), "Q_A_RAT_PIT_P": (0.0, 100.0),
    "Q_A_RAT_PIT_I": (0.0, 200.0), "Q_A_RAT_YAW_P": (0.0, 100.0), "Q_A_RAT_YAW_I": (0.0, 200.0),
    "Q_A_RATE_R_MAX": (10.0, 720.0), "Q_A_RATE_P_MAX": (10.0, 720.0),
    "Q_LOIT_SPEED": (0.5, 20.0), "MOT_FR_B": (-50.0, 50.0),
}


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def new_value(rng, name, old):
    """A value in range whose four bytes all differ from ``old``'s, so that a record cut at any
    byte would show as a value nobody set."""
    lo, hi = PARAMS[name]
    ob = struct.pack("<f", old)
    while True:
        v = f32(rng.uniform(lo + 0.01 * (hi - lo), hi))
        if all(a != b for a, b in zip(struct.pack("<f", v), ob)):
            return v


def boot(sitl):
    sitl.start()
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}", timeout=20)
    return m


def echoed_before_death(m, name, value):
    """True if the vehicle's PARAM_VALUE for the set had arrived (read after the kill)."""
    deadline = time.monotonic() + 0.3
    while time.monotonic() < deadline:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.1)
        if p is not None and p.param_id == name and f32(p.param_value) == value:
            return True
    return False


def crash_sitl(sitl_factory, tmp_path):
    return sitl_factory(state_dir=tmp_path / "state", speedup="4", tlog=False,
                        extra=["--storage-byte-us", str(BYTE_US)])


@pytest.mark.timeout(150)
def test_sigkill_during_parameter_saves_leaves_old_or_new_values(sitl_factory, tmp_path):
    print(f"seed {SEED} (PACFLYER_CRASH_SEED replays)")
    rng = random.Random(SEED)
    sitl = crash_sitl(sitl_factory, tmp_path)
    m = boot(sitl)
    before = gcslib.param_list(m)
    model = {n: f32(before[n]) for n in PARAMS}
    sets = 0
    outcome = {"old": 0, "new": 0}
    latency = []
    for cycle in range(PARAM_CYCLES):
        # The sets of this cycle: all but the last acknowledged, the last cut by the kill
        # somewhere in its save (a random delay within a save's measured duration).
        n = max(1, round((PARAM_SETS - sets) / (PARAM_CYCLES - cycle)))
        for k in range(n):
            name = rng.choice(sorted(PARAMS))
            value = new_value(rng, name, model[name])
            if k < n - 1:
                t0 = time.monotonic()
                got = gcslib.param_set(m, name, value)
                latency.append(time.monotonic() - t0)
                assert got == value, f"{name}: set {value}, vehicle says {got}"
                model[name] = value
            else:
                window = sorted(latency)[len(latency) // 2] if latency else 0.01
                m.mav.param_set_send(m.target_system, m.target_component, name.encode(), value,
                                     mavlink.MAV_PARAM_TYPE_REAL32)
                time.sleep(rng.uniform(0.0, 1.2 * window))
                sitl.proc.kill()
                sitl.proc.wait(10)
                echoed = echoed_before_death(m, name, value)
                m.close()
                pending = (name, value)
            sets += 1
        m = boot(sitl)
        for name in PARAMS:
            got = f32(gcslib.param_get(m, name))
            if name == pending[0]:
                assert got in (model[name], pending[1]), (
                    f"cycle {cycle}: {name} is {got!r}, neither the old {model[name]!r} nor the "
                    f"new {pending[1]!r} (seed {SEED})")
                if echoed:
                    assert got == pending[1], f"cycle {cycle}: {name} acknowledged, not stored"
                outcome["old" if got == model[name] else "new"] += 1
                model[name] = got
            else:
                assert got == model[name], (
                    f"cycle {cycle}: {name} is {got!r}, acknowledged {model[name]!r} "
                    f"(seed {SEED})")
    # Nothing else moved: the whole list is the defaults but for the parameters set.
    after = gcslib.param_list(m)
    assert after.keys() == before.keys()
    for name, v in after.items():
        want = model[name] if name in PARAMS else before[name]
        assert f32(v) == f32(want), f"{name} is {v}, expected {want} (seed {SEED})"
    m.close()
    print(f"{sets} sets, {PARAM_CYCLES} kills inside a save: {outcome['old']} came back old, "
          f"{outcome['new']} new; median save round trip {1000 * sorted(latency)[len(latency) // 2]:.1f} ms")
    assert sets == PARAM_SETS
    # The kill points span the save: both outcomes occur.
    assert outcome["old"] > 0 and outcome["new"] > 0, outcome


def mission(n, tag):
    """Home and ``n - 1`` waypoints; ``tag`` marks every item so missions are told apart."""
    lat0, lon0 = 47.3977, 8.5456
    items = []
    for seq in range(n):
        items.append(Item(seq=seq, frame=3 if seq else 0, command=mavlink.MAV_CMD_NAV_WAYPOINT,
                          current=0, autocontinue=1, param1=0.0, param2=0.0, param3=0.0,
                          param4=0.0, x=int(round((lat0 + 1e-4 * seq) * 1e7)) + tag,
                          y=int(round(lon0 * 1e7)), z=float(30 + tag)))
    return items


def key(items):
    """What identifies a mission (item 0 is home, which the vehicle replaces with its own)."""
    return [(it.x, it.y, it.z) for it in items[1:]]


def upload_until(m, items, last_seq):
    """Upload ``items``, answering the vehicle's requests, until item ``last_seq`` is sent;
    returns the time it was sent."""
    m.mav.mission_count_send(m.target_system, m.target_component, len(items), 0)
    while True:
        r = gcslib.wait_msg(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST"], 5.0,
                            cond=lambda r: r.mission_type == 0)
        it = items[r.seq]
        m.mav.mission_item_int_send(m.target_system, m.target_component, it.seq, it.frame,
                                    it.command, it.current, it.autocontinue, it.param1,
                                    it.param2, it.param3, it.param4, it.x, it.y, it.z, 0)
        if r.seq == last_seq:
            return time.monotonic()


def accepted_before_death(m):
    """True if MISSION_ACK ACCEPTED had arrived (read after the kill, from what was sent)."""
    deadline = time.monotonic() + 0.3
    while time.monotonic() < deadline:
        a = m.recv_match(type="MISSION_ACK", blocking=True, timeout=0.1)
        if a is not None and a.mission_type == 0:
            return a.type == mavlink.MAV_MISSION_ACCEPTED
    return False


@pytest.mark.timeout(150)
def test_sigkill_during_mission_uploads_leaves_the_old_or_the_new_mission(sitl_factory, tmp_path):
    print(f"seed {SEED} (PACFLYER_CRASH_SEED replays)")
    rng = random.Random(SEED + 1)
    sitl = crash_sitl(sitl_factory, tmp_path)
    m = boot(sitl)
    stored = mission(12, 0)
    t0 = time.monotonic()
    sent = upload_until(m, stored, len(stored) - 1)
    ack = gcslib.wait_msg(m, "MISSION_ACK", 5.0, cond=lambda a: a.mission_type == 0)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    # The commit (last item stored, header through the journal) and one item's round trip.
    commit_s = time.monotonic() - sent
    item_s = (sent - t0) / (len(stored) - 1)
    outcome = {"old": 0, "new": 0}
    for cycle in range(MISSION_CYCLES):
        new = mission(rng.randint(8, 30), cycle + 1)
        if cycle % 2 == 0:
            # Killed around the commit: after the last item, within the commit's duration.
            last, delay = len(new) - 1, rng.uniform(0.0, 1.5 * commit_s)
        else:
            # Killed while the items are written.
            last, delay = rng.randint(1, len(new) - 2), rng.uniform(0.0, item_s)
        upload_until(m, new, last)
        time.sleep(delay)
        sitl.proc.kill()
        sitl.proc.wait(10)
        acked = accepted_before_death(m)
        m.close()
        m = boot(sitl)
        got = gcslib.mission_download(m, timeout=20.0)
        if acked:
            assert key(got) == key(new), f"cycle {cycle}: acknowledged upload lost (seed {SEED})"
        assert key(got) in (key(stored), key(new)), (
            f"cycle {cycle}: {len(got)} items, neither the old {len(stored)} nor the new "
            f"{len(new)} (seed {SEED})")
        outcome["new" if key(got) == key(new) else "old"] += 1
        stored = got
    m.close()
    print(f"{MISSION_CYCLES} kills during uploads: {outcome['old']} came back old, "
          f"{outcome['new']} new; commit {1000 * commit_s:.1f} ms")
    assert outcome["old"] > 0, outcome
