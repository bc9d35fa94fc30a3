"""MAV_CMD_DO_MOTOR_TEST against the real SITL, as a first-flight motor check uses it: with
the vehicle disarmed one hover motor at a time spins at the asked throttle for the asked time
(ArduPilot's test order: 1 front right, 2 rear, 3 front left), then stops by itself; a bad
request or an armed vehicle is refused with its reason.

SERVO_OUTPUT_RAW carries the board's outputs OUT1-8 (firmware/README.md, "Channel map"):
servo3 front right, servo4 front left, servo5 rear, at Q_M_PWM_MIN..Q_M_PWM_MAX."""

import pytest

import gcslib
from gcslib import mavlink

SERVO_OUTPUT_RAW = 36


def motors(s):
    """(front right, front left, rear) pulses."""
    return s.servo3_raw, s.servo4_raw, s.servo5_raw


@pytest.mark.timeout(60)
def test_motor_test_spins_one_motor_in_test_order_then_stops(sitl):
    m = sitl.ground_station(10)
    gcslib.set_message_interval(m, SERVO_OUTPUT_RAW, 20)
    s = gcslib.wait_msg(m, "SERVO_OUTPUT_RAW", 10)
    assert max(motors(s)) <= 1000, motors(s)

    # Motor 2 in test order is the rear one: 20 % for 2 s.
    r = gcslib.command(m, mavlink.MAV_CMD_DO_MOTOR_TEST, [2, 0, 20, 2, 1])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    s = gcslib.wait_msg(m, "SERVO_OUTPUT_RAW", 5, cond=lambda s: s.servo5_raw > 1100)
    on_us = s.time_usec
    fr, fl, rear = motors(s)
    assert abs(rear - 1200) <= 2 and fr <= 1000 and fl <= 1000, motors(s)
    s = gcslib.wait_msg(m, "SERVO_OUTPUT_RAW", 10, cond=lambda s: s.servo5_raw <= 1000)
    ran_s = (s.time_usec - on_us) * 1e-6
    assert 1.8 <= ran_s <= 2.2, ran_s

    # By pulse width, motor 1 (front right) at 1300 us.
    r = gcslib.command(m, mavlink.MAV_CMD_DO_MOTOR_TEST, [1, 1, 1300, 1, 1])
    assert r == mavlink.MAV_RESULT_ACCEPTED
    s = gcslib.wait_msg(m, "SERVO_OUTPUT_RAW", 5, cond=lambda s: s.servo3_raw > 1100)
    fr, fl, rear = motors(s)
    assert abs(fr - 1300) <= 2 and rear <= 1000, motors(s)


@pytest.mark.timeout(60)
def test_motor_test_refusals_say_why(sitl):
    m = sitl.ground_station(4)
    for params, text in [
        ([4, 0, 20, 2, 1], "Motor test: motor 1-3 only"),
        ([1, 0, 150, 2, 1], "Motor test: throttle out of range"),
        ([1, 0, 20, 0, 1], "Motor test: timeout 0-600 s"),
    ]:
        r = gcslib.command(m, mavlink.MAV_CMD_DO_MOTOR_TEST, params)
        assert r == mavlink.MAV_RESULT_FAILED, params
        gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t, text=text: t.text.startswith(text))
    gcslib.arm(m)
    r = gcslib.command(m, mavlink.MAV_CMD_DO_MOTOR_TEST, [1, 0, 20, 2, 1])
    assert r == mavlink.MAV_RESULT_FAILED
    gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: t.text.startswith("Motor test: disarm first"))
    gcslib.disarm(m)
