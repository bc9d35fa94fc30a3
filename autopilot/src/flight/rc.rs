//! Pilot input from RC channels (which channel is which stick and its pulse range:
//! [`super::rc_map`]), the ground station's overrides on top of the receiver, the flight-mode
//! switch and RC loss detection. Without any RC the sticks read neutral and the throttle
//! centre (hold).
//!
//! Two sources, merged per channel as ArduPilot's `RC_Channels` does: the receiver (the board's
//! PPM frames, the SITL's simulated receiver) and overrides (RC_CHANNELS_OVERRIDE and
//! MANUAL_CONTROL, decoded by `gcs::commands` to an [`RcOverride`]). A channel reads its
//! override while one is set and younger than RC_OVERRIDE_TIME, else the receiver's last valid
//! frame if that is younger than FS_SHORT_TIMEOUT. Each arriving frame or override message
//! forms the merged frame; it counts as valid RC (what the failsafe timers and the sticks
//! use) when the four stick channels all have a value and the throttle channel is not below
//! THR_FS_VALUE.

use super::rc_map::{ChannelCal, RcMap, ThrottleStick};
use crate::params::{ParamId as P, Params};
use crate::types::sensors::{RcInput, RcOverride};
use crate::types::time::Micros;

/// Normalised sticks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sticks {
    /// -1..1, right positive.
    pub roll: f32,
    /// -1..1, pulled back (nose up) positive: PWM high = nose up, as ArduPilot.
    pub pitch: f32,
    /// 0..1.
    pub throttle: f32,
    /// -1..1, yaw right positive.
    pub yaw: f32,
    /// Throttle as a climb demand about the centre, -1..1 with dead zone.
    pub climb: f32,
}

/// Channels the core reads (as [`RcInput`]).
const CHANNELS: usize = 16;

/// Throttle stick position below which it counts as low (1100 us on a 1000-2000 us radio).
const THROTTLE_LOW: f32 = 0.1;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RcState {
    /// The receiver's last valid frame and when it came.
    receiver: RcInput,
    receiver_at: Option<Micros>,
    /// Overrides per channel in us (0: none) and when each was set, boot milliseconds
    /// (`u32`: half the SRAM of `Micros`; wraps after 49 days).
    override_us: [u16; CHANNELS],
    override_ms: [u32; CHANNELS],
    /// The last valid merged frame.
    last: RcInput,
    last_valid_at: Option<Micros>,
    mode_switch: ModeSwitch,
    pub short_failsafe: bool,
    pub long_failsafe: bool,
}

impl RcState {
    /// A receiver frame; the new flight-mode switch position if the switch moved. A frame
    /// whose throttle is below THR_FS_VALUE is the receiver's own failsafe signal: the
    /// receiver's channels are not used from then on.
    pub fn handle(&mut self, now: Micros, rc: &RcInput, p: &Params) -> Option<u8> {
        let thr = RcMap::of(p).throttle;
        if rc.count >= 4 && rc.channels_us[thr] as f32 >= p.get(P::THR_FS_VALUE) {
            self.receiver = *rc;
            self.receiver_at = Some(now);
        } else {
            self.receiver_at = None;
        }
        self.merge(now, p)
    }

    /// A ground station's override, per channel: set, release or keep; the new flight-mode
    /// switch position if the switch moved.
    pub fn handle_override(&mut self, now: Micros, o: &RcOverride, p: &Params) -> Option<u8> {
        let ms = now.as_boot_ms();
        for (i, &v) in o.channels_us.iter().enumerate() {
            match v {
                RcOverride::KEEP => {}
                RcOverride::RELEASE => self.override_us[i] = 0,
                v => {
                    self.override_us[i] = v;
                    self.override_ms[i] = ms;
                }
            }
        }
        self.merge(now, p)
    }

