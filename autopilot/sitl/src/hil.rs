//! The plant link's messages (PX4-style HIL over UDP), translated to and from the core's types.
//!
//! plant -> autopilot: `HIL_SENSOR` (IMU, mag, baro, differential pressure), `HIL_GPS`,
//! `HIL_STATE_QUATERNION` (ground truth: logs and tests only, never fed to the core),
//! `BATTERY_STATUS` (the power module: cell voltages, current), optional `HIL_RC_INPUTS_RAW`. autopilot -> plant: `HIL_ACTUATOR_CONTROLS`, `controls` in
//! the wire order of [`pacflyer_autopilot::actuators`], `flags` = LOCKSTEP in lockstep mode.
//!
//! Unit conversions (MAVLink common.xml): pressures hPa -> Pa, velocities cm/s -> m/s, GPS
//! `eph`/`epv` are taken as accuracy in cm (PX4's simulators use them so; common.xml calls them
//! "DOP x 100", which for a simulator without satellite geometry is the same number).

use ::mavlink::dialects::common::{
    HilActuatorControlsFlags, HilSensorUpdatedFlags, MavMessage, MavModeFlag,
    HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_RC_INPUTS_RAW_DATA, HIL_SENSOR_DATA,
    HIL_STATE_QUATERNION_DATA,
};
use ::mavlink::{MavHeader, MavlinkVersion, Message};

use crate::framing::{common_crc_extra, Chunk, FrameSplitter, STX_V1, STX_V2};
use pacflyer_autopilot::actuators::{ActuatorCommands, CHANNELS};
use pacflyer_autopilot::sensors::{
    AirspeedSample, BaroSample, BatterySample, GpsFix, GpsFixType, ImuSample, MagSample, RcInput,
};
use pacflyer_plant::server::link::{append_data, x25_crc};

/// One `HIL_SENSOR`: the samples it marks as updated (all of them if it marks none, as some
/// simulators leave `fields_updated` zero).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorSet {
    pub imu: Option<ImuSample>,
    pub mag: Option<MagSample>,
    pub baro: Option<BaroSample>,
    pub airspeed: Option<AirspeedSample>,
}

/// Ground truth from `HIL_STATE_QUATERNION`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Truth {
    /// Attitude quaternion w, x, y, z (body FRD to NED).
    pub q: [f32; 4],
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_m: f32,
    pub vel_ned_m_s: [f32; 3],
    pub true_airspeed_m_s: f32,
}

/// A decoded plant message and its simulation time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantMsg {
    Sensors(SensorSet),
    Gps(GpsFix),
    Truth(Truth),
    Rc(RcInput),
    Battery(BatterySample),
}

/// Decodes plant datagrams; counts what it could not use.
pub struct HilDecoder {
    splitter: FrameSplitter,
    /// Frames that failed CRC, were not HIL messages, or did not parse.
    pub rejected: u64,
}

impl Default for HilDecoder {
    fn default() -> Self {
        Self { splitter: FrameSplitter::new(common_crc_extra), rejected: 0 }
    }
}

impl HilDecoder {
    /// Decode one datagram into `(time_us, msg)` pairs, in order.
    pub fn decode(&mut self, datagram: &[u8], out: &mut Vec<(u64, PlantMsg)>) {
        let start = out.len();
        if decode_plant_datagram(datagram, out) {
            return;
        }
        out.truncate(start);
        self.decode_general(datagram, out);
    }

    /// Any datagram: frames found by the splitter, parsed by the dialect.
    fn decode_general(&mut self, datagram: &[u8], out: &mut Vec<(u64, PlantMsg)>) {
        let mut rejected = 0;
        let mut take = |c: Chunk<'_>| match c {
            Chunk::Frame(f) => match parse_frame(f).and_then(to_plant_msg) {
                Some(m) => out.push(m),
                None => rejected += 1,
            },
            Chunk::Junk(_) => rejected += 1,
        };
        self.splitter.push(datagram, &mut take);
        self.splitter.flush(&mut take);
        self.rejected += rejected;
    }
}

