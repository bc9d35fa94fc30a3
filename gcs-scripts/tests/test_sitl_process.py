"""The SITL process itself: start/stop, no orphans, exit codes, --mission, the tlog, plant loss."""

import os
import signal
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

import gcslib
from sitl import REPO, pid_alive, sitl_binary

MISSIONS = REPO / "gcs-scripts" / "missions"


def wait_dead(pid, timeout=5.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if not pid_alive(pid):
            return True
        time.sleep(0.05)
    return False


@pytest.mark.timeout(60)
def test_sigint_stops_autopilot_and_plant(sitl):
    plant = sitl.plant_pid()
    sitl.wait_log("lockstep")
    assert pid_alive(plant)
    assert sitl.stop(signal.SIGINT) == 130, sitl.log()[-2000:]
    assert wait_dead(plant), "plant left running after Ctrl-C"
    assert "plant stopped" in sitl.log()


@pytest.mark.timeout(60)
def test_sigterm_exit_code(sitl):
    sitl.wait_log("lockstep")
    assert sitl.stop(signal.SIGTERM) == 143


@pytest.mark.timeout(60)
def test_sigkill_leaves_no_orphan_plant(sitl):
    plant = sitl.plant_pid()
    sitl.wait_log("lockstep")
    sitl.proc.kill()
    sitl.proc.wait(10)
    assert wait_dead(plant), "plant outlived a SIGKILLed autopilot (PDEATHSIG)"


@pytest.mark.timeout(30)
def test_bad_mission_file_is_a_usage_error(tmp_path):
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0 1 0 16 0 0 0\n")
    r = subprocess.run([str(sitl_binary()), "--state-dir", str(tmp_path), "--no-default-links",
                        "--mission", str(bad)], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2, r.stderr
    assert "expected 12 fields" in r.stderr


def mavlogdump(tlog, types):
    r = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", types,
                        str(tlog)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@pytest.mark.timeout(120)
def test_tlog_has_both_directions_and_mavlogdump_reads_it(sitl):
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}")
    gcslib.param_get(m, "SCHED_FAST_HZ")
    assert gcslib.command(m, 31337) == gcslib.mavlink.MAV_RESULT_UNSUPPORTED
    gcslib.request_streams(m, 10)
    for _ in range(20):
        gcslib.wait_msg(m, "ATTITUDE", 5)
    m.close()
    assert sitl.stop() == 130
    out = mavlogdump(sitl.tlog, "HEARTBEAT,PARAM_REQUEST_READ,PARAM_VALUE,COMMAND_LONG,COMMAND_ACK")
    # Vehicle -> ground (HEARTBEAT autopilot 3 = ARDUPILOTMEGA) and ground -> vehicle (our
    # HEARTBEAT type 6 = GCS, the requests) frames, decoded by pymavlink.
    for what in ("autopilot : 3,", "type : 6,", "PARAM_REQUEST_READ",
                 "PARAM_VALUE", "COMMAND_LONG", "COMMAND_ACK"):
        assert what in out, what
    assert "31337" in out
    # Time stamps are monotonic (they follow the simulation clock).
    stamps = []
    data = sitl.tlog.read_bytes()
    from pymavlink import mavutil
    log = mavutil.mavlink_connection(str(sitl.tlog))
    while True:
        msg = log.recv_match()
        if msg is None:
            break
        stamps.append(msg._timestamp)
    assert len(stamps) > 50 and len(data) > 2000, (len(stamps), len(data))
    assert all(b >= a for a, b in zip(stamps, stamps[1:]))


@pytest.mark.timeout(60)
def test_mission_rejected_by_the_vehicle_exits_1(tmp_path):
    bad = tmp_path / "unsupported.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3977\t8.5456\t488\t1\n"
                   "1\t0\t3\t31337\t0\t0\t0\t0\t47.3977\t8.5456\t20\t1\n")
    r = subprocess.run([str(sitl_binary()), "--state-dir", str(tmp_path), "--no-default-links",
                        "--mission", str(bad)], capture_output=True, text=True, timeout=50)
    assert r.returncode == 1, r.stderr[-3000:]
    assert "mission FAILED: mission rejected" in r.stdout


@pytest.mark.timeout(240)
def test_mission_flies_unattended(tmp_path):
    tlog = tmp_path / "m.tlog"
    r = subprocess.run([str(sitl_binary()), "--state-dir", str(tmp_path), "--no-default-links",
                        "--mission", str(MISSIONS / "hover-10s.plan"), "--tlog", str(tlog),
                        "--mission-timeout", "300"],
                       capture_output=True, text=True, timeout=200)
    log = r.stderr
    assert r.returncode == 0, log[-4000:]
    assert "mission SUCCESS" in r.stdout
    assert "items reached 4/4" in r.stdout
    used = re.search(r"battery (\d+\.\d\d) V, used (\d+) mAh", r.stdout)
    assert used and 14.0 < float(used.group(1)) < 16.8 and int(used.group(2)) > 0, r.stdout
    # Judged on the plant's truth: the height at the take-off and loiter items, and where it
    # came down against the land item's point (the GPS's own error is most of it).
    alt_err = re.search(r"max altitude error (\d+\.\d) m at the items reached", r.stdout)
    assert alt_err and float(alt_err.group(1)) <= 1.0, r.stdout
    landing = re.search(r"landing error (\d+\.\d) m", r.stdout)
    assert landing and float(landing.group(1)) <= 3.0, r.stdout
    # Progress lines: mode, item n/N, altitude, distance.
    assert "mode AUTO" in log and "item 3/4" in log and " alt " in log and " dist " in log
    assert "MISSION_ITEM_INT" in mavlogdump(tlog, "MISSION_ITEM_INT")


@pytest.mark.timeout(120)
def test_plant_death_is_reported_and_links_stay_up(sitl):
    m = sitl.ground_station(4)
    plant = sitl.plant_pid()
    os.kill(plant, signal.SIGKILL)
    t = gcslib.wait_msg(m, "STATUSTEXT", 20, cond=lambda t: "plant lost" in t.text)
    assert t.severity <= 2, "reported as CRITICAL or worse"
    assert sitl.proc.poll() is None, "the autopilot stays up"
    hb1 = gcslib.wait_msg(m, "HEARTBEAT", 5)
    hb2 = gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert hb1 and hb2
    # Still serving protocols: a parameter read answers.
    name = next(iter(gcslib.param_list(m)))
    gcslib.param_get(m, name)
    assert "plant lost" in sitl.log() or "plant process exited" in sitl.log()
