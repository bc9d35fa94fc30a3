//! The one static parameter table: every gain and limit, with name (at most 16 characters,
//! as MAVLink `PARAM_VALUE.param_id` allows), default, range, unit and description.
//! The table drives the parameter protocol, persistence and the generated documentation.
//!
//! Access in code is typed (`params.get(ParamId::Q_A_RAT_RLL_P)`), never by string: a typo is
//! a compile error, not a silent default. Names follow ArduPlane where a counterpart exists.
//!
//! Add a parameter by adding one line to the `param_table!` invocation below.

use crate::flash::{FlashTable, Name16};
use crate::storage::{write_atomic, Storage, StorageError};

/// One row of the table. Rows live in flash on the AVR ([`FlashTable`]): read them by value
/// with [`def`], never by reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDef {
    /// At most 16 bytes (MAVLink `param_id`); `name.wire()` is the zero-padded `param_id`.
    pub name: Name16,
    pub default: f32,
    pub min: f32,
    pub max: f32,
}

/// Row `index` of the table (`ParamId as usize`, the MAVLink `param_index`), `None` past the end.
#[inline]
pub fn def(index: usize) -> Option<ParamDef> {
    TABLE.get(index)
}

/// Every row in index order, by value.
pub fn defs() -> impl Iterator<Item = ParamDef> {
    TABLE.iter()
}

macro_rules! param_table {
    ($( $id:ident : $default:expr, $min:expr, $max:expr, $unit:literal, $desc:literal; )*) => {
        /// Typed handle of each parameter; the discriminant is the MAVLink `param_index`.
        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        // u16: the table outgrew the 256 handles of a u8 (MAVLink's param_index is a u16).
        #[repr(u16)]
        pub enum ParamId { $($id,)* }

        /// Number of parameters.
        pub const COUNT: usize = [$(ParamId::$id),*].len();

        /// The table, indexed by `ParamId as usize`; in flash on the AVR (it and its names
        /// would take about 6 KB of the 8 KB SRAM there). Read it with [`def`] / [`defs`].
        #[cfg_attr(target_arch = "avr", link_section = ".progmem.data")]
        static TABLE: FlashTable<ParamDef, COUNT> = FlashTable::new([
            $(ParamDef {
                name: Name16::new(stringify!($id)),
                default: $default,
                min: $min,
                max: $max,
            },)*
        ]);
        // A name over 16 bytes would be cut silently by `Name16::new`: refuse it at build time.
        const _: () = { $(assert!(stringify!($id).len() <= 16, "parameter name over 16 bytes");)* };

        /// One-line descriptions (host builds only: on the AVR they would cost SRAM).
        #[cfg(feature = "std")]
        pub static DESCRIPTIONS: [&str; COUNT] = [$($desc,)*];

        /// SI-style unit symbols ("rad/s", "m", "deg", "" for dimensionless), by `ParamId`.
        /// Host builds only: nothing on the board reads them, and as a 17-byte `Name16` per
        /// row they were 4.2 KB of the table in flash.
        #[cfg(feature = "std")]
        pub static UNITS: [&str; COUNT] = [$($unit,)*];

        impl ParamId {
            pub const ALL: [ParamId; COUNT] = [$(ParamId::$id),*];
        }
    };
}

/// SCHED_OUTER_HZ's default: 50 Hz on the host, 10 Hz on the ATmega2560. There the outer task
/// is about 5 ms of soft-float arithmetic; at 50 Hz it alone took a quarter of the CPU and the
/// loop never slept (firmware/README.md, "Where the CPU goes"). ArduCopter on the APM2 ran its
/// GPS position loops at 10 Hz too.
pub const SCHED_OUTER_HZ_DEFAULT: f32 =
    if cfg!(target_arch = "avr") { BOARD_OUTER_HZ } else { 50.0 };
/// The ATmega2560's outer loop rate (SCHED_OUTER_HZ there), Hz.
pub const BOARD_OUTER_HZ: f32 = 10.0;

/// Q_P_VELXY_P's default: 2 1/s at the host's 50 Hz outer loop, 1 1/s on the ATmega2560's 10 Hz
/// (`BOARD_VELXY_P`). Sampled at 10 Hz, 2 1/s leaves the hover's horizontal loop so little
/// phase margin that the take-off climb rocks by up to 14 deg of roll and 22 deg of pitch
/// against 4 at 50 Hz, and an AUTO forward transition started from it lost 14 m; 1 1/s flies
/// as the 50 Hz loop does (`cargo run --release --bin scenario -- run vtol-mission --param
/// SCHED_OUTER_HZ=10 [--param Q_P_VELXY_P=1]`; tests/tests/vtol_flight.rs flies the board's
/// pair). The board simulator's survey showed the same rocking, 8-10 deg, before.
pub const Q_P_VELXY_P_DEFAULT: f32 = if cfg!(target_arch = "avr") { BOARD_VELXY_P } else { 2.0 };
/// The ATmega2560's horizontal velocity gain (Q_P_VELXY_P there), 1/s.
pub const BOARD_VELXY_P: f32 = 1.0;

/// INS_GYRO_FILTER's default: ArduPilot's 20 Hz on Plane and Copter on the host, off on the
/// ATmega2560. There the fast task is already over its share of the CPU and the filter's step
/// costs about 4 k cycles of soft float per fast step, 2.5 % of the CPU at 100 Hz
/// (firmware/README.md, "Gyro low-pass"); the board's 1 kHz IMU sum over each step is a 10 ms
/// average already.
pub const INS_GYRO_FILTER_DEFAULT: f32 = if cfg!(target_arch = "avr") { 0.0 } else { 20.0 };

