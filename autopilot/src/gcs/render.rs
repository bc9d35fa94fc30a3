//! Messages built from core values: the telemetry streams from a [`Telemetry`] snapshot, and
//! the protocol replies. Unit conversions to MAVLink's integer units happen here only, with
//! saturating casts (`as` from f32 saturates and maps NaN to 0: no input can panic).
//! Every field is written out (no `..X::DEFAULT`): on the AVR a `DEFAULT` constant used that
//! way is copied from a template in SRAM (.data).

use mavlink_core::types::CharArray;

use crate::battery::{BatteryReport, Level};
use crate::mavlink::consts::{
    capability, charge_state, frame, mav_autopilot, mav_type, mode_flag, MAV_BATTERY_FUNCTION_ALL,
    MAV_BATTERY_TYPE_LIPO, MAV_PARAM_TYPE_REAL32,
};
use crate::mavlink::messages::*;
use crate::mission::MissionStore;
use crate::params::{self, Params, COUNT};
use crate::storage::Storage;
use crate::types::mission_item::MissionItem;
use crate::types::modes::FlightMode;
use crate::types::time::Micros;

use super::host::{Position, Telemetry};
use super::reply::{Peer, Reply};
use super::streams::Stream;
use super::text::Text;

const RAD_TO_DEG: f32 = 57.295_78;

/// `MAV_MODE_FLAG`s for `base_mode`, as ArduPlane sets them per mode.
pub fn base_mode(mode: FlightMode, armed: bool) -> u8 {
    use FlightMode as F;
    let flags = match mode {
        F::Manual | F::QAcro => mode_flag::MANUAL_INPUT_ENABLED,
        F::Stabilize
        | F::Acro
        | F::Fbwa
        | F::Fbwb
        | F::Cruise
        | F::QStabilize
        | F::QHover
        | F::QLand => mode_flag::MANUAL_INPUT_ENABLED | mode_flag::STABILIZE_ENABLED,
        F::Auto => {
            mode_flag::AUTO_ENABLED | mode_flag::GUIDED_ENABLED | mode_flag::STABILIZE_ENABLED
        }
        F::Rtl
        | F::Loiter
        | F::Circle
        | F::Takeoff
        | F::Guided
        | F::QLoiter
        | F::QRtl
        | F::Thermal => mode_flag::GUIDED_ENABLED | mode_flag::STABILIZE_ENABLED,
    };
    let armed = if armed { mode_flag::SAFETY_ARMED } else { 0 };
    flags | mode_flag::CUSTOM_MODE_ENABLED | armed
}

/// The version in AUTOPILOT_VERSION: major.minor.patch of this crate, type DEV (0).
const fn flight_sw_version() -> u32 {
    const fn num(s: &str) -> u32 {
        let b = s.as_bytes();
        let mut i = 0;
        let mut n = 0u32;
        while i < b.len() {
            n = n * 10 + (b[i] - b'0') as u32;
            i += 1;
        }
        n
    }
    num(env!("CARGO_PKG_VERSION_MAJOR")) << 24
        | num(env!("CARGO_PKG_VERSION_MINOR")) << 16
        | num(env!("CARGO_PKG_VERSION_PATCH")) << 8
}

/// AUTOPILOT_VERSION capability bits: float and int missions, float parameters, COMMAND_INT,
/// MAVLink 2 (what MAVSDK checks before it uses MISSION_ITEM_INT), and FTP in builds that
/// serve it (the `ftp` feature; QGroundControl downloads the parameters by FTP only then).
pub const CAPABILITIES: u64 = capability::MISSION_FLOAT
    | capability::PARAM_FLOAT
    | capability::MISSION_INT
    | capability::COMMAND_INT
    | capability::MAVLINK2
    | capability::MISSION_FENCE
    | capability::MISSION_RALLY
    | if cfg!(feature = "ftp") { capability::FTP } else { 0 };

/// Saturating f32 -> i16 / u16 / i32 (NaN -> 0).
fn i16s(v: f32) -> i16 {
    v as i16
}
fn u16s(v: f32) -> u16 {
    v as u16
}
fn i32s(v: f32) -> i32 {
    v as i32
}

/// Heading in [0, 360) degrees from an angle in radians.
fn heading_deg(rad: f32) -> f32 {
    let d = rad * RAD_TO_DEG;
    if d < 0.0 {
        d + 360.0
    } else {
        d
    }
}

