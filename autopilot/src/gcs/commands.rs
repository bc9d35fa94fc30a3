//! The command protocol: COMMAND_LONG / COMMAND_INT (and the legacy SET_MODE) decoded, checked
//! and answered with exactly one COMMAND_ACK each.
//!
//! Results: ACCEPTED when done; UNSUPPORTED for commands (or modes) this autopilot does not
//! have; DENIED for parameters out of range; FAILED / TEMPORARILY_REJECTED as the vehicle
//! decides (e.g. pre-arm checks failing, with the reason as STATUSTEXT).

use crate::flight::motor_test::MotorTestRequest;
use crate::flight::rc_map::{ChannelCal, RcMap};
use crate::mavlink::consts::{cmd, frame, mode_flag, result};
use crate::mavlink::messages::{
    COMMAND_INT_DATA, COMMAND_LONG_DATA, MANUAL_CONTROL_DATA, RC_CHANNELS_OVERRIDE_DATA,
    SET_MODE_DATA,
};
use crate::params::Params;
use crate::types::modes::FlightMode;
use crate::types::sensors::RcOverride;
use crate::types::time::Micros;

use super::host::{AccelCalibration, GcsHost, Position, VehicleCommand};
use super::link::LinkId;
use super::reply::{Peer, Reply};
use super::streams::Stream;
use super::Gcs;

/// AUTOPILOT_VERSION message id.
const AUTOPILOT_VERSION_ID: u32 = 148;
/// HOME_POSITION message id.
const HOME_POSITION_ID: u32 = 242;
/// MAV_CMD_DO_SET_MISSION_CURRENT.
const DO_SET_MISSION_CURRENT: u16 = 224;
/// SET_MODE is acknowledged as a DO_SET_MODE (ArduPilot does the same).
const SET_MODE_ACK_COMMAND: u16 = cmd::DO_SET_MODE;

/// A command from either message, in one shape. Positions: `lat_e7`/`lon_e7` from COMMAND_INT
/// x/y, or from COMMAND_LONG param5/6 in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandIn {
    pub command: u16,
    pub params: [f32; 4],
    pub lat_e7: i32,
    pub lon_e7: i32,
    /// Whether param5/param6 are valid finite numbers (COMMAND_LONG) / always for COMMAND_INT.
    pub position_valid: bool,
    pub z: f32,
    /// `MAV_FRAME` (COMMAND_INT), `None` for COMMAND_LONG.
    pub frame: Option<u8>,
    /// Raw param5/param6 as floats (message ids and other non-position uses).
    pub p5: f32,
    pub p6: f32,
}

/// Degrees to 1e-7 degrees in f32 (f64 is unreliable on the AVR); saturates, NaN -> 0.
fn deg_to_e7(deg: f32) -> i32 {
    (deg * 1e7) as i32
}

impl CommandIn {
    pub fn from_long(m: &COMMAND_LONG_DATA) -> Self {
        CommandIn {
            command: m.command,
            params: [m.param1, m.param2, m.param3, m.param4],
            lat_e7: deg_to_e7(m.param5),
            lon_e7: deg_to_e7(m.param6),
            position_valid: m.param5.is_finite() && m.param6.is_finite(),
            z: m.param7,
            frame: None,
            p5: m.param5,
            p6: m.param6,
        }
    }

    pub fn from_int(m: &COMMAND_INT_DATA) -> Self {
        CommandIn {
            command: m.command,
            params: [m.param1, m.param2, m.param3, m.param4],
            lat_e7: m.x,
            lon_e7: m.y,
            position_valid: true,
            z: m.z,
            frame: Some(m.frame),
            p5: m.x as f32,
            p6: m.y as f32,
        }
    }

    /// SET_MODE as a DO_SET_MODE.
    pub fn from_set_mode(m: &SET_MODE_DATA) -> Self {
        CommandIn {
            command: SET_MODE_ACK_COMMAND,
            params: [m.base_mode as f32, m.custom_mode as f32, 0.0, 0.0],
            lat_e7: 0,
            lon_e7: 0,
            position_valid: false,
            z: 0.0,
            frame: None,
            p5: 0.0,
            p6: 0.0,
        }
    }
}