/// The datagram as the plant sends it: unsigned MAVLink 2 frames back to back, each a plant
/// message with a good checksum. Decodes each frame by its message type directly (no frame
/// search, no copy into the splitter's buffer, no dialect-wide `match`), the per-step cost the
/// shell pays before the core can run; false for anything else, which the general path then
/// decodes (and counts) from the start, so both give the same messages.
fn decode_plant_datagram(d: &[u8], out: &mut Vec<(u64, PlantMsg)>) -> bool {
    use ::mavlink::dialects::common::{
        BATTERY_STATUS_DATA as Bat, HIL_GPS_DATA as Gps, HIL_RC_INPUTS_RAW_DATA as Rc,
        HIL_SENSOR_DATA as Sensor, HIL_STATE_QUATERNION_DATA as State,
    };
    use ::mavlink::{MavlinkVersion::V2, MessageData};
    let mut rest = d;
    while !rest.is_empty() {
        let Some(head) = rest.get(..10) else { return false };
        let end = 10 + head[1] as usize;
        if head[0] != STX_V2 || head[2] != 0 || rest.len() < end + 2 {
            return false;
        }
        let id = u32::from_le_bytes([head[7], head[8], head[9], 0]);
        let extra = match id {
            Sensor::ID => Sensor::EXTRA_CRC,
            Gps::ID => Gps::EXTRA_CRC,
            State::ID => State::EXTRA_CRC,
            Bat::ID => Bat::EXTRA_CRC,
            Rc::ID => Rc::EXTRA_CRC,
            _ => return false,
        };
        if x25_crc(&rest[1..end], extra) != u16::from_le_bytes([rest[end], rest[end + 1]]) {
            return false;
        }
        let p = &rest[10..end];
        let m = match id {
            Sensor::ID => Sensor::deser(V2, p).map(|s| sensor_msg(&s)),
            Gps::ID => Gps::deser(V2, p).map(|g| gps_msg(&g)),
            State::ID => State::deser(V2, p).map(|t| truth_msg(&t)),
            Bat::ID => Bat::deser(V2, p).map(|b| (0, PlantMsg::Battery(battery_sample(&b)))),
            _ => Rc::deser(V2, p).map(|r| rc_msg(&r)),
        };
        let Ok(m) = m else { return false };
        out.push(m);
        rest = &rest[end + 2..];
    }
    true
}

/// Parse a whole, CRC-checked frame with the `common` dialect.
pub fn parse_frame(f: &[u8]) -> Option<MavMessage> {
    let (version, hdr) =
        if f[0] == STX_V1 { (MavlinkVersion::V1, 6) } else { (MavlinkVersion::V2, 10) };
    let id = crate::framing::message_id(f)?;
    let len = *f.get(1)? as usize;
    MavMessage::parse(version, id, f.get(hdr..hdr + len)?).ok()
}

fn to_plant_msg(m: MavMessage) -> Option<(u64, PlantMsg)> {
    Some(match m {
        MavMessage::HIL_SENSOR(s) => sensor_msg(&s),
        MavMessage::HIL_GPS(g) => gps_msg(&g),
        MavMessage::HIL_STATE_QUATERNION(t) => truth_msg(&t),
        // BATTERY_STATUS carries no time: it belongs to the step whose HIL_SENSOR follows,
        // and the loop clamps time 0 to its clock.
        MavMessage::BATTERY_STATUS(b) => (0, PlantMsg::Battery(battery_sample(&b))),
        MavMessage::HIL_RC_INPUTS_RAW(r) => rc_msg(&r),
        _ => return None,
    })
}

