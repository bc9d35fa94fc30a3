//! AUTO: the mission executor. It reads one item at a time from the stored mission (item 0 is
//! home, the mission starts at 1) and turns it into the hover hold point and height that the
//! GUIDED/QLOITER position path of `hover.rs` flies, or into a fixed-wing leg (fixed_wing.rs).
//!
//! Which stack flies an item is ArduPlane QuadPlane's rule (`QuadPlane::in_vtol_auto`): the
//! VTOL items (NAV_VTOL_TAKEOFF, NAV_VTOL_LAND, and NAV_TAKEOFF / NAV_LAND, which a QuadPlane
//! without Q_OPTIONS bits 1/2 flies as VTOL take-off and landing) in hover; every other NAV item
//! on the wing, so a waypoint after the take-off starts the forward transition by itself and is
//! flown as a fixed-wing leg from the previous item, passed within WP_RADIUS or when overflown;
//! loiter items circle WP_LOITER_RAD. DO_VTOL_TRANSITION with param1 3 (MC) puts the mission in
//! "VTOL mode" (ArduPlane's `auto_state.vtol_mode`): the NAV items after it are flown in hover
//! until a DO_VTOL_TRANSITION with param1 4 (FW); entering AUTO leaves VTOL mode, as ArduPlane
//! with Q_ENABLE 1. A VTOL landing (or an RTL item) in FW starts the back transition one
//! stopping distance before the point, hovers to it and descends (ArduPlane without the
//! approach stage, Q_OPTIONS bit 16). An RTL item is flown in the VTOL state the vehicle is in.
//! DO_CHANGE_SPEED sets the airspeed (FW) or the hover speed limit. After the last item the
//! vehicle holds at the last point (ArduPlane's end-of-mission loiter); a landing item ends
//! the mission on the ground.
//!
//! State is kept small for the AVR (about 48 bytes): the current item's target, never a copy
//! of the item, plus four DO_JUMP counters. Texts are short: on the AVR they sit in SRAM.

use crate::math::f;

use super::blend::Loops;
use super::events::EventQueue;
use super::{LandedState, Severity, Vehicle};
use crate::estimation::Health;
use crate::mavlink::consts::cmd;
use crate::mission::MissionSource;
use crate::params::{ParamId as P, Params};
use crate::texts;
use crate::types::mission_item::MissionItem;

/// Largest acceptance radius of a hover leg, m. WP_RADIUS (ArduPlane) is a fixed-wing turn
/// radius (default 30 m); in hover the radius is capped like PX4's multicopter NAV_ACC_RAD
/// (assumed 2 m, PX4 default).
const HOVER_RADIUS_MAX_M: f32 = 2.0;
/// Height error within which a point counts as reached, m (assumed: the hold band of
/// the altitude loop, as TAKEOFF_DONE_BAND_M in hover.rs).
const ALT_REACHED_M: f32 = 1.0;
/// Items (DO commands, jumps) looked at per tick before giving up (a DO_JUMP loop without a
/// NAV item would otherwise never end; ArduPilot bounds this the same way).
const ITEMS_PER_TICK: u8 = 16;
/// DO_JUMP counters kept at once (nesting depth; assumed enough for hand-written missions).
const JUMP_SLOTS: usize = 4;
/// NAV_LOITER_TO_ALT in FW: circling ends within this of the item's height, m (assumed: the
/// height band the cruise altitude loop holds in a steady circle, a few metres).
const FW_ALT_REACHED_M: f32 = 5.0;
const TWO_PI: f32 = 2.0 * core::f32::consts::PI;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Phase {
    /// Load the current item at the next tick.
    #[default]
    Load,
    /// Climbing to the take-off height.
    Takeoff,
    /// Flying to the target point.
    Fly,
    /// At the point, waiting `timer_s` (negative: forever; NAV_LOITER_TURNS: radians of
    /// turn left; NAV_LOITER_TO_ALT in FW: until the height is reached).
    Hold,
    /// At the landing point: vertical descent (QLAND's), disarm on touchdown.
    Land,
    /// Mission over: hold the last point (or landed).
    End,
}

