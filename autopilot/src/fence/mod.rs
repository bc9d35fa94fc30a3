//! The geofence and the rally points. The geofence (ArduPilot AC_Fence semantics, ArduPlane's breach handling): which fences are
//! breached, when a breach is new, and what the breach action is. Like the failsafes, it
//! decides and the caller applies: the [`Autopilot`](crate::autopilot::Autopilot) turns a
//! [`Decision`] into a mode change, STATUSTEXTs and the ground reports.
//!
//! - FENCE_TYPE bits (AC_Fence numbering): 1 maximum altitude (FENCE_ALT_MAX above home),
//!   2 circle of FENCE_RADIUS around home, 4 the uploaded polygons and circles ([`geometry`]),
//!   8 minimum altitude (FENCE_ALT_MIN). The floor only counts once the vehicle has been
//!   FENCE_MARGIN above it since arming, and never while landing (ArduPilot's automatic floor).
//! - FENCE_ENABLE switches the fence at start and whenever it is set; MAV_CMD_DO_FENCE_ENABLE
//!   switches it in flight (1 on, 0 off, 2 the floor off) without changing the parameter.
//! - A breach is new when a fence type is breached that was not at the last check. A new
//!   breach while armed and flying takes FENCE_ACTION (ArduPlane numbering: 0 report only,
//!   1 RTL, 6 GUIDED to the return point; 2-5 are Copter's and report only on a plane). While
//!   the vehicle flies the mode the action chose, no further action is taken; once the pilot
//!   changes mode away, the action is taken again only for a new breach (ArduPlane's
//!   `in_fence_recovery`), so the pilot can fly the aircraft back by hand.

pub mod geometry;
pub mod rally;

use crate::params::{ParamId as P, Params};
use crate::types::modes::FlightMode;
use crate::types::time::Micros;

pub use geometry::Zones;

/// FENCE_TYPE bits, also the breach bits (AC_FENCE_TYPE_*).
pub mod kind {
    pub const ALT_MAX: u8 = 1;
    pub const CIRCLE: u8 = 2;
    pub const POLYGON: u8 = 4;
    pub const ALT_MIN: u8 = 8;
    /// The fences that must hold before arming (the floor cannot: the vehicle is on the ground).
    pub const ARMING: u8 = ALT_MAX | CIRCLE | POLYGON;
}

/// `FENCE_BREACH` of FENCE_STATUS.
pub mod breach_type {
    pub const NONE: u8 = 0;
    pub const MINALT: u8 = 1;
    pub const MAXALT: u8 = 2;
    pub const BOUNDARY: u8 = 3;
}

/// FENCE_ACTION values a plane acts on (AC_Fence::Action).
pub mod action {
    pub const REPORT_ONLY: u8 = 0;
    pub const RTL: u8 = 1;
    pub const GUIDED: u8 = 6;
}

/// How often the fence is checked (ArduPlane: 3 Hz).
pub const CHECK_INTERVAL_US: u64 = 333_000;

/// What the check needs from the vehicle, taken just before it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    /// Height above home, m (`None`: no height estimate).
    pub alt_rel_m: Option<f32>,
    /// Horizontal distance from home, m (`None`: no home or no position).
    pub home_dist_m: Option<f32>,
    /// The uploaded zones ([`geometry::check`]).
    pub zones: Zones,
    /// Home (lat, lon in 1e-7 deg): where GUIDED goes without a return point.
    pub home: Option<(i32, i32)>,
    /// A position estimate exists.
    pub has_position: bool,
    pub armed: bool,
    /// Armed and off the ground.
    pub flying: bool,
    /// Landing vertically (QLAND, AUTO's landing): the floor does not count.
    pub landing: bool,
    pub mode: FlightMode,
}

/// What the breach action asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// RTL through the ordinary mode requests (QRTL, else QLAND where RTL cannot be flown).
    Rtl,
    /// GUIDED to `lat_e7`/`lon_e7` at `alt_rel_m` above home.
    Guided { lat_e7: i32, lon_e7: i32, alt_rel_m: f32 },
}

/// The outcome of one check.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Decision {
    /// Fence types newly breached (announce them).
    pub new_breaches: u8,
    /// Every breach has cleared.
    pub cleared: bool,
    /// The breach action to take now.
    pub action: Option<Action>,
}