// Sources: "thesis" = Verling & Zilly 2013; "ArduPlane" = the ArduPlane parameter of the same
// name (default copied where the meaning is the same); otherwise tuned on the plant in the
// scenarios (docs/scenarios.md; measured results in autopilot/README.md).
param_table! {
    SCHED_FAST_HZ: 100.0, 50.0, 400.0, "Hz", "Fast loop rate: estimation, inner loops, mixer, outputs (thesis app. A)";
    SCHED_OUTER_HZ: SCHED_OUTER_HZ_DEFAULT, 10.0, 200.0, "Hz", "Outer loop rate: position and navigation (thesis ch. 6; 10 Hz on the ATmega2560)";
    SCHED_MED_HZ: 10.0, 1.0, 50.0, "Hz", "Medium task rate: pre-arm checks, land detector, failsafes (thesis app. A)";
    SCHED_SLOW_HZ: 1.0, 0.1, 10.0, "Hz", "Slow task rate: derived-constant refresh, housekeeping (thesis app. A)";

    // --- Airframe (docs/airframe.md) used by the hover feed-forward and the mixer ---
    AF_MASS: 5.035, 1.0, 20.0, "kg", "Take-off mass for the hover thrust feed-forward and the stall speed (thesis eq. 3.1.8)";
    AF_WING_AREA: 0.432, 0.05, 5.0, "m2", "Wing area for the stall speed (docs/airframe.md)";
    AF_CL_MAX: 1.15, 0.3, 3.0, "", "Trimmed aircraft's CL_max for the stall speed: the wing's 1.2 less the tail download (plant trim: stall 13.0 m/s true at 588 m, plant MODEL.md)";
    MIX_ARM_F: 0.342, 0.05, 2.0, "m", "Front rotors' arm ahead of the CoG, L_f = 0.240 L_b / (2 * 0.379) (docs/airframe.md, derived)";
    MIX_ARM_B: 1.08, 0.1, 3.0, "m", "Rear rotor's arm behind the CoG, L_b (docs/airframe.md, derived)";
    MIX_ARM_S: 0.45, 0.05, 2.0, "m", "Front rotors' lateral arm, L_s (docs/airframe.md, assumed)";
    MIX_K_F: 0.0226, 0.0, 0.1, "m", "Front rotor drag torque per thrust d/b, k_front (thesis eq. 3.2.2; derived from the figure of merit, docs/airframe.md)";
    MIX_K_R: 0.0171, 0.0, 0.1, "m", "Rear rotor drag torque per thrust d/b, k_rear (thesis eq. 3.2.2; derived from the figure of merit, docs/airframe.md)";

    // --- Identified actuator maps y = A*cmd + B (thesis §3.1.1), inverted by the mixer ---
    MOT_FR_A: 25.564, 1.0, 100.0, "N", "Front-right thrust per unit throttle (pacflyer-plant identify: bench 14.8 V, cmd 0.1-1)";
    MOT_FR_B: 1.255, -50.0, 50.0, "N", "Front-right thrust at zero throttle (linear fit offset, identify)";
    MOT_FL_A: 25.564, 1.0, 100.0, "N", "Front-left thrust per unit throttle (identify, as MOT_FR_A)";
    MOT_FL_B: 1.255, -50.0, 50.0, "N", "Front-left thrust at zero throttle (linear fit offset, identify)";
    MOT_RR_A: 16.747, 1.0, 100.0, "N", "Rear thrust per unit throttle (identify: bench 14.8 V, cmd 0.1-1)";
    MOT_RR_B: 0.442, -50.0, 50.0, "N", "Rear thrust at zero throttle (linear fit offset, identify)";
    MOT_F_MAX: 27.0, 1.0, 100.0, "N", "Front rotor thrust limit used by the mixer (thesis table 3.2)";
    MOT_R_MAX: 17.0, 1.0, 100.0, "N", "Rear rotor thrust limit used by the mixer (thesis table 3.2)";
    TILT_R_A: 15.0, -90.0, 90.0, "deg", "Rear tilt angle per unit command (identify; +-15 deg travel, thesis table 3.2; sign = servo direction)";
    TILT_R_B: 0.0, -15.0, 15.0, "deg", "Rear tilt angle at zero command (linear fit offset)";
    TILT_R_MAX: 15.0, 1.0, 30.0, "deg", "Rear tilt limit used by the mixer (thesis table 3.2)";
    Q_M_SPIN_ARM: 0.08, 0.0, 0.3, "", "Throttle of every motor when armed on the ground (ArduPlane Q_M_SPIN_ARM)";

    // --- Hover attitude (thesis §3.2.1): P on angle -> PID on rate -> torque (N m) ---
    Q_A_ANG_RLL_P: 6.0, 0.0, 20.0, "1/s", "Roll angle error to roll rate target";
    Q_A_ANG_PIT_P: 6.0, 0.0, 20.0, "1/s", "Pitch angle error to pitch rate target";
    Q_A_ANG_YAW_P: 2.0, 0.0, 20.0, "1/s", "Heading error to yaw rate target; 0 = yaw as a rate only (thesis §3.3)";
    Q_A_RAT_RLL_P: 12.0, 0.0, 100.0, "N m s/rad", "Roll rate P: torque per rate error (physical, not ArduPlane's normalised units)";
    Q_A_RAT_RLL_I: 12.0, 0.0, 200.0, "N m/rad", "Roll rate I";
    Q_A_RAT_RLL_D: 0.3, 0.0, 10.0, "N m s2/rad", "Roll rate D on measurement (thesis ch. 6.2: keep small, gyro noise)";
    Q_A_RAT_RLL_IMX: 4.0, 0.0, 20.0, "N m", "Roll rate integrator limit";
    Q_A_RAT_RLL_FLTD: 20.0, 0.0, 100.0, "Hz", "Roll rate derivative low-pass cut-off";
    Q_A_RAT_PIT_P: 8.0, 0.0, 100.0, "N m s/rad", "Pitch rate P";
    Q_A_RAT_PIT_I: 8.0, 0.0, 200.0, "N m/rad", "Pitch rate I";
    Q_A_RAT_PIT_D: 0.2, 0.0, 10.0, "N m s2/rad", "Pitch rate D on measurement";
    Q_A_RAT_PIT_IMX: 4.0, 0.0, 20.0, "N m", "Pitch rate integrator limit";
    Q_A_RAT_PIT_FLTD: 20.0, 0.0, 100.0, "Hz", "Pitch rate derivative low-pass cut-off";
    Q_A_RAT_YAW_P: 8.0, 0.0, 100.0, "N m s/rad", "Yaw rate P";
    Q_A_RAT_YAW_I: 2.0, 0.0, 200.0, "N m/rad", "Yaw rate I";
    Q_A_RAT_YAW_D: 0.0, 0.0, 10.0, "N m s2/rad", "Yaw rate D on measurement";
    Q_A_RAT_YAW_IMX: 2.0, 0.0, 20.0, "N m", "Yaw rate integrator limit";
    Q_A_RAT_YAW_FLTD: 10.0, 0.0, 100.0, "Hz", "Yaw rate derivative low-pass cut-off";
    Q_A_RATE_R_MAX: 90.0, 10.0, 720.0, "deg/s", "Roll rate target limit";
    Q_A_RATE_P_MAX: 90.0, 10.0, 720.0, "deg/s", "Pitch rate target limit";
    Q_A_RATE_Y_MAX: 45.0, 5.0, 360.0, "deg/s", "Yaw rate target limit (also full pilot yaw stick)";
    Q_ANGLE_MAX: 30.0, 5.0, 60.0, "deg", "Tilt limit for pilot and position controller (ArduPlane uses cdeg)";

    // --- Hover position (thesis §3.2.2): P on position -> PID on velocity -> thrust vector ---
    Q_P_POSXY_P: 1.0, 0.0, 10.0, "1/s", "Horizontal position error to velocity target";
    Q_P_VELXY_P: Q_P_VELXY_P_DEFAULT, 0.0, 20.0, "1/s", "Horizontal velocity error to acceleration (1 on the ATmega2560, whose outer loop runs at 10 Hz)";
    Q_P_VELXY_I: 0.5, 0.0, 20.0, "1/s2", "Horizontal velocity integral (wind, trim)";
    Q_P_VELXY_D: 0.0, 0.0, 5.0, "", "Horizontal velocity derivative on measurement";
    Q_P_VELXY_IMAX: 2.0, 0.0, 10.0, "m/s2", "Horizontal velocity integrator limit";
    Q_P_POSZ_P: 1.0, 0.0, 10.0, "1/s", "Altitude error to climb rate target";
    Q_P_VELZ_P: 4.0, 0.0, 20.0, "1/s", "Climb rate error to vertical acceleration";
    Q_P_VELZ_I: 2.0, 0.0, 20.0, "1/s2", "Climb rate integral (mass and thrust map errors)";
    Q_P_VELZ_IMAX: 8.0, 0.0, 10.0, "m/s2", "Climb rate integrator limit (0.8 g: in wind the rotors' translational lift and the wing carry part of the weight, and at 4 m/s2 a landing in 6 m/s of wind could not sink below 0.4 x hover thrust)";
    Q_LOIT_SPEED: 5.0, 0.5, 20.0, "m/s", "Horizontal speed limit and full-stick speed in QLOITER (ArduPlane cm/s)";
    Q_LOIT_ACC_MAX: 3.0, 0.5, 10.0, "m/s2", "Horizontal acceleration limit of the position controller";
    Q_PILOT_SPD_UP: 2.5, 0.2, 10.0, "m/s", "Full-stick climb rate (ArduPlane Q_PILOT_SPD_UP in cm/s)";
    Q_PILOT_SPD_DN: 1.5, 0.2, 10.0, "m/s", "Full-stick descent rate";
    Q_WP_SPEED_UP: 2.0, 0.2, 10.0, "m/s", "Climb rate of a VTOL take-off";
    Q_WP_SPEED_DN: 1.5, 0.2, 10.0, "m/s", "Descent rate of QLAND above Q_LAND_FINAL_ALT";
    Q_LAND_SPEED: 0.5, 0.1, 3.0, "m/s", "Final descent rate of QLAND (ArduPlane cm/s)";
    Q_LAND_FINAL_ALT: 6.0, 0.5, 50.0, "m", "Height above home where QLAND slows to Q_LAND_SPEED";
    Q_THR_MID: 0.5, 0.2, 0.8, "", "Throttle stick that gives hover thrust in QSTABILIZE";
    RC_DEADZONE: 0.05, 0.0, 0.3, "", "Stick dead zone about centre, fraction of half travel";
    RCMAP_ROLL: 1.0, 1.0, 8.0, "", "RC channel of the roll stick (ArduPilot RCMAP_ROLL)";
    RCMAP_PITCH: 2.0, 1.0, 8.0, "", "RC channel of the pitch stick";
    RCMAP_THROTTLE: 3.0, 1.0, 8.0, "", "RC channel of the throttle stick";
    RCMAP_YAW: 4.0, 1.0, 8.0, "", "RC channel of the yaw (rudder) stick";
    RC1_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 1 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC1_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 1 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC1_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 1 pulse with the stick centred";
    RC1_REVERSED: 0.0, 0.0, 1.0, "", "Channel 1 reversed: 1 reads a high pulse as the stick's low end";
    RC2_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 2 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC2_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 2 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC2_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 2 pulse with the stick centred";
    RC2_REVERSED: 0.0, 0.0, 1.0, "", "Channel 2 reversed: 1 reads a high pulse as the stick's low end";
    RC3_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 3 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC3_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 3 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC3_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 3 pulse with the stick centred";
    RC3_REVERSED: 0.0, 0.0, 1.0, "", "Channel 3 reversed: 1 reads a high pulse as the stick's low end";
    RC4_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 4 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC4_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 4 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC4_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 4 pulse with the stick centred";
    RC4_REVERSED: 0.0, 0.0, 1.0, "", "Channel 4 reversed: 1 reads a high pulse as the stick's low end";
    RC5_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 5 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC5_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 5 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC5_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 5 pulse with the stick centred";
    RC5_REVERSED: 0.0, 0.0, 1.0, "", "Channel 5 reversed: 1 reads a high pulse as the stick's low end";
    RC6_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 6 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC6_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 6 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC6_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 6 pulse with the stick centred";
    RC6_REVERSED: 0.0, 0.0, 1.0, "", "Channel 6 reversed: 1 reads a high pulse as the stick's low end";
    RC7_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 7 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC7_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 7 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC7_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 7 pulse with the stick centred";
    RC7_REVERSED: 0.0, 0.0, 1.0, "", "Channel 7 reversed: 1 reads a high pulse as the stick's low end";
    RC8_MIN: 1000.0, 800.0, 2200.0, "us", "Channel 8 pulse at the stick's low end, from the radio calibration (ArduPilot's default is 1100)";
    RC8_MAX: 2000.0, 800.0, 2200.0, "us", "Channel 8 pulse at the stick's high end (ArduPilot's default is 1900)";
    RC8_TRIM: 1500.0, 800.0, 2200.0, "us", "Channel 8 pulse with the stick centred";
    RC8_REVERSED: 0.0, 0.0, 1.0, "", "Channel 8 reversed: 1 reads a high pulse as the stick's low end";
    RC_OVERRIDE_TIME: 3.0, -1.0, 120.0, "s", "A ground station's RC override lapses this long after it was last set: 0 ignores overrides, -1 never lapses (ArduPilot, default 3)";
    FLTMODE_CH: 8.0, 0.0, 16.0, "", "RC channel of the flight-mode switch, 0 none (ArduPlane default 8)";
    FLTMODE1: 11.0, 0.0, 25.0, "", "Mode of switch position 1 (up to 1230 us), ArduPlane number (ArduPlane default 11 RTL)";
    FLTMODE2: 11.0, 0.0, 25.0, "", "Mode of switch position 2 (1231-1360 us) (ArduPlane default 11 RTL)";
    FLTMODE3: 5.0, 0.0, 25.0, "", "Mode of switch position 3 (1361-1490 us) (ArduPlane default 5 FBWA)";
    FLTMODE4: 5.0, 0.0, 25.0, "", "Mode of switch position 4 (1491-1620 us) (ArduPlane default 5 FBWA)";
    FLTMODE5: 0.0, 0.0, 25.0, "", "Mode of switch position 5 (1621-1749 us) (ArduPlane default 0 MANUAL)";
    FLTMODE6: 0.0, 0.0, 25.0, "", "Mode of switch position 6 (1750 us and up) (ArduPlane default 0 MANUAL)";

    // --- Estimation ---
    AHRS_RP_P: 0.3, 0.01, 5.0, "1/s", "Attitude filter: accelerometer correction gain (Mahony kp)";
    AHRS_YAW_P: 0.3, 0.01, 5.0, "1/s", "Attitude filter: magnetometer heading correction gain";
    AHRS_GYRO_KI: 0.02, 0.0, 1.0, "1/s2", "Attitude filter: gyro bias estimation gain (Mahony ki)";
    AHRS_TRIM_X: 0.0, -0.1745, 0.1745, "rad", "Board-level trim, roll: the board's roll when the airframe is level, taken off the published attitude; set by PREFLIGHT_CALIBRATION param5 2 (ArduPilot AHRS_TRIM_X, same limit); a change while armed applies at disarm";
    AHRS_TRIM_Y: 0.0, -0.1745, 0.1745, "rad", "Board-level trim, pitch (ArduPilot AHRS_TRIM_Y)";
    INS_GYRO_FILTER: INS_GYRO_FILTER_DEFAULT, 0.0, 200.0, "Hz", "Gyro low-pass cut-off for the rate loops, a 2nd-order Butterworth at the fast rate (ArduPilot INS_GYRO_FILTER, default 20); 0 off, at or above half SCHED_FAST_HZ off";
    INS_ACCOFFS_X: 0.0, -3.5, 3.5, "m/s2", "Accelerometer offset, body x, taken off every sample; set by the level accelerometer calibration (PREFLIGHT_CALIBRATION param5 4) (ArduPilot INS_ACCOFFS_X, same limit)";
    INS_ACCOFFS_Y: 0.0, -3.5, 3.5, "m/s2", "Accelerometer offset, body y (ArduPilot INS_ACCOFFS_Y)";
    INS_ACCOFFS_Z: 0.0, -3.5, 3.5, "m/s2", "Accelerometer offset, body z (ArduPilot INS_ACCOFFS_Z)";
    INS_ACCSCAL_X: 1.0, 0.8, 1.2, "", "Accelerometer scale factor, body x: corrected = (raw - INS_ACCOFFS_X) * INS_ACCSCAL_X; set by the six-position calibration (PREFLIGHT_CALIBRATION param5 1, host builds) (ArduPilot INS_ACCSCAL_X, same limits); a change while armed applies at disarm";
    INS_ACCSCAL_Y: 1.0, 0.8, 1.2, "", "Accelerometer scale factor, body y (ArduPilot INS_ACCSCAL_Y)";
    INS_ACCSCAL_Z: 1.0, 0.8, 1.2, "", "Accelerometer scale factor, body z (ArduPilot INS_ACCSCAL_Z)";
    COMPASS_OFS_X: 0.0, -400.0, 400.0, "mGauss", "Compass offset, body x, added to every sample (minus the hard iron); from a ground station's compass calibration (ArduPilot COMPASS_OFS_X, same sign and range)";
    COMPASS_OFS_Y: 0.0, -400.0, 400.0, "mGauss", "Compass offset, body y (ArduPilot COMPASS_OFS_Y)";
    COMPASS_OFS_Z: 0.0, -400.0, 400.0, "mGauss", "Compass offset, body z (ArduPilot COMPASS_OFS_Z)";
    COMPASS_DEC: 0.0647, -core::f32::consts::PI, core::f32::consts::PI, "rad", "Magnetic declination, field east of north (default: the plant's Zurich field 0.216 N, 0.014 E G)";
    INAV_ACC_NSE: 0.35, 0.01, 10.0, "m/s2", "Position filter: acceleration process noise";
    INAV_ABIAS_NSE: 0.005, 0.0, 1.0, "m/s3", "Position filter: accelerometer bias random walk";
    INAV_GPS_P_NSE: 1.5, 0.1, 20.0, "m", "Position filter: GPS horizontal position noise";
    INAV_GPS_V_NSE: 0.2, 0.01, 5.0, "m/s", "Position filter: GPS velocity noise";
    INAV_BARO_NSE: 0.3, 0.01, 10.0, "m", "Position filter: barometric altitude noise";
    GPS_DELAY_MS: 150.0, 0.0, 300.0, "ms", "GPS solution latency compensated by the position filter (ArduPilot GPS_DELAY_MS)";
    GPS_MIN_SATS: 6.0, 4.0, 20.0, "", "Satellites needed for a healthy GPS";
    GPS_MAX_HACC: 5.0, 0.5, 50.0, "m", "Horizontal accuracy needed for a healthy GPS";
    ARSPD_RATIO: 1.6327, 0.5, 5.0, "m3/kg", "EAS^2 per differential pressure: 2 / 1.225 for a loss-free pitot (ArduPilot ARSPD_RATIO; its 1.9936 default absorbs a real pitot's losses)";

    // --- Arming, landing, failsafe ---
    ARMING_CHECK: 1.0, 0.0, 255.0, "", "Pre-arm checks: 0 none, 1 all, else bits 2 baro, 4 compass, 8 GPS, 16 IMU/AHRS, 64 RC";
    ARMING_RUDDER: 1.0, 0.0, 2.0, "", "Rudder-stick arming with the throttle low: 0 off, 1 arm (full right, 3 s), 2 also disarm on the ground (full left); ArduPlane default 1";
    DISARM_DELAY: 10.0, 0.0, 127.0, "s", "Auto-disarm after this long armed and landed with throttle low (0 = never)";
    LAND_DET_TIME: 1.5, 1.0, 10.0, "s", "Touchdown: how long the landed conditions must hold (at least the thrust's 0.7 s ramp to its floor and 0.3 s there)";
    LAND_DET_VZ: 0.3, 0.05, 2.0, "m/s", "Touchdown: vertical speed below this";
    FS_SHORT_TIMEOUT: 1.5, 0.1, 100.0, "s", "RC lost this long: failsafe warning (ArduPlane)";
    FS_LONG_TIMEOUT: 5.0, 1.0, 300.0, "s", "RC lost this long: failsafe action, QLAND in hover modes (ArduPlane)";
    THR_FS_VALUE: 950.0, 800.0, 1100.0, "us", "Throttle pulse below this means the receiver signals RC loss (ArduPlane)";
    // --- Ground link ---
    SYSID_THISMAV: 1.0, 1.0, 255.0, "", "MAVLink system id of this vehicle (ArduPilot)";
    SYSID_MYGCS: 255.0, 1.0, 255.0, "", "System id of the ground station whose heartbeat the GCS failsafe watches (ArduPilot)";
    FS_GCS_ENABL: 0.0, 0.0, 1.0, "", "GCS heartbeat loss failsafe: 0 off, 1 on (ArduPlane)";
    FS_GCS_TIMEOUT: 5.0, 1.0, 120.0, "s", "No GCS heartbeat this long: GCS failsafe (ArduPlane)";

    // --- Cruise attitude (thesis §4.2.2): surface command (-1..1) per rad ---
    RLL2SRV_P: 1.2, 0.0, 10.0, "1/rad", "Roll angle error to aileron, times the speed scaler (ArduPlane name; tuned on the plant)";
    RLL2SRV_I: 0.05, 0.0, 10.0, "1/(rad s)", "Roll integrator gain (not speed scaled, thesis §4.2.2)";
    RLL2SRV_D: 0.25, 0.0, 5.0, "s/rad", "Roll rate damping on the gyro, times the speed scaler";
    RLL2SRV_IMAX: 0.2, 0.0, 1.0, "", "Roll integrator limit, aileron command";
    PTCH2SRV_P: 10.0, 0.0, 20.0, "1/rad", "Pitch angle error to elevator, times the speed scaler (tuned on the plant: docs/scenarios.md, cruise-attitude)";
    PTCH2SRV_I: 0.7, 0.0, 10.0, "1/(rad s)", "Pitch integrator gain (not speed scaled; tuned on the plant with PTCH2SRV_P)";
    PTCH2SRV_D: 0.6, 0.0, 5.0, "s/rad", "Pitch rate damping on the gyro less a level turn's pitch rate, times the speed scaler";
    PTCH2SRV_IMAX: 0.4, 0.0, 1.0, "", "Pitch integrator limit, elevator command";
    YAW2SRV_DAMP: 0.5, 0.0, 5.0, "s/rad", "Rudder per rad/s of yaw-rate error against the coordinated-turn rate (ArduPlane)";
    YAW2SRV_RLL: 1.0, 0.0, 3.0, "", "Turn coordination: share of g tan(roll)/V in the yaw-rate target (ArduPlane)";
    YAW2SRV_INT: 0.2, 0.0, 5.0, "1/rad", "Yaw-rate error integrator gain (ArduPlane)";
    YAW2SRV_IMAX: 0.2, 0.0, 1.0, "", "Yaw integrator limit, rudder command";
    SCALING_SPEED: 18.0, 5.0, 50.0, "m/s", "Speed scaler numerator k: sigma = k/|v_x|, EAS (thesis §4.2.2; ArduPlane SCALING_SPEED; AIRSPEED_CRUISE)";
    SCALER_MIN: 0.5, 0.1, 1.0, "", "Lower bound of the speed scaler (ArduPlane's fixed 0.5)";
    SCALER_MAX: 2.0, 1.0, 5.0, "", "Upper bound of the speed scaler (ArduPlane's fixed 2.0)";
    TRIM_ELEV_DEG: -14.8, -30.0, 30.0, "deg", "Elevator trim delta = A + B/V^2: A (fit of the plant's level trims 14-22 m/s true at 588 m, in EAS)";
    TRIM_ELEV_V2: 3857.0, 0.0, 20000.0, "deg m2/s2", "Elevator trim delta = A + B/V^2, V EAS: B (fit of the plant's level trims 14-22 m/s true at 588 m, in EAS)";
    ELEV_UP_DEG: 10.0, 1.0, 45.0, "deg", "Elevator travel up at command +1 (thesis table 3.2)";
    ELEV_DN_DEG: 6.5, 1.0, 45.0, "deg", "Elevator travel down at command -1 (thesis table 3.2)";

    // --- Cruise navigation (thesis §4.2.2 bearing/altitude controller) ---
    ROLL_LIMIT_DEG: 30.0, 5.0, 70.0, "deg", "Roll reference limit (ArduPlane ROLL_LIMIT_DEG, default 45)";
    PTCH_LIM_MAX_DEG: 20.0, 0.0, 45.0, "deg", "Pitch reference upper limit (ArduPlane)";
    PTCH_LIM_MIN_DEG: -15.0, -45.0, 0.0, "deg", "Pitch reference lower limit (ArduPlane)";
    PTCH_TRIM_DEG: 3.1, -10.0, 15.0, "deg", "Pitch of level flight at AIRSPEED_CRUISE (plant trim alpha at 18.5 m/s true, 588 m; ArduPlane)";
    NAVL1_PERIOD: 18.0, 1.0, 60.0, "s", "L1 guidance period (ArduPlane, default 17; 12-15 overshot the heading by 6-9 deg in cruise-bearing)";
    NAVL1_DAMPING: 0.82, 0.6, 1.0, "", "L1 guidance damping ratio (ArduPlane, default 0.75; 0.85 overshot cruise-bearing's heading by over 5 deg once PTCH2SRV_P was raised, 0.8 left the e2e wind test's estimate at its bound)";
    WP_RADIUS: 30.0, 1.0, 500.0, "m", "Waypoint acceptance radius (ArduPlane, default 90)";
    NAV_ALT_P: 0.5, 0.0, 5.0, "1/s", "Altitude error to climb-rate target (assumed)";
    NAV_VZ_P: 0.05, 0.0, 1.0, "rad s/m", "Climb-rate error to pitch reference (assumed)";
    NAV_VZ_I: 0.02, 0.0, 1.0, "rad/m", "Climb-rate error integrator (trim, assumed)";
    NAV_VZ_IMAX: 0.1, 0.0, 0.5, "rad", "Climb-rate integrator limit";
    TECS_CLMB_MAX: 4.0, 0.5, 20.0, "m/s", "Climb-rate target limit (ArduPlane name, no TECS)";
    TECS_SINK_MAX: 4.0, 0.5, 20.0, "m/s", "Sink-rate target limit (ArduPlane name, no TECS)";
    AIRSPEED_MIN: 15.5, 5.0, 50.0, "m/s", "Lowest cruise airspeed (EAS); forward transition ends its low-tilt phase here; at least 1.2 x stall (control/envelope.rs: 12.7 m/s EAS; plant 13.0 m/s true = 12.6 EAS at 588 m)";
    AIRSPEED_MAX: 21.0, 5.0, 60.0, "m/s", "Highest cruise airspeed (EAS; elevator trim limit about 22 m/s true = 21.4 EAS at 588 m, plant MODEL.md)";
    AIRSPEED_CRUISE: 18.0, 5.0, 50.0, "m/s", "Cruise airspeed target (EAS; 18.5 m/s true at 588 m, the speed the FW tuning was done at; docs/airframe.md)";
    TRIM_THROTTLE: 0.38, 0.0, 1.0, "", "Front-motor throttle of level flight at AIRSPEED_CRUISE (plant trim at 18.5 m/s true: 3.5 N, 0.377 at 14.8 V; ArduPlane uses %)";
    THR_MIN: 0.0, 0.0, 1.0, "", "Cruise throttle lower limit";
    THR_MAX: 1.0, 0.0, 1.0, "", "Cruise throttle upper limit";
    THR_SPD_P: 0.08, 0.0, 1.0, "s/m", "Airspeed error to throttle (assumed)";
    THR_SPD_I: 0.04, 0.0, 1.0, "1/m", "Airspeed error integrator (assumed)";
    THR_SPD_IMAX: 0.4, 0.0, 1.0, "", "Airspeed integrator limit, throttle";
    THR_CLMB_FF: 0.06, 0.0, 1.0, "s/m", "Throttle per m/s of climb target (m g / V per unit thrust, assumed)";

    // --- Transitions (thesis §5.2; ArduPlane tilt-rotor) ---
    Q_TRANSITION_MS: 2000.0, 0.0, 30000.0, "ms", "Forward transition: time after the airspeed is reached until done (ArduPlane, default 5000)";
    Q_TRANS_FAIL: 20.0, 0.0, 120.0, "s", "Forward transition without airspeed this long: back to hover (ArduPlane; 0 = never)";
    Q_TILT_MAX: 20.0, 5.0, 60.0, "deg", "Front tilt until the airspeed is reached (thesis §5.2; ArduPlane Q_TILT_MAX)";
    Q_TILT_RATE_DN: 40.0, 5.0, 180.0, "deg/s", "Front tilt rate forward (ArduPlane; servo 45 deg/s, docs/airframe.md)";
    Q_TILT_RATE_UP: 40.0, 5.0, 180.0, "deg/s", "Front tilt rate up (ArduPlane)";
    Q_TRANS_W0_DEG: 20.0, 0.0, 90.0, "deg", "Hover weighting: w = 1 below this front tilt (thesis §5.2)";
    Q_TRANS_W1_DEG: 40.0, 1.0, 90.0, "deg", "Hover weighting: w = 0 above this front tilt (thesis §5.2)";
    Q_TRANS_DECEL: 2.0, 0.2, 10.0, "m/s2", "Back transition braking deceleration (ArduPlane)";
    Q_TRANS_THR_MAX: 0.2, 0.0, 1.0, "", "Front throttle limit while the rotors tilt past Q_TILT_MAX (front lift ahead of the CoG pitches up; tuned: 0.3 held the elevator at full nose-down 1.1 s after the 16 m/s true hand-off, 0.2 never)";
    Q_BCK_PIT_LIM: 7.0, 0.0, 45.0, "deg", "Back transition: braking nose-up limit at the stall speed, scaled by (V_stall/V)^2, EAS (ArduPlane name; control/envelope.rs)";
    Q_BACKTRANS_MS: 1000.0, 0.0, 30000.0, "ms", "Back transition: time after the rotors are up until MC (ArduPlane)";
    Q_ASSIST_SPEED: 14.0, -1.0, 50.0, "m/s", "FW flight below this EAS for Q_ASSIST_DELAY: the rotors tilt up and help (ArduPlane); at least 1.1 x stall (flight/assist.rs: 14.0); <= 0 turns every Q-assist trigger off";
    Q_ASSIST_DELAY: 0.5, 0.0, 2.0, "s", "A Q-assist trigger holds this long before assistance starts; the angle and height ones clear after twice this (ArduPlane)";
    Q_ASSIST_ANGLE: 30.0, 0.0, 90.0, "deg", "FW roll or pitch this far off its reference and over 5 deg past ROLL_LIMIT_DEG/PTCH_LIM_*: the rotors help (ArduPlane); 0 off";
    Q_ASSIST_ALT: 0.0, 0.0, 500.0, "m", "FW flight below this height above home: the rotors help and lift the pilot's attitude modes 2 m above it (ArduPlane, no climb there); 0 off";
    // --- Fixed-wing modes (flight/fixed_wing.rs) ---
    ALT_HOLD_RTL: 100.0, -1.0, 1000.0, "m", "RTL altitude above home; -1 keeps the altitude RTL started at (ArduPlane, in cm there)";
    FBWB_CLIMB_RATE: 2.0, 0.5, 10.0, "m/s", "FBWB: climb or sink rate at full pitch stick (ArduPlane)";
    WP_LOITER_RAD: 60.0, 20.0, 500.0, "m", "Fixed-wing loiter radius: GUIDED, end of mission, loiter items (ArduPlane)";
    ACRO_ROLL_RATE: 180.0, 10.0, 500.0, "deg/s", "ACRO: roll rate at full roll stick (ArduPlane default)";
    ACRO_PITCH_RATE: 180.0, 10.0, 500.0, "deg/s", "ACRO: pitch rate at full pitch stick (ArduPlane default)";
    TKOFF_ALT: 50.0, 5.0, 200.0, "m", "TAKEOFF: climb to this height above the take-off point, then loiter at it (ArduPlane default)";
    // --- Soaring (flight/soaring.rs; ArduPlane SOAR_* names and defaults) ---
    SOAR_ENABLE: 0.0, 0.0, 1.0, "", "1: motor-off gliding in AUTO/FBWB/CRUISE/LOITER between SOAR_ALT_MIN and SOAR_ALT_CUTOFF/MAX, THERMAL in lift (ArduPlane)";
    SOAR_VSPEED: 0.7, 0.0, 10.0, "m/s", "THERMAL starts when the filtered total-energy climb rate exceeds this (ArduPlane compares its netto rate)";
    SOAR_ALT_MIN: 50.0, 0.0, 3000.0, "m", "Below this height above home the motor runs again and THERMAL ends (ArduPlane)";
    SOAR_ALT_MAX: 350.0, 0.0, 3000.0, "m", "THERMAL ends above this height above home (ArduPlane)";
    SOAR_ALT_CUTOFF: 250.0, 0.0, 3000.0, "m", "A motor climb stops above this height above home; gliding down to SOAR_ALT_MIN follows (ArduPlane)";
    SOAR_MIN_THML_S: 20.0, 0.0, 600.0, "s", "THERMAL circles at least this long before the lift is judged gone (ArduPlane)";
    SOAR_MIN_CRSE_S: 10.0, 0.0, 600.0, "s", "After THERMAL, no new thermal for this long (ArduPlane)";
    // --- Battery monitor and failsafe (battery.rs; ArduPilot AP_BattMonitor names) ---
    BATT_CAPACITY: 5000.0, 0.0, 100000.0, "mAh", "Pack capacity for remaining % and the BATT_*_MAH reserves (docs/airframe.md: 4S 5000 mAh, assumed)";
    BATT_LOW_VOLT: 14.0, 0.0, 60.0, "V", "Low-battery failsafe below this for BATT_LOW_TIMER; 0 off (3.5 V per cell of the 4S pack, assumed)";
    BATT_CRT_VOLT: 13.2, 0.0, 60.0, "V", "Critical-battery failsafe below this for BATT_LOW_TIMER; 0 off (3.3 V per cell: plant cell_empty_v)";
    BATT_LOW_MAH: 0.0, 0.0, 100000.0, "mAh", "Low-battery failsafe when less than this is left of BATT_CAPACITY; 0 off (ArduPilot default)";
    BATT_CRT_MAH: 0.0, 0.0, 100000.0, "mAh", "Critical-battery failsafe when less than this is left; 0 off (ArduPilot default)";
    BATT_LOW_TIMER: 10.0, 0.0, 120.0, "s", "Voltage below BATT_LOW_VOLT / BATT_CRT_VOLT this long before the failsafe (ArduPilot default)";
    BATT_FS_LOW_ACT: 1.0, 0.0, 6.0, "", "Low-battery action: 0 none, 1 RTL (QRTL in hover), 2 land, 4 QLAND, 6 loiter to QLAND (= QLAND); ArduPlane numbering";
    BATT_FS_CRT_ACT: 4.0, 0.0, 6.0, "", "Critical-battery action, as BATT_FS_LOW_ACT (ArduPlane default 0: here QLAND, a VTOL can always land)";
    BATT_ARM_VOLT: 0.0, 0.0, 60.0, "V", "No arming below this (and below BATT_LOW_VOLT); 0 off (ArduPilot default)";
    // --- Geofence (fence/; ArduPilot AC_Fence names, numbering and defaults) ---
    FENCE_ENABLE: 0.0, 0.0, 1.0, "", "Fence on (DO_FENCE_ENABLE switches it in flight without changing this) (ArduPilot)";
    FENCE_TYPE: 4.0, 0.0, 15.0, "", "Fence types, bits: 1 max altitude, 2 circle around home, 4 uploaded polygons and circles, 8 min altitude (ArduPlane default 4)";
    FENCE_ACTION: 1.0, 0.0, 6.0, "", "Breach action (ArduPlane numbering): 0 report only, 1 RTL (QRTL/QLAND where RTL cannot fly), 6 GUIDED to the return point; 2-5 report only";
    FENCE_ALT_MAX: 100.0, 10.0, 1000.0, "m", "Ceiling above home (FENCE_TYPE bit 1) (ArduPilot)";
    FENCE_ALT_MIN: -10.0, -100.0, 100.0, "m", "Floor above home (FENCE_TYPE bit 8); counts once FENCE_MARGIN above it since arming, never while landing (ArduPilot)";
    FENCE_RADIUS: 300.0, 30.0, 10000.0, "m", "Circle around home (FENCE_TYPE bit 2) (ArduPilot)";
    FENCE_MARGIN: 2.0, 1.0, 10.0, "m", "Distance kept from floor and ceiling by the GUIDED return altitude; the floor counts once this far above it (ArduPilot)";
    FENCE_RET_ALT: 0.0, 0.0, 1000.0, "m", "GUIDED breach action's altitude above home; 0: half way between floor and ceiling (ArduPilot)";
    // --- Rally points (fence/rally.rs; ArduPlane AP_Rally names and defaults) ---
    RALLY_LIMIT_KM: 5.0, 0.0, 100.0, "km", "Every rally point farther than this: RTL goes home if home is nearer; 0 no limit (ArduPlane)";
    RALLY_INCL_HOME: 0.0, 0.0, 1.0, "", "1: home counts as a rally point (RTL goes home when it is the nearest) (ArduPlane default 0)";
    Q_RTL_MODE: 1.0, 0.0, 1.0, "", "RTL at its destination (home or rally point): 0 loiter on the wing, 1 back transition and land vertically (ArduPlane; its default is 0)";
    // --- Board outputs and analog inputs (the APM 2.5 firmware; firmware/BOARD.md). SITL and
    // the harness fly on normalised actuator commands and SI samples; they use the pulse
    // ranges only for the OUT1-8 pulses they report (outputs.rs, SERVO_OUTPUT_RAW).
    Q_M_PWM_MIN: 1000.0, 800.0, 2200.0, "us", "ESC pulse at zero throttle and whenever disarmed (ArduPlane)";
    Q_M_PWM_MAX: 2000.0, 800.0, 2200.0, "us", "ESC pulse at full throttle (ArduPlane)";
    SERVO1_MIN: 1000.0, 800.0, 2200.0, "us", "Aileron (OUT1) pulse at -1; above SERVO1_MAX reverses the servo (ArduPlane)";
    SERVO1_TRIM: 1500.0, 800.0, 2200.0, "us", "Aileron (OUT1) pulse at 0 (ArduPlane)";
    SERVO1_MAX: 2000.0, 800.0, 2200.0, "us", "Aileron (OUT1) pulse at +1 (ArduPlane)";
    SERVO2_MIN: 1000.0, 800.0, 2200.0, "us", "Elevator (OUT2) pulse at -1; above SERVO2_MAX reverses the servo (ArduPlane)";
    SERVO2_TRIM: 1500.0, 800.0, 2200.0, "us", "Elevator (OUT2) pulse at 0 (ArduPlane)";
    SERVO2_MAX: 2000.0, 800.0, 2200.0, "us", "Elevator (OUT2) pulse at +1 (ArduPlane)";
    SERVO6_MIN: 1000.0, 800.0, 2200.0, "us", "Rudder (OUT6) pulse at -1; above SERVO6_MAX reverses the servo (ArduPlane)";
    SERVO6_TRIM: 1500.0, 800.0, 2200.0, "us", "Rudder (OUT6) pulse at 0 (ArduPlane)";
    SERVO6_MAX: 2000.0, 800.0, 2200.0, "us", "Rudder (OUT6) pulse at +1 (ArduPlane)";
    SERVO7_MIN: 1000.0, 800.0, 2200.0, "us", "Front tilt (OUT7) pulse with the rotors up; above SERVO7_MAX reverses (ArduPlane)";
    SERVO7_MAX: 2000.0, 800.0, 2200.0, "us", "Front tilt (OUT7) pulse fully forward (ArduPlane)";
    SERVO8_MIN: 1000.0, 800.0, 2200.0, "us", "Rear tilt (OUT8) pulse at -1; above SERVO8_MAX reverses the servo (ArduPlane)";
    SERVO8_TRIM: 1500.0, 800.0, 2200.0, "us", "Rear tilt (OUT8) pulse at 0 (ArduPlane)";
    SERVO8_MAX: 2000.0, 800.0, 2200.0, "us", "Rear tilt (OUT8) pulse at +1 (ArduPlane)";
    ARSPD_TYPE: 2.0, 0.0, 2.0, "", "Airspeed sensor: 0 none, 2 analog on the A0 header (ArduPilot numbering)";
    ARSPD_OFFSET: 2.5, 0.0, 5.0, "V", "Airspeed sensor output at zero airspeed, measured at each boot (ArduPilot ARSPD_OFFSET, volts here)";
    BATT_MONITOR: 4.0, 0.0, 4.0, "", "Battery monitor: 0 none, 3 analog voltage, 4 analog voltage and current (power module; ArduPilot numbering)";
    BATT_VOLT_MULT: 10.1, 0.0, 100.0, "", "Power module voltage divider ratio (3DR power module; ArduPilot)";
    BATT_AMP_PERVLT: 17.0, 0.0, 200.0, "A/V", "Power module current per volt on its current pin (3DR power module; ArduPilot)";
    BATT_AMP_OFFSET: 0.0, -1.0, 5.0, "V", "Power module current pin voltage at zero current (ArduPilot)";
    // --- Onboard logs (log/mod.rs; ArduPlane's bit numbers; the board has no log storage yet)
    LOG_BITMASK: 12983.0, 0.0, 16777215.0, "", "Logged record groups, bits: 1 ATT 25 Hz, 2 ATT 10 Hz, 4 GPS, 16 CTUN/QTUN, 32 NTUN, 128 IMU/BARO/MAG/ARSP, 512 BAT, 4096 PID, 8192 RCIN/RCOU; 0 no log (ArduPlane numbering)";
    LOG_DISARMED: 0.0, 0.0, 1.0, "", "1: log from boot, also while disarmed, one log per boot; 0: one log per arming (ArduPilot)";
}

