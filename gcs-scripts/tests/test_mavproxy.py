"""MAVProxy, scripted (no person at the keyboard), on the SITL's TCP server: connects, shows
the ArduPlane mode names, loads a ``QGC WPL 110`` file with ``wp load`` and a ``NAME VALUE``
.parm file with ``param load`` (both checked on the vehicle afterwards through a second link
with pymavlink: the out-of-range value refused and left unchanged), and never announces a
fence breach (SYS_STATUS GEOFENCE health as ArduPilot sets it).

``--cmd`` cannot be used for ``wp load``: MAVProxy runs those commands before the vehicle's
HEARTBEAT arrives, and resets its waypoint state when it does."""

import pytest

import gcslib
from clients import mavproxy
from sitl import REPO

WAYPOINTS = REPO / "gcs-scripts" / "missions" / "hover-box.waypoints"


@pytest.mark.timeout(180)
def test_mavproxy_modes_and_wp_load(sitl, tmp_path):
    """Driven through MAVProxy's own shell with pexpect, as ArduPilot's autotest does: the
    prompt is the mode name MAVProxy decoded from the HEARTBEAT."""
    parm = tmp_path / "tuning.parm"
    # Two values in range, one out of range (BATT_LOW_VOLT max 60 V), one unknown name.
    parm.write_text("# PacFlyer tuning\nBATT_LOW_TIMER 7\nWP_LOITER_RAD,80.5\n"
                    "BATT_LOW_VOLT 999\nNO_SUCH_PARAM 1\n")
    with mavproxy(sitl.tcp, tmp_path, "wp,mode,param,cmdlong,arm,misc") as (child, log):
        # The prompt is the current mode, decoded with MAVProxy's ArduPlane table.
        child.expect(r"(QSTABILIZE|QHOVER|QLOITER|MANUAL|STABILIZE)> ")
        child.expect(r"Received \d+ parameters")
        child.sendline(f"param load {parm}")
        child.expect(r"Loaded \d+ parameters from .*\(changed \d+\)")
        child.sendline(f"wp load {WAYPOINTS}")
        child.expect(r"Loaded 8 waypoints? from")
        child.expect(r"Sent all 8 waypoints")
        child.sendline("mode QLOITER")
        child.expect(r"QLOITER> ")
        child.sendline("mode QHOVER")
        child.expect(r"QHOVER> ")
        text = "".join(log)
        assert "Unknown mode" not in text and "unrecognised" not in text.lower(), text[-2000:]
        assert "Unknown parameter NO_SUCH_PARAM" in text, text[-2000:]
        assert "fence breach" not in text, text[-2000:]
    # The vehicle has the file's mission (item 0 = home is the vehicle's own).
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}")
    got = gcslib.mission_download(m)
    want = gcslib.load_mission(WAYPOINTS)
    assert [i.key() for i in got[1:]] == [i.key() for i in want[1:]]
    assert m.flightmode == "QHOVER"
    assert gcslib.param_get(m, "BATT_LOW_TIMER") == 7.0
    assert abs(gcslib.param_get(m, "WP_LOITER_RAD") - 80.5) < 1e-4
    assert gcslib.param_get(m, "BATT_LOW_VOLT") == 14.0, "out of range: refused, unchanged"

