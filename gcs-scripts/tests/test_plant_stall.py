"""Plant stalls and plant death in a hover, through the real SITL and plant processes.

The plant process is stopped with SIGSTOP (its sensors stop coming) while the vehicle hovers
at 20 m in GUIDED:

- for 1 s, then continued: in lockstep the autopilot's clock waits for the plant, so the core
  sees no gap: the hover goes on where it was (no jump in time or height, no failsafe), and the
  ground links stay up;
- for good: after ``--plant-timeout`` (2 s of wall time) the SITL declares the plant lost
  ("SITL: plant lost, no sensor data", CRITICAL) and runs the core on the wall clock with no
  sensors, as a board whose sensors died: 0.1 s later the core's IMU failsafe stops the motors
  ("IMU lost: motors off", CRITICAL; SERVO_OUTPUT_RAW motors at 1000 us)."""

import os
import signal
import time

import pytest

import gcslib
from sitl import pid_alive

SPEEDUP = 4


def hover(sitl):
    m = sitl.ground_station(10)
    gcslib.guided_vtol_takeoff(m, 20)
    gcslib.wait_msg(m, "STATUSTEXT", 90, cond=lambda t: t.text == "Takeoff complete")
    return m


def positions(m, secs, texts):
    """GLOBAL_POSITION_INT for ``secs`` of vehicle time as (t_s, height_m); texts seen go to
    ``texts``."""
    out = []

    def note(msg):
        if msg.get_type() == "STATUSTEXT":
            texts.append((msg.severity, msg.text))
            return False
        out.append((msg.time_boot_ms / 1000, msg.relative_alt / 1000))
        return out[-1][0] - out[0][0] >= secs

    gcslib.wait_msg(m, ["GLOBAL_POSITION_INT", "STATUSTEXT"], 60, cond=note)
    return out


def steps(track):
    dt = max(b[0] - a[0] for a, b in zip(track, track[1:]))
    dh = max(abs(b[1] - a[1]) for a, b in zip(track, track[1:]))
    return dt, dh


@pytest.mark.timeout(150)
def test_plant_stall_of_1s_is_ridden_out_and_plant_death_stops_the_motors(sitl_factory):
    sitl = sitl_factory(speedup=str(SPEEDUP)).start()
    plant = sitl.plant_pid()
    m = hover(sitl)
    texts = []
    before = positions(m, 3.0, texts)
    os.kill(plant, signal.SIGSTOP)
    wall0 = time.monotonic()
    hb = None
    while time.monotonic() - wall0 < 1.0:
        # The links are served while the plant is silent (the vehicle's clock stands still).
        hb = m.recv_match(blocking=True, timeout=0.1) or hb
    os.kill(plant, signal.SIGCONT)
    across = positions(m, 4.0, texts)
    dt_before, dh_before = steps(before)
    dt_across, dh_across = steps(across)
    print(f"1 s stall: largest sample gap {dt_across:.2f} s (before {dt_before:.2f}), largest "
          f"height step {dh_across:.3f} m (before {dh_before:.3f}); height "
          f"{before[-1][1]:.2f} -> {across[0][1]:.2f} m")
    assert not [t for t in texts if t[0] <= 2], texts
    # No gap in the vehicle's time and no jump in height: the stall is invisible to the core.
    assert dt_across <= dt_before + 0.05
    assert dh_across <= max(0.2, 2 * dh_before)
    assert abs(across[-1][1] - 20) < 2.0, across[-1]
    gcslib.wait_msg(m, "HEARTBEAT", 5)
    assert gcslib.mode_name(m) == "GUIDED"

    # Now for good: the plant is declared lost, then the IMU failsafe. Its delay is taken in
    # the vehicle's time (time_boot_ms), which stands still while the SITL waits for the plant
    # and runs on once it has given up: from the last stamp before "plant lost" to the first
    # one after "IMU lost" (an upper bound: one stream period more).
    tail = positions(m, 0.2, texts)
    os.kill(plant, signal.SIGSTOP)
    stopped = time.monotonic()
    # The last stamp read just before the stop (any later one, still on its way, replaces it).
    seen = {"frozen": tail[-1][0], "lost": None, "imu": None, "after": None}

    def note(msg):
        if msg.get_type() == "STATUSTEXT":
            if "plant lost" in msg.text and seen["lost"] is None:
                seen["lost"] = (msg, time.monotonic())
            elif msg.text == "IMU lost: motors off" and seen["lost"] is not None:
                seen["imu"] = msg
            return False
        t = getattr(msg, "time_boot_ms", None)
        if t is None:
            return False
        if seen["lost"] is None:
            seen["frozen"] = max(seen["frozen"], t / 1000)
        elif seen["imu"] is not None:
            seen["after"] = t / 1000
            return True
        return False

    gcslib.wait_msg(m, ["STATUSTEXT", "ATTITUDE", "GLOBAL_POSITION_INT"], 30, cond=note)
    lost, lost_at = seen["lost"]
    imu = seen["imu"]
    # SERVO_OUTPUT_RAW shows the pulses the shell last drove, so the one taken in the
    # failsafe's own step may still carry the motors' last throttle: the motors must read
    # minimum (OUT3-5, firmware/README.md "Channel map") within one stream period (1 Hz).
    servo = gcslib.wait_msg(m, "SERVO_OUTPUT_RAW", 5, cond=lambda s: (
        s.servo3_raw, s.servo4_raw, s.servo5_raw) == (1000, 1000, 1000))
    motors_off_s = servo.time_usec * 1e-6 - seen["after"]
    delay = seen["after"] - seen["frozen"]
    # The SITL has ended the stalled plant (SIGKILL reaches a stopped process).
    for _ in range(50):
        if not pid_alive(plant):
            break
        time.sleep(0.1)
    print(f"plant declared lost {lost_at - stopped:.2f} s (wall) after it stopped; IMU failsafe "
          f"within {delay:.2f} s of vehicle time after the last sensor step; motors "
          f"{servo.servo3_raw} {servo.servo4_raw} {servo.servo5_raw} us {motors_off_s:.2f} s after")
    assert not pid_alive(plant), "the stalled plant was left behind"
    assert lost.severity <= 2 and imu.severity <= 2
    # The plant timeout (2 s) plus a wait slice.
    assert lost_at - stopped < 3.0
    # IMU_LOST_US (0.1 s) plus a fast step, plus one 10 Hz stream period of the stamp taken.
    assert delay <= 0.25
    assert motors_off_s <= 1.1, motors_off_s
    assert sitl.proc.poll() is None, "the autopilot stays up"
    gcslib.wait_msg(m, "HEARTBEAT", 5)
