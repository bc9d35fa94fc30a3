//! The release firmware ELF on the simulated board, without the plant: it boots, talks
//! MAVLink on USART0 at its own pace, and its CPU sleeps between loop steps.
//!
//! Needs the ELF (`cd firmware && cargo build --release`; `PACFLYER_FW_ELF` overrides it).
//! Without it the test fails and says how to build it: CI builds the firmware first.

use std::path::PathBuf;

use pacflyer_boardsim::board::Board;
use pacflyer_boardsim::chip::{Mcu, CYCLES_PER_US};
use pacflyer_boardsim::cli::DEFAULT_ELF;
use pacflyer_sitl::framing::{common_crc_extra, message_id, Chunk, FrameSplitter};

fn elf() -> PathBuf {
    let p = std::env::var_os("PACFLYER_FW_ELF")
        .map_or_else(|| PathBuf::from(DEFAULT_ELF), PathBuf::from);
    assert!(p.is_file(), "{} missing: cd firmware && cargo build --release", p.display());
    p
}

#[test]
fn boots_and_sends_heartbeats_on_usart0() {
    let seconds = 3;
    let mut mcu = board_after_ms(seconds * 1_000);
    let bytes = mcu.with(|b, _| std::mem::take(&mut b.telemetry_out));
    let mut ids = Vec::new();
    let mut split = FrameSplitter::new(common_crc_extra);
    split.push(&bytes, &mut |c| {
        if let Chunk::Frame(f) = c {
            ids.push(message_id(f).unwrap());
        }
    });
    let heartbeats = ids.iter().filter(|&&i| i == 0).count();
    assert!((2..=4).contains(&heartbeats), "{heartbeats} HEARTBEATs in {seconds} s: {ids:?}");
    assert!(ids.contains(&1), "SYS_STATUS among {ids:?}");
    // 57600 baud is at most 5760 bytes/s; the firmware's streams use part of it.
    assert!(bytes.len() < 5760 * seconds as usize, "{} bytes", bytes.len());
    let a = mcu.take_awake();
    // The last instruction may end a few cycles past the target.
    let ran = mcu.cycle();
    assert!(
        a.awake_cycles > 0 && a.awake_cycles <= ran,
        "awake {} of {ran} cycles",
        a.awake_cycles
    );
}

/// The payload of a whole frame, zero-padded to `len` (MAVLink 2 trims trailing zeros).
fn payload(f: &[u8], len: usize) -> Vec<u8> {
    let start = if f[0] == 0xFD { 10 } else { 6 };
    let mut p = f[start..start + f[1] as usize].to_vec();
    p.resize(len.max(p.len()), 0);
    p
}