    /// Whether channel `i`'s override is in force now (ArduPilot `RC_Channel::has_override`).
    fn override_active(&self, i: usize, now: Micros, p: &Params) -> bool {
        let timeout_s = p.get(P::RC_OVERRIDE_TIME);
        if self.override_us[i] == 0 || timeout_s == 0.0 {
            return false;
        }
        timeout_s < 0.0
            || (now.as_boot_ms().wrapping_sub(self.override_ms[i]) as f32) < timeout_s * 1000.0
    }

    /// Forms the merged frame; the new flight-mode switch position if it moved.
    fn merge(&mut self, now: Micros, p: &Params) -> Option<u8> {
        let rx = self.receiver_at.is_some_and(|t| now.secs_since(t) < p.get(P::FS_SHORT_TIMEOUT));
        let mut m = RcInput::default();
        if rx {
            m = self.receiver;
        }
        for i in 0..CHANNELS {
            if self.override_active(i, now, p) {
                m.channels_us[i] = self.override_us[i];
                m.count = m.count.max(i as u8 + 1);
            }
        }
        let map = RcMap::of(p);
        let sticks_set =
            map.sticks().iter().all(|&i| i < m.count as usize && m.channels_us[i] != 0);
        if !sticks_set || (m.channels_us[map.throttle] as f32) < p.get(P::THR_FS_VALUE) {
            return None;
        }
        let resumed = !self.healthy(now, p);
        self.last = m;
        self.last_valid_at = Some(now);
        let ch = p.get(P::FLTMODE_CH) as usize;
        let pulse = if (1..=m.count as usize).contains(&ch) { m.channels_us[ch - 1] } else { 0 };
        self.mode_switch.update(pulse, resumed)
    }

    /// The last valid RC input (for the RC_CHANNELS telemetry).
    pub fn last_input(&self) -> Option<RcInput> {
        self.last_valid_at.map(|_| self.last)
    }

    /// Ever had valid RC.
    pub fn seen(&self) -> bool {
        self.last_valid_at.is_some()
    }

    /// Valid RC within the short failsafe timeout.
    pub fn healthy(&self, now: Micros, p: &Params) -> bool {
        self.healthy_within(now, p.get(P::FS_SHORT_TIMEOUT))
    }

    pub fn healthy_within(&self, now: Micros, timeout_s: f32) -> bool {
        self.last_valid_at.is_some_and(|t| now.secs_since(t) < timeout_s)
    }

    /// Update the failsafe flags; returns true on the rising edge of the long failsafe.
    pub fn check_failsafe(&mut self, now: Micros, p: &Params) -> bool {
        let Some(t) = self.last_valid_at else {
            self.short_failsafe = false;
            self.long_failsafe = false;
            return false;
        };
        let lost_s = now.secs_since(t);
        self.short_failsafe = lost_s >= p.get(P::FS_SHORT_TIMEOUT);
        let was = self.long_failsafe;
        self.long_failsafe = lost_s >= p.get(P::FS_LONG_TIMEOUT);
        self.long_failsafe && !was
    }

    /// Sticks now: neutral (throttle centre) without healthy RC.
    pub fn sticks(&self, now: Micros, p: &Params) -> Sticks {
        if !self.healthy(now, p) {
            return Sticks { throttle: 0.5, ..Sticks::default() };
        }
        let dz = p.get(P::RC_DEADZONE);
        let map = RcMap::of(p);
        let c = &self.last.channels_us;
        let thr = ChannelCal::of(p, map.throttle);
        let stick = |i: usize| ChannelCal::of(p, i).bipolar(c[i], dz);
        Sticks {
            roll: stick(map.roll),
            pitch: stick(map.pitch),
            throttle: thr.unipolar(c[map.throttle]),
            yaw: stick(map.yaw),
            climb: thr.centred(c[map.throttle], dz),
        }
    }

    /// Throttle stick in the bottom tenth of its range (pre-arm, auto-disarm), or no healthy
    /// RC at all.
    pub fn throttle_low(&self, now: Micros, fs_short_s: f32, t: &ThrottleStick) -> bool {
        !self.healthy_within(now, fs_short_s)
            || t.cal.unipolar(self.last.channels_us[t.channel]) < THROTTLE_LOW
    }
}