/// Why a parameter could not be set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamError {
    /// No parameter of that name or index.
    Unknown,
    /// Value outside `[min, max]` (or not finite); the stored value is unchanged.
    OutOfRange { min: f32, max: f32 },
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParamError::Unknown => f.write_str("unknown parameter"),
            ParamError::OutOfRange { min, max } => write!(f, "value out of range [{min}, {max}]"),
        }
    }
}

/// The live parameter values.
#[derive(Clone, Debug)]
pub struct Params {
    values: [f32; COUNT],
    /// Counts the changes of any value (wrapping), so that a shell can keep what it derives
    /// from parameters (the board's pulse ranges) and redo it only when this moves.
    revision: u16,
}

/// Equal values are equal parameters, whatever their history.
impl PartialEq for Params {
    fn eq(&self, other: &Self) -> bool {
        self.values == other.values
    }
}

impl Default for Params {
    fn default() -> Self {
        Self::defaults()
    }
}

impl Params {
    /// Every parameter at its default.
    pub fn defaults() -> Self {
        let mut p = Self { values: [0.0; COUNT], revision: 0 };
        p.reset();
        p
    }

    fn reset(&mut self) {
        for (v, d) in self.values.iter_mut().zip(defs()) {
            *v = d.default;
        }
        self.revision = self.revision.wrapping_add(1);
    }

