"""Sensor faults scripted in the real plant process (``--disturbance-script`` with
``[[sensor_fault]]``, passed through the SITL's ``--plant-arg``), seen from the ground as a
user would: STATUSTEXT, SYS_STATUS health bits, VFR_HUD."""

import pytest

import gcslib
from gcslib import mavlink
from test_fw_modes import STALL_M_S, fly_fw

#: Plant time at which the pitot blocks, s: well after fly_fw's take-off, transition and
#: settling (about 45 s of flight, more when the machine is slow: the client's round trips
#: cost simulated seconds at 50x).
PITOT_BLOCKED_AT_S = 150.0
#: The consistency check's 4.4 s, the 1 Hz text and the stream's period, s
#: (autopilot/src/estimation/airspeed_check.rs).
DETECT_S = 6.0
AIRSPEED = mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE


@pytest.mark.timeout(180)
def test_blocked_pitot_in_cruise_flies_on_the_synthetic_airspeed(sitl_factory, tmp_path):
    script = tmp_path / "faults.toml"
    script.write_text(
        f'[[sensor_fault]]\nstart_s = {PITOT_BLOCKED_AT_S}\nduration_s = 1e9\n'
        'kind = "pitot_blocked"\n')
    _, m = fly_fw(sitl_factory, extra=[f"--plant-arg=--disturbance-script={script}"])
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    assert g.time_boot_ms < (PITOT_BLOCKED_AT_S - 5) * 1000, "not settled on the wing in time"
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 30,
                    cond=lambda g: g.time_boot_ms > (PITOT_BLOCKED_AT_S - 3) * 1000)
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert s.onboard_control_sensors_health & AIRSPEED, "pitot healthy before the fault"

    t = gcslib.wait_msg(m, "STATUSTEXT", 60,
                        cond=lambda t: t.text.startswith("Airspeed sensor failed"))
    assert t.text == "Airspeed sensor failed: using synthetic"
    assert t.severity == mavlink.MAV_SEVERITY_WARNING
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    detected_after_s = g.time_boot_ms / 1000.0 - PITOT_BLOCKED_AT_S
    assert 0 < detected_after_s <= DETECT_S, detected_after_s

    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert s.onboard_control_sensors_present & AIRSPEED
    assert not s.onboard_control_sensors_health & AIRSPEED, "pitot still reported healthy"
    # Flying on: 20 s of vehicle time on the synthetic airspeed, on the wing, in GUIDED.
    first = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    low_alt, low_speed = float("inf"), float("inf")
    while True:
        h = gcslib.wait_msg(m, "VFR_HUD", 5)
        low_speed = min(low_speed, h.airspeed)
        g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
        low_alt = min(low_alt, g.relative_alt / 1000.0)
        if g.time_boot_ms - first.time_boot_ms >= 20_000:
            break
    assert low_speed > STALL_M_S + 2, low_speed
    assert low_alt > 30.0, low_alt
    hb = gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert gcslib.mode_name(m) == "GUIDED", hb
    e = gcslib.wait_msg(m, "EXTENDED_SYS_STATE", 5)
    assert e.vtol_state == mavlink.MAV_VTOL_STATE_FW
