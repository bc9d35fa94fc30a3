"""Onboard DataFlash logs against the real SITL + plant: a short flight (GUIDED VTOL take-off,
a QLOITER hover, the forward transition in GUIDED, a few seconds on the wing, QLAND with its
back transition until it disarms itself) leaves one .bin under the state directory's logs/
(ArduPilot's 00000001.BIN and LASTLOG.TXT); pymavlink downloads it with the MAVLink log
protocol (LOG_REQUEST_LIST / LOG_ENTRY, LOG_REQUEST_DATA / LOG_DATA, re-requesting what UDP
lost), reads it with DFReader and plots it with plot_log.py, and MAVProxy's ``log list`` / ``log download`` fetches the
same bytes; LOG_ERASE empties the list."""

import math
import statistics
import time

import pytest
from pymavlink import DFReader

import gcslib
import plot_log
from clients import mavproxy
from gcslib import mavlink

#: Every record type the core writes with the default LOG_BITMASK (autopilot/src/log/).
RECORDS = ["FMT", "FMTU", "UNIT", "MULT", "PARM", "MSG", "MODE", "EV", "TRN", "ATT", "IMU",
           "BARO", "MAG", "GPS", "ARSP", "RCIN", "RCOU", "BAT", "CTUN", "NTUN", "QTUN",
           "PIQR", "PIQP", "PIQY", "PIDR", "PIDP", "PIDY"]
FW = mavlink.MAV_VTOL_STATE_FW
MC = mavlink.MAV_VTOL_STATE_MC
CHUNK = 90


def entries(m, timeout=5.0):
    """LOG_REQUEST_LIST: {id: LOG_ENTRY} (empty for the protocol's one id-0 entry)."""
    m.mav.log_request_list_send(m.target_system, m.target_component, 0, 0xFFFF)
    got = {}
    while True:
        e = gcslib.wait_msg(m, "LOG_ENTRY", timeout)
        if e.num_logs == 0:
            return {}
        got[e.id] = e
        if len(got) == e.num_logs:
            return got


def download(m, log_id, size, timeout=30.0):
    """LOG_REQUEST_DATA for the whole log, then for each gap UDP left: the log's bytes."""
    chunks = {}
    deadline = time.time() + timeout
    m.mav.log_request_data_send(m.target_system, m.target_component, log_id, 0, 0xFFFFFFFF)
    while time.time() < deadline:
        d = m.recv_match(type="LOG_DATA", blocking=True, timeout=0.5)
        if d is not None:
            assert d.id == log_id
            chunks[d.ofs] = bytes(d.data[:d.count])
            continue
        missing = [o for o in range(0, size, CHUNK) if o not in chunks]
        if not missing:
            break
        m.mav.log_request_data_send(m.target_system, m.target_component, log_id,
                                    missing[0], CHUNK * 20)
    data = b"".join(chunks[o] for o in sorted(chunks))
    assert len(data) == size, (len(data), size)
    return data


def read_log(path):
    """{record name: [messages]} of a .bin, read with pymavlink's DFReader."""
    log = DFReader.DFReader_binary(str(path), zero_time_base=True)
    out = {}
    while True:
        msg = log.recv_msg()
        if msg is None:
            return out, log
        out.setdefault(msg.get_type(), []).append(msg)


def pidr_att(recs, pidr):
    """The ATT record nearest in time to each of ``pidr``."""
    att = recs["ATT"]
    return [min(att, key=lambda a: abs(a.TimeUS - p.TimeUS)) for p in pidr]


