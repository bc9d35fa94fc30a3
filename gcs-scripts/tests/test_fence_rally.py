"""Geofence and rally points through the real SITL: the lists uploaded and downloaded with
the mission protocol's ``mission_type`` by pymavlink, by MAVProxy's own ``fence`` and
``rally`` commands (files in gcs-scripts/missions/) and from a QGroundControl .plan, a bad fence refused with its reason while
the stored one stays, the pre-arm check refusing to arm outside an enabled fence, and a breach
in hover: STATUSTEXT, FENCE_STATUS, the SYS_STATUS GEOFENCE bits and the RTL action (flown as
QRTL in hover); and RTL landing on the nearest rally point instead of home."""

import math

import pytest

import gcslib
from clients import mavproxy
from gcslib import Item, mavlink
from sitl import REPO

FENCE_FILE = REPO / "gcs-scripts" / "missions" / "fence-square.waypoints"
RALLY_FILE = REPO / "gcs-scripts" / "missions" / "rally-two.waypoints"
FENCE, RALLY = mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY
HOME = (47.3977, 8.5456)
#: Metres per degree at HOME (north, east).
M_PER_DEG = (111_132.0, 75_355.0)
GEOFENCE = mavlink.MAV_SYS_STATUS_GEOFENCE


def at(north_m, east_m):
    return HOME[0] + north_m / M_PER_DEG[0], HOME[1] + east_m / M_PER_DEG[1]


def item(seq, command, param1, lat, lon, z=0.0, frame=mavlink.MAV_FRAME_GLOBAL_INT):
    return Item(seq=seq, frame=frame, command=command, current=0, autocontinue=1,
                param1=float(param1), param2=0.0, param3=0.0, param4=0.0,
                x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=float(z))


def keys(items):
    return [i.key() for i in items]