/// The board at rest on a bench: the firmware finds every sensor, and the power module's
/// voltage and current arrive scaled as the parameters say.
#[test]
fn every_sensor_is_found_and_the_power_module_is_read() {
    use pacflyer_autopilot::sensors::{
        AirspeedSample, BaroSample, BatterySample, ImuSample, MagSample,
    };
    use pacflyer_sitl::hil::SensorSet;
    let mut mcu = Mcu::load(&elf(), Board::new()).expect("load");
    let rest = SensorSet {
        imu: Some(ImuSample { accel_m_s2: [0.0, 0.0, -9.81], gyro_rad_s: [0.0; 3] }),
        mag: Some(MagSample { field_gauss: [0.21, 0.0, 0.43] }),
        baro: Some(BaroSample { pressure_pa: 95_000.0, temperature_c: 20.0 }),
        airspeed: Some(AirspeedSample { diff_pressure_pa: 0.0, temperature_c: 20.0 }),
    };
    let battery = BatterySample { voltage_v: 16.0, current_a: Some(5.0), ..Default::default() };
    mcu.with(|b, chip| {
        b.attach(chip);
        b.set_sensors(chip, &rest);
        b.set_battery(chip, &battery);
    });
    // The airspeed sensor's zero takes the first second of samples after the set-up. The
    // gyro's x reading alternates by about 1 LSB every 2 ms, as a real MPU-6000's noise
    // does: the core takes an IMU whose six axes repeat exactly, after they have once
    // differed, for a stuck one (autopilot/src/estimation/mod.rs). With a constant reading
    // the gyro and accel health fell after about 3 s once the board ran its outer task at
    // 10 Hz in two halves, so some boot-time sample differed (not traced further).
    let seconds = 4;
    let step_cycles = 2_000 * CYCLES_PER_US;
    let mut t = 0;
    while t < seconds * 1_000_000 * CYCLES_PER_US {
        t += step_cycles;
        let mut s = rest;
        if (t / step_cycles) % 2 == 0 {
            s.imu =
                Some(ImuSample { accel_m_s2: [0.0, 0.0, -9.81], gyro_rad_s: [0.002, 0.0, 0.0] });
        }
        mcu.with(|b, chip| b.set_sensors(chip, &s));
        mcu.run_until(t).expect("firmware runs");
    }
    let bytes = mcu.with(|b, _| std::mem::take(&mut b.telemetry_out));
    let mut texts = Vec::new();
    let mut status = None;
    let mut split = FrameSplitter::new(common_crc_extra);
    split.push(&bytes, &mut |c| {
        if let Chunk::Frame(f) = c {
            match message_id(f) {
                Some(253) => {
                    let p = payload(f, 51);
                    let text: Vec<u8> = p[1..51].iter().copied().take_while(|&b| b != 0).collect();
                    texts.push(String::from_utf8_lossy(&text).into_owned());
                }
                Some(1) => status = Some(payload(f, 31)),
                _ => {}
            }
        }
    });
    for part in ["MPU6000", "MS5611", "HMC5883L"] {
        assert!(!texts.iter().any(|t| t.contains(part)), "{part} reported: {texts:?}");
    }
    let s = status.expect("a SYS_STATUS");
    let word = |o: usize| u32::from_le_bytes([s[o], s[o + 1], s[o + 2], s[o + 3]]);
    let (present, health) = (word(0), word(8));
    // MAV_SYS_STATUS_SENSOR 3D gyro, 3D accel, 3D mag, absolute pressure. (Differential
    // pressure follows once the core's own airspeed calibration is through, after 4 s.)
    let sensors = 0x01 | 0x02 | 0x04 | 0x08;
    assert_eq!(present & sensors, sensors, "present {present:#x}; texts {texts:?}");
    assert_eq!(health & sensors, sensors, "healthy {health:#x}; texts {texts:?}");
    let mv = u16::from_le_bytes([s[14], s[15]]);
    let ca = i16::from_le_bytes([s[16], s[17]]);
    // 10-bit ADC at 5 V: one count is 49 mV of battery (x10.1) and 83 mA (x17 A/V).
    assert!((15_900..=16_100).contains(&mv), "battery {mv} mV");
    assert!((450..=550).contains(&ca), "current {ca} x 10 mA");
}

/// Every output runs at the rate of the channel map (firmware/README.md): the three ESCs at
/// 490 Hz, the five servos at 50 Hz, OUT1/OUT2 (Timer1, which is also the clock) included.
#[test]
fn outputs_run_at_the_channel_map_rates() {
    let mut mcu = board_after_ms(2_000);
    let periods = mcu.with(|b, _| b.frame_periods_us());
    let esc_us = 1e6 / 490.0;
    for (i, p) in periods.iter().enumerate() {
        let p = p.unwrap_or_else(|| panic!("OUT{} makes no pulses: {periods:?}", i + 1));
        let want = if (2..=4).contains(&i) { esc_us } else { 20_000.0 };
        // The timers' TOPs are whole ticks of 0.5 us: 40000 for 20 ms, 4081 ticks for 490 Hz.
        assert!((p - want).abs() < 2.0, "OUT{}: frame {p:.1} us, want {want:.1}", i + 1);
    }
}

/// OUT1/OUT2 keep their pulse while the firmware writes PORTB around them (the MPU-6000's
/// chip select is PB0): the compare unit owns a pin whose COMnx bits are set. The board is run
/// in the plant's 2 ms steps, as a flight runs it; simavr's own pin model cut these pulses to
/// 598 us (1100 us here) whenever a PORTB write fell inside one, so the aileron and elevator
/// of every simulated flight sat at full deflection.
#[test]
fn timer1_outputs_keep_their_pulses_through_port_writes() {
    let mut mcu = Mcu::load(&elf(), Board::new()).expect("load");
    mcu.with(|b, chip| b.attach(chip));
    let (mut lo, mut hi) = ([f64::MAX; 2], [0.0f64; 2]);
    for step in 1..=1_500u64 {
        mcu.run_until(step * 2_000 * CYCLES_PER_US).expect("firmware runs");
        if step < 50 {
            continue;
        }
        let now = mcu.cycle();
        let w = mcu.with(|b, _| b.pulse_widths(now));
        for i in 0..2 {
            let w = w[i].unwrap_or_else(|| panic!("OUT{} makes no pulses at {step}", i + 1));
            lo[i] = lo[i].min(w);
            hi[i] = hi[i].max(w);
        }
    }
    // Disarmed the surfaces sit at SERVOn_TRIM, 1500 us.
    for i in 0..2 {
        assert!(lo[i] >= 1499.0 && hi[i] <= 1501.0, "OUT{}: {} .. {} us", i + 1, lo[i], hi[i]);
    }
}

