//! Cycle benchmark of the core's loop on the ATmega2560, for simavr (cycle accurate):
//! `simavr -m atmega2560 -f 16000000 bench.elf` (firmware/bench.py runs and parses it).
//!
//! Feeds the core a steady synthetic sensor stream (level, at rest: IMU every iteration, baro
//! and magnetometer at 50 Hz, GPS at 5 Hz, so the estimator takes its full path rather than
//! the sensor-missing shortcut) and steps its clock by exactly one fast-loop period (10 ms)
//! per iteration. Timer1 (clk/8) times each iteration (`handle_*` + `update`) to 8 cycles.
//! Iterations alternate between "fast task" (every tenth with the 10 Hz task, which the
//! scheduler staggers away from the outer task) and "fast + 50 Hz outer task" (every twentieth
//! with a GPS fix). Prints `key=value` lines on USART0, then halts (simavr exits).
#![no_std]
#![no_main]

use pacflyer_autopilot::sensors::{BaroSample, GpsFix, GpsFixType, ImuSample, MagSample};
use pacflyer_autopilot::time::Micros;
use pacflyer_firmware::shell::{self, Core};
use pacflyer_firmware::{clock, eeprom::Eeprom, halt, idle, outputs, stack, text, usart0};

/// Fast-loop period at the default SCHED_FAST_HZ = 100 (thesis app. A).
const FAST_PERIOD_US: u64 = 10_000;
/// Iterations before measuring (estimator start-up, first GPS fix).
const WARMUP: u32 = 100;
/// Measured iterations (2 s of flight time).
const MEASURED: u32 = 200;

#[avr_device::entry]
fn main() -> ! {
    stack::paint();
    let dp = match avr_device::atmega2560::Peripherals::take() {
        Some(dp) => dp,
        None => halt(),
    };
    clock::init(&dp.TC1, clock::Mode::ClockOnly);
    usart0::init(&dp.USART0);
    // SAFETY: drivers initialised.
    unsafe { avr_device::interrupt::enable() };

    let (slept_us, load) = idle_check(&dp.TC2);
    // First, so a run that dies later (stack overflow) still tells the size.
    text::put_u32("autopilot_bytes=", core::mem::size_of::<Core>() as u32);
    text::put("\n");
    let t_new = clock::ticks();
    // SAFETY: the only call.
    let ap = unsafe { shell::start(Eeprom::new(dp.EEPROM), Micros(0)) };
    let new_ticks = clock::ticks() - t_new;
    // The board's output update after a step (the timers are stopped here: the compare
    // writes are only register writes), armed, on the boot commands: motors only, and motors
    // and servos.
    let mut out = outputs::Outputs::new(ap.params());
    let cmd = core::hint::black_box(ap.actuators());
    let t_out = clock::ticks();
    out.update(&cmd, true, core::hint::black_box(ap.params()), false);
    let t_mid = clock::ticks();
    out.update(&cmd, true, core::hint::black_box(ap.params()), true);
    let (motor_ticks, all_ticks) = (t_mid - t_out, clock::ticks() - t_mid);

    // Level and at rest, FRD body axes: the accelerometer reads -g on z.
    let imu = ImuSample { accel_m_s2: [0.0, 0.0, -9.806_65], gyro_rad_s: [0.0; 3] };
    // Earth field at Zurich, roughly: 0.21 G north, 0.43 G down (assumed, typical).
    let mag = MagSample { field_gauss: [0.21, 0.0, 0.43] };
    let baro = BaroSample { pressure_pa: 95_500.0, temperature_c: 15.0 };
    let gps = GpsFix {
        fix: GpsFixType::Fix3d,
        lat_e7: 473_977_420,
        lon_e7: 85_455_940,
        alt_msl_mm: 488_000,
        vel_ned_m_s: [0.0; 3],
        h_acc_m: 1.0,
        v_acc_m: 1.5,
        satellites: 10,
    };

    let inputs = Inputs { imu, baro, mag, gps };
    let mut stats = [Stats::new(), Stats::new()]; // [odd iterations, even iterations]
    let mut all = Stats::new();
    for i in 0..WARMUP + MEASURED {
        let now = Micros(u64::from(i) * FAST_PERIOD_US);
        let t0 = clock::ticks();
        step(ap, now, i, &inputs);
        let cycles = (clock::ticks() - t0) as u32 * clock::CYCLES_PER_TICK;
        if i >= WARMUP {
            stats[(i % 2) as usize].add(cycles);
            all.add(cycles);
        }
    }

    text::put_u32("cpu_hz=", clock::CPU_HZ);
    text::put_u32("\nfast_period_us=", FAST_PERIOD_US as u32);
    text::put_u32("\niterations=", MEASURED);
    text::put_u32("\nnew_cycles=", new_ticks as u32 * clock::CYCLES_PER_TICK);
    text::put_u32("\noutputs_motors_cycles=", motor_ticks as u32 * clock::CYCLES_PER_TICK);
    text::put_u32("\noutputs_all_cycles=", all_ticks as u32 * clock::CYCLES_PER_TICK);
    stats[1].print("odd");
    stats[0].print("even");
    all.print("all");
    math_costs();
    // The stack's peak before the framing measurement, whose buffers are the bench's own.
    let (peak, headroom) = (stack::peak_bytes() as u32, stack::headroom_bytes() as u32);
    mavlink_costs();
    #[cfg(feature = "signing")]
    signing_costs();
    text::put_u32("\nidle_slept_us=", slept_us);
    text::put_u32("\nidle_load_permille=", u32::from(load));
    text::put_u32("\nstack_peak_bytes=", peak);
    text::put_u32("\nstack_headroom_bytes=", headroom);
    text::put("\ndone\n");
    usart0::flush();
    halt()
}