@pytest.mark.timeout(180)
def test_pymavlink_and_mavproxy_fence_and_rally_round_trip(sitl, tmp_path):
    m = sitl.ground_station(4)
    # pymavlink: a mission, a fence and rally points side by side.
    mission = gcslib.load_mission(REPO / "gcs-scripts" / "missions" / "hover-box.waypoints")
    assert gcslib.mission_upload(m, mission) == mavlink.MAV_MISSION_ACCEPTED
    v = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    fence = [item(0, mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT, 0, *at(0, 0), z=35)]
    fence += [item(1 + i, v, 3, *at(n, e)) for i, (n, e) in enumerate([(50, 50), (80, 50), (80, 90)])]
    fence.append(item(4, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 400, *at(0, 0)))
    assert gcslib.mission_upload(m, fence, mission_type=FENCE) == mavlink.MAV_MISSION_ACCEPTED
    rally = [item(i, mavlink.MAV_CMD_NAV_RALLY_POINT, 0, *at(100 * i, -50), z=50 + i,
                  frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) for i in range(3)]
    assert gcslib.mission_upload(m, rally, mission_type=RALLY) == mavlink.MAV_MISSION_ACCEPTED
    assert keys(gcslib.mission_download(m, mission_type=FENCE)) == keys(fence)
    assert keys(gcslib.mission_download(m, mission_type=RALLY)) == keys(rally)
    assert keys(gcslib.mission_download(m)[1:]) == keys(mission[1:]), "the mission is untouched"

    # A polygon of two vertices: refused with its reason, the stored fence stays.
    bad = [item(0, v, 2, *at(0, 10)), item(1, v, 2, *at(10, 10))]
    assert gcslib.mission_upload(m, bad, mission_type=FENCE) == mavlink.MAV_MISSION_INVALID_PARAM1
    text = gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: t.text.startswith("Fence:")).text
    assert text == "Fence: polygon needs 3 or more vertices"
    assert keys(gcslib.mission_download(m, mission_type=FENCE)) == keys(fence)
    # Too many rally points for the SITL's storage: the limit is stated.
    m.mav.mission_count_send(m.target_system, m.target_component, 21, RALLY)
    ack = gcslib.wait_msg(m, "MISSION_ACK", 5, cond=lambda a: a.mission_type == RALLY)
    assert ack.type == mavlink.MAV_MISSION_NO_SPACE
    gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: t.text == "Rally too big: max 20 items")
    m.close()

    # MAVProxy's own commands load the files and list them back from the vehicle.
    with mavproxy(sitl.tcp, tmp_path, "fence,rally,wp,mode") as (child, log):
        child.expect(r"(QSTABILIZE|QHOVER|QLOITER|MANUAL|STABILIZE)> ")
        child.sendline(f"fence load {FENCE_FILE}")
        child.expect(r"Loaded 6 fence items from")
        child.expect(r"Sent all 6 fence items")
        child.expect(r"Got MISSION_ACK: TYPE_FENCE: ACCEPTED")
        child.sendline(f"rally load {RALLY_FILE}")
        child.expect(r"Loaded 2 rally items from")
        child.expect(r"Sent all 2 rally items")
        child.expect(r"Got MISSION_ACK: TYPE_RALLY: ACCEPTED")
        # `list` downloads and prints each item: command frame lat lon alt params.
        child.sendline("fence list")
        child.expect(r"Requesting 6 fence items")
        child.expect(r"5000 0 47\.39770\d* 8\.54560\d* 40\.0+ p1=0\.0")
        child.expect(r"5004 0 47\.39860\d* 8\.54680\d* 0\.0+ p1=25\.0")
        child.sendline("rally list")
        child.expect(r"Requesting 2 rally items")
        child.expect(r"5100 3 47\.39700\d* 8\.54690\d* 70\.0+ p1=0\.0")
        out = "".join(log)
        assert "Bad" not in out and "failed" not in out.lower(), out[-2000:]
    m = sitl.ground_station(4)
    assert keys(gcslib.mission_download(m, mission_type=FENCE)) == keys(gcslib.load_mission(FENCE_FILE))
    assert keys(gcslib.mission_download(m, mission_type=RALLY)) == keys(gcslib.load_mission(RALLY_FILE))

    # A QGroundControl .plan's "geoFence" and "rallyPoints" (what fly_mission.py uploads).
    plan = REPO / "gcs-scripts" / "missions" / "hover-box-fenced.plan"
    plan_fence, plan_rally = gcslib.load_plan_fence(plan), gcslib.load_plan_rally(plan)
    assert [i.command for i in plan_fence] == [5002] * 3 + [5003, 5000]
    assert len(plan_rally) == 2
    assert gcslib.mission_upload(m, plan_fence, mission_type=FENCE) == mavlink.MAV_MISSION_ACCEPTED
    assert gcslib.mission_upload(m, plan_rally, mission_type=RALLY) == mavlink.MAV_MISSION_ACCEPTED
    assert keys(gcslib.mission_download(m, mission_type=FENCE)) == keys(plan_fence)
    assert keys(gcslib.mission_download(m, mission_type=RALLY)) == keys(plan_rally)

    # Cleared one list at a time; MAV_MISSION_TYPE_ALL clears all three.
    assert gcslib.mission_clear(m, RALLY) == mavlink.MAV_MISSION_ACCEPTED
    assert gcslib.mission_download(m, mission_type=RALLY) == []
    assert len(gcslib.mission_download(m, mission_type=FENCE)) == 5
    assert gcslib.mission_clear(m, mavlink.MAV_MISSION_TYPE_ALL) == mavlink.MAV_MISSION_ACCEPTED
    assert gcslib.mission_download(m, mission_type=FENCE) == []
    assert len(gcslib.mission_download(m)) == 1, "only home"


def sys_status_fence(m):
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    return (bool(s.onboard_control_sensors_present & GEOFENCE),
            bool(s.onboard_control_sensors_enabled & GEOFENCE),
            bool(s.onboard_control_sensors_health & GEOFENCE))