/// The last SYS_STATUS payload (31 bytes) among the frames in `bytes`.
fn last_sys_status(bytes: &[u8]) -> Option<Vec<u8>> {
    let mut status = None;
    let mut split = FrameSplitter::new(common_crc_extra);
    split.push(bytes, &mut |c| {
        if let Chunk::Frame(f) = c {
            if message_id(f) == Some(1) {
                status = Some(payload(f, 31));
            }
        }
    });
    status
}

/// SYS_STATUS `errors_count1..4` (GPS bad checksums, GPS garbage bytes, PPM frames
/// rejected, telemetry bytes dropped).
fn error_counts(s: &[u8]) -> [u16; 4] {
    std::array::from_fn(|i| u16::from_le_bytes([s[22 + 2 * i], s[23 + 2 * i]]))
}

/// Text on the GPS line is dropped by the u-blox decoder, counted, and the count reaches the
/// ground in SYS_STATUS `errors_count2` within about a second.
#[test]
fn gps_line_noise_is_counted_in_sys_status() {
    let mut mcu = board_after_ms(3_000);
    let second = 1_000_000 * CYCLES_PER_US;
    let before = last_sys_status(&mcu.with(|b, _| std::mem::take(&mut b.telemetry_out)))
        .map(|s| error_counts(&s))
        .expect("a SYS_STATUS");
    let noise = b"$GPTXT,01,01,02,ANTSTATUS=OK*3B\r\n$GPTXT,01,01,02,ANTSTATUS=OK*3B\r\n";
    mcu.with(|b, _| b.gps_line_noise(noise));
    mcu.run_until(6 * second).expect("firmware runs");
    let after = last_sys_status(&mcu.with(|b, _| std::mem::take(&mut b.telemetry_out)))
        .map(|s| error_counts(&s))
        .expect("a SYS_STATUS");
    let garbage = after[1] - before[1];
    assert!(
        garbage as usize >= noise.len(),
        "{garbage} garbage bytes counted: {before:?} -> {after:?}"
    );
    // Nothing else went wrong: no checksum errors, no PPM frames (no receiver), no lost bytes.
    assert_eq!([after[0], after[2], after[3]], [0, 0, 0], "{after:?}");
}

/// SERVO_OUTPUT_RAW reports OUT1-8 as a servo sees them: each `servoN_raw` within a
/// microsecond of the pulse width measured on OUTN's pin (disarmed: the motors on OUT3-5 at
/// Q_M_PWM_MIN, the surfaces and the rear tilt at trim, the front tilt at SERVO7_MIN).
#[test]
fn servo_output_raw_is_the_pulses_on_the_pins() {
    let mut mcu = board_after_ms(3_000);
    let bytes = mcu.with(|b, _| std::mem::take(&mut b.telemetry_out));
    let now = mcu.cycle();
    let widths = mcu.with(|b, _| b.pulse_widths(now));
    let mut reported = None;
    let mut split = FrameSplitter::new(common_crc_extra);
    split.push(&bytes, &mut |c| {
        if let Chunk::Frame(f) = c {
            if message_id(f) == Some(36) {
                // time_usec (4 B), then servo1..8_raw.
                let p = payload(f, 21);
                reported = Some(std::array::from_fn::<u16, 8, _>(|i| {
                    u16::from_le_bytes([p[4 + 2 * i], p[5 + 2 * i]])
                }));
            }
        }
    });
    let reported = reported.expect("a SERVO_OUTPUT_RAW within 3 s");
    for (i, (r, w)) in reported.iter().zip(widths).enumerate() {
        let w = w.unwrap_or_else(|| panic!("OUT{} makes no pulses", i + 1));
        assert!((f64::from(*r) - w).abs() <= 1.0, "OUT{}: reported {r} us, pin {w:.1} us", i + 1);
    }
    assert_eq!(&reported[2..5], &[1000, 1000, 1000], "motors at Q_M_PWM_MIN: {reported:?}");
}