    /// Moves whenever a value may have changed (see the field).
    #[inline]
    pub fn revision(&self) -> u16 {
        self.revision
    }

    #[inline]
    pub fn get(&self, id: ParamId) -> f32 {
        self.values[id as usize]
    }

    /// Value by MAVLink index.
    pub fn get_index(&self, index: usize) -> Option<f32> {
        self.values.get(index).copied()
    }

    /// Index of the parameter called `name` (exact match, as MAVLink compares names).
    pub fn find(name: &str) -> Option<usize> {
        defs().position(|d| d.name.as_str() == name)
    }

    /// Set by index, bounds-checked. A rejected value leaves the stored value unchanged.
    pub fn set_index(&mut self, index: usize, value: f32) -> Result<(), ParamError> {
        let def = def(index).ok_or(ParamError::Unknown)?;
        if !value.is_finite() || value < def.min || value > def.max {
            return Err(ParamError::OutOfRange { min: def.min, max: def.max });
        }
        // -0.0 is stored as 0.0: the two compare equal, so a -0.0 loaded over a default of 0.0
        // would be dropped by the comparison below and a restart would not give back the bits
        // that were set (found by the param_set fuzz target).
        let value = if value == 0.0 { 0.0 } else { value };
        if self.values[index] != value {
            self.values[index] = value;
            self.revision = self.revision.wrapping_add(1);
        }
        Ok(())
    }