@pytest.mark.timeout(240)
def test_prearm_refusal_and_breach_in_hover_takes_rtl(sitl_factory):
    sitl = sitl_factory(speedup="50").start()
    m = sitl.ground_station(4)
    gcslib.set_message_interval(m, mavlink.MAVLINK_MSG_ID_FENCE_STATUS, 4)
    # No fence: GEOFENCE healthy, not present.
    assert sys_status_fence(m) == (False, False, True)
    # An exclusion circle over home, enabled: arming is refused with the reason.
    over_home = [item(0, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 60, *HOME)]
    assert gcslib.mission_upload(m, over_home, mission_type=FENCE) == mavlink.MAV_MISSION_ACCEPTED
    assert gcslib.param_set(m, "FENCE_ENABLE", 1) == 1
    gcslib.set_mode(m, "GUIDED")
    gcslib.wait_msg(m, "SYS_STATUS", 30,
                    cond=lambda s: s.onboard_control_sensors_enabled & GEOFENCE
                    and not s.onboard_control_sensors_health & GEOFENCE)
    r = gcslib.command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1])
    assert r == mavlink.MAV_RESULT_FAILED
    gcslib.wait_msg(m, "STATUSTEXT", 5,
                    cond=lambda t: t.text == "PreArm: Fence: vehicle outside fence")
    # The square of the MAVProxy file instead: inside it, armable.
    square = gcslib.load_mission(FENCE_FILE)
    assert gcslib.mission_upload(m, square, mission_type=FENCE) == mavlink.MAV_MISSION_ACCEPTED
    gcslib.wait_msg(m, "SYS_STATUS", 10, cond=lambda s: s.onboard_control_sensors_health & GEOFENCE)
    assert sys_status_fence(m) == (True, True, True)
    # The exclusion circle's breach on the ground counted (as AC_Fence counts it), now clear.
    status = gcslib.wait_msg(m, "FENCE_STATUS", 5)
    assert (status.breach_status, status.breach_count) == (0, 1)
    gcslib.arm(m)
    r = gcslib.vtol_takeoff(m, 30)
    assert r == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 90,
                    cond=lambda e: e.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR)
    # Out east in hover, past the square's 150 m.
    lat, lon = at(0, 300)
    r = gcslib.command(m, mavlink.MAV_CMD_DO_REPOSITION, [-1, 0, 0, math.nan, lat, lon, 30])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    text = gcslib.wait_msg(m, "STATUSTEXT", 120, cond=lambda t: t.text.startswith("Fence breached"))
    assert text.text == "Fence breached: polygon"
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    east_m = (g.lon * 1e-7 - HOME[1]) * M_PER_DEG[1]
    assert 140 < east_m < 170, f"breach at {east_m:.0f} m east, the boundary is at 150 m"
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5, cond=lambda h: h.custom_mode in (11, 21))
    assert gcslib.mode_name(m) in ("RTL", "QRTL"), hb
    st = gcslib.wait_msg(m, "FENCE_STATUS", 5, cond=lambda s: s.breach_status == 1)
    assert (st.breach_count, st.breach_type) == (2, mavlink.FENCE_BREACH_BOUNDARY)
    assert st.breach_mitigation == 2, "FENCE_MITIGATE_ACTIVE"
    present, enabled, healthy = sys_status_fence(m)
    assert present and enabled and not healthy
    # Back inside on its own: cleared; then home and landed.
    gcslib.wait_msg(m, "STATUSTEXT", 60, cond=lambda t: t.text == "Fence breach cleared")
    gcslib.wait_msg(m, "SYS_STATUS", 10, cond=lambda s: s.onboard_control_sensors_health & GEOFENCE)
    gcslib.wait_msg(m, "HEARTBEAT", 180, cond=lambda h: not gcslib.is_armed(h))
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    d = gcslib.distance_m(g.lat, g.lon, int(HOME[0] * 1e7), int(HOME[1] * 1e7))
    assert d < 10, f"landed {d:.1f} m from home"


@pytest.mark.timeout(240)
def test_rtl_lands_at_the_nearest_rally_point(sitl_factory):
    """RTL from a hover 100 m west of home with rally points 200 m north (40 m) and 2 km
    south: flown as QRTL (the rally point is near), it lands on the nearer rally point, not at
    home."""
    sitl = sitl_factory(speedup="50").start()
    m = sitl.ground_station(4)
    rf = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    rally = [item(0, mavlink.MAV_CMD_NAV_RALLY_POINT, 0, *at(200, 0), z=40, frame=rf),
             item(1, mavlink.MAV_CMD_NAV_RALLY_POINT, 0, *at(-2000, 0), z=60, frame=rf)]
    assert gcslib.mission_upload(m, rally, mission_type=RALLY) == mavlink.MAV_MISSION_ACCEPTED
    gcslib.guided_vtol_takeoff(m, 30)
    gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 90,
                    cond=lambda e: e.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR)
    lat, lon = at(0, -100)
    r = gcslib.command(m, mavlink.MAV_CMD_DO_REPOSITION, [-1, 0, 0, math.nan, lat, lon, 30])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    west = (int(lat * 1e7), int(lon * 1e7))
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 90,
                    cond=lambda g: gcslib.distance_m(g.lat, g.lon, *west) < 3)
    assert gcslib.command(m, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH) == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "HEARTBEAT", 5, cond=lambda h: h.custom_mode == 21)  # QRTL
    gcslib.wait_msg(m, "HEARTBEAT", 180, cond=lambda h: not gcslib.is_armed(h))
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    to_rally = gcslib.distance_m(g.lat, g.lon, rally[0].x, rally[0].y)
    to_home = gcslib.distance_m(g.lat, g.lon, int(HOME[0] * 1e7), int(HOME[1] * 1e7))
    assert to_rally < 8, f"landed {to_rally:.1f} m from the rally point ({to_home:.0f} m from home)"