/// What a command asks for, after the parameter checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    Vehicle(VehicleCommand),
    SetMessageInterval { stream: Stream, interval_us: i64 },
    GetMessageInterval { message_id: u32 },
    RequestMessage { message_id: u32 },
}

fn valid_lat_lon(lat_e7: i32, lon_e7: i32) -> bool {
    (-900_000_000..=900_000_000).contains(&lat_e7)
        && (-1_800_000_000..=1_800_000_000).contains(&lon_e7)
}

/// A message id from a float parameter (exact small integers only).
fn message_id(p: f32) -> Option<u32> {
    ((0.0..16_777_216.0).contains(&p) && p == (p as u32) as f32).then_some(p as u32)
}

/// PREFLIGHT_CALIBRATION param5 = 1, the six-position calibration, where it is built.
#[cfg(feature = "accel_cal6")]
fn six_position(p5: f32) -> Result<AccelCalibration, u8> {
    if p5 == cmd::CALIBRATION_ACCEL_SIX {
        Ok(AccelCalibration::SixPosition)
    } else {
        Err(result::UNSUPPORTED)
    }
}

#[cfg(not(feature = "accel_cal6"))]
fn six_position(_: f32) -> Result<AccelCalibration, u8> {
    Err(result::UNSUPPORTED)
}