/// What the next NAV item is (the result of sequencing through DO items).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Next {
    Nav(MissionItem),
    /// Past the last item.
    End,
    /// An item could not be read, or DO items without a NAV item exceeded the budget.
    Invalid,
}

/// The executor's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AutoState {
    current: u16,
    command: u16,
    phase: Phase,
    /// Target point, NED m from the origin.
    north_m: f32,
    east_m: f32,
    down_m: f32,
    radius_m: f32,
    timer_s: f32,
    /// DO_JUMP counters: (item seq, jumps left).
    jumps: [(u16, i16); JUMP_SLOTS],
    /// A reached item not yet polled by the ground side.
    reached: Option<u16>,
    /// Items in the stored mission (home included), from `Vehicle::set_mission_count`.
    pub(super) count: u16,
    /// DO items met by `sequence`, applied by the vehicle when it loads the NAV item:
    /// DO_VTOL_TRANSITION (true = to FW) and DO_CHANGE_SPEED (airspeed?, m/s).
    transition: Option<bool>,
    speed: Option<(bool, f32)>,
    /// DO_SET_HOME met by `sequence`: its item, re-read and applied at the NAV item's load.
    set_home: Option<u16>,
    /// ArduPlane's VTOL mode of a mission (DO_VTOL_TRANSITION 3 sets it, 4 clears it): NAV
    /// items are flown in hover.
    vtol_mode: bool,
}

impl AutoState {
    /// The current item (MISSION_CURRENT).
    pub fn current(&self) -> u16 {
        self.current
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// True while the executor lands (the vertical target is QLAND's descent).
    pub fn landing(&self) -> bool {
        self.phase == Phase::Land
    }

    /// The current item's height, NED down m.
    pub fn target_down_m(&self) -> f32 {
        self.down_m
    }

    /// True while flying to the current item (in FW: a leg; otherwise a loiter circle).
    pub fn flying_leg(&self) -> bool {
        self.phase == Phase::Fly
    }

    /// Start (again) from item `seq` (MISSION_SET_CURRENT; 0 means 1, as ArduPilot).
    pub fn set_current(&mut self, seq: u16) {
        self.current = seq.max(1);
        self.phase = Phase::Load;
    }

    /// A fresh run of the mission: jump counters cleared; the current item stays (MISSION_START
    /// and a mode change to AUTO resume where the mission was, as ArduPilot with MIS_RESTART 0).
    pub fn restart(&mut self) {
        self.current = self.current.max(1);
        self.phase = Phase::Load;
        self.jumps = [(0, 0); JUMP_SLOTS];
        self.vtol_mode = false;
    }

    /// True while the mission's NAV items are flown in hover (DO_VTOL_TRANSITION 3).
    pub fn vtol_mode(&self) -> bool {
        self.vtol_mode
    }

    /// Make `ne_m` the previous item's point: a FW leg resumed in AUTO starts where the
    /// vehicle is, not at a point of an earlier run.
    pub(super) fn set_previous_point(&mut self, ne_m: [f32; 2]) {
        self.north_m = ne_m[0];
        self.east_m = ne_m[1];
    }

    /// The stored mission changed: re-read the current item.
    pub fn mission_changed(&mut self) {
        if self.phase != Phase::End {
            self.phase = Phase::Load;
        }
    }

    pub fn poll_reached(&mut self) -> Option<u16> {
        self.reached.take()
    }

    /// From `self.current`, run DO items until a NAV item (which becomes current) or the end.
    pub fn sequence(&mut self, src: &mut dyn MissionSource, ev: &mut EventQueue) -> Next {
        for _ in 0..ITEMS_PER_TICK {
            if self.current >= src.count() {
                return Next::End;
            }
            let Some(it) = src.item(self.current) else { return Next::Invalid };
            match it.command {
                cmd::DO_JUMP => self.jump(&it),
                cmd::DO_CHANGE_SPEED => {
                    // param1 0: airspeed, else ground speed (validated at upload).
                    self.speed = Some((it.param1 == 0.0, it.param2));
                    self.current += 1;
                }
                cmd::DO_SET_HOME => {
                    self.set_home = Some(it.seq);
                    self.current += 1;
                }
                cmd::DO_VTOL_TRANSITION => {
                    match it.param1 as i32 {
                        4 => self.transition = Some(true),
                        3 => self.transition = Some(false),
                        _ => ev.push(Severity::Warning, texts::AUTO_BAD_TRANSITION),
                    }
                    self.current += 1;
                }
                _ => return Next::Nav(it),
            }
        }
        Next::Invalid
    }

    /// DO_JUMP: param1 target item, param2 repeat count (-1 forever).
    fn jump(&mut self, it: &MissionItem) {
        let target = it.param1 as i32;
        let repeat = it.param2 as i32;
        let seq = it.seq;
        if target < 1 || target as u16 == seq {
            self.current += 1;
            return;
        }
        if repeat < 0 {
            self.current = target as u16;
            return;
        }
        let slot = match self.jumps.iter().position(|&(s, _)| s == seq) {
            Some(i) => i,
            None => match self.jumps.iter().position(|&(s, _)| s == 0) {
                Some(i) => {
                    self.jumps[i] = (seq, repeat.min(i16::MAX as i32) as i16);
                    i
                }
                // More nested jumps than slots: not repeated (logged by the caller's budget).
                None => {
                    self.current += 1;
                    return;
                }
            },
        };
        if self.jumps[slot].1 > 0 {
            self.jumps[slot].1 -= 1;
            self.current = target as u16;
        } else {
            self.current += 1;
        }
    }

    fn mark_reached(&mut self) {
        self.reached = Some(self.current);
    }
}

impl Vehicle {
    pub fn mission_current(&self) -> u16 {
        self.auto.current()
    }