/// Fence state for the ground reports (FENCE_STATUS, SYS_STATUS).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status {
    /// Something to check: an altitude or home-circle type, or uploaded zones.
    pub present: bool,
    pub enabled: bool,
    /// Fence types breached now (`kind` bits).
    pub breaches: u8,
    pub breach_count: u16,
    /// `FENCE_BREACH` of the last breach.
    pub breach_type: u8,
    /// Boot time of the last breach, ms.
    pub breach_time_ms: u32,
    /// The breach action is being flown.
    pub mitigating: bool,
}

/// Why arming is refused by the fence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmBlock {
    /// Outside an enabled fence.
    Outside,
    /// Horizontal fences enabled but no position to check them with.
    NoPosition,
}

/// DO_FENCE_ENABLE's `param1` was not 0, 1 or 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BadEnable;

impl core::fmt::Display for BadEnable {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("fence enable: param1 must be 0, 1 or 2")
    }
}

/// The fence: enable state, breach state and the breach action's bookkeeping (a few bytes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fence {
    enabled: bool,
    /// FENCE_ENABLE at the last check (a change of the parameter switches the fence).
    param_enabled: bool,
    /// DO_FENCE_ENABLE 2: the floor is off until the fence is enabled again.
    floor_off: bool,
    /// The vehicle has been above the floor plus the margin since arming.
    floor_armed: bool,
    status: Status,
    /// The mode the breach action chose, while the vehicle still flies it.
    recovery: Option<FlightMode>,
    next_check: Option<Micros>,
}

impl Fence {
    pub fn new(p: &Params) -> Self {
        let on = p.get(P::FENCE_ENABLE) != 0.0;
        Fence {
            enabled: on,
            param_enabled: on,
            floor_off: false,
            floor_armed: false,
            status: Status { enabled: on, ..Status::default() },
            recovery: None,
            next_check: None,
        }
    }

    /// A check is due (at [`CHECK_INTERVAL_US`]).
    pub fn due(&mut self, now: Micros) -> bool {
        if self.next_check.is_some_and(|t| now < t) {
            return false;
        }
        self.next_check = Some(now.plus_us(CHECK_INTERVAL_US));
        true
    }

    /// MAV_CMD_DO_FENCE_ENABLE `param1`: 0 off, 1 on, 2 floor off. `Err` for other values.
    pub fn handle_enable(&mut self, param1: f32) -> Result<(), BadEnable> {
        if param1 == 0.0 {
            self.enabled = false;
        } else if param1 == 1.0 {
            self.enabled = true;
            self.floor_off = false;
        } else if param1 == 2.0 {
            self.floor_off = true;
        } else {
            return Err(BadEnable);
        }
        self.status.enabled = self.enabled;
        Ok(())
    }

    pub fn status(&self) -> Status {
        self.status
    }

    /// The fence's pre-arm check on the last check's state (`has_position`: a position
    /// estimate exists).
    pub fn arm_check(&self, has_position: bool, p: &Params) -> Option<ArmBlock> {
        if !self.enabled {
            return None;
        }
        let types = fence_types(p);
        let horizontal = types & (kind::CIRCLE | kind::POLYGON) != 0;
        if horizontal && !has_position {
            return Some(ArmBlock::NoPosition);
        }
        (self.status.breaches & kind::ARMING != 0).then_some(ArmBlock::Outside)
    }

    /// The breach action was applied and the vehicle now flies `mode` (the mode it actually
    /// entered: RTL may have become QRTL or QLAND).
    pub fn action_taken(&mut self, mode: FlightMode) {
        self.recovery = Some(mode);
        self.status.mitigating = true;
    }

