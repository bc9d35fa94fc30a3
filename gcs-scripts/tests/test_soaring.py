"""Soaring through the real SITL and plant: a thermal scripted in the plant process
(``[[thermal]]`` in ``--disturbance-script``), SOAR_ENABLE set from the ground, CRUISE on the
wing; the vehicle must stop its motor, switch to THERMAL (mode 24, HEARTBEAT), climb in the
lift with the throttle at 0, and go back to CRUISE at SOAR_ALT_MAX."""

import pytest

from fixed_wing import fly_fw
import gcslib
from gcslib import mavlink

#: Plant time at which the thermal appears, s: after fly_fw's take-off, transition and
#: settling (about 150 s of boot time, more on a slow machine), so they fly in still air.
THERMAL_AT_S = 240.0
#: A wide thermal round the take-off point: fly_fw's GUIDED loiter and the CRUISE leg after it
#: stay within a few hundred metres, where it lifts by 1.5 m/s and more (3 exp(-(r/R)^2)).
THERMAL = ('[[thermal]]\nnorth_m = 0.0\neast_m = 0.0\nstrength_m_s = 3.0\nradius_m = 400.0\n'
           f'start_s = {THERMAL_AT_S}\n')
#: SOAR_* for a 40 m flight: motor off above 20 m, THERMAL up to 80 m. The glide in CRUISE
#: already rises in the lift before THERMAL is triggered (by 10 m and more when the trigger is
#: late), so SOAR_ALT_MAX leaves room for the 20 m the test wants climbed in THERMAL itself.
PARAMS = {"SOAR_ALT_MIN": 20.0, "SOAR_ALT_CUTOFF": 30.0, "SOAR_ALT_MAX": 80.0,
          "SOAR_MIN_CRSE_S": 0.0, "SOAR_ENABLE": 1.0}
THERMAL_MODE = 24
CRUISE_MODE = 7


@pytest.mark.timeout(180)
def test_thermal_found_and_climbed_with_the_motor_off(sitl_factory, tmp_path):
    script = tmp_path / "thermal.toml"
    script.write_text(THERMAL)
    _, m = fly_fw(sitl_factory, extra=[f"--plant-arg=--disturbance-script={script}"])
    for name, value in PARAMS.items():
        gcslib.param_set(m, name, value)
    g = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    assert g.time_boot_ms < (THERMAL_AT_S - 5) * 1000, "not on the wing before the thermal"
    gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 60,
                    cond=lambda g: g.time_boot_ms > (THERMAL_AT_S + 1) * 1000)
    gcslib.set_mode(m, "CRUISE", timeout=10)
    # The motor stops (above SOAR_ALT_MIN), the lift is found: THERMAL.
    hb = gcslib.wait_msg(m, "HEARTBEAT", 30, cond=lambda h: h.custom_mode == THERMAL_MODE)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
    start = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    top, throttle_max = start.relative_alt / 1000.0, 0
    # Circling up with the throttle at 0 until THERMAL ends at SOAR_ALT_MAX.
    while True:
        msg = gcslib.wait_msg(m, ["VFR_HUD", "GLOBAL_POSITION_INT", "HEARTBEAT"], 10)
        t = msg.get_type()
        if t == "HEARTBEAT":
            if msg.custom_mode != THERMAL_MODE:
                break
        elif t == "VFR_HUD":
            throttle_max = max(throttle_max, msg.throttle)
        else:
            top = max(top, msg.relative_alt / 1000.0)
            assert msg.time_boot_ms - start.time_boot_ms < 90_000, "no exit from THERMAL"
    end = gcslib.wait_msg(m, "GLOBAL_POSITION_INT", 5)
    climb_s = (end.time_boot_ms - start.time_boot_ms) / 1000.0
    assert throttle_max == 0, throttle_max
    assert top - start.relative_alt / 1000.0 >= 20.0, (start.relative_alt, top)
    assert top >= PARAMS["SOAR_ALT_MAX"] - 3.0, top
    assert msg.custom_mode == CRUISE_MODE, msg
    assert climb_s > 0