/// The main loop's idle half (`idle`), before any UART traffic: how long a sleep until a
/// deadline 12 ms ahead lasts (woken as the main loop is: sleeping again until the deadline),
/// and the load a loop that is busy 5 ms of every 10 ms reports for its first second.
fn idle_check(tc2: &avr_device::atmega2560::TC2) -> (u32, u16) {
    let mut idle = idle::Idle::new(tc2, idle::alarm_present(tc2));
    let t0 = clock::now();
    let deadline = Micros(t0.0 + 12_000);
    while clock::now() < deadline {
        idle.sleep_until(deadline);
    }
    let slept_us = (clock::now().0 - t0.0) as u32;
    let start = clock::now();
    let load = loop {
        let s = clock::now();
        while clock::now().0 - s.0 < 5_000 {}
        idle.sleep_until(Micros(s.0 + 10_000));
        if let Some(l) = idle.load_permille() {
            break l;
        }
        if clock::now().0 - start.0 > 3_000_000 {
            break u16::MAX;
        }
    };
    (slept_us, load)
}

// avr-libc's float math (`double` is 32-bit on AVR), which the core calls on the AVR
// (`math::f`). The `libm` crate's routines, 2-16x slower there, are left out: their tables
// (256 B for `sqrtf` alone) put this binary over the SRAM budget (docs/platform.md has their
// cycle counts).
extern "C" {
    fn sqrt(x: f32) -> f32;
    fn sin(x: f32) -> f32;
    fn atan2(y: f32, x: f32) -> f32;
    fn asin(x: f32) -> f32;
}

/// Cycles of one call of each avr-libc math routine the core uses.
fn math_costs() {
    fn time(name: &str, f: impl Fn(f32) -> f32) -> u32 {
        let mut sink = 0.0;
        let t0 = clock::ticks();
        for i in 0..16 {
            // black_box: the argument must not be constant-folded.
            sink += f(core::hint::black_box(0.1 + i as f32 * 0.05));
        }
        let cycles = (clock::ticks() - t0) as u32 * clock::CYCLES_PER_TICK / 16;
        core::hint::black_box(sink);
        if !name.is_empty() {
            text::put("\nmath_");
            text::put(name);
            text::put_u32("_cycles=", cycles);
        }
        cycles
    }
    // The loop, the argument and the sum cost the same for every routine: printed once.
    text::put_u32("\nmath_loop_overhead_cycles=", time("", |x| x));
    // Per call, including the loop overhead above.
    time("avrlibc_sqrt", |x| unsafe { sqrt(x) });
    time("avrlibc_sin", |x| unsafe { sin(x) });
    time("avrlibc_atan2", |x| unsafe { atan2(x, 0.7) });
    time("avrlibc_asin", |x| unsafe { asin(x) });
    time("mul", |x| x * 1.0001);
    time("div", |x| 1.0 / x);
    gyro_filter_cost();
}