    /// One check at `now` (call when [`due`](Self::due)).
    pub fn check(&mut self, now: Micros, p: &Params, input: &Input) -> Decision {
        let param_on = p.get(P::FENCE_ENABLE) != 0.0;
        if param_on != self.param_enabled {
            self.param_enabled = param_on;
            self.enabled = param_on;
            self.floor_off = false;
        }
        if !input.armed {
            self.floor_armed = false;
            self.recovery = None;
        }
        let types = fence_types(p);
        let margin = p.get(P::FENCE_MARGIN);
        let mut now_bits = 0u8;
        if self.enabled {
            if let Some(alt) = input.alt_rel_m {
                if types & kind::ALT_MAX != 0 && alt > p.get(P::FENCE_ALT_MAX) {
                    now_bits |= kind::ALT_MAX;
                }
                let floor = p.get(P::FENCE_ALT_MIN);
                if input.flying && alt >= floor + margin {
                    self.floor_armed = true;
                }
                let floor_counts = types & kind::ALT_MIN != 0
                    && !self.floor_off
                    && self.floor_armed
                    && input.flying
                    && !input.landing;
                if floor_counts && alt < floor {
                    now_bits |= kind::ALT_MIN;
                }
            }
            if types & kind::CIRCLE != 0
                && input.home_dist_m.is_some_and(|d| d > p.get(P::FENCE_RADIUS))
            {
                now_bits |= kind::CIRCLE;
            }
            if types & kind::POLYGON != 0 && input.zones.breached {
                now_bits |= kind::POLYGON;
            }
        }
        let new = now_bits & !self.status.breaches;
        let cleared = self.status.breaches != 0 && now_bits == 0;
        if new != 0 {
            self.status.breach_count = self.status.breach_count.saturating_add(1);
            self.status.breach_time_ms = now.as_boot_ms();
            self.status.breach_type = if new & kind::ALT_MIN != 0 {
                breach_type::MINALT
            } else if new & kind::ALT_MAX != 0 {
                breach_type::MAXALT
            } else {
                breach_type::BOUNDARY
            };
        }
        self.status.breaches = now_bits;
        self.status.enabled = self.enabled;
        self.status.present = types & (kind::ALT_MAX | kind::ALT_MIN | kind::CIRCLE) != 0
            || (types & kind::POLYGON != 0 && input.zones.present);
        // The pilot (or anything else) took the vehicle out of the action's mode: the
        // recovery is over; only a new breach acts again.
        if let Some(m) = self.recovery {
            if input.mode != m && !continues(m, input.mode) {
                self.recovery = None;
            }
        }
        self.status.mitigating = self.recovery.is_some();
        let action = if new != 0 && input.armed && input.flying && self.recovery.is_none() {
            breach_action(p, input)
        } else {
            None
        };
        Decision { new_breaches: new, cleared, action }
    }
}

/// FENCE_TYPE as its four bits.
fn fence_types(p: &Params) -> u8 {
    (p.get(P::FENCE_TYPE) as u8) & (kind::ALT_MAX | kind::CIRCLE | kind::POLYGON | kind::ALT_MIN)
}

/// `to` is where the action's mode `from` goes on its own: RTL ends in a vertical landing
/// (QRTL, then QLAND), QRTL lands.
fn continues(from: FlightMode, to: FlightMode) -> bool {
    matches!(
        (from, to),
        (FlightMode::Rtl, FlightMode::QRtl | FlightMode::QLand)
            | (FlightMode::QRtl, FlightMode::QLand)
    )
}

/// FENCE_ACTION for this breach.
fn breach_action(p: &Params, input: &Input) -> Option<Action> {
    match p.get(P::FENCE_ACTION) as u8 {
        action::RTL => Some(Action::Rtl),
        action::GUIDED => {
            // ArduPlane: FENCE_RET_ALT if set, else half way between the floor and ceiling
            // kept FENCE_MARGIN from each, else the RTL altitude.
            let margin = p.get(P::FENCE_MARGIN);
            let (lo, hi) = (p.get(P::FENCE_ALT_MIN) + margin, p.get(P::FENCE_ALT_MAX) - margin);
            let ret_alt = p.get(P::FENCE_RET_ALT);
            let alt_rel_m = if ret_alt > 0.0 {
                ret_alt
            } else if lo < hi {
                0.5 * (lo + hi)
            } else {
                p.get(P::ALT_HOLD_RTL).max(0.0)
            };
            let (lat_e7, lon_e7) = input.zones.return_point.or(input.home)?;
            Some(Action::Guided { lat_e7, lon_e7, alt_rel_m })
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests;

/// What the fence and rally unit tests share: a list held in memory and their origin.
#[cfg(test)]
pub(crate) mod test_list {
    use crate::types::mission_item::MissionItem;

    pub struct List(pub Vec<MissionItem>);
    impl crate::mission::MissionSource for List {
        fn count(&self) -> u16 {
            self.0.len() as u16
        }
        fn item(&mut self, seq: u16) -> Option<MissionItem> {
            self.0.get(seq as usize).copied()
        }
    }

    pub const LAT0: i32 = 473_977_420;
    pub const LON0: i32 = 85_455_940;
}
