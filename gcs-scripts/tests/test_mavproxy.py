"""MAVProxy, scripted (no person at the keyboard), on the SITL's TCP server: connects, shows
the ArduPlane mode names, loads a ``QGC WPL 110`` file with ``wp load`` and a ``NAME VALUE``
.parm file with ``param load`` (both checked on the vehicle afterwards through a second link
with pymavlink: the out-of-range value refused and left unchanged), and never announces a
fence breach (SYS_STATUS GEOFENCE health as ArduPilot sets it).

``--cmd`` cannot be used for ``wp load``: MAVProxy runs those commands before the vehicle's
HEARTBEAT arrives, and resets its waypoint state when it does."""

import shutil

import pytest

import gcslib
from sitl import REPO

WAYPOINTS = REPO / "gcs-scripts" / "missions" / "hover-box.waypoints"


@pytest.mark.timeout(180)
def test_mavproxy_modes_and_wp_load(sitl, tmp_path):
    """Driven through MAVProxy's own shell with pexpect, as ArduPilot's autotest does: the
    prompt is the mode name MAVProxy decoded from the HEARTBEAT."""
    import pexpect

    parm = tmp_path / "tuning.parm"
    # Two values in range, one out of range (BATT_LOW_VOLT max 60 V), one unknown name.
    parm.write_text("# PacFlyer tuning\nBATT_LOW_TIMER 7\nWP_LOITER_RAD,80.5\n"
                    "BATT_LOW_VOLT 999\nNO_SUCH_PARAM 1\n")
    exe = shutil.which("mavproxy.py")
    assert exe, "mavproxy.py not installed (pip install -r gcs-scripts/requirements.txt)"
    child = pexpect.spawn(exe, [f"--master=tcp:127.0.0.1:{sitl.tcp}", "--no-state",
                                "--source-system=250", "--default-modules=wp,mode,param,cmdlong,arm,misc"],
                          cwd=str(tmp_path), encoding="utf-8", timeout=60)
    log = []
    child.logfile_read = _Collect(log)
    try:
        # The prompt is the current mode, decoded with MAVProxy's ArduPlane table.
        child.expect(r"(QSTABILIZE|QHOVER|QLOITER|MANUAL|STABILIZE)> ")
        child.expect(r"Received \d+ parameters")
        child.sendline(f"param load {parm}")
        child.expect(r"Loaded \d+ parameters from .*\(changed \d+\)")
        child.sendline(f"wp load {WAYPOINTS}")
        child.expect(r"Loaded 7 waypoints? from")
        child.expect(r"Sent all 7 waypoints")
        child.sendline("mode QLOITER")
        child.expect(r"QLOITER> ")
        child.sendline("mode QHOVER")
        child.expect(r"QHOVER> ")
        text = "".join(log)
        assert "Unknown mode" not in text and "unrecognised" not in text.lower(), text[-2000:]
        assert "Unknown parameter NO_SUCH_PARAM" in text, text[-2000:]
        assert "fence breach" not in text, text[-2000:]
    except (pexpect.TIMEOUT, pexpect.EOF) as e:
        raise AssertionError(f"MAVProxy: {type(e).__name__}; output:\n{''.join(log)[-3000:]}")
    finally:
        _kill(child)
    # The vehicle has the file's mission (item 0 = home is the vehicle's own).
    m = gcslib.connect(f"udpin:127.0.0.1:{sitl.udp}")
    got = gcslib.mission_download(m)
    want = gcslib.load_mission(WAYPOINTS)
    assert [i.key() for i in got[1:]] == [i.key() for i in want[1:]]
    assert m.flightmode == "QHOVER"
    assert gcslib.param_get(m, "BATT_LOW_TIMER") == 7.0
    assert abs(gcslib.param_get(m, "WP_LOITER_RAD") - 80.5) < 1e-4
    assert gcslib.param_get(m, "BATT_LOW_VOLT") == 14.0, "out of range: refused, unchanged"


def _kill(child):
    """MAVProxy's threads can outlive SIGHUP/SIGINT; make sure it is gone."""
    import os
    import signal
    import time

    if child.isalive():
        os.kill(child.pid, signal.SIGKILL)
        for _ in range(50):
            if not child.isalive():
                break
            time.sleep(0.1)
    try:
        child.close(force=True)
    except Exception:
        pass


class _Collect:
    def __init__(self, out):
        self.out = out

    def write(self, s):
        self.out.append(s)

    def flush(self):
        pass