pub fn heartbeat(t: &Telemetry) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: t.mode.number(),
        mavtype: mav_type::VTOL_TILTROTOR,
        autopilot: mav_autopilot::ARDUPILOTMEGA,
        base_mode: base_mode(t.mode, t.armed),
        system_status: t.system_status,
        mavlink_version: 3,
    })
}

/// A telemetry stream message; `None` when there is nothing to report (no RC seen, no
/// battery monitor, no home, no fence enabled).
pub fn stream(
    s: Stream,
    t: &Telemetry,
    now: Micros,
    rx_errors: u32,
    mission_total: u16,
) -> Option<MavMessage> {
    let ms = now.as_boot_ms();
    let m = match s {
        Stream::Heartbeat => heartbeat(t),
        Stream::SysStatus => {
            // UINT16_MAX / -1: not measured (MAVLink).
            let (mv, ca, pct) = match &t.battery {
                Some(b) => (u16s(b.voltage_v * 1000.0), centiamps(b.current_a), percent(b)),
                None => (u16::MAX, -1, -1),
            };
            MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                onboard_control_sensors_present: t.sensors_present,
                onboard_control_sensors_enabled: t.sensors_enabled,
                onboard_control_sensors_health: t.sensors_health,
                load: t.load_permille,
                voltage_battery: mv,
                current_battery: ca,
                battery_remaining: pct,
                errors_comm: rx_errors.min(u16::MAX as u32) as u16,
                drop_rate_comm: 0,
                errors_count1: t.error_counts[0],
                errors_count2: t.error_counts[1],
                errors_count3: t.error_counts[2],
                errors_count4: t.error_counts[3],
                onboard_control_sensors_present_extended: 0,
                onboard_control_sensors_enabled_extended: 0,
                onboard_control_sensors_health_extended: 0,
            })
        }
        Stream::ExtendedSysState => MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: t.vtol_state,
            landed_state: t.landed_state,
        }),
        Stream::Attitude => MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: ms,
            roll: t.euler_rad[0],
            pitch: t.euler_rad[1],
            yaw: t.euler_rad[2],
            rollspeed: t.rate_rad_s[0],
            pitchspeed: t.rate_rad_s[1],
            yawspeed: t.rate_rad_s[2],
        }),
        Stream::GlobalPositionInt => {
            if !t.global_valid {
                return None;
            }
            let v = t.vel_ned_m_s;
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: ms,
                lat: t.lat_e7,
                lon: t.lon_e7,
                alt: i32s(t.alt_msl_m * 1000.0),
                relative_alt: i32s(t.alt_rel_m * 1000.0),
                vx: i16s(v[0] * 100.0),
                vy: i16s(v[1] * 100.0),
                vz: i16s(v[2] * 100.0),
                hdg: u16s(heading_deg(t.euler_rad[2]) * 100.0).min(35_999),
            })
        }
        Stream::LocalPositionNed => {
            if !t.local_valid {
                return None;
            }
            let (p, v) = (t.pos_ned_m, t.vel_ned_m_s);
            MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: ms,
                x: p[0],
                y: p[1],
                z: p[2],
                vx: v[0],
                vy: v[1],
                vz: v[2],
            })
        }
        Stream::VfrHud => {
            let v = t.vel_ned_m_s;
            MavMessage::VFR_HUD(VFR_HUD_DATA {
                airspeed: t.airspeed_m_s,
                groundspeed: crate::math::f::sqrtf(v[0] * v[0] + v[1] * v[1]),
                alt: t.alt_msl_m,
                climb: -v[2],
                heading: i16s(heading_deg(t.euler_rad[2])),
                throttle: u16s(t.throttle * 100.0 + 0.5).min(100),
            })
        }
        Stream::GpsRawInt => {
            let g = &t.gps;
            MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                time_usec: now.0,
                lat: g.lat_e7,
                lon: g.lon_e7,
                alt: g.alt_msl_mm,
                // HDOP/VDOP are not measured: the accuracies stand in for them (x100, as
                // ArduPilot scales DOP), UINT16_MAX when unknown.
                eph: if g.fix_type >= 2 { u16s(g.h_acc_m * 100.0) } else { u16::MAX },
                epv: if g.fix_type >= 3 { u16s(g.v_acc_m * 100.0) } else { u16::MAX },
                vel: u16s(g.ground_speed_m_s * 100.0),
                cog: u16s(heading_deg(g.course_rad) * 100.0).min(35_999),
                fix_type: g.fix_type,
                satellites_visible: g.satellites,
                h_acc: (g.h_acc_m * 1000.0) as u32,
                v_acc: (g.v_acc_m * 1000.0) as u32,
                alt_ellipsoid: 0,
                vel_acc: 0,
                hdg_acc: 0,
                yaw: 0,
            })
        }
        Stream::NavControllerOutput => {
            let n = &t.nav;
            MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
                nav_roll: n.nav_roll_rad * RAD_TO_DEG,
                nav_pitch: n.nav_pitch_rad * RAD_TO_DEG,
                alt_error: n.alt_error_m,
                aspd_error: 0.0,
                xtrack_error: n.xtrack_error_m,
                nav_bearing: i16s(heading_deg(n.nav_bearing_rad)),
                target_bearing: i16s(heading_deg(n.target_bearing_rad)),
                wp_dist: u16s(n.wp_dist_m),
            })
        }
        Stream::MissionCurrent => MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq: t.mission_current,
            total: mission_total,
            mission_state: 0,
            mission_mode: 0,
            mission_id: 0,
            fence_id: 0,
            rally_points_id: 0,
        }),
        Stream::ServoOutputRaw => {
            let p = t.servo_pwm_us;
            MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                time_usec: now.0 as u32,
                servo1_raw: p[0],
                servo2_raw: p[1],
                servo3_raw: p[2],
                servo4_raw: p[3],
                servo5_raw: p[4],
                servo6_raw: p[5],
                servo7_raw: p[6],
                servo8_raw: p[7],
                port: 0,
                servo9_raw: 0,
                servo10_raw: 0,
                servo11_raw: 0,
                servo12_raw: 0,
                servo13_raw: 0,
                servo14_raw: 0,
                servo15_raw: 0,
                servo16_raw: 0,
            })
        }
        Stream::RcChannels => {
            let rc = t.rc?;
            let c = |i: usize| if i < rc.count as usize { rc.channels_us[i] } else { u16::MAX };
            MavMessage::RC_CHANNELS(RC_CHANNELS_DATA {
                time_boot_ms: ms,
                chan1_raw: c(0),
                chan2_raw: c(1),
                chan3_raw: c(2),
                chan4_raw: c(3),
                chan5_raw: c(4),
                chan6_raw: c(5),
                chan7_raw: c(6),
                chan8_raw: c(7),
                chan9_raw: c(8),
                chan10_raw: c(9),
                chan11_raw: c(10),
                chan12_raw: c(11),
                chan13_raw: c(12),
                chan14_raw: c(13),
                chan15_raw: c(14),
                chan16_raw: c(15),
                chan17_raw: u16::MAX,
                chan18_raw: u16::MAX,
                chancount: rc.count.min(16),
                rssi: u8::MAX,
            })
        }
        Stream::BatteryStatus => battery_status(t.battery.as_ref()?),
        Stream::SystemTime => MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
            // 0 means "unknown" to ground stations.
            time_unix_usec: if t.unix_boot_us == 0 { 0 } else { t.unix_boot_us + now.0 },
            time_boot_ms: ms,
        }),
        // ArduPilot's: where the wind comes from (-180..180 deg), its speed; the vertical
        // wind is not estimated.
        Stream::Wind => {
            let [n, e] = t.wind_ne_m_s;
            MavMessage::WIND(WIND_DATA {
                direction: crate::math::f::atan2f(-e, -n) * crate::math::RAD_TO_DEG,
                speed: crate::math::f::sqrtf(n * n + e * e),
                speed_z: 0.0,
            })
        }
        // One accelerometer: the second and third clipping counters stay 0.
        #[cfg(not(feature = "imu_checks"))]
        Stream::Vibration => return None,
        #[cfg(feature = "imu_checks")]
        Stream::Vibration => {
            let [x, y, z] = t.vibration_m_s2;
            MavMessage::VIBRATION(VIBRATION_DATA {
                time_usec: now.0,
                vibration_x: x,
                vibration_y: y,
                vibration_z: z,
                clipping_0: t.clipping,
                clipping_1: 0,
                clipping_2: 0,
            })
        }
        // ArduPilot sends it while a fence is enabled.
        Stream::FenceStatus => {
            let f = t.fence.filter(|f| f.enabled && f.present)?;
            MavMessage::FENCE_STATUS(FENCE_STATUS_DATA {
                breach_time: f.breach_time_ms,
                breach_count: f.breach_count,
                breach_status: (f.breaches != 0) as u8,
                breach_type: f.breach_type,
                // FENCE_MITIGATE: 1 none, 2 active.
                breach_mitigation: if f.mitigating { 2 } else { 1 },
            })
        }
        Stream::HomePosition => {
            let h = t.home?;
            MavMessage::HOME_POSITION(HOME_POSITION_DATA {
                latitude: h.lat_e7,
                longitude: h.lon_e7,
                altitude: i32s(h.alt_msl_m * 1000.0),
                q: [1.0, 0.0, 0.0, 0.0],
                time_usec: now.0,
                x: 0.0,
                y: 0.0,
                z: 0.0,
                approach_x: 0.0,
                approach_y: 0.0,
                approach_z: 0.0,
            })
        }
    };
    Some(m)
}

