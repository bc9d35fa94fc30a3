"""The SITL process itself: start/stop, no orphans, exit codes, --mission, the tlog, plant loss."""

import os
import signal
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


@pytest.mark.timeout(240)
def test_mission_flies_unattended_and_the_tlog_reads_back(tmp_path):
    tlog = tmp_path / "m.tlog"
    r = subprocess.run([str(sitl_binary()), "--state-dir", str(tmp_path), "--no-default-links",
                        "--mission", str(MISSIONS / "hover-10s.plan"), "--tlog", str(tlog),
                        "--mission-timeout", "300"],
                       capture_output=True, text=True, timeout=200)
    log = r.stderr
    assert r.returncode == 0, log[-4000:]
    assert "mission SUCCESS" in r.stdout
    assert "items reached 3/3" in r.stdout
    # Progress lines: mode, item n/N, altitude, distance.
    assert "mode AUTO" in log and "item 2/3" in log and " alt " in log and " dist " in log
    # pymavlink's mavlogdump reads the log: both directions are in it.
    dump = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types",
                           "HEARTBEAT,MISSION_ITEM_INT,COMMAND_ACK", str(tlog)],
                          capture_output=True, text=True, timeout=60)
    if dump.returncode != 0 or not dump.stdout:
        dump = subprocess.run(["mavlogdump.py", "--types", "HEARTBEAT,MISSION_ITEM_INT,COMMAND_ACK",
                               str(tlog)], capture_output=True, text=True, timeout=60)
    out = dump.stdout
    assert "HEARTBEAT" in out, dump.stderr[-2000:]
    assert "MISSION_ITEM_INT" in out, "the mission upload (ground -> vehicle) is logged"
    assert "COMMAND_ACK" in out, "the vehicle's answers are logged"
    assert "MAV_AUTOPILOT_ARDUPILOTMEGA" in out and "MAV_TYPE_GCS" in out


@pytest.mark.timeout(120)
def test_plant_death_is_reported_and_links_stay_up(sitl):
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}")
    gcslib.request_streams(m, 4)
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