fn sensor_msg(s: &HIL_SENSOR_DATA) -> (u64, PlantMsg) {
    let u = s.fields_updated;
    let all = u.is_empty();
    let has = |f: HilSensorUpdatedFlags| all || u.intersects(f);
    use HilSensorUpdatedFlags as F;
    let set = SensorSet {
        imu: has(F::HIL_SENSOR_UPDATED_XACC | F::HIL_SENSOR_UPDATED_XGYRO).then_some(ImuSample {
            accel_m_s2: [s.xacc, s.yacc, s.zacc],
            gyro_rad_s: [s.xgyro, s.ygyro, s.zgyro],
        }),
        mag: has(F::HIL_SENSOR_UPDATED_XMAG)
            .then_some(MagSample { field_gauss: [s.xmag, s.ymag, s.zmag] }),
        baro: has(F::HIL_SENSOR_UPDATED_ABS_PRESSURE).then_some(BaroSample {
            pressure_pa: s.abs_pressure * 100.0,
            temperature_c: s.temperature,
        }),
        airspeed: has(F::HIL_SENSOR_UPDATED_DIFF_PRESSURE).then_some(AirspeedSample {
            diff_pressure_pa: s.diff_pressure * 100.0,
            temperature_c: s.temperature,
        }),
    };
    (s.time_usec, PlantMsg::Sensors(set))
}

fn gps_msg(g: &HIL_GPS_DATA) -> (u64, PlantMsg) {
    let fix = match g.fix_type {
        0 | 1 => GpsFixType::NoFix,
        2 => GpsFixType::Fix2d,
        _ => GpsFixType::Fix3d,
    };
    let acc = |cm: u16| if cm == u16::MAX { f32::INFINITY } else { cm as f32 * 0.01 };
    (
        g.time_usec,
        PlantMsg::Gps(GpsFix {
            fix,
            lat_e7: g.lat,
            lon_e7: g.lon,
            alt_msl_mm: g.alt,
            vel_ned_m_s: [g.vn as f32 * 0.01, g.ve as f32 * 0.01, g.vd as f32 * 0.01],
            h_acc_m: acc(g.eph),
            v_acc_m: acc(g.epv),
            satellites: g.satellites_visible,
        }),
    )
}

fn truth_msg(t: &HIL_STATE_QUATERNION_DATA) -> (u64, PlantMsg) {
    (
        t.time_usec,
        PlantMsg::Truth(Truth {
            q: t.attitude_quaternion,
            lat_e7: t.lat,
            lon_e7: t.lon,
            alt_msl_m: t.alt as f32 * 1e-3,
            vel_ned_m_s: [t.vx as f32 * 0.01, t.vy as f32 * 0.01, t.vz as f32 * 0.01],
            true_airspeed_m_s: t.true_airspeed as f32 * 0.01,
        }),
    )
}

fn rc_msg(r: &HIL_RC_INPUTS_RAW_DATA) -> (u64, PlantMsg) {
    let ch = [
        r.chan1_raw,
        r.chan2_raw,
        r.chan3_raw,
        r.chan4_raw,
        r.chan5_raw,
        r.chan6_raw,
        r.chan7_raw,
        r.chan8_raw,
        r.chan9_raw,
        r.chan10_raw,
        r.chan11_raw,
        r.chan12_raw,
    ];
    let mut rc = RcInput::default();
    rc.channels_us[..12].copy_from_slice(&ch);
    // Trailing zero channels are absent (the message has no channel count).
    rc.count = ch.iter().rposition(|&c| c != 0).map_or(0, |i| i as u8 + 1);
    (r.time_usec, PlantMsg::Rc(rc))
}

/// BATTERY_STATUS (common.xml units: cell mV, UINT16_MAX = no cell; cA, -1 = not measured)
/// as a monitor sample: the pack voltage is the sum of the cells.
fn battery_sample(b: &::mavlink::dialects::common::BATTERY_STATUS_DATA) -> BatterySample {
    let mut s = BatterySample::default();
    let mut mv = 0u32;
    for (i, &c) in b.voltages.iter().enumerate().filter(|(_, &c)| c != u16::MAX) {
        mv += c as u32;
        if let Some(slot) = s.cells_mv.get_mut(i) {
            *slot = c;
        }
    }
    s.voltage_v = mv as f32 * 1e-3;
    s.current_a = (b.current_battery != -1).then_some(b.current_battery as f32 * 0.01);
    s
}