    /// Start the mission at `seq` (MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT).
    pub fn mission_set_current(&mut self, seq: u16) -> bool {
        if seq >= self.auto.count {
            return false;
        }
        self.auto.set_current(seq);
        true
    }

    /// The next reached mission item (MISSION_ITEM_REACHED).
    pub fn poll_mission_reached(&mut self) -> Option<u16> {
        self.auto.poll_reached()
    }

    /// Items in the stored mission, home included (the `Autopilot` passes it every tick).
    pub fn set_mission_count(&mut self, count: u16) {
        if count != self.auto.count {
            self.auto.count = count;
            self.auto.mission_changed();
        }
    }

    /// The stored mission was replaced (same length or not): re-read the current item.
    pub fn mission_changed(&mut self) {
        self.auto.mission_changed();
    }

    pub fn auto_state(&self) -> &AutoState {
        &self.auto
    }

    /// One AUTO step before the outer task: sequence items, set the hold point and height.
    #[inline(never)] // its own frame in profiles and stack reports (firmware/profile.py)
    pub fn auto_update(&mut self, p: &Params, src: &mut dyn MissionSource) {
        if self.mode != crate::types::modes::FlightMode::Auto {
            return;
        }
        if !self.armed {
            // Disarmed while landing (touchdown, or the pilot): the landing item is done.
            self.auto_touchdown();
            return;
        }
        let e = *self.estimator.estimate();
        let dt = self.clock.outer_period_s;
        if self.auto.phase == Phase::Load {
            self.auto_load(p, src);
        }
        let dn = self.auto.north_m - e.pos_ned_m.x;
        let de = self.auto.east_m - e.pos_ned_m.y;
        let dist_m = f::sqrtf(dn * dn + de * de);
        let alt_err_m = (self.auto.down_m - e.pos_ned_m.z).abs();
        match self.auto.phase {
            Phase::Load | Phase::End => {}
            Phase::Takeoff => {
                if self.targets.takeoff_down_m.is_none() && self.landed == LandedState::InAir {
                    self.auto.mark_reached();
                    self.auto_advance();
                }
            }
            Phase::Fly if self.fw.transition.fw_or_to_fw() => self.auto_fly_fw(p, dist_m),
            // Braking after a back transition: the hover checks start when it holds.
            Phase::Fly if self.fw.outer_loops() == Loops::Blended => {}
            Phase::Fly => {
                if dist_m < self.auto.radius_m && alt_err_m < ALT_REACHED_M {
                    match self.auto.command {
                        cmd::NAV_LAND | cmd::NAV_VTOL_LAND | cmd::NAV_RETURN_TO_LAUNCH => {
                            self.auto.phase = Phase::Land;
                            self.landed = LandedState::Landing;
                            self.events.push(Severity::Info, texts::AUTO_LANDING);
                        }
                        _ => {
                            self.auto.mark_reached();
                            self.auto.phase = Phase::Hold;
                        }
                    }
                }
            }
            Phase::Hold => {
                let fw = self.fw.transition.fw_or_to_fw();
                let spent = match self.auto.command {
                    // FW: the heading turned, (q sin(roll) + r cos(roll)) / cos(pitch); hover
                    // (no circle): the time the FW circle would take at AIRSPEED_CRUISE.
                    cmd::NAV_LOITER_TURNS if fw => {
                        let (r, w) = (e.euler_rad, e.rate_rad_s);
                        let cos_pitch = f::cosf(r.y).max(0.1);
                        let yaw_rate = (w.y * f::sinf(r.x) + w.z * f::cosf(r.x)) / cos_pitch;
                        yaw_rate.abs() * dt
                    }
                    cmd::NAV_LOITER_TURNS => {
                        p.get(P::AIRSPEED_CRUISE) / self.cfg.loiter_rad_m.max(1.0) * dt
                    }
                    cmd::NAV_LOITER_TO_ALT if fw => {
                        if alt_err_m < FW_ALT_REACHED_M {
                            self.auto_advance();
                        }
                        0.0
                    }
                    _ => dt,
                };
                if self.auto.timer_s >= 0.0 && self.auto.phase == Phase::Hold {
                    self.auto.timer_s -= spent;
                    if self.auto.timer_s <= 0.0 {
                        self.auto_advance();
                    }
                }
            }
            Phase::Land => {
                // The descent, touchdown and disarm are QLAND's (tasks.rs, `medium`).
                if self.landed == LandedState::OnGround {
                    self.auto_touchdown();
                }
            }
        }
    }