    pub fn set(&mut self, id: ParamId, value: f32) -> Result<(), ParamError> {
        self.set_index(id as usize, value)
    }

    /// Save all values. Layout: `b"PFP1"`, `u16` count, then per parameter a `u16` hash of its
    /// name and the `f32` value (little endian), so a reordered table still loads by name.
    ///
    /// Crash-safe: over a stored block, each record that differs is replaced whole through the
    /// storage journal (so every slot holds an old or a new record, and both give each
    /// parameter its old or its new value), the header last. Without a block (new or foreign
    /// storage) the records go first and the magic last, so a cut-short save leaves no block:
    /// the defaults, which were the values before it.
    pub fn save(&self, storage: &mut dyn Storage, offset: usize) -> Result<(), StorageError> {
        let mut head = [0u8; HEADER];
        storage.read(offset, &mut head)?;
        let over_block = head[..4] == MAGIC;
        for i in 0..COUNT {
            let at = offset + HEADER + i * RECORD;
            let rec = self.record(i);
            if over_block {
                let mut old = [0u8; RECORD];
                storage.read(at, &mut old)?;
                if old != rec {
                    write_atomic(storage, at, &rec)?;
                }
            } else {
                storage.write(at, &rec)?;
            }
        }
        let mut new_head = [0u8; HEADER];
        new_head[..4].copy_from_slice(&MAGIC);
        new_head[4..].copy_from_slice(&(COUNT as u16).to_le_bytes());
        if over_block {
            if head != new_head {
                write_atomic(storage, offset, &new_head)?;
            }
            return Ok(());
        }
        // The count before the magic: a block is only ever seen with its final count.
        storage.write(offset + 4, &new_head[4..])?;
        storage.flush()?;
        storage.write(offset, &MAGIC)?;
        storage.flush()
    }