/// Cycles of one step of the rate loops' gyro low-pass (`math::lowpass2`, three axes) at
/// INS_GYRO_FILTER's 20 Hz and the 100 Hz fast rate, and of the check that finds its
/// coefficients current; the loop overhead is the one printed above.
#[inline(never)]
fn gyro_filter_cost() {
    use pacflyer_autopilot::math::{lowpass2::LowPass2, Vec3};
    let mut lp = LowPass2::new();
    lp.configure(20.0, 100.0);
    let mut sink = Vec3::ZERO;
    lp.apply(sink);
    let t0 = clock::ticks();
    for i in 0..16 {
        let x = core::hint::black_box(0.1 + i as f32 * 0.05);
        sink += lp.apply(Vec3::new(x, -x, 0.5 * x));
    }
    let step = (clock::ticks() - t0) as u32 * clock::CYCLES_PER_TICK / 16;
    let t0 = clock::ticks();
    for i in 0..16 {
        lp.configure(core::hint::black_box(20.0), core::hint::black_box(100.0 + 0.0 * i as f32));
    }
    let configure = (clock::ticks() - t0) as u32 * clock::CYCLES_PER_TICK / 16;
    core::hint::black_box(sink);
    text::put_u32("\ngyro_filter_step_cycles=", step);
    text::put_u32("\ngyro_filter_configure_cycles=", configure);
}

/// Cycles of the MAVLink framing: eight messages of the telemetry and the ground protocols
/// (every field non-zero, a text and a parameter name) each serialized as MAVLink 2 and the
/// frames parsed back, in sum; `mavlink_ok` says every frame came back as the message sent.
#[inline(never)]
fn mavlink_costs() {
    use pacflyer_autopilot::mavlink::frame::{self, FrameParser, Version};
    let mut buf = [0u8; frame::MAX_FRAME_LEN];
    let mut parser = FrameParser::new();
    let (mut ser_cycles, mut parse_cycles, mut ok, mut bytes) = (0u32, 0u32, true, 0u32);
    for i in 0..SAMPLE_MESSAGES {
        // One at a time: an array of all eight would be 0.5 KB of this frame.
        let msg = &core::hint::black_box(sample_message(i));
        let t0 = clock::ticks();
        let n = frame::serialize(Version::V2, i, 1, 1, msg, &mut buf);
        let t1 = clock::ticks();
        let Some(n) = n else {
            ok = false;
            continue;
        };
        let mut rest: &[u8] = core::hint::black_box(&buf[..n]);
        let got = parser.parse(&mut rest);
        let t2 = clock::ticks();
        ok &= got.is_some_and(|(_, m)| m == *msg);
        ser_cycles += (t1 - t0) as u32 * clock::CYCLES_PER_TICK;
        parse_cycles += (t2 - t1) as u32 * clock::CYCLES_PER_TICK;
        bytes += n as u32;
    }
    text::put_u32("\nmavlink_messages=", u32::from(SAMPLE_MESSAGES));
    text::put_u32("\nmavlink_frame_bytes=", bytes);
    text::put_u32("\nmavlink_serialize_cycles=", ser_cycles);
    text::put_u32("\nmavlink_parse_cycles=", parse_cycles);
    text::put_u32("\nmavlink_ok=", u32::from(ok));
}

const SAMPLE_MESSAGES: u8 = 8;

/// Message `i` of [`mavlink_costs`].
#[inline(never)]
fn sample_message(i: u8) -> pacflyer_autopilot::mavlink::MavMessage {
    use pacflyer_autopilot::mavlink::messages::*;
    match i {
        0 => MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 17,
            mavtype: 21,
            autopilot: 3,
            base_mode: 129,
            system_status: 4,
            mavlink_version: 3,
        }),
        1 => MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            onboard_control_sensors_present: 0x0020_fc2f,
            onboard_control_sensors_enabled: 0x0020_fc2f,
            onboard_control_sensors_health: 0x0020_fc2f,
            load: 864,
            voltage_battery: 12_150,
            current_battery: 1_520,
            battery_remaining: 87,
            ..SYS_STATUS_DATA::DEFAULT
        }),
        2 => MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: 123_456,
            roll: 0.12,
            pitch: -0.05,
            yaw: 1.57,
            rollspeed: 0.01,
            pitchspeed: -0.02,
            yawspeed: 0.03,
        }),
        3 => MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: 123_456,
            lat: 473_977_420,
            lon: 85_455_940,
            alt: 508_000,
            relative_alt: 20_000,
            vx: 120,
            vy: -40,
            vz: 5,
            hdg: 9_000,
        }),
        4 => MavMessage::VFR_HUD(VFR_HUD_DATA {
            airspeed: 14.5,
            groundspeed: 13.9,
            alt: 508.0,
            climb: 0.2,
            heading: 90,
            throttle: 42,
        }),
        5 => MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: 0.15,
            param_count: 248,
            param_index: 17,
            param_id: "Q_A_RAT_RLL_P".into(),
            param_type: 9,
        }),
        6 => MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity: 6,
            text: "Mission: 3 WP reached, next 4".into(),
            id: 0,
            chunk_seq: 0,
        }),
        _ => MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: 1.0,
            param2: 2.0,
            param3: 3.0,
            param4: 4.0,
            x: 473_977_420,
            y: 85_455_940,
            z: 30.0,
            seq: 3,
            command: 16,
            target_system: 255,
            target_component: 190,
            frame: 6,
            current: 1,
            autocontinue: 1,
            mission_type: 0,
        }),
    }
}