    /// Touchdown of a landing item (tasks.rs `medium`, just before it disarms).
    pub(super) fn auto_touchdown(&mut self) {
        if self.auto.phase == Phase::Land {
            self.auto.mark_reached();
            self.auto.phase = Phase::End;
            self.events.push(Severity::Info, texts::AUTO_DONE_LANDED);
        }
    }

    /// A NAV item in FW: legs are passed (no hold time, as ArduPlane), loiter items circle
    /// their point, landings start the back transition one stopping distance out.
    fn auto_fly_fw(&mut self, p: &Params, dist_m: f32) {
        match self.auto.command {
            cmd::NAV_LAND | cmd::NAV_VTOL_LAND | cmd::NAV_RETURN_TO_LAUNCH => {
                let v = self.estimator.estimate().vel_ned_m_s;
                let gs = f::sqrtf(v.x * v.x + v.y * v.y);
                if dist_m < crate::control::transition::stopping_distance_m(p, &gs) {
                    self.start_back();
                    // Hover to the point at the height the back transition holds.
                    self.auto.down_m = self.targets.down_m;
                }
            }
            // A loiter item starts circling once on its circle, within WP_RADIUS as a waypoint
            // (ArduPlane's L1 "reached loiter target"); also when the previous item left the
            // vehicle circling the same point (a zero-length leg never ends).
            cmd::NAV_LOITER_TIME
            | cmd::NAV_LOITER_UNLIM
            | cmd::NAV_LOITER_TURNS
            | cmd::NAV_LOITER_TO_ALT
                if dist_m < self.cfg.loiter_rad_m + p.get(P::WP_RADIUS) =>
            {
                self.fw.reached = false;
                self.auto.mark_reached();
                self.auto.phase = Phase::Hold;
            }
            _ if self.fw.reached => {
                self.fw.reached = false;
                self.auto.mark_reached();
                match self.auto.command {
                    cmd::NAV_LOITER_TIME
                    | cmd::NAV_LOITER_UNLIM
                    | cmd::NAV_LOITER_TURNS
                    | cmd::NAV_LOITER_TO_ALT => self.auto.phase = Phase::Hold,
                    _ => self.auto_advance(),
                }
            }
            _ => {}
        }
    }