    /// The stored record of parameter `i`: name hash and value.
    fn record(&self, i: usize) -> [u8; RECORD] {
        let mut rec = [0u8; RECORD];
        if let Some(d) = def(i) {
            rec[..2].copy_from_slice(&name_hash(d.name.as_str()).to_le_bytes());
        }
        rec[2..].copy_from_slice(&self.values[i].to_le_bytes());
        rec
    }

    /// Save one value (after a `PARAM_SET`) without rewriting the whole block: its record,
    /// whole, through the storage journal (old or new value after a cut, never a mix of their
    /// bytes). Requires a block written by `save` at `offset` with the same table.
    pub fn save_one(
        &self,
        storage: &mut dyn Storage,
        offset: usize,
        index: usize,
    ) -> Result<(), StorageError> {
        if index >= COUNT {
            return Err(StorageError::OutOfRange);
        }
        write_atomic(storage, offset + HEADER + index * RECORD, &self.record(index))
    }

    /// Load values saved by `save`. Empty or foreign storage gives the defaults; a stored
    /// value that is now out of range keeps the default. Returns how many values were loaded.
    pub fn load(storage: &mut dyn Storage, offset: usize) -> Result<(Self, usize), StorageError> {
        let mut params = Self::defaults();
        let loaded = params.load_records(storage, offset)?;
        Ok((params, loaded))
    }

