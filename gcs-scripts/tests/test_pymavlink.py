"""pymavlink against the real SITL: connect, parameters (list, set, persist over a restart),
mission upload/download, arm, VTOL take-off to 20 m, hold, land, disarm."""

import time

import pytest

import gcslib
from gcslib import mavlink
from sitl import REPO

MISSIONS = REPO / "gcs-scripts" / "missions"
PLANE_TYPES = {mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_TYPE_VTOL_TILTROTOR}


@pytest.mark.timeout(60)
def test_connect_identifies_as_arduplane(sitl):
    m = sitl.ground_station(10)
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.type in PLANE_TYPES
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    # pymavlink decodes the mode with the ArduPlane table.
    assert m.flightmode in m.mode_mapping(), m.flightmode
    assert m.mode_mapping()["QLOITER"] == 19
    sys_status = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert sys_status.onboard_control_sensors_present & mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    r = gcslib.command(m, mavlink.MAV_CMD_REQUEST_MESSAGE, [mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    ver = gcslib.wait_msg(m, "AUTOPILOT_VERSION", 5)
    for cap in (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT, mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
                mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT, mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2):
        assert ver.capabilities & cap, cap


@pytest.mark.timeout(60)
def test_read_all_parameters(sitl):
    m = sitl.ground_station(10)
    params = gcslib.param_list(m)
    assert len(params) >= 2
    assert "SCHED_FAST_HZ" in params and params["SCHED_FAST_HZ"] == 100.0
    assert all(len(n) <= 16 for n in params)


@pytest.mark.timeout(120)
def test_param_set_survives_restart_and_bad_values_are_refused(sitl):
    m = sitl.ground_station(10)
    name = "SCHED_OUTER_HZ"
    old = gcslib.param_get(m, name)
    new = 40.0 if old != 40.0 else 60.0
    assert gcslib.param_set(m, name, new) == new
    # Out of range: reported back unchanged.
    assert gcslib.param_set(m, name, 1e6) == new
    assert gcslib.param_get(m, name) == new
    m.close()
    assert sitl.stop() == 130
    sitl.start()
    m = sitl.ground_station(10)
    assert gcslib.param_get(m, name) == new, "the value was persisted to the storage file"
    # .parm round trip through the file format MAVProxy and Mission Planner use.
    path = sitl.state_dir / "saved.parm"
    gcslib.write_parm_file(path, gcslib.param_list(m))
    assert gcslib.read_parm_file(path)[name] == new


@pytest.mark.timeout(120)
def test_mission_upload_download_identical_and_persistent(sitl):
    m = sitl.ground_station(10)
    items = gcslib.load_mission(MISSIONS / "hover-box.plan")
    assert gcslib.mission_upload(m, items) == mavlink.MAV_MISSION_ACCEPTED
    got = gcslib.mission_download(m)
    assert len(got) == len(items)
    # Item 0 is home (the vehicle's own, as on ArduPilot); the rest comes back identical.
    assert [i.key() for i in got[1:]] == [i.key() for i in items[1:]]
    m.close()
    sitl.stop()
    sitl.start()
    m = sitl.ground_station(10)
    again = gcslib.mission_download(m)
    assert [i.key() for i in again[1:]] == [i.key() for i in items[1:]], "mission survives a restart"
    assert gcslib.mission_clear(m) == mavlink.MAV_MISSION_ACCEPTED
    assert len(gcslib.mission_download(m)) <= 1


def rel_alt_m(m):
    return gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5).relative_alt * 1e-3


@pytest.mark.timeout(240)
def test_arm_vtol_takeoff_hold_land_disarm(sitl):
    m = sitl.ground_station(10)
    gcslib.guided_vtol_takeoff(m, 20)
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 120, cond=lambda g: g.relative_alt > 19_000)
    start = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    # Hold: 10 s of simulated time within +-2 m of 20 m and 3 m of the point.
    t_end = start.time_boot_ms + 10_000
    worst_alt, worst_drift = 0.0, 0.0
    while True:
        g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
        worst_alt = max(worst_alt, abs(g.relative_alt * 1e-3 - 20.0))
        worst_drift = max(worst_drift, gcslib.distance_m(start.lat, start.lon, g.lat, g.lon))
        if g.time_boot_ms >= t_end:
            break
    assert worst_alt < 2.0, worst_alt
    assert worst_drift < 3.0, worst_drift
    r = gcslib.command(m, mavlink.MAV_CMD_NAV_VTOL_LAND)
    assert r == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 120,
                    cond=lambda e: e.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND)
    assert rel_alt_m(m) < 1.0
    # ArduPilot disarms by itself after landing; ask in case it has not yet.
    deadline = time.time() + 30
    while time.time() < deadline:
        hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
        if not gcslib.is_armed(hb):
            break
        gcslib.disarm(m)
    assert not gcslib.is_armed(hb)


@pytest.mark.timeout(60)
def test_two_tcp_clients_and_udp_at_once(sitl):
    """Several ground stations: two on the TCP server, one on UDP, each answered."""
    a = gcslib.connect(f"tcp:127.0.0.1:{sitl.tcp}", source_system=250)
    b = gcslib.connect(f"tcp:127.0.0.1:{sitl.tcp}", source_system=251)
    u = sitl.ground_station(10)
    for m in (a, b, u):
        assert gcslib.param_get(m, "SCHED_FAST_HZ") == 100.0
    for m in (a, b):
        m.close()
    assert gcslib.wait_msg(u, "HEARTBEAT", 5), "UDP link unaffected by TCP clients leaving"


@pytest.mark.timeout(90)
def test_sysid_option_sets_and_keeps_sysid_thismav(sitl_factory):
    s = sitl_factory(extra=["--sysid", "7"]).start()
    m = gcslib.connect(f"udpin:127.0.0.1:{s.udp}", sysid=7)
    assert gcslib.param_get(m, "SYSID_THISMAV") == 7.0
    m.close()
    s.stop()
    s.extra = []
    s.start()
    m = gcslib.connect(f"udpin:127.0.0.1:{s.udp}", sysid=7)
    assert m.target_system == 7, "stored like any parameter: still 7 without --sysid"