/// Current in cA, -1 when not measured.
fn centiamps(a: Option<f32>) -> i16 {
    a.map_or(-1, |a| i16s(a * 100.0))
}

fn percent(b: &BatteryReport) -> i8 {
    b.remaining_pct.map_or(-1, |p| p.min(100) as i8)
}

/// BATTERY_STATUS as ArduPilot sends it: measured cells in `voltages` (UINT16_MAX beyond
/// them); without cell readings the pack voltage in cell 0, split over the next cells when it
/// exceeds 65.534 V; consumed charge and energy integrated by the monitor.
fn battery_status(b: &BatteryReport) -> MavMessage {
    let mut voltages = [u16::MAX; 10];
    if b.cells_mv.iter().any(|&c| c != 0) {
        for (v, &c) in voltages.iter_mut().zip(b.cells_mv.iter()) {
            if c != 0 {
                *v = c.min(u16::MAX - 1);
            }
        }
    } else {
        let mut mv = (b.voltage_v * 1000.0) as u32;
        for v in voltages.iter_mut() {
            let part = mv.min(u16::MAX as u32 - 1);
            *v = part as u16;
            mv -= part;
            if mv == 0 {
                break;
            }
        }
    }
    let charge_state = match (b.failsafe, b.healthy) {
        (Level::Critical, _) => charge_state::CRITICAL,
        (Level::Low, _) => charge_state::LOW,
        (Level::None, false) => charge_state::UNHEALTHY,
        (Level::None, true) => charge_state::OK,
    };
    let measured = b.current_a.is_some();
    MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
        current_consumed: if measured { i32s(b.consumed_mah) } else { -1 },
        // hJ = Wh x 36.
        energy_consumed: if measured { i32s(b.consumed_wh * 36.0) } else { -1 },
        temperature: i16::MAX,
        voltages,
        current_battery: centiamps(b.current_a),
        battery_function: MAV_BATTERY_FUNCTION_ALL,
        mavtype: MAV_BATTERY_TYPE_LIPO,
        battery_remaining: percent(b),
        id: 0,
        time_remaining: 0,
        charge_state,
        voltages_ext: [0; 4],
        mode: 0,
        fault_bitmask: 0,
    })
}

