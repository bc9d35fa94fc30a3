"""The calibrations at rest against the real SITL with pymavlink, sent as a ground station
sends them (MAV_CMD_PREFLIGHT_CALIBRATION): the accelerometer's one-position ("simple") level
calibration, param5 = 4: on the ground, disarmed and still, the offsets are found and saved as
INS_ACCOFFS_*, and the attitude then reads level whatever the plant's accelerometer bias and
the stance on the gear; the gyro calibration (param1 = 1, MAVProxy's `gyrocal`), the baro's
ground (param3 = 1, `calpress`) and the board-level trim (param5 = 2, `ahrstrim`); armed they
are refused with their reason; the forms not built answer UNSUPPORTED."""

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
    gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: t.text == "Calibration: disarm first")
    gcslib.disarm(m)
    # The compass (param2) and radio (param4) calibrations are not built.
    for params in ([0, 1, 0, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0, 0]):
        r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, params)
        assert r == mavlink.MAV_RESULT_UNSUPPORTED, params


def calibrate_when_still(m, params):
    """PREFLIGHT_CALIBRATION, asked again while the vehicle has not been still for 3 s."""
    for _ in range(20):
        r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, params)
        if r != mavlink.MAV_RESULT_TEMPORARILY_REJECTED:
            return r
        gcslib.messages_over(m, "ATTITUDE", 0.5)
    return r


def max_rate_deg_s(m, secs=1.0):
    msgs = gcslib.messages_over(m, "ATTITUDE", secs)
    return max(max(abs(a.rollspeed), abs(a.pitchspeed), abs(a.yawspeed)) for a in msgs) * 57.2958


@pytest.mark.timeout(120)
def test_gyro_baro_and_trim_calibrations_on_the_ground(sitl):
    m = sitl.ground_station(10)
    # The gyro: the plant's gyro bias (normal, 0.5 deg/s per axis) is the rest mean; the
    # ATTITUDE rates, bias-corrected, read about zero at once.
    before = max_rate_deg_s(m)
    r = calibrate_when_still(m, [1, 0, 0, 0, 0, 0, 0])
    assert r == mavlink.MAV_RESULT_ACCEPTED, r
    after = max_rate_deg_s(m)
    print(f"largest ATTITUDE rate at rest: {before:.3f} deg/s before, {after:.3f} after")
    assert after < 0.1, after
    # The baro's ground: the height above home reads 0 again (ArduPilot's text).
    r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, [0, 0, 1, 0, 0, 0, 0])
    assert r == mavlink.MAV_RESULT_ACCEPTED, r
    gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: t.text == "Updating barometer calibration")
    gcslib.messages_over(m, "ATTITUDE", 3.0)
    alts = [g.relative_alt / 1000 for g in gcslib.messages_over(m, "GLOBAL_POSITION_INT", 2.0)]
    print(f"height above home after the baro calibration: {min(alts):.2f}..{max(alts):.2f} m")
    assert all(abs(a) < 0.5 for a in alts), alts
    # The board-level trim: AHRS_TRIM_X/Y from the attitude at rest (the plant's accelerometer
    # bias and the stance on the gear, not yet taken off by INS_ACCOFFS), then level.
    before = level_error_deg(m)
    r = calibrate_when_still(m, [0, 0, 0, 0, 2, 0, 0])
    assert r == mavlink.MAV_RESULT_ACCEPTED, r
    trim = [gcslib.param_get(m, f"AHRS_TRIM_{a}") for a in "XY"]
    print(f"AHRS_TRIM {trim} rad; level within {before:.2f} deg before")
    assert any(t != 0.0 for t in trim) and all(abs(t) <= 0.1745 for t in trim), trim
    err = level_error_deg(m)
    print(f"roll/pitch after the trim: within {err:.2f} deg")
    assert err < 0.3, err
    # Armed: each refused with the reason, and the trim kept.
    gcslib.arm(m)
    for params in ([1, 0, 0, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0, 0], [0, 0, 0, 0, 2, 0, 0]):
        r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, params)
        assert r == mavlink.MAV_RESULT_FAILED, params
    gcslib.disarm(m)
    assert [gcslib.param_get(m, f"AHRS_TRIM_{a}") for a in "XY"] == trim