    /// [`load`](Self::load) into `self`, for a core built in place (the AVR firmware's has no
    /// stack to spare for a copy); unreadable storage leaves the defaults and gives 0.
    pub fn load_or_defaults(&mut self, storage: &mut dyn Storage, offset: usize) -> usize {
        self.reset();
        self.load_records(storage, offset).unwrap_or_else(|_| {
            self.reset();
            0
        })
    }

    /// The stored records over the current values (defaults expected); how many were taken.
    fn load_records(
        &mut self,
        storage: &mut dyn Storage,
        offset: usize,
    ) -> Result<usize, StorageError> {
        let mut head = [0u8; HEADER];
        storage.read(offset, &mut head)?;
        if head[..4] != MAGIC {
            return Ok(0);
        }
        let stored = u16::from_le_bytes([head[4], head[5]]) as usize;
        let mut loaded = 0;
        for slot in 0..stored {
            let mut rec = [0u8; RECORD];
            storage.read(offset + HEADER + slot * RECORD, &mut rec)?;
            let hash = u16::from_le_bytes([rec[0], rec[1]]);
            let value = f32::from_le_bytes([rec[2], rec[3], rec[4], rec[5]]);
            // Same position first (the common case), then search.
            let index = if def(slot).is_some_and(|d| name_hash(d.name.as_str()) == hash) {
                Some(slot)
            } else {
                defs().position(|d| name_hash(d.name.as_str()) == hash)
            };
            if let Some(i) = index {
                if self.set_index(i, value).is_ok() {
                    loaded += 1;
                }
            }
        }
        Ok(loaded)
    }