/// The flight-mode switch: six positions over the pulse width, as ArduPlane's `readSwitch`
/// (up to 1230, 1360, 1490, 1620, 1749 us, above; below 900 or from 2200 us: no reading).
/// A new position acts once it reads the same twice in a row (ArduPlane's debounce). Unlike
/// ArduPlane, which applies the position of the first frame, the position at the first
/// valid frame, and again when RC comes back after a loss, is only noted: switching a
/// transmitter on, or RC returning, keeps the boot mode or the failsafe's mode until the
/// pilot moves the switch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct ModeSwitch {
    /// The position acted on or noted (`None`: not yet read).
    position: Option<u8>,
    /// A new position seen once.
    pending: Option<u8>,
}

impl ModeSwitch {
    /// Position 0-5 of a pulse width, `None` outside the switch's range.
    fn position_of(pulse_us: u16) -> Option<u8> {
        if pulse_us <= 900 || pulse_us >= 2200 {
            return None;
        }
        let bands = [1230, 1360, 1490, 1620, 1749];
        Some(bands.iter().position(|&b| pulse_us <= b).unwrap_or(5) as u8)
    }

    /// The position to act on now, if the switch moved.
    fn update(&mut self, pulse_us: u16, resumed: bool) -> Option<u8> {
        let pos = Self::position_of(pulse_us)?;
        if resumed || self.position.is_none() {
            self.position = Some(pos);
            self.pending = None;
            return None;
        }
        if self.position == Some(pos) {
            self.pending = None;
            return None;
        }
        if self.pending != Some(pos) {
            self.pending = Some(pos);
            return None;
        }
        self.position = Some(pos);
        self.pending = None;
        Some(pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rc(ch: [u16; 4]) -> RcInput {
        let mut r = RcInput { count: 8, ..RcInput::default() };
        r.channels_us[..4].copy_from_slice(&ch);
        r
    }

    /// The SITL receiver's idle frame: sticks centred, throttle low, channels 5 and 8 high.
    fn receiver() -> RcInput {
        let mut r = RcInput { count: 8, ..RcInput::default() };
        r.channels_us[..8].copy_from_slice(&[1500, 1500, 1000, 1500, 1800, 1000, 1000, 1800]);
        r
    }

    fn set(pairs: &[(usize, u16)]) -> RcOverride {
        let mut o = RcOverride::NONE;
        for &(ch, v) in pairs {
            o.channels_us[ch - 1] = v;
        }
        o
    }

    fn ms(t: u64) -> Micros {
        Micros(t * 1000)
    }

    #[test]
    fn an_override_of_one_channel_leaves_the_others_to_the_receiver() {
        let p = Params::defaults();
        let mut s = RcState::default();
        s.handle(ms(0), &receiver(), &p);
        // MAVProxy's `rc 3 1800`: channel 3 set, every other channel 0 (released).
        let mut o = set(&[(3, 1800)]);
        for (i, c) in o.channels_us.iter_mut().enumerate() {
            if i != 2 {
                *c = RcOverride::RELEASE;
            }
        }
        s.handle_override(ms(10), &o, &p);
        let rc = s.last_input().unwrap();
        assert_eq!(&rc.channels_us[..8], &[1500, 1500, 1800, 1500, 1800, 1000, 1000, 1800]);
        assert!(s.sticks(ms(10), &p).climb > 0.5);
        // The receiver's next frame keeps the override in force.
        s.handle(ms(20), &receiver(), &p);
        assert_eq!(s.last_input().unwrap().channels_us[2], 1800);
        // Released: the receiver's throttle again.
        s.handle_override(ms(30), &set(&[(3, RcOverride::RELEASE)]), &p);
        assert_eq!(s.last_input().unwrap().channels_us[2], 1000);
    }

    #[test]
    fn keep_leaves_an_override_and_overrides_lapse_after_rc_override_time() {
        let p = Params::defaults();
        let mut s = RcState::default();
        s.handle(ms(0), &receiver(), &p);
        s.handle_override(ms(0), &set(&[(1, 1700), (3, 1600)]), &p);
        // A later message keeps channel 1 (UINT16_MAX) and sets channel 2.
        s.handle(ms(2000), &receiver(), &p);
        s.handle_override(ms(2000), &set(&[(2, 1300)]), &p);
        let c = s.last_input().unwrap().channels_us;
        assert_eq!(&c[..3], &[1700, 1300, 1600]);
        // RC_OVERRIDE_TIME 3 s after each was set: 1 and 3 lapse at 3 s, 2 at 5 s.
        s.handle(ms(3100), &receiver(), &p);
        assert_eq!(&s.last_input().unwrap().channels_us[..3], &[1500, 1300, 1000]);
        s.handle(ms(5100), &receiver(), &p);
        assert_eq!(&s.last_input().unwrap().channels_us[..3], &[1500, 1500, 1000]);
    }

    #[test]
    fn rc_override_time_zero_ignores_overrides_and_minus_one_never_lapses() {
        let mut p = Params::defaults();
        p.set(P::RC_OVERRIDE_TIME, 0.0).unwrap();
        let mut s = RcState::default();
        s.handle(ms(0), &receiver(), &p);
        s.handle_override(ms(0), &set(&[(3, 1800)]), &p);
        assert_eq!(s.last_input().unwrap().channels_us[2], 1000);
        p.set(P::RC_OVERRIDE_TIME, -1.0).unwrap();
        s.handle_override(ms(0), &set(&[(3, 1800)]), &p);
        s.handle(ms(600_000), &receiver(), &p);
        assert_eq!(s.last_input().unwrap().channels_us[2], 1800);
    }

    #[test]
    fn without_a_receiver_an_override_must_give_all_four_sticks() {
        let p = Params::defaults();
        let mut s = RcState::default();
        s.handle_override(ms(0), &set(&[(3, 1500)]), &p);
        assert!(!s.seen(), "roll, pitch and yaw released to a receiver that is not there");
        s.handle_override(ms(10), &set(&[(1, 1500), (2, 1500), (4, 1500)]), &p);
        assert!(s.healthy(ms(10), &p));
        assert_eq!(s.last_input().unwrap().count, 4);
        // The overrides stop: RC loss after FS_SHORT_TIMEOUT, as with a receiver.
        s.check_failsafe(ms(1600), &p);
        assert!(s.short_failsafe);
    }

    #[test]
    fn a_receiver_in_failsafe_is_not_used_and_a_stale_one_not_merged() {
        let p = Params::defaults();
        let mut s = RcState::default();
        s.handle(ms(0), &receiver(), &p);
        let mut fs = receiver();
        fs.channels_us[2] = 900;
        // The receiver's failsafe throttle from 100 ms on: no valid frame after 0.
        for t in (100..2000).step_by(20) {
            s.handle(ms(t), &fs, &p);
        }
        s.check_failsafe(ms(2000), &p);
        assert!(s.short_failsafe);
        // An override of all sticks alone keeps RC valid; the failed receiver adds nothing.
        s.handle_override(ms(2000), &set(&[(1, 1500), (2, 1500), (3, 1500), (4, 1500)]), &p);
        assert_eq!(s.last_input().unwrap().count, 4);
    }

    #[test]
    fn the_mode_switch_acts_when_moved_and_debounced() {
        let p = Params::defaults();
        let mut s = RcState::default();
        let at = |ch8: u16| {
            let mut r = receiver();
            r.channels_us[7] = ch8;
            r
        };
        // The position at the first frame is noted, not acted on.
        assert_eq!(s.handle(ms(0), &at(1800), &p), None);
        assert_eq!(s.handle(ms(20), &at(1800), &p), None);
        // Moved: acts on the second frame in the new position.
        assert_eq!(s.handle(ms(40), &at(1100), &p), None);
        assert_eq!(s.handle(ms(60), &at(1100), &p), Some(0));
        assert_eq!(s.handle(ms(80), &at(1100), &p), None);
        // One stray frame does not switch.
        assert_eq!(s.handle(ms(100), &at(1550), &p), None);
        assert_eq!(s.handle(ms(120), &at(1100), &p), None);
        // Band edges as ArduPlane's readSwitch; out of range reads nothing.
        for (us, pos) in [(1230, 0), (1231, 1), (1360, 1), (1490, 2), (1620, 3), (1749, 4)] {
            assert_eq!(ModeSwitch::position_of(us), Some(pos), "{us}");
        }
        assert_eq!(ModeSwitch::position_of(1750), Some(5));
        assert_eq!(ModeSwitch::position_of(900), None);
        assert_eq!(ModeSwitch::position_of(2200), None);
        // Through an override too (MAVProxy `rc 8 1300`).
        s.handle_override(ms(140), &set(&[(8, 1300)]), &p);
        assert_eq!(s.handle(ms(160), &receiver(), &p), Some(1));
        // After an RC loss the position is noted again, not acted on.
        assert_eq!(s.handle(ms(5000), &at(1900), &p), None);
        assert_eq!(s.handle(ms(5020), &at(1900), &p), None);
    }

    #[test]
    fn sticks_follow_rcmap_and_the_radio_calibration() {
        // Roll and pitch swapped, a 1100-1900 us radio, throttle reversed.
        let mut p = Params::defaults();
        for (id, v) in [
            (P::RCMAP_ROLL, 2.0),
            (P::RCMAP_PITCH, 1.0),
            (P::RC1_MIN, 1100.0),
            (P::RC1_MAX, 1900.0),
            (P::RC2_MIN, 1100.0),
            (P::RC2_MAX, 1900.0),
            (P::RC3_MIN, 1100.0),
            (P::RC3_MAX, 1900.0),
            (P::RC3_REVERSED, 1.0),
        ] {
            p.set(id, v).unwrap();
        }
        let mut s = RcState::default();
        s.handle(Micros(0), &rc([1900, 1300, 1900, 1500]), &p);
        let st = s.sticks(Micros(10), &p);
        assert_eq!(st.pitch, 1.0, "channel 1 is pitch now");
        assert!((st.roll + (0.5 - 0.05) / 0.95).abs() < 1e-5, "channel 2 is roll: {}", st.roll);
        assert_eq!(st.throttle, 0.0, "reversed: the high pulse is the low end");
        assert!(s.throttle_low(Micros(10), 1.5, &ThrottleStick::of(&p)));
    }

    #[test]
    fn sticks_failsafe_and_neutral_without_rc() {
        let p = Params::defaults();
        let mut s = RcState::default();
        assert_eq!(s.sticks(Micros(0), &p).throttle, 0.5);
        s.handle(Micros(0), &rc([2000, 1000, 1000, 1500]), &p);
        let st = s.sticks(Micros(10), &p);
        assert_eq!((st.roll, st.pitch, st.throttle, st.climb), (1.0, -1.0, 0.0, -1.0));
        assert!(s.throttle_low(Micros(10), 1.5, &ThrottleStick::of(&p)));
        // Receiver failsafe value is ignored, then the link times out.
        s.handle(Micros(100_000), &rc([1500, 1500, 900, 1500]), &p);
        assert!(!s.check_failsafe(Micros(1_000_000), &p));
        assert!(!s.short_failsafe);
        s.check_failsafe(Micros(2_000_000), &p);
        assert!(s.short_failsafe && !s.long_failsafe);
        assert!(s.check_failsafe(Micros(5_100_000), &p));
        assert!(!s.check_failsafe(Micros(5_200_000), &p), "edge only once");
    }
}