/// Decodes and range-checks `c`; `Err` is the COMMAND_ACK result.
pub fn decode(c: &CommandIn) -> Result<Action, u8> {
    let [p1, p2, _p3, _p4] = c.params;
    let v = |vc| Ok(Action::Vehicle(vc));
    match c.command {
        cmd::COMPONENT_ARM_DISARM => {
            let force = p2 == cmd::ARM_FORCE_MAGIC;
            if p1 == 1.0 {
                v(VehicleCommand::Arm { force })
            } else if p1 == 0.0 {
                v(VehicleCommand::Disarm { force })
            } else {
                Err(result::DENIED)
            }
        }
        cmd::DO_SET_MODE => {
            let base = p1 as u32;
            if !p1.is_finite() || base & mode_flag::CUSTOM_MODE_ENABLED as u32 == 0 {
                return Err(result::DENIED);
            }
            if !(p2 >= 0.0 && p2 <= u32::MAX as f32) {
                return Err(result::DENIED);
            }
            match FlightMode::from_number(p2 as u32) {
                Some(mode) => v(VehicleCommand::SetMode(mode)),
                None => Err(result::UNSUPPORTED),
            }
        }
        cmd::NAV_TAKEOFF | cmd::NAV_VTOL_TAKEOFF => {
            if !(c.z.is_finite() && c.z > 0.0) {
                return Err(result::DENIED);
            }
            v(VehicleCommand::Takeoff { alt_m: c.z, vtol: c.command == cmd::NAV_VTOL_TAKEOFF })
        }
        cmd::NAV_LAND | cmd::NAV_VTOL_LAND => v(VehicleCommand::Land),
        cmd::NAV_RETURN_TO_LAUNCH => v(VehicleCommand::ReturnToLaunch),
        cmd::MISSION_START => {
            if !(p1 >= 0.0 && p1 <= u16::MAX as f32) {
                return Err(result::DENIED);
            }
            v(VehicleCommand::MissionStart { first: p1 as u16 })
        }
        DO_SET_MISSION_CURRENT => {
            if !(p1 >= 0.0 && p1 <= u16::MAX as f32) {
                return Err(result::DENIED);
            }
            v(VehicleCommand::MissionSetCurrent { seq: p1 as u16 })
        }
        cmd::DO_SET_HOME => {
            if p1 == 1.0 {
                return v(VehicleCommand::SetHome(None));
            }
            if !c.position_valid || !valid_lat_lon(c.lat_e7, c.lon_e7) || !c.z.is_finite() {
                return Err(result::DENIED);
            }
            // COMMAND_INT: the altitude must be AMSL (a relative or terrain frame would need
            // the old home or terrain data to resolve).
            if !matches!(c.frame, None | Some(frame::GLOBAL) | Some(frame::GLOBAL_INT)) {
                return Err(result::DENIED);
            }
            let pos = Position { lat_e7: c.lat_e7, lon_e7: c.lon_e7, alt_msl_m: c.z };
            v(VehicleCommand::SetHome(Some(pos)))
        }
        // param1: 0 off, 1 on, 2 the floor off (ArduPilot); anything else is refused.
        cmd::DO_FENCE_ENABLE if p1 == 0.0 || p1 == 1.0 || p1 == 2.0 => {
            v(VehicleCommand::FenceEnable { param1: p1 })
        }
        cmd::DO_FENCE_ENABLE => Err(result::DENIED),
        cmd::DO_VTOL_TRANSITION => match p1 as u8 {
            _ if p1 != 3.0 && p1 != 4.0 => Err(result::DENIED),
            state => v(VehicleCommand::Transition { to_fixed_wing: state == 4 }),
        },
        cmd::DO_CHANGE_SPEED => {
            // param1: 0 airspeed, 1 ground speed (2/3 climb/descent: not supported).
            let airspeed = match p1 as i32 {
                0 if p1 == 0.0 => true,
                1 if p1 == 1.0 => false,
                _ => return Err(result::DENIED),
            };
            if !(p2 > 0.0 && p2 <= crate::mission::validate::SPEED_MAX_M_S) {
                return Err(result::DENIED);
            }
            v(VehicleCommand::ChangeSpeed { airspeed, speed_m_s: p2 })
        }
        cmd::DO_REPOSITION => {
            if !c.position_valid || !valid_lat_lon(c.lat_e7, c.lon_e7) || !c.z.is_finite() {
                return Err(result::DENIED);
            }
            let relative = match c.frame {
                None | Some(frame::GLOBAL_RELATIVE_ALT) | Some(frame::GLOBAL_RELATIVE_ALT_INT) => {
                    true
                }
                Some(frame::GLOBAL) | Some(frame::GLOBAL_INT) => false,
                Some(_) => return Err(result::DENIED),
            };
            v(VehicleCommand::Reposition {
                lat_e7: c.lat_e7,
                lon_e7: c.lon_e7,
                alt_m: c.z,
                alt_relative: relative,
            })
        }
        // The gyro (param1 1), the baro's ground (param3 1) and param5's level (4) and
        // board-level trim (2), alone or together, as ArduPilot takes them; the compass (2),
        // radio (4), param6 and param7 forms are not built (the compass offsets come from
        // the ground station's own calibration as COMPASS_OFS_*, as with ArduPilot on the
        // APM 2.5), and a command asking for one of them is refused whole.
        cmd::PREFLIGHT_CALIBRATION => {
            let [_, _, p3, p4] = c.params;
            let (gyro, baro) = (p1 == 1.0, p3 == 1.0);
            let accel = if c.p5 == 0.0 {
                AccelCalibration::None
            } else if c.p5 == cmd::CALIBRATION_ACCEL_SIMPLE {
                AccelCalibration::Level
            } else if c.p5 == cmd::CALIBRATION_ACCEL_TRIM {
                AccelCalibration::Trim
            } else {
                six_position(c.p5)?
            };
            let others = !(gyro || p1 == 0.0) || !(baro || p3 == 0.0) || p2 != 0.0 || p4 != 0.0;
            if others
                || c.p6 != 0.0
                || c.z != 0.0
                || !(gyro || baro || accel != AccelCalibration::None)
            {
                return Err(result::UNSUPPORTED);
            }
            v(VehicleCommand::Calibrate { gyro, baro, accel })
        }
        #[cfg(feature = "accel_cal6")]
        cmd::ACCELCAL_VEHICLE_POS => v(VehicleCommand::AccelcalPlaced(Some(p1))),
        cmd::DO_MOTOR_TEST => v(VehicleCommand::MotorTest(MotorTestRequest {
            seq: p1,
            throttle_type: p2,
            value: c.params[2],
            timeout_s: c.params[3],
            count: c.p5,
        })),
        cmd::SET_MESSAGE_INTERVAL => {
            let stream = message_id(p1).and_then(Stream::from_message_id).ok_or(result::DENIED)?;
            if !p2.is_finite() || p2 < -1.0 {
                return Err(result::DENIED);
            }
            Ok(Action::SetMessageInterval { stream, interval_us: p2 as i64 })
        }
        cmd::GET_MESSAGE_INTERVAL => {
            let message_id = message_id(p1).ok_or(result::DENIED)?;
            Ok(Action::GetMessageInterval { message_id })
        }
        cmd::REQUEST_MESSAGE => {
            let message_id = message_id(p1).ok_or(result::DENIED)?;
            Ok(Action::RequestMessage { message_id })
        }
        cmd::REQUEST_AUTOPILOT_CAPABILITIES => {
            if p1 != 1.0 {
                return Err(result::DENIED);
            }
            Ok(Action::RequestMessage { message_id: AUTOPILOT_VERSION_ID })
        }
        cmd::GET_HOME_POSITION => Ok(Action::RequestMessage { message_id: HOME_POSITION_ID }),
        _ => Err(result::UNSUPPORTED),
    }
}

