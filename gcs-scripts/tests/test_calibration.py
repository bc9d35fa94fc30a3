"""The accelerometer's level calibration against the real SITL with pymavlink, sent as a
ground station's one-position ("simple") accelerometer calibration sends it:
MAV_CMD_PREFLIGHT_CALIBRATION with param5 = 4. On the ground, disarmed and still, the offsets
are found and saved as INS_ACCOFFS_*, and the attitude then reads level whatever the plant's
accelerometer bias and the stance on the gear; armed it is refused with its reason; the forms
not built answer UNSUPPORTED."""

import pytest

import gcslib
from gcslib import mavlink

CALIBRATE_ACCEL_SIMPLE = [0, 0, 0, 0, 4, 0, 0]


def level_error_deg(m):
    """The largest |roll| and |pitch| over a second of ATTITUDE, deg."""
    msgs = gcslib.messages_over(m, "ATTITUDE", 1.0)
    return max(max(abs(a.roll), abs(a.pitch)) for a in msgs) * 57.2958


@pytest.mark.timeout(120)
def test_level_accel_calibration_on_the_ground(sitl):
    m = sitl.ground_station(10)
    # Still for the calibration's 3 s since boot: ask until it is (vehicle time runs at the
    # lockstep's speed-up, so the wall time is short).
    for _ in range(20):
        r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, CALIBRATE_ACCEL_SIMPLE)
        if r != mavlink.MAV_RESULT_TEMPORARILY_REJECTED:
            break
        gcslib.messages_over(m, "ATTITUDE", 0.5)
    assert r == mavlink.MAV_RESULT_ACCEPTED, r
    offsets = [gcslib.param_get(m, f"INS_ACCOFFS_{a}") for a in "XYZ"]
    print(f"INS_ACCOFFS {offsets}")
    assert any(o != 0.0 for o in offsets) and all(abs(o) < 3.5 for o in offsets), offsets
    # The attitude filter converges on the corrected accelerometer: level within 0.3 deg.
    gcslib.messages_over(m, "ATTITUDE", 5.0)
    err = level_error_deg(m)
    print(f"roll/pitch after the calibration: within {err:.2f} deg")
    assert err < 0.3, err

    gcslib.arm(m)
    r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, CALIBRATE_ACCEL_SIMPLE)
    assert r == mavlink.MAV_RESULT_FAILED
    gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: t.text == "Accel calibration: disarm first")
    gcslib.disarm(m)
    # The gyro calibration (param1) and the board-level one (param5 = 2) are not built.
    for params in ([1, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 2, 0, 0]):
        r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, params)
        assert r == mavlink.MAV_RESULT_UNSUPPORTED, params
