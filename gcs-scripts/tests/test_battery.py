"""Battery monitor through the real processes: the plant's pack (4S, 16.8 V full) reaches the
ground station as BATTERY_STATUS (cells, current, consumed charge) and SYS_STATUS; the battery
arming check refuses a pack below BATT_LOW_VOLT; in flight the low-battery failsafe announces
"Battery 1 is low ..." and flies QRTL (BATT_FS_LOW_ACT = 1)."""

import math
import re
import time

import pytest

import gcslib
from gcslib import mavlink

SENSOR_BATTERY = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
QRTL, QLAND = 21, 20  # ArduPlane mode numbers


def wait_text(m, pattern, timeout):
    t = gcslib.wait_msg(m, "STATUSTEXT", timeout, cond=lambda s: re.search(pattern, s.text))
    return t


@pytest.mark.timeout(150)
def test_battery_reported_arming_check_and_low_battery_failsafe(sitl):
    m = sitl.ground_station(10)
    b = gcslib.wait_msg(m, "BATTERY_STATUS", 20)
    cells = [v for v in b.voltages if v != 65535]
    assert len(cells) == 4, b.voltages  # airframe: 4S
    assert all(4000 < c <= 4200 for c in cells), cells
    assert b.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_OK
    assert 95 <= b.battery_remaining <= 100, b.battery_remaining
    s = gcslib.wait_msg(m, "SYS_STATUS", 10)
    assert s.onboard_control_sensors_present & SENSOR_BATTERY
    assert s.onboard_control_sensors_health & SENSOR_BATTERY
    assert abs(s.voltage_battery - sum(cells)) < 100, (s.voltage_battery, cells)

    # A pack below the low-voltage level may not be armed.
    assert gcslib.param_set(m, "BATT_LOW_VOLT", 17.5) == pytest.approx(17.5)
    gcslib.set_mode(m, "QLOITER")
    # Tried until the battery check answers (the AHRS may still be converging: at 4x its
    # 3 simulated seconds pass in under a second of tries).
    texts = []
    deadline = time.time() + 20
    while time.time() < deadline:
        r = gcslib.command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1, 0])
        t = gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda x: x.text.startswith("PreArm"))
        texts.append(t.text)
        if "Battery" in t.text:
            break
        time.sleep(0.1)
    assert r == mavlink.MAV_RESULT_FAILED
    assert "PreArm: Battery 1 below minimum arming voltage" in texts, texts
    s = gcslib.wait_msg(m, "SYS_STATUS", 10)
    assert not s.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK

    # Back to the default, arm, climb; then the pack "drops" below the level in flight.
    gcslib.param_set(m, "BATT_LOW_VOLT", 14.0)
    gcslib.param_set(m, "BATT_LOW_TIMER", 2.0)
    gcslib.arm(m)
    # The throttle stick centred on the simulated receiver: QLOITER holds after the take-off.
    sitl.send_rc([0, 0, 1500, 0, 0, 0, 0, 0])
    r = gcslib.command(m, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, [0, 0, 0, math.nan, 0, 0, 10])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60, cond=lambda g: g.relative_alt > 8_000)
    # Hovering: NAV_CONTROLLER_OUTPUT's desired heading is the held heading.
    hud = gcslib.wait_msg(m, "VFR_HUD", 5)
    nav = gcslib.wait_msg(m, "NAV_CONTROLLER_OUTPUT", 5)
    assert abs((nav.nav_bearing - hud.heading + 180) % 360 - 180) < 10, (nav.nav_bearing, hud.heading)
    gcslib.param_set(m, "BATT_LOW_VOLT", 17.5)
    t = wait_text(m, r"^Battery 1 is low \d+\.\d\dV used \d+ mAh$", 30)
    assert t.severity == mavlink.MAV_SEVERITY_WARNING
    used_mah = int(re.search(r"used (\d+) mAh", t.text).group(1))
    assert used_mah > 0
    # QRTL; at home already, the vehicle's QRTL goes straight on to its landing (QLAND).
    wait_text(m, r"^Mode QRTL$", 10)
    gcslib.wait_msg(m, "HEARTBEAT", 10, cond=lambda h: h.custom_mode in (QRTL, QLAND))
    b = gcslib.wait_msg(m, "BATTERY_STATUS", 10,
                        cond=lambda x: x.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_LOW)
    assert b.current_consumed >= used_mah and b.current_battery > 0
    s = gcslib.wait_msg(m, "SYS_STATUS", 10)
    assert not s.onboard_control_sensors_health & SENSOR_BATTERY, "unhealthy once in failsafe"