@pytest.mark.timeout(120)
def test_flight_log_downloads_and_reads(sitl_factory, tmp_path):
    sitl = sitl_factory(speedup="20").start()
    m = sitl.ground_station(4)
    assert entries(m) == {}, "no log before the first arming (LOG_DISARMED 0)"
    home = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30)
    gcslib.guided_vtol_takeoff(m, 30)
    gcslib.wait_msg(m, "STATUSTEXT", 60, cond=lambda t: t.text == "Takeoff complete")
    gcslib.set_mode(m, "QLOITER")
    t0 = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).time_boot_ms
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30, cond=lambda g: g.time_boot_ms > t0 + 5000)
    gcslib.set_mode(m, "GUIDED")
    assert gcslib.command(m, mavlink.MAV_CMD_DO_VTOL_TRANSITION, [FW]) == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 60, cond=lambda e: e.vtol_state == FW)
    t0 = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).time_boot_ms
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30, cond=lambda g: g.time_boot_ms > t0 + 5000)
    gcslib.set_mode(m, "QLAND")
    gcslib.wait_msg(m, "HEARTBEAT", 120, cond=lambda h: not gcslib.is_armed(h))

    logs_dir = sitl.state_dir / "logs"
    assert (logs_dir / "00000001.BIN").exists()
    assert (logs_dir / "LASTLOG.TXT").read_text().strip() == "1"
    listed = entries(m)
    assert list(listed) == [1], listed
    size = listed[1].size
    assert size == (logs_dir / "00000001.BIN").stat().st_size and size > 10_000, size
    assert listed[1].time_utc > 1_600_000_000
    data = download(m, 1, size)
    assert data == (logs_dir / "00000001.BIN").read_bytes()
    path = tmp_path / "flight.bin"
    path.write_bytes(data)

    recs, log = read_log(path)
    missing = [r for r in RECORDS if r not in recs]
    assert not missing, f"missing {missing}; have {sorted(recs)}"
    # The whole flight: from arming (GUIDED) to the landing's disarm.
    modes = [r.ModeNum for r in recs["MODE"]]
    assert modes == [15, 19, 15, 20], modes  # GUIDED, QLOITER, GUIDED, QLAND (ArduPlane's)
    # The VTOL states (MAV_VTOL_STATE): MC, to FW, FW, back to MC, MC.
    assert [r.State for r in recs["TRN"]] == [MC, 1, FW, 2, MC], recs["TRN"]
    to_fw_us = recs["TRN"][1].TimeUS
    assert [e.Id for e in recs["EV"]][0] == 10 and recs["EV"][-1].Id == 11, "armed ... disarmed"
    assert any(msg.Message == "Takeoff complete" for msg in recs["MSG"])
    assert recs["MSG"][0].Message.startswith("PacFlyer")
    parms = {p.Name: p.Value for p in recs["PARM"]}
    assert parms["LOG_BITMASK"] == 12983 and "Q_A_RAT_RLL_P" in parms, len(parms)
    # The hover leg (before the transition): level within a few degrees, GPS at home, up at
    # about 30 m.
    def hover(name):
        return [r for r in recs[name] if r.TimeUS < to_fw_us]
    att = hover("ATT")
    assert max(abs(a.Roll) for a in att) < 15 and max(abs(a.Pitch) for a in att) < 15
    assert statistics.median(abs(a.Roll) for a in att) < 3
    gps = hover("GPS")
    assert all(g.Status >= 3 for g in recs["GPS"])
    # GPS time from the SITL's wall clock: the log is placed in time, as ArduPilot's.
    assert gps[0].GWk > 2000
    boot = DFReader.DFReader_binary(str(path)).clock.timebase
    assert abs(boot - time.time()) < 300, boot
    far = max(gcslib.distance_m(home.lat, home.lon, int(g.Lat * 1e7), int(g.Lng * 1e7))
              for g in gps)
    assert far < 10, far
    top = max(q.Alt for q in hover("QTUN"))
    assert 29.0 < top < 32.0, top
    assert max(b.Alt for b in hover("BARO")) > 27.0
    # Specific force: about -1 g down the body z axis in a hover (the plant's IMU).
    assert abs(statistics.median(i.AccZ for i in hover("IMU")) + 9.8) < 0.3
    assert all(q.Trn == MC for q in hover("QTUN"))
    # On the wing: flying above the stall speed (13 m/s, plant/MODEL.md) with the cruise loops
    # logged, and no hover loop records while only they fly.
    fw_from, fw_to = recs["TRN"][2].TimeUS, recs["TRN"][3].TimeUS
    wing = [c for c in recs["CTUN"] if fw_from < c.TimeUS < fw_to]
    assert wing and min(c.As for c in wing) > 13.0, [c.As for c in wing]
    assert not [p for p in recs["PIQR"] if fw_from < p.TimeUS < fw_to]
    pidr = [p for p in recs["PIDR"] if fw_from < p.TimeUS < fw_to]
    assert pidr and all(abs(p.Act - a.Roll) < 5 for p, a in zip(pidr, pidr_att(recs, pidr)))
    assert all(1000 <= r.C3 <= 2000 for r in recs["RCOU"])
    # Time goes forward; ATT at 25 Hz (LOG_BITMASK bit 0).
    ts = [a.TimeUS for a in recs["ATT"]]
    assert ts == sorted(ts)
    rate = (len(ts) - 1) / ((ts[-1] - ts[0]) * 1e-6)
    assert 24 < rate < 26, rate
    # The hover roll rate loop: its P term is Q_A_RAT_RLL_P times the rate error (rad/s) of
    # the same record, and the measured rate follows the target.
    piqr = hover("PIQR")
    kp = parms["Q_A_RAT_RLL_P"]
    assert all(abs(p.P - kp * math.radians(p.Tar - p.Act)) < 1e-4 for p in piqr)
    assert statistics.correlation([p.Tar for p in piqr], [p.Act for p in piqr]) > 0.3
    # The units reached the reader (FMTU / UNIT / MULT).
    assert log.formats[log.name_to_id["ATT"]].units is not None

    # The MAVExplorer-style plot of it (gcs-scripts/plot_log.py).
    png = plot_log.plot(path, tmp_path / "flight.png")
    assert png.stat().st_size > 20_000

    # MAVProxy lists and downloads the same log over TCP, then erases every log.
    out = tmp_path / "mavproxy.bin"
    with mavproxy(sitl.tcp, tmp_path, "log") as (child, _):
        child.expect(r"Received \d+ parameters|> ", timeout=30)
        child.sendline("log list")
        child.expect(rf"Log 1\s+numLogs 1 lastLog 1 size {size}")
        child.sendline(f"log download 1 {out}")
        child.expect(r"Finished downloading .* \((\d+) bytes", timeout=30)
        assert int(child.match.group(1)) == size
        child.sendline("log erase")
        child.sendline("log list")
        child.expect("No logs")
    assert out.read_bytes() == data
    assert not list(logs_dir.glob("*.BIN"))