/// The answer to a TIMESYNC request: `tc1` = our clock in ns, `ts1` echoed.
pub fn timesync(now: Micros, ts1: i64, to: Peer) -> MavMessage {
    MavMessage::TIMESYNC(TIMESYNC_DATA {
        tc1: now.0.saturating_mul(1000).min(i64::MAX as u64) as i64,
        ts1,
        target_system: to.system_id,
        target_component: to.component_id,
    })
}

pub fn statustext(severity: u8, text: &Text) -> MavMessage {
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity,
        text: CharArray::new(text.wire()),
        id: 0,
        chunk_seq: 0,
    })
}

/// PARAM_VALUE of parameter `index` (callers pass `index < COUNT`; a larger one reports 0).
pub fn param_value(params: &Params, index: u16) -> MavMessage {
    let id = params::def(index as usize).map_or([0u8; 16], |d| d.name.wire());
    MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: params.get_index(index as usize).unwrap_or(0.0),
        param_count: COUNT as u16,
        param_index: index,
        param_id: CharArray::new(id),
        param_type: MAV_PARAM_TYPE_REAL32,
    })
}

/// Item 0 as downloaded: the vehicle's home if set, else what was uploaded as item 0, else
/// an all-zero waypoint (ArduPilot reports home the same way).
pub fn home_item(
    home: Option<Position>,
    store: &MissionStore,
    storage: &mut dyn Storage,
) -> MissionItem {
    let base = MissionItem {
        seq: 0,
        frame: frame::GLOBAL,
        command: crate::mavlink::consts::cmd::NAV_WAYPOINT,
        autocontinue: true,
        ..Default::default()
    };
    match home {
        Some(h) => MissionItem { x: h.lat_e7, y: h.lon_e7, z: h.alt_msl_m, ..base },
        None => store.read(storage, 0).unwrap_or(base),
    }
}

