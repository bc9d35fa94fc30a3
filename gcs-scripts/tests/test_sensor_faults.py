"""Sensor faults scripted in the real plant process (``--disturbance-script`` with
``[[sensor_fault]]``, passed through the SITL's ``--plant-arg``), seen from the ground as a
user would: STATUSTEXT, SYS_STATUS health bits, VFR_HUD."""

import pytest

from fixed_wing import STALL_M_S, fly_fw
import gcslib
from gcslib import mavlink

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


#: Plant time at which the vibration burst starts, s: after the take-off to 30 m (about 30 s,
#: more on a slow machine: each arming retry of a loaded ground station costs a second of wall
#: time, 25 s of vehicle time at the test's speedup; at 50x one CI run reached 30 m only at
#: 125 s). Later is not kinder: with the burst at 200 s the hover reaches the ground
#: (autopilot/OPEN-WORK.md, "IMU noise bursts").
VIBRATION_AT_S = 80.0
VIBRATION_S = 20.0
ACCEL = mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL


@pytest.mark.timeout(180)
def test_vibration_burst_in_hover_is_reported_and_compensated(sitl_factory, tmp_path):
    """30 m/s/s and 0.5 rad/s of IMU noise for 20 s in the hover: VIBRATION (EXTRA3) shows it,
    "Vibration compensation ON" within 3.5 s (autopilot/src/estimation/vibration.rs: 1 s
    above 25 m/s/s after the 2 Hz smoothing, the 1 Hz text, the stream's period), SYS_STATUS
    reports the accelerometer unhealthy, the hover stays above 10 m (with the plant's rotor
    vibration and the rate loops' gyro low-pass it loses about 8 m of its 30 here, 15 m
    without the low-pass: autopilot/OPEN-WORK.md) in GUIDED, and OFF within 8 s of the end
    (5 s under the level)."""
    script = tmp_path / "faults.toml"
    script.write_text(
        f'[[sensor_fault]]\nstart_s = {VIBRATION_AT_S}\nduration_s = {VIBRATION_S}\n'
        'kind = "imu_noise_burst"\ngyro_noise_deg_s = 28.6\naccel_noise_m_s2 = 30.0\n')
    sitl = sitl_factory(speedup="25",
                        extra=[f"--plant-arg=--disturbance-script={script}"]).start()
    m = sitl.ground_station(10)
    gcslib.guided_vtol_takeoff(m, 30)
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 90, cond=lambda g: g.relative_alt > 29_000)
    assert g.time_boot_ms < (VIBRATION_AT_S - 5) * 1000, "not hovering in time"
    v = gcslib.wait_msg(m, "VIBRATION", 5)
    assert max(v.vibration_x, v.vibration_y, v.vibration_z) < 5.0, v
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert s.onboard_control_sensors_health & ACCEL, "accelerometer unhealthy before the fault"

    t = gcslib.wait_msg(m, "STATUSTEXT", 60,
                        cond=lambda t: t.text.startswith("Vibration compensation"))
    assert t.text == "Vibration compensation ON" and t.severity == mavlink.MAV_SEVERITY_WARNING
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    assert 0 < g.time_boot_ms / 1000.0 - VIBRATION_AT_S <= 3.5, g.time_boot_ms
    v = gcslib.wait_msg(m, "VIBRATION", 5)
    assert max(v.vibration_x, v.vibration_y, v.vibration_z) > 25.0, v
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert s.onboard_control_sensors_present & ACCEL
    assert not s.onboard_control_sensors_health & ACCEL, "accelerometer still reported healthy"

    low = float("inf")
    while True:
        t = gcslib.wait_msg(m, ["STATUSTEXT", "GLOBAL_POSITION_INT"], 60)
        if t.get_type() == "GLOBAL_POSITION_INT":
            low = min(low, t.relative_alt / 1000.0)
        elif t.text.startswith("Vibration compensation"):
            break
    assert t.text == "Vibration compensation OFF", t
    assert low > 10.0, low
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    assert g.time_boot_ms / 1000.0 - (VIBRATION_AT_S + VIBRATION_S) <= 8.0, g.time_boot_ms
    s = gcslib.wait_msg(m, "SYS_STATUS", 5)
    assert s.onboard_control_sensors_health & ACCEL, "accelerometer not healthy again"
    assert gcslib.mode_name(m) == "GUIDED"