/// Cycles of MAVLink 2 signing: parsing a signed COMMAND_LONG (45 bytes of frame, two SHA-256
/// blocks with the key) with and without checking its signature, and one signature over a
/// frame of the largest payload (255 bytes, five blocks). Only with the `signing` feature.
#[cfg(feature = "signing")]
fn signing_costs() {
    use pacflyer_autopilot::mavlink::frame::{self, FrameParser, Version};
    use pacflyer_autopilot::mavlink::signing;
    let key = [0x5a; 32];
    let msg = pacflyer_autopilot::mavlink::command_long(
        (1, 1),
        400,
        &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let mut buf = [0u8; frame::MAX_FRAME_LEN];
    let Some(n) = frame::serialize(Version::V2, 0, 255, 190, &msg, &mut buf) else { return };
    let Some(n) = frame::sign(&mut buf, n, &key, 0, 1_000_000) else { return };
    let mut parser = FrameParser::new();
    let mut time_parse = |k: Option<&signing::SecretKey>| {
        let t0 = clock::ticks();
        let mut rest: &[u8] = core::hint::black_box(&buf[..n]);
        let ok = parser.parse_keyed(&mut rest, k).is_some()
            && parser.last_signature().is_some_and(|s| s.valid == k.is_some());
        let cycles = (clock::ticks() - t0) as u32 * clock::CYCLES_PER_TICK;
        (cycles, ok)
    };
    let (plain, ok_plain) = time_parse(None);
    let (checked, ok_checked) = time_parse(Some(&key));
    let big = [0xa5u8; 267];
    let t0 = clock::ticks();
    core::hint::black_box(signing::signature(&key, core::hint::black_box(&big), 0, 1));
    let big_cycles = (clock::ticks() - t0) as u32 * clock::CYCLES_PER_TICK;
    text::put_u32("\nsigning_frame_bytes=", n as u32);
    text::put_u32("\nsigning_parse_cycles=", plain);
    text::put_u32("\nsigning_parse_checked_cycles=", checked);
    text::put_u32("\nsigning_ok=", u32::from(ok_plain && ok_checked));
    text::put_u32("\nsigning_signature_267_cycles=", big_cycles);
}

/// The synthetic sensor samples.
struct Inputs {
    imu: ImuSample,
    baro: BaroSample,
    mag: MagSample,
    gps: GpsFix,
}

/// One loop iteration: this iteration's sensor samples, then the due tasks.
///
/// At most 18 bytes of arguments (all in registers r8-r25): rustc nightly 1.97's AVR backend
/// reads stack-passed arguments one byte too low on the ATmega2560 (3-byte return address),
/// which crashed this function when it took seven arguments.
#[inline(never)]
fn step(ap: &mut Core, now: Micros, i: u32, inputs: &Inputs) {
    ap.handle_imu(now, &inputs.imu);
    if i.is_multiple_of(2) {
        ap.handle_baro(now, &inputs.baro);
        ap.handle_mag(now, &inputs.mag);
    }
    if i.is_multiple_of(20) {
        ap.handle_gps(now, &inputs.gps);
    }
    shell::tasks(ap, now);
}

struct Stats {
    n: u32,
    sum: u32,
    min: u32,
    max: u32,
}

impl Stats {
    const fn new() -> Self {
        Stats { n: 0, sum: 0, min: u32::MAX, max: 0 }
    }
    fn add(&mut self, c: u32) {
        self.n += 1;
        self.sum = self.sum.saturating_add(c);
        self.min = self.min.min(c);
        self.max = self.max.max(c);
    }
    fn print(&self, name: &str) {
        text::put("\n");
        text::put(name);
        text::put_u32("_mean_cycles=", self.sum / self.n.max(1));
        text::put("\n");
        text::put(name);
        text::put_u32("_min_cycles=", self.min);
        text::put("\n");
        text::put(name);
        text::put_u32("_max_cycles=", self.max);
    }
}