    /// DO_SET_HOME (ArduPilot's mission semantics): param1 1, or lat/lon 0/0, = here; else
    /// the item's point, its altitude AMSL in the global frames (0, 5) and above the present
    /// home in the relative ones.
    fn auto_set_home(&mut self, src: &mut dyn MissionSource, seq: u16) {
        let Some(it) = src.item(seq) else { return };
        if it.param1 == 1.0 || (it.x == 0 && it.y == 0) {
            self.set_home_here();
            if self.home.is_some_and(|h| h.resolved) {
                self.events.push(Severity::Info, texts::HOME_SET);
            }
            return;
        }
        let alt_msl_m = match (it.frame, self.home) {
            (0 | 5, _) => it.z,
            (_, Some(h)) => h.home.alt_msl_m + it.z,
            (_, None) => {
                self.estimator.estimate().alt_msl_m - self.estimator.estimate().alt_rel_m + it.z
            }
        };
        self.set_home_to(&super::Home { lat_e7: it.x, lon_e7: it.y, alt_msl_m });
    }

    fn auto_advance(&mut self) {
        self.auto.current += 1;
        self.auto.phase = Phase::Load;
    }

    /// Read the current NAV item and aim at it.
    fn auto_load(&mut self, p: &Params, src: &mut dyn MissionSource) {
        let next = self.auto.sequence(src, &mut self.events);
        if let Some((airspeed, v)) = self.auto.speed.take() {
            let _ = self.request_speed(crate::types::time::Micros::ZERO, airspeed, v);
        }
        if let Some(seq) = self.auto.set_home.take() {
            self.auto_set_home(src, seq);
        }
        let flying = self.armed && self.landed == LandedState::InAir;
        if let Some(to_fw) = self.auto.transition.take() {
            // ArduPlane: the item sets the mission's VTOL mode; flying, the transition starts
            // now (before the next NAV item is loaded), on the ground it applies to the items
            // after the take-off.
            self.auto.vtol_mode = !to_fw;
            match (to_fw, flying) {
                (true, true) => self.start_forward(),
                (false, true) => self.start_back(),
                _ => {}
            }
        }
        let it = match next {
            Next::Nav(it) => it,
            Next::End | Next::Invalid => {
                // Hold where we are (end-of-mission loiter), at the hold height.
                self.auto.phase = Phase::End;
                self.events.push(
                    Severity::Info,
                    if next == Next::End { texts::AUTO_DONE_HOLDING } else { texts::AUTO_BAD_ITEM },
                );
                return;
            }
        };
        let e = *self.estimator.estimate();
        let home = self.home.filter(|h| h.resolved);
        let home_down = home.map_or(e.pos_ned_m.z, |h| h.down_m);
        // Lat/lon 0/0: here (ArduPilot's take-off/land without a position).
        let (mut n, mut east) = (e.pos_ned_m.x, e.pos_ned_m.y);
        if it.x != 0 || it.y != 0 {
            if let Some(o) = self.estimator.origin() {
                (n, east) = o.to_ne(it.x, it.y);
            }
        }
        // Altitude: frames 0/5 (global AMSL) against the origin, everything else relative.
        let down = match (it.frame, self.estimator.origin()) {
            (0 | 5, Some(o)) => o.alt_msl_m - it.z,
            _ => home_down - it.z,
        };
        let item_r = if it.param2 > 0.0 { it.param2 } else { p.get(P::WP_RADIUS) };
        self.auto.radius_m = item_r.min(HOVER_RADIUS_MAX_M);
        // A FW leg starts at the previous item's point (in hover: here).
        self.fw.leg_from = if self.fw.transition.fw_or_to_fw() {
            [self.auto.north_m, self.auto.east_m]
        } else {
            [e.pos_ned_m.x, e.pos_ned_m.y]
        };
        self.fw.reached = false;
        self.auto.command = it.command;
        self.auto.timer_s = 0.0;
        self.targets.stick_h = false;
        self.targets.stick_v = false;
        let hold_down = self.targets.down_m;
        match it.command {
            cmd::NAV_TAKEOFF | cmd::NAV_VTOL_TAKEOFF => {
                self.auto.north_m = e.pos_ned_m.x;
                self.auto.east_m = e.pos_ned_m.y;
                self.auto.down_m = down;
                if self.landed == LandedState::OnGround {
                    self.start_climb(down);
                    self.auto.phase = Phase::Takeoff;
                    return;
                }
                // Already flying: climb (or descend) to the height where we are.
                self.auto.phase = Phase::Fly;
            }
            cmd::NAV_RETURN_TO_LAUNCH => {
                let (hn, he) = home.map_or((n, east), |h| (h.north_m, h.east_m));
                self.auto.north_m = hn;
                self.auto.east_m = he;
                self.auto.down_m = hold_down;
                self.auto.phase = Phase::Fly;
            }
            cmd::NAV_LAND | cmd::NAV_VTOL_LAND => {
                // Go to the point at the present height, then descend there.
                self.auto.north_m = n;
                self.auto.east_m = east;
                self.auto.down_m = hold_down;
                self.auto.phase = Phase::Fly;
            }
            _ => {
                // NAV_WAYPOINT (param1 hold s), NAV_LOITER_TIME (param1 s), NAV_LOITER_UNLIM,
                // and any other accepted NAV command: fly to the point and hold; on the wing
                // unless the mission is in VTOL mode (ArduPlane's in_vtol_auto).
                if flying && self.auto.vtol_mode {
                    self.start_back();
                } else if flying && !self.fw.transition.fw_or_to_fw() {
                    // The leg starts where the transition starts (start_forward sets leg_from).
                    self.start_forward();
                }
                self.auto.north_m = n;
                self.auto.east_m = east;
                self.auto.down_m = down;
                self.auto.timer_s = match it.command {
                    cmd::NAV_LOITER_UNLIM => -1.0,
                    // param1 turns (validated >= 0), counted in radians of heading.
                    cmd::NAV_LOITER_TURNS => it.param1 * TWO_PI,
                    // param1 is a heading flag, not a time: in FW the circle ends at the
                    // height (Hold), in hover reaching the point at the height is the end.
                    cmd::NAV_LOITER_TO_ALT => -1.0,
                    _ => it.param1.max(0.0),
                };
                if it.command == cmd::NAV_LOITER_TO_ALT && !self.fw.transition.fw_or_to_fw() {
                    self.auto.timer_s = 0.0;
                }
                self.auto.phase = Phase::Fly;
            }
        }
        if !e.health.has(Health::HORIZ_POS) {
            self.auto.north_m = e.pos_ned_m.x;
            self.auto.east_m = e.pos_ned_m.y;
        }
        self.targets.north_m = self.auto.north_m;
        self.targets.east_m = self.auto.east_m;
        self.targets.down_m = self.auto.down_m;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Items(&'static [(u16, f32, f32)]);

    impl MissionSource for Items {
        fn count(&self) -> u16 {
            self.0.len() as u16
        }
        fn item(&mut self, seq: u16) -> Option<MissionItem> {
            let &(command, param1, param2) = self.0.get(seq as usize)?;
            if command == 0 {
                return None; // unreadable
            }
            Some(MissionItem { seq, command, param1, param2, ..Default::default() })
        }
    }

    fn nav(st: &mut AutoState, src: &mut Items) -> Option<u16> {
        let mut ev = EventQueue::new();
        match st.sequence(src, &mut ev) {
            Next::Nav(it) => Some(it.seq),
            _ => None,
        }
    }

    #[test]
    fn advances_through_nav_items_to_the_end() {
        let mut src = Items(&[(16, 0.0, 0.0), (84, 0.0, 0.0), (16, 0.0, 0.0), (85, 0.0, 0.0)]);
        let mut st = AutoState::default();
        st.restart();
        assert_eq!(nav(&mut st, &mut src), Some(1));
        st.current += 1;
        assert_eq!(nav(&mut st, &mut src), Some(2));
        st.current += 1;
        assert_eq!(nav(&mut st, &mut src), Some(3));
        st.current += 1;
        let mut ev = EventQueue::new();
        assert_eq!(st.sequence(&mut src, &mut ev), Next::End);
    }

    #[test]
    fn do_jump_repeats_count_times() {
        // 1 wp, 2 wp, 3 jump to 1 twice, 4 wp.
        let mut src = Items(&[
            (16, 0.0, 0.0),
            (16, 0.0, 0.0),
            (16, 0.0, 0.0),
            (177, 1.0, 2.0),
            (16, 0.0, 0.0),
        ]);
        let mut st = AutoState::default();
        st.restart();
        let mut flown = [0u16; 12];
        let mut n = 0;
        while let Some(s) = nav(&mut st, &mut src) {
            flown[n] = s;
            n += 1;
            st.current = s + 1;
            assert!(n < flown.len());
        }
        assert_eq!(&flown[..n], &[1, 2, 1, 2, 1, 2, 4]);
    }

    #[test]
    fn jump_loop_without_nav_and_unreadable_items_are_invalid() {
        let mut src = Items(&[(16, 0.0, 0.0), (177, 2.0, -1.0), (177, 1.0, -1.0)]);
        let mut st = AutoState::default();
        st.restart();
        let mut ev = EventQueue::new();
        assert_eq!(st.sequence(&mut src, &mut ev), Next::Invalid);
        let mut bad = Items(&[(16, 0.0, 0.0), (0, 0.0, 0.0)]);
        st.set_current(1);
        assert_eq!(st.sequence(&mut bad, &mut ev), Next::Invalid);
        // Empty mission (home only): straight to the end.
        let mut empty = Items(&[(16, 0.0, 0.0)]);
        st.set_current(0);
        assert_eq!(st.current(), 1);
        assert_eq!(st.sequence(&mut empty, &mut ev), Next::End);
    }

    #[test]
    fn do_items_are_taken_for_the_vehicle() {
        let mut src = Items(&[
            (16, 0.0, 0.0),
            (178, 1.0, 3.0),
            (3000, 4.0, 0.0),
            (179, 1.0, 0.0),
            (16, 0.0, 0.0),
        ]);
        let mut st = AutoState::default();
        st.restart();
        let mut ev = EventQueue::new();
        assert!(matches!(st.sequence(&mut src, &mut ev), Next::Nav(it) if it.seq == 4));
        assert!(ev.pop().is_none(), "all three understood");
        assert_eq!(st.speed, Some((false, 3.0)));
        assert_eq!(st.transition, Some(true));
        assert_eq!(st.set_home, Some(3), "DO_SET_HOME is a DO item, not a waypoint");
        // A transition state other than 3/4 is reported.
        let mut bad = Items(&[(16, 0.0, 0.0), (3000, 1.0, 0.0), (16, 0.0, 0.0)]);
        st.set_current(1);
        assert!(matches!(st.sequence(&mut bad, &mut ev), Next::Nav(it) if it.seq == 2));
        assert!(ev.pop().is_some());
    }
}