impl Gcs {
    // Not inlined into the dispatcher: each handler's locals then share one stack slot
    // range instead of adding up (AVR stack).
    #[inline(never)]
    pub(super) fn handle_command<H: GcsHost>(
        &mut self,
        now: Micros,
        link: LinkId,
        from: Peer,
        c: &CommandIn,
        host: &mut H,
    ) {
        let (res, extra) = match decode(c) {
            Err(r) => (r, None),
            Ok(action) => self.carry_out(now, link, action, host),
        };
        let q = &mut self.links[link as usize].queue;
        q.push(Reply::CommandAck { to: from, command: c.command, result: res });
        if let Some(r) = extra {
            q.push(r);
        }
    }

    /// Returns the COMMAND_ACK result and a message to send after it.
    fn carry_out<H: GcsHost>(
        &mut self,
        now: Micros,
        link: LinkId,
        action: Action,
        host: &mut H,
    ) -> (u8, Option<Reply>) {
        match action {
            Action::Vehicle(vc) => {
                if matches!(vc, VehicleCommand::MissionStart { .. }) && self.transfer.busy() {
                    return (result::TEMPORARILY_REJECTED, None);
                }
                if let VehicleCommand::MissionSetCurrent { seq } = vc {
                    if seq >= super::mission_transfer::reported_count(host.mission().store) {
                        return (result::DENIED, None);
                    }
                }
                match host.command(now, vc) {
                    Ok(()) => {
                        let follow = match vc {
                            VehicleCommand::MissionSetCurrent { .. } => Some(Reply::MissionCurrent),
                            _ => None,
                        };
                        // The next HEARTBEAT/EXTENDED_SYS_STATE should show the change.
                        self.telemetry_stale = true;
                        (result::ACCEPTED, follow)
                    }
                    Err(refusal) => {
                        if let Some(t) = refusal.text {
                            self.texts.push(crate::mavlink::consts::severity::WARNING, t);
                        }
                        (refusal.result, None)
                    }
                }
            }
            Action::SetMessageInterval { stream, interval_us } => {
                self.links[link as usize].schedule.set_interval_us(now, stream, interval_us);
                (result::ACCEPTED, None)
            }
            Action::GetMessageInterval { message_id } => {
                let interval_us = match Stream::from_message_id(message_id) {
                    Some(s) => {
                        self.links[link as usize].schedule.interval_us(s).map_or(-1, |us| us as i32)
                    }
                    None => 0,
                };
                let reply = Reply::MessageInterval { message_id: message_id as u16, interval_us };
                (result::ACCEPTED, Some(reply))
            }
            Action::RequestMessage { message_id } => {
                if message_id == AUTOPILOT_VERSION_ID {
                    return (result::ACCEPTED, Some(Reply::AutopilotVersion));
                }
                match Stream::from_message_id(message_id) {
                    Some(Stream::HomePosition) if self.telemetry.home.is_none() => {
                        (result::FAILED, None)
                    }
                    Some(s) => {
                        self.telemetry_stale = true;
                        (result::ACCEPTED, Some(Reply::Stream(s)))
                    }
                    None => (result::DENIED, None),
                }
            }
        }
    }
}

