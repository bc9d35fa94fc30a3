//! Home: set where the vehicle arms (unless the ground set one), by DO_SET_HOME or by a
//! mission's DO_SET_HOME item, and resolved into the estimator's NED frame once it has an
//! origin, so the modes can fly to it and the estimator can report height above it.

use super::events::Severity;
use super::status::Home;
use super::Vehicle;
use crate::estimation::Health;
use crate::texts;
use crate::types::time::Micros;

/// Home in the estimator's NED frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct HomeNed {
    pub home: Home,
    pub north_m: f32,
    pub east_m: f32,
    pub down_m: f32,
    /// NED coordinates resolved against the origin.
    pub resolved: bool,
}

impl Vehicle {
    pub fn home(&self) -> Option<Home> {
        self.home.map(|h| h.home)
    }

    /// Home resolved in the NED frame: (north, east) m and its altitude AMSL, m.
    pub fn home_ne(&self) -> Option<([f32; 2], f32)> {
        self.home.filter(|h| h.resolved).map(|h| ([h.north_m, h.east_m], h.home.alt_msl_m))
    }

    /// The rally point RTL would choose now (`None`: home), from the `Autopilot`'s rally check.
    pub fn set_rally_point(&mut self, rp: Option<crate::fence::rally::RallyPoint>) {
        self.rally = rp;
    }

    /// Where RTL/QRTL returns to: the chosen rally point, else home (NE m); `None` without a
    /// resolved home and rally point.
    pub(super) fn return_ne(
        &self,
        rp: Option<crate::fence::rally::RallyPoint>,
    ) -> Option<(f32, f32)> {
        match rp {
            Some(r) => Some((r.north_m, r.east_m)),
            None => self.home.filter(|h| h.resolved).map(|h| (h.north_m, h.east_m)),
        }
    }

    /// Set home (GCS `DO_SET_HOME`). Always inlined: 22 bytes of arguments would cross the
    /// AVR backend's 18-byte stack-argument bug (firmware notes).
    #[inline(always)]
    pub fn set_home(&mut self, now: Micros, lat_e7: i32, lon_e7: i32, alt_msl_m: f32) {
        let _ = now;
        self.set_home_to(&Home { lat_e7, lon_e7, alt_msl_m });
    }

    /// Set home from a [`Home`] value.
    pub fn set_home_to(&mut self, home: &Home) {
        self.home =
            Some(HomeNed { home: *home, north_m: 0.0, east_m: 0.0, down_m: 0.0, resolved: false });
        self.resolve_home();
        self.events.push(Severity::Info, texts::HOME_SET);
    }

    pub(super) fn set_home_here(&mut self) {
        let e = *self.estimator.estimate();
        if self.estimator.origin().is_some() && e.health.has(Health::HORIZ_POS) {
            self.home = Some(HomeNed {
                home: Home { lat_e7: e.lat_e7, lon_e7: e.lon_e7, alt_msl_m: e.alt_msl_m },
                north_m: e.pos_ned_m.x,
                east_m: e.pos_ned_m.y,
                down_m: e.pos_ned_m.z,
                resolved: true,
            });
            self.estimator.set_home_down(e.pos_ned_m.z);
        }
    }

    pub(super) fn resolve_home(&mut self) {
        let Some(o) = self.estimator.origin().copied() else { return };
        if let Some(h) = self.home.as_mut() {
            if !h.resolved {
                let (n, e) = o.to_ne(h.home.lat_e7, h.home.lon_e7);
                h.north_m = n;
                h.east_m = e;
                h.down_m = o.alt_msl_m - h.home.alt_msl_m;
                h.resolved = true;
                self.estimator.set_home_down(h.down_m);
            }
        }
    }
}