/// Encodes `HIL_ACTUATOR_CONTROLS` with its own sequence counter.
pub struct HilEncoder {
    header: MavHeader,
}

impl HilEncoder {
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Self { header: MavHeader { system_id: system_id as u32, component_id, sequence: 0 } }
    }

    /// One `HIL_ACTUATOR_CONTROLS` frame for core time `time_us`, into `out` (cleared first).
    pub fn actuators(
        &mut self,
        time_us: u64,
        cmds: &ActuatorCommands,
        armed: bool,
        lockstep: bool,
        out: &mut Vec<u8>,
    ) {
        let mut controls = [0.0f32; 16];
        controls[..CHANNELS].copy_from_slice(&cmds.0);
        let msg = HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: time_us,
            flags: if lockstep {
                HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
            } else {
                HilActuatorControlsFlags::empty()
            },
            controls,
            mode: if armed {
                MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED | MavModeFlag::MAV_MODE_FLAG_HIL_ENABLED
            } else {
                MavModeFlag::MAV_MODE_FLAG_HIL_ENABLED
            },
        };
        // The plant's encoder: the frame `mavlink::write_versioned_msg` writes, with a faster
        // checksum.
        out.clear();
        append_data(out, self.header, &msg);
        self.header.sequence = self.header.sequence.wrapping_add(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(msg: &MavMessage) -> Vec<u8> {
        let mut v = Vec::new();
        ::mavlink::write_versioned_msg(&mut v, MavlinkVersion::V2, MavHeader::default(), msg)
            .unwrap();
        v
    }

    #[test]
    fn sensor_and_gps_units_are_converted() {
        let s = MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
            time_usec: 1234,
            zacc: -9.81,
            xgyro: 0.1,
            abs_pressure: 1013.25,
            diff_pressure: 0.5,
            temperature: 20.0,
            fields_updated: HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_XACC
                | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_ABS_PRESSURE,
            ..Default::default()
        });
        let g = MavMessage::HIL_GPS(HIL_GPS_DATA {
            time_usec: 2000,
            lat: 473_977_419,
            alt: 488_000,
            eph: 150,
            vn: 120,
            vd: -50,
            fix_type: 3,
            satellites_visible: 10,
            ..Default::default()
        });
        let mut datagram = frame(&s);
        datagram.extend(frame(&g));
        datagram.extend([0xFD, 0x09]); // a truncated tail is counted, not fatal
        let mut d = HilDecoder::default();
        let mut out = Vec::new();
        d.decode(&datagram, &mut out);
        assert_eq!(out.len(), 2);
        let (t, PlantMsg::Sensors(set)) = out[0] else { panic!("{:?}", out[0]) };
        assert_eq!(t, 1234);
        assert_eq!(set.imu.unwrap().accel_m_s2[2], -9.81);
        assert!((set.baro.unwrap().pressure_pa - 101_325.0).abs() < 0.01);
        assert!(set.mag.is_none() && set.airspeed.is_none());
        let (t, PlantMsg::Gps(fix)) = out[1] else { panic!() };
        assert_eq!(t, 2000);
        assert_eq!(fix.fix, GpsFixType::Fix3d);
        assert_eq!((fix.lat_e7, fix.alt_msl_mm), (473_977_419, 488_000));
        assert!((fix.h_acc_m - 1.5).abs() < 1e-6);
        assert!((fix.vel_ned_m_s[0] - 1.2).abs() < 1e-6 && (fix.vel_ned_m_s[2] + 0.5).abs() < 1e-6);
        assert_eq!(d.rejected, 1);
    }

    #[test]
    fn a_plant_datagram_decodes_by_type_as_the_general_path_does() {
        use ::mavlink::dialects::common::{
            BATTERY_STATUS_DATA, HIL_RC_INPUTS_RAW_DATA, HIL_STATE_QUATERNION_DATA,
        };
        use pacflyer_plant::server::link::append_frame;
        let msgs = [
            MavMessage::HIL_GPS(HIL_GPS_DATA {
                time_usec: 10_000,
                lat: 473_977_419,
                lon: 85_455_943,
                alt: 488_000,
                eph: 120,
                epv: u16::MAX,
                vn: -30,
                fix_type: 3,
                satellites_visible: 9,
                ..Default::default()
            }),
            MavMessage::HIL_STATE_QUATERNION(HIL_STATE_QUATERNION_DATA {
                time_usec: 10_000,
                attitude_quaternion: [1.0, 0.0, 0.01, 0.0],
                alt: 508_000,
                vz: -120,
                true_airspeed: 310,
                ..Default::default()
            }),
            MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                voltages: [4100, 4100, 4100, 4100, u16::MAX, 0, 0, 0, 0, 0],
                current_battery: 2_550,
                ..Default::default()
            }),
            MavMessage::HIL_RC_INPUTS_RAW(HIL_RC_INPUTS_RAW_DATA {
                time_usec: 10_000,
                chan1_raw: 1500,
                chan3_raw: 1100,
                chan8_raw: 1800,
                ..Default::default()
            }),
            MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
                time_usec: 10_000,
                zacc: -9.8,
                ygyro: 0.02,
                abs_pressure: 954.6,
                temperature: 12.0,
                fields_updated: HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_XACC
                    | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_ABS_PRESSURE,
                ..Default::default()
            }),
        ];
        let mut datagram = Vec::new();
        for (i, m) in msgs.iter().enumerate() {
            let h = MavHeader { system_id: 1, component_id: 200, sequence: i as u8 };
            append_frame(&mut datagram, h, m);
        }
        let (mut fast, mut general) = (Vec::new(), Vec::new());
        assert!(decode_plant_datagram(&datagram, &mut fast));
        let mut d = HilDecoder::default();
        d.decode_general(&datagram, &mut general);
        assert_eq!(fast.len(), 5);
        assert_eq!(fast, general);
        assert_eq!(d.rejected, 0);
        // Anything else (here a bad checksum in the last frame) takes the general path, which
        // keeps the good frames and counts the bad one as two pieces of junk (its start byte,
        // then the rest, given up at the datagram's end).
        let last = datagram.len() - 1;
        datagram[last] ^= 1;
        let mut out = Vec::new();
        assert!(!decode_plant_datagram(&datagram, &mut out));
        out.clear();
        d.decode(&datagram, &mut out);
        assert_eq!((out.len(), d.rejected), (4, 2));
        assert_eq!(out[..], general[..4]);
    }

    #[test]
    fn actuator_frame_round_trips() {
        let mut e = HilEncoder::new(1, 1);
        let mut cmds = ActuatorCommands::SAFE;
        cmds.0[pacflyer_autopilot::actuators::FRONT_TILT] = 0.25;
        let mut f = Vec::new();
        e.actuators(5_000, &cmds, true, true, &mut f);
        let MavMessage::HIL_ACTUATOR_CONTROLS(a) = parse_frame(&f).unwrap() else { panic!() };
        assert_eq!(a.time_usec, 5_000);
        assert_eq!(a.controls[4], 0.25);
        assert!(a.flags.contains(HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP));
        assert!(a.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
        let mut f2 = Vec::new();
        e.actuators(6_000, &cmds, false, false, &mut f2);
        assert_eq!(f2[4], 1, "sequence advances");
        // Byte for byte what the mavlink crate writes, checksum included.
        let MavMessage::HIL_ACTUATOR_CONTROLS(a2) = parse_frame(&f2).unwrap() else { panic!() };
        let h = MavHeader { system_id: 1, component_id: 1, sequence: 1 };
        let mut want = Vec::new();
        ::mavlink::write_versioned_msg(
            &mut want,
            MavlinkVersion::V2,
            h,
            &MavMessage::HIL_ACTUATOR_CONTROLS(a2),
        )
        .unwrap();
        assert_eq!(f2, want);
    }
}