/// RC_CHANNELS_OVERRIDE as an override, with common.xml's meanings, which differ between the
/// two groups: channels 1-8 UINT16_MAX keep, 0 release; channels 9-18 0 and UINT16_MAX keep,
/// UINT16_MAX-1 release. Channels 17 and 18 are not read (the core has 16).
pub fn rc_from_override(m: &RC_CHANNELS_OVERRIDE_DATA) -> RcOverride {
    let raw = [
        m.chan1_raw,
        m.chan2_raw,
        m.chan3_raw,
        m.chan4_raw,
        m.chan5_raw,
        m.chan6_raw,
        m.chan7_raw,
        m.chan8_raw,
        m.chan9_raw,
        m.chan10_raw,
        m.chan11_raw,
        m.chan12_raw,
        m.chan13_raw,
        m.chan14_raw,
        m.chan15_raw,
        m.chan16_raw,
    ];
    let mut o = RcOverride::NONE;
    for (i, (&v, slot)) in raw.iter().zip(o.channels_us.iter_mut()).enumerate() {
        *slot = match (i < 8, v) {
            (_, u16::MAX) => RcOverride::KEEP,
            (true, 0) => RcOverride::RELEASE,
            (false, 0) => RcOverride::KEEP,
            (false, 0xFFFE) => RcOverride::RELEASE,
            (_, v) => v,
        };
    }
    o
}

/// MANUAL_CONTROL as an override of the stick channels (RCMAP_*), as ArduPlane maps it
/// (`GCS_MAVLINK_Plane::handle_manual_control_axes`): y roll and r yaw -1000..1000 and z
/// throttle 0..1000 over each channel's RCn_MIN..RCn_MAX, x pitch reversed (stick forward =
/// nose down = low pulse). An axis at INT16_MAX (unused) releases its channel to the
/// receiver, as ArduPilot's override value 0. Axes beyond their range are clamped to it
/// (ArduPilot passes them on).
pub fn rc_from_manual(m: &MANUAL_CONTROL_DATA, p: &Params) -> RcOverride {
    let map = RcMap::of(p);
    // ArduPilot's `manual_override`: min + (max - min) * (value + offset) / scaler.
    let axis = |v: i16, reversed: bool, ch: usize, offset: i32, scaler: i32, lowest: i32| {
        if v == i16::MAX {
            return RcOverride::RELEASE;
        }
        let v = if reversed { -(v as i32) } else { v as i32 }.clamp(lowest, 1000);
        let c = ChannelCal::of(p, ch);
        (c.min_us + (c.max_us - c.min_us) * (v + offset) as f32 / scaler as f32 + 0.5) as u16
    };
    let mut o = RcOverride::NONE;
    o.channels_us[map.roll] = axis(m.y, false, map.roll, 1000, 2000, -1000);
    o.channels_us[map.pitch] = axis(m.x, true, map.pitch, 1000, 2000, -1000);
    o.channels_us[map.throttle] = axis(m.z, false, map.throttle, 0, 1000, 0);
    o.channels_us[map.yaw] = axis(m.r, false, map.yaw, 1000, 2000, -1000);
    o
}