/// The board on the bench (no plant: the models' resting values), its firmware run for its
/// first `ms` milliseconds.
fn board_after_ms(ms: u64) -> Mcu<Board> {
    let mut mcu = Mcu::load(&elf(), Board::new()).expect("load");
    mcu.with(|b, chip| b.attach(chip));
    mcu.run_until(ms * 1_000 * CYCLES_PER_US).expect("firmware runs");
    mcu
}

/// A COMMAND_LONG from a ground station (system 255) to the firmware (1, 1), MAVLink 2.
fn command_long(command: mavlink::dialects::common::MavCmd, params: [f32; 7]) -> Vec<u8> {
    use mavlink::dialects::common::{MavMessage, COMMAND_LONG_DATA};
    let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        param5: params[4],
        param6: params[5],
        param7: params[6],
        command,
        target_system: 1,
        target_component: 1,
        confirmation: 0,
    });
    let header = mavlink::MavHeader { system_id: 255, component_id: 190, sequence: 0 };
    let mut frame = Vec::new();
    mavlink::write_v2_msg(&mut frame, header, &msg).expect("a frame");
    frame
}

/// The COMMAND_ACK results for `command` among the frames in `bytes`.
fn acks(bytes: &[u8], command: u16) -> Vec<u8> {
    let mut results = Vec::new();
    let mut split = FrameSplitter::new(common_crc_extra);
    split.push(bytes, &mut |c| {
        if let Chunk::Frame(f) = c {
            if message_id(f) == Some(77) {
                // command (2 B), result (1 B).
                let p = payload(f, 3);
                if u16::from_le_bytes([p[0], p[1]]) == command {
                    results.push(p[2]);
                }
            }
        }
    });
    results
}

/// The first flight's motor check (firmware/README.md "First flight"), as a ground station
/// sends it: MAV_CMD_DO_MOTOR_TEST for motor 2 in ArduPilot's test order (the rear one) at
/// 20 % for 1 s. Measured on the pins: OUT5 (rear motor) at 20 % of Q_M_PWM_MIN..MAX, 1200 us,
/// OUT3 and OUT4 at Q_M_PWM_MIN meanwhile, and all three at the minimum after the second.
#[test]
fn motor_test_spins_the_asked_motor_on_its_pin_and_stops() {
    use mavlink::dialects::common::MavCmd;
    let mut mcu = board_after_ms(3_000);
    let ms = 1_000 * CYCLES_PER_US;
    let before = mcu.cycle();
    let motors = |w: [Option<f64>; 8]| [w[2], w[3], w[4]].map(|p| p.expect("motor pulses"));
    // A pin's pulse reads within a microsecond of the width the firmware set.
    let idle = motors(mcu.with(|b, _| b.pulse_widths(before)));
    assert!(idle.iter().all(|&p| (p - 1000.0).abs() <= 1.5), "disarmed: {idle:?}");
    let frame = command_long(MavCmd::MAV_CMD_DO_MOTOR_TEST, [2.0, 0.0, 20.0, 1.0, 1.0, 0.0, 0.0]);
    mcu.with(|b, _| b.telemetry_in(&frame));
    mcu.run_until(3_500 * ms).expect("firmware runs");
    let on = mcu.cycle();
    let [fr, fl, rear] = motors(mcu.with(|b, _| b.pulse_widths(on)));
    let out = mcu.with(|b, _| std::mem::take(&mut b.telemetry_out));
    assert_eq!(acks(&out, MavCmd::MAV_CMD_DO_MOTOR_TEST as u16), [0], "one ACCEPTED");
    assert!((rear - 1200.0).abs() <= 2.0, "rear motor (OUT5) {rear:.1} us");
    assert!(fr <= 1001.5 && fl <= 1001.5, "front motors {fr:.1}, {fl:.1} us");
    mcu.run_until(4_800 * ms).expect("firmware runs");
    let off = mcu.cycle();
    let after = motors(mcu.with(|b, _| b.pulse_widths(off)));
    assert!(after.iter().all(|&p| p <= 1001.5), "after the test: {after:?}");
}