    /// Bytes `save` writes.
    pub const fn storage_size() -> usize {
        HEADER + COUNT * RECORD
    }
}

const MAGIC: [u8; 4] = *b"PFP1";
const HEADER: usize = 6;
const RECORD: usize = 6;

/// FNV-1a folded to 16 bits: cheap on the AVR, and a table test checks there are no collisions.
fn name_hash(name: &str) -> u16 {
    let mut h: u32 = 0x811c_9dc5;
    for b in name.bytes() {
        h ^= b as u32;
        h = h.wrapping_mul(0x0100_0193);
    }
    (h ^ (h >> 16)) as u16
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::storage::RamStorage;

    /// A parameter set to -0.0 reads back, and survives a restart, as the same bits.
    #[test]
    fn negative_zero_is_kept_as_zero() {
        let i = defs().position(|d| d.default == 0.0 && d.max > 0.0).expect("a zero default");
        let mut p = Params::defaults();
        p.set_index(i, 5.0).unwrap();
        p.set_index(i, -0.0).unwrap();
        assert_eq!(p.get_index(i).unwrap().to_bits(), 0.0f32.to_bits());
        let mut storage = RamStorage::<{ crate::autopilot::PARAMS_RESERVED }>::new();
        p.save(&mut storage, 0).unwrap();
        let (q, _) = Params::load(&mut storage, 0).unwrap();
        assert_eq!(q.get_index(i).unwrap().to_bits(), p.get_index(i).unwrap().to_bits());
    }

    #[test]
    fn table_is_well_formed() {
        assert_eq!(defs().count(), COUNT);
        for (i, d) in defs().enumerate() {
            let name = d.name.as_str();
            assert_eq!(name, format!("{:?}", ParamId::ALL[i]), "row {i} is not its ParamId");
            assert!(d.min <= d.default && d.default <= d.max, "{name} default out of range");
            assert!(UNITS[i].len() < 16, "{name}: unit over 15 bytes");
            for e in defs().skip(i + 1) {
                let other = e.name.as_str();
                assert_ne!(name_hash(name), name_hash(other), "hash collision {name} {other}");
            }
            assert!(!DESCRIPTIONS[i].is_empty());
        }
    }

    #[test]
    fn revision_moves_with_every_change_and_only_then() {
        let mut p = Params::defaults();
        let r0 = p.revision();
        let v = p.get(ParamId::SERVO1_TRIM);
        p.set(ParamId::SERVO1_TRIM, v).unwrap();
        assert_eq!(p.revision(), r0, "same value: no change");
        assert!(p.set(ParamId::SERVO1_TRIM, f32::NAN).is_err());
        assert_eq!(p.revision(), r0, "rejected: no change");
        p.set(ParamId::SERVO1_TRIM, v + 10.0).unwrap();
        assert_ne!(p.revision(), r0);
        assert_ne!(p, Params::defaults());
        p.set(ParamId::SERVO1_TRIM, v).unwrap();
        assert_eq!(p, Params::defaults(), "equality is of the values");
    }

    #[test]
    fn out_of_range_rejected_and_unchanged() {
        let mut p = Params::defaults();
        let before = p.get(ParamId::SCHED_FAST_HZ);
        assert!(matches!(p.set(ParamId::SCHED_FAST_HZ, 1e6), Err(ParamError::OutOfRange { .. })));
        assert!(p.set(ParamId::SCHED_FAST_HZ, f32::NAN).is_err());
        assert_eq!(p.get(ParamId::SCHED_FAST_HZ), before);
    }

    #[test]
    fn load_or_defaults_in_place() {
        let mut s = RamStorage::<{ crate::autopilot::PARAMS_RESERVED }>::new();
        let mut p = Params::defaults();
        p.set(ParamId::SCHED_OUTER_HZ, 25.0).unwrap();
        p.save(&mut s, 0).unwrap();
        let mut q = Params::defaults();
        q.set(ParamId::SCHED_FAST_HZ, 200.0).unwrap(); // not stored: must go back to default
        assert_eq!(q.load_or_defaults(&mut s, 0), COUNT);
        assert_eq!(q, p);
        // A block cut off by the end of storage (read error): defaults, nothing loaded.
        let mut short = RamStorage::<64>::new();
        short.bytes.copy_from_slice(&s.bytes[..64]);
        assert_eq!(q.load_or_defaults(&mut short, 0), 0);
        assert_eq!(q, Params::defaults());
    }

    #[test]
    fn save_load_round_trip() {
        let mut s = RamStorage::<{ crate::autopilot::PARAMS_RESERVED }>::new();
        let (p, n) = Params::load(&mut s, 0).unwrap();
        assert_eq!((p, n), (Params::defaults(), 0));
        let mut p = Params::defaults();
        p.set(ParamId::SCHED_OUTER_HZ, 25.0).unwrap();
        p.save(&mut s, 0).unwrap();
        p.set(ParamId::SCHED_FAST_HZ, 200.0).unwrap();
        p.save_one(&mut s, 0, ParamId::SCHED_FAST_HZ as usize).unwrap();
        let (q, n) = Params::load(&mut s, 0).unwrap();
        assert_eq!(n, COUNT);
        assert_eq!(q, p);
    }
}
