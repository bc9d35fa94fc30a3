"""Mission size through the real SITL with pymavlink: a 300-item survey (QGroundControl's
survey patterns easily have several hundred) is stored and read back identical; one past the
SITL's storage is refused with MAV_MISSION_NO_SPACE and a STATUSTEXT that states the limit."""

import re

import pytest

import gcslib
from gcslib import Item, mavlink

HOME = (47.3977, 8.5456)


def survey(count):
    """Home, VTOL take-off, a lawnmower of waypoints 20 m apart at 50 m, VTOL land:
    ``count`` items in all."""
    def item(seq, command, lat=0.0, lon=0.0, alt=0.0):
        return Item(seq=seq, frame=3 if seq else 0, command=command, current=0, autocontinue=1,
                    param1=0.0, param2=0.0, param3=0.0, param4=0.0,
                    x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=alt)

    items = [item(0, mavlink.MAV_CMD_NAV_WAYPOINT, *HOME, 0.0),
             item(1, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, *HOME, 40.0)]
    deg_per_20_m = 20.0 / 111_320.0
    for k in range(count - 3):
        row, col = divmod(k, 20)
        col = col if row % 2 == 0 else 19 - col
        items.append(item(len(items), mavlink.MAV_CMD_NAV_WAYPOINT, HOME[0] + row * deg_per_20_m,
                          HOME[1] + col * deg_per_20_m * 1.48, 50.0))
    items.append(item(len(items), mavlink.MAV_CMD_NAV_VTOL_LAND, *HOME, 0.0))
    return items


@pytest.mark.timeout(120)
def test_300_item_mission_round_trip_and_the_limit_is_stated(sitl):
    m = sitl.ground_station(2)
    items = survey(300)
    assert gcslib.mission_upload(m, items) == mavlink.MAV_MISSION_ACCEPTED
    got = gcslib.mission_download(m, timeout=60.0)
    assert len(got) == 300
    # Item 0 is home (the vehicle's own, as on ArduPilot); the rest comes back identical.
    assert [i.key() for i in got[1:]] == [i.key() for i in items[1:]]

    # Far past the storage: NO_SPACE, and the text says how many items fit.
    m.mav.mission_count_send(m.target_system, m.target_component, 5000, 0)
    ack = gcslib.wait_msg(m, "MISSION_ACK", 5)
    assert ack.type == mavlink.MAV_MISSION_NO_SPACE
    text = gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: "Mission too big" in t.text).text
    limit = int(re.search(r"max (\d+) items", text).group(1))
    assert limit >= 724, f"{text}: fewer than ArduPlane holds on a 16 KB board"
    # The limit is exact: that many are accepted (the stored 300 stay until it commits).
    assert gcslib.mission_upload(m, survey(limit), timeout=60.0) == mavlink.MAV_MISSION_ACCEPTED
    m.mav.mission_count_send(m.target_system, m.target_component, limit + 1, 0)
    assert gcslib.wait_msg(m, "MISSION_ACK", 5).type == mavlink.MAV_MISSION_NO_SPACE