@pytest.mark.timeout(120)
def test_baro_ground_calibration_takes_out_a_drift(sitl_factory, tmp_path):
    """The baro's ground calibration (PREFLIGHT_CALIBRATION param3 = 1, MAVProxy's
    `calpress`): the plant's baro reads 2 m higher from 8 s on (weather, within the baro
    check's gate), so the height above home on the ground drifts to about 2 m; after the
    calibration it reads 0 again."""
    script = tmp_path / "drift.toml"
    script.write_text('[[sensor_fault]]\nstart_s = 8\nduration_s = 1e6\nkind = "baro_jump"\n'
                      'height_m = 2.0\n')
    sitl = sitl_factory(extra=[f"--plant-arg=--disturbance-script={script}"]).start()
    m = sitl.ground_station(10)
    gcslib.wait_msg(m, "ATTITUDE", 60, cond=lambda a: a.time_boot_ms > 20_000)
    alts = [g.relative_alt / 1000 for g in gcslib.messages_over(m, "GLOBAL_POSITION_INT", 1.0)]
    drifted = sum(alts) / len(alts)
    r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, [0, 0, 1, 0, 0, 0, 0])
    assert r == mavlink.MAV_RESULT_ACCEPTED, r
    t = gcslib.wait_msg(m, "ATTITUDE", 5).time_boot_ms
    gcslib.wait_msg(m, "ATTITUDE", 60, cond=lambda a: a.time_boot_ms > t + 10_000)
    alts = [g.relative_alt / 1000 for g in gcslib.messages_over(m, "GLOBAL_POSITION_INT", 1.0)]
    after = sum(alts) / len(alts)
    print(f"height above home on the ground: {drifted:.2f} m drifted, {after:.2f} m 10 s "
          f"after the baro calibration")
    assert drifted > 1.5 and abs(after) < 0.3, (drifted, after)


# The six-position calibration: the plant holds the aircraft still in each position for
# HOLD_S from FIRST_HOLD_S on (its fault script's `held`), with a known accelerometer scale
# error and bias (and a little noise instead of the plant's random bias: `--no-noise`).
FIRST_HOLD_S, HOLD_S = 15.0, 8.0
POSES_DEG = [(0, 0), (-90, 0), (90, 0), (0, -90), (0, 90), (180, 0)]
SCALE = (1.03, 0.97, 1.02)
BIAS = (0.25, -0.3, 0.4)
POS_SUCCESS, POS_FAILED = 16777215, 16777216
ACCELCAL_VEHICLE_POS = 42429


def six_position_script(path):
    lines = [
        "[[sensor_fault]]\nstart_s = 0\nduration_s = 1e6\nkind = \"accel_scale\"\n"
        f"scale = {list(SCALE)}\n",
        "[[sensor_fault]]\nstart_s = 0\nduration_s = 1e6\nkind = \"accel_bias_jump\"\n"
        f"accel_m_s2 = {list(BIAS)}\n",
        "[[sensor_fault]]\nstart_s = 0\nduration_s = 1e6\nkind = \"imu_noise_burst\"\n"
        "gyro_noise_deg_s = 0.05\naccel_noise_m_s2 = 0.02\n",
    ]
    for k, (roll, pitch) in enumerate(POSES_DEG):
        lines.append(
            f"[[sensor_fault]]\nstart_s = {FIRST_HOLD_S + k * HOLD_S}\nduration_s = {HOLD_S}\n"
            f"kind = \"held\"\nattitude_deg = [{roll}, {pitch}, 30]\n")
    path.write_text("\n".join(lines))


def next_of(m, prompts, types, cond=lambda x: True):
    """The next message of `types` meeting `cond`, keeping every "Place vehicle" text seen."""
    while True:
        x = gcslib.wait_msg(m, types + ["STATUSTEXT"], 60)
        if x.get_type() == "STATUSTEXT":
            if x.text.startswith("Place vehicle"):
                prompts.append(x.text)
        elif cond(x):
            return x