/// MISSION_ITEM_INT / MISSION_ITEM `$ty` (the same field names) from item `$it` addressed to
/// `$to`, with x/y given in the message's unit.
macro_rules! item_msg {
    ($ty:ident, $it:expr, $to:expr, $x:expr, $y:expr, $mt:expr) => {
        $ty {
            param1: $it.param1,
            param2: $it.param2,
            param3: $it.param3,
            param4: $it.param4,
            x: $x,
            y: $y,
            z: $it.z,
            seq: $it.seq,
            command: $it.command,
            target_system: $to.system_id,
            target_component: $to.component_id,
            frame: $it.frame,
            current: $it.current as u8,
            autocontinue: $it.autocontinue as u8,
            mission_type: $mt,
        }
    };
}

/// Item `it` of list `mission_type` as MISSION_ITEM_INT (`int`) or MISSION_ITEM.
pub fn mission_item(it: &MissionItem, to: Peer, int: bool, mission_type: u8) -> MavMessage {
    let mt = mission_type;
    if int {
        MavMessage::MISSION_ITEM_INT(item_msg!(MISSION_ITEM_INT_DATA, it, to, it.x, it.y, mt))
    } else {
        let (x, y) = (it.x as f32 * 1e-7, it.y as f32 * 1e-7);
        MavMessage::MISSION_ITEM(item_msg!(MISSION_ITEM_DATA, it, to, x, y, mt))
    }
}

/// The protocol replies that need no state beyond the reply itself; `uid` for
/// AUTOPILOT_VERSION.
pub fn reply(r: &Reply, uid: u64) -> Option<MavMessage> {
    let m = match *r {
        #[cfg(not(feature = "logs"))]
        Reply::NoLogs => MavMessage::LOG_ENTRY(Default::default()),
        Reply::CommandAck { to, command, result } => MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command,
            result,
            progress: 0,
            result_param2: 0,
            target_system: to.system_id,
            target_component: to.component_id,
        }),
        Reply::MissionAck { to, result, mission_type } => {
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: to.system_id,
                target_component: to.component_id,
                mavtype: result,
                mission_type,
                opaque_id: 0,
            })
        }
        Reply::MissionCount { to, count, mission_type } => {
            MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count,
                target_system: to.system_id,
                target_component: to.component_id,
                mission_type,
                opaque_id: 0,
            })
        }
        Reply::MissionRequest { to, seq, int: true, mission_type } => {
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: to.system_id,
                target_component: to.component_id,
                mission_type,
            })
        }
        Reply::MissionRequest { to, seq, int: false, mission_type } => {
            MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq,
                target_system: to.system_id,
                target_component: to.component_id,
                mission_type,
            })
        }
        Reply::MissionItemReached { seq } => {
            MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq })
        }
        // To every system on the link (target 0), as ArduPilot sends it.
        #[cfg(feature = "accel_cal6")]
        Reply::AccelcalPos { pos } => MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: crate::mavlink::consts::cmd::ACCELCAL_VEHICLE_POS,
            param1: pos as f32,
            ..Default::default()
        }),
        Reply::MessageInterval { message_id, interval_us } => {
            MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA { interval_us, message_id })
        }
        Reply::AutopilotVersion => MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
            capabilities: CAPABILITIES,
            flight_sw_version: flight_sw_version(),
            uid,
            middleware_sw_version: 0,
            os_sw_version: 0,
            board_version: 0,
            vendor_id: 0,
            product_id: 0,
            flight_custom_version: [0; 8],
            middleware_custom_version: [0; 8],
            os_custom_version: [0; 8],
            uid2: [0; 18],
        }),
        // Rendered by the caller (they need the parameter table, storage or telemetry).
        Reply::ParamValue { .. }
        | Reply::MissionItem { .. }
        | Reply::MissionCurrent
        | Reply::Stream(_) => return None,
    };
    Some(m)
}
