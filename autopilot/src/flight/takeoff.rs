//! TAKEOFF (13) as a QuadPlane without Q_OPTIONS bit 1 (ALLOW_FW_TAKEOFF) flies a take-off:
//! a vertical climb to TKOFF_ALT above the take-off point, holding it there, then the forward
//! transition and a fixed-wing loiter at WP_LOITER_RAD about the point [`TKOFF_DIST_M`] ahead
//! (the heading it stood at) at that height. ArduPlane's own TAKEOFF mode is a fixed-wing
//! climb-out at full throttle; this tilt-rotor has no runway or launcher to fly it from, and a
//! QuadPlane flies NAV_TAKEOFF vertically in the same case (autopilot/README.md "TAKEOFF").
//!
//! Entered in the air: in hover, the climb (if below TKOFF_ALT above home) and the rest as
//! from the ground; on the wing, ArduPlane's rule: at or above TKOFF_ALT above home it
//! loiters where it is, below it climbs to TKOFF_ALT on a loiter TKOFF_DIST ahead along its
//! course. The direction is the ground course, or the heading below 1 m/s (standing, or
//! hovering on the point).

use super::{LandedState, Vehicle};

/// TKOFF_DIST, m: ArduPlane's default, a constant here (the board's parameter block has no
/// room for it).
pub const TKOFF_DIST_M: f32 = 200.0;

impl Vehicle {
    /// TAKEOFF entered (or armed in it on the ground): latch the loiter point and height
    /// and start the climb, or the loiter on the wing.
    pub(super) fn enter_takeoff(&mut self) {
        let e = *self.estimator.estimate();
        let home_down = self.home.filter(|h| h.resolved).map_or(e.pos_ned_m.z, |h| h.down_m);
        let alt = self.cfg.tkoff_alt_m;
        let (un, ue) = super::fixed_wing::track_dir(&e);
        let ahead = [e.pos_ned_m.x + un * TKOFF_DIST_M, e.pos_ned_m.y + ue * TKOFF_DIST_M];
        self.targets.takeoff_loiter = None;
        if self.fw.transition.fw_or_to_fw() {
            if home_down - e.pos_ned_m.z < alt {
                self.targets.north_m = ahead[0];
                self.targets.east_m = ahead[1];
                self.targets.down_m = home_down - alt;
            }
            // At or above TKOFF_ALT: loiter here, at this height (the latched hold).
            return;
        }
        let on_ground = self.landed == LandedState::OnGround;
        // From the ground: above the take-off point; in the air: above home, never down.
        let down =
            if on_ground { e.pos_ned_m.z - alt } else { (home_down - alt).min(e.pos_ned_m.z) };
        self.targets.takeoff_loiter = Some([ahead[0], ahead[1], down]);
        if !self.armed {
            return;
        }
        if on_ground {
            self.start_climb(down);
        } else {
            self.targets.takeoff_down_m = Some(down);
        }
    }

    /// Outer step in TAKEOFF before the loops: the climb starts once armed on the ground;
    /// once it is done the forward transition starts towards the loiter.
    pub(super) fn takeoff_step(&mut self) {
        let Some([n, e, down]) = self.targets.takeoff_loiter else { return };
        if !self.armed {
            return;
        }
        if self.landed == LandedState::OnGround {
            self.enter_takeoff();
        } else if self.targets.takeoff_down_m.is_none() && self.landed == LandedState::InAir {
            self.targets.takeoff_loiter = None;
            self.targets.down_m = down;
            self.start_forward();
            self.targets.north_m = n;
            self.targets.east_m = e;
        }
    }
}