@pytest.mark.timeout(240)
@pytest.mark.parametrize("form", ["accelcal_vehicle_pos", "command_ack"])
def test_six_position_accel_calibration(sitl_factory, tmp_path, form):
    """The whole calibration as a ground station runs it, in both answer forms: Mission
    Planner's and QGC's COMMAND_LONG ACCELCAL_VEHICLE_POS with the position, and MAVProxy's
    `accelcal` COMMAND_ACK (command = the count, result 1). The vehicle asks for each position
    with ACCELCAL_VEHICLE_POS every second (and, until the new form is heard, with ArduPilot's
    "Place vehicle ... and press any key." text); INS_ACCOFFS_* come out as the plant's bias
    and INS_ACCSCAL_* as the inverse of its scale error."""
    script = tmp_path / "six.toml"
    six_position_script(script)
    sitl = sitl_factory(extra=["--plant-arg=--no-noise",
                               f"--plant-arg=--disturbance-script={script}"]).start()
    m = sitl.ground_station(10)
    r = gcslib.command(m, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, [0, 0, 0, 0, 1, 0, 0])
    assert r == mavlink.MAV_RESULT_ACCEPTED, r
    prompts, answered = [], 0
    while True:
        msg = next_of(m, prompts, ["COMMAND_LONG"], lambda x: x.command == ACCELCAL_VEHICLE_POS)
        pos = int(msg.param1)
        if pos in (POS_SUCCESS, POS_FAILED) or pos <= answered:
            if pos in (POS_SUCCESS, POS_FAILED):
                break
            continue
        # Placed: wait for the plant's hold of this position, then answer.
        start = FIRST_HOLD_S + (pos - 1) * HOLD_S
        while next_of(m, prompts, ["ATTITUDE"]).time_boot_ms < (start + 1.0) * 1000:
            pass
        if form == "accelcal_vehicle_pos":
            if pos == 1:
                # Another position than the one asked for is refused.
                r = gcslib.command(m, ACCELCAL_VEHICLE_POS, [2, 0, 0, 0, 0, 0, 0])
                assert r == mavlink.MAV_RESULT_FAILED, r
            r = gcslib.command(m, ACCELCAL_VEHICLE_POS, [pos, 0, 0, 0, 0, 0, 0])
            assert r == mavlink.MAV_RESULT_ACCEPTED, (pos, r)
        else:
            m.mav.command_ack_send(pos, 1)
        answered = pos
    assert pos == POS_SUCCESS, pos
    gcslib.wait_msg(m, "STATUSTEXT", 5, cond=lambda t: t.text == "Calibration successful")
    print(f"prompts: {prompts}")
    want_prompts = 1 if form == "accelcal_vehicle_pos" else 6
    assert len(prompts) == want_prompts and prompts[0] == \
        "Place vehicle level and press any key.", prompts
    offs = [gcslib.param_get(m, f"INS_ACCOFFS_{a}") for a in "XYZ"]
    scal = [gcslib.param_get(m, f"INS_ACCSCAL_{a}") for a in "XYZ"]
    print(f"INS_ACCOFFS {offs} (plant bias {BIAS}); INS_ACCSCAL {scal} "
          f"(1 / plant scale {[round(1 / k, 5) for k in SCALE]})")
    for got, want in zip(offs, BIAS):
        assert abs(got - want) < 0.02, (offs, BIAS)
    for got, k in zip(scal, SCALE):
        assert abs(got - 1 / k) < 0.002, (scal, SCALE)
    # The level position (held exactly level) is the trim, as ArduPilot's INS_TRIM_OPTION 1.
    trim = [gcslib.param_get(m, f"AHRS_TRIM_{a}") for a in "XY"]
    assert all(abs(t) < 0.002 for t in trim), trim


@pytest.mark.timeout(240)
def test_six_position_accel_calibration_through_mavproxy_accelcal(sitl_factory, tmp_path):
    """MAVProxy's own `accelcal` command, scripted with pexpect as a person at the keyboard
    runs it: it starts the calibration, waits for each "Place vehicle ..." text, and on Enter
    answers with COMMAND_ACK (command = the count, result 1). Enter is pressed once the plant
    holds the asked position (its time read on a second link); "Calibration successful" comes
    back and the stored INS_ACCOFFS/INS_ACCSCAL are the plant's."""
    pytest.importorskip("MAVProxy")
    pytest.importorskip("pexpect")
    from clients import mavproxy

    script = tmp_path / "six.toml"
    six_position_script(script)
    sitl = sitl_factory(extra=["--plant-arg=--no-noise",
                               f"--plant-arg=--disturbance-script={script}"]).start()
    m = sitl.ground_station(10)
    names = ["level", "on its LEFT side", "on its RIGHT side", "nose DOWN", "nose UP",
             "on its BACK"]
    with mavproxy(sitl.tcp, tmp_path, "calibration,misc", timeout=90) as (child, log):
        # The mode prompt means MAVProxy has taken a HEARTBEAT and set its target system. Until
        # then it prints the vehicle's STATUSTEXT but hands no message to its calibration module
        # (sysid != target 0), so a "Place vehicle" text that came first was never armed for
        # Enter: a race that lost once in CI under load.
        child.expect(r"QSTABILIZE> ")
        child.sendline("accelcal")
        for k, name in enumerate(names):
            child.expect(f"Place vehicle {name} and press any key")
            start = FIRST_HOLD_S + k * HOLD_S
            while gcslib.wait_msg(m, "ATTITUDE", 5).time_boot_ms < (start + 1.0) * 1000:
                pass
            child.sendline("")
        child.expect("Calibration successful")
    offs = [gcslib.param_get(m, f"INS_ACCOFFS_{a}") for a in "XYZ"]
    scal = [gcslib.param_get(m, f"INS_ACCSCAL_{a}") for a in "XYZ"]
    print(f"through MAVProxy: INS_ACCOFFS {offs}; INS_ACCSCAL {scal}")
    for got, want in zip(offs, BIAS):
        assert abs(got - want) < 0.02, (offs, BIAS)
    for got, k in zip(scal, SCALE):
        assert abs(got - 1 / k) < 0.002, (scal, SCALE)
