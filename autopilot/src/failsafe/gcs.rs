//! Ground-station loss (FS_GCS_ENABL = 1): heartbeats of the ground station seen, then none
//! for FS_GCS_TIMEOUT while flying. Acts once per loss.

use super::{return_or_land, Action, Situation};
use crate::estimation::Health;
use crate::params::{ParamId as P, Params};
use crate::types::{FlightMode, Micros};

/// Whether the current loss was already acted on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GcsFailsafe {
    acted: bool,
}

impl GcsFailsafe {
    /// `last_heartbeat`: the last heartbeat of the ground station (`None`: never seen, so no
    /// failsafe, as ArduPilot). A fixed-wing mode returns home; a hover mode returns in hover
    /// (QRTL) with home and position, else lands; QLAND, QRTL and AUTO continue.
    pub fn check(
        &mut self,
        now: Micros,
        last_heartbeat: Option<Micros>,
        p: &Params,
        s: &Situation,
    ) -> Option<Action> {
        let lost = p.get(P::FS_GCS_ENABL) >= 1.0
            && last_heartbeat.is_some_and(|t| now.secs_since(t) >= p.get(P::FS_GCS_TIMEOUT));
        if !lost {
            self.acted = false;
            return None;
        }
        if self.acted || !s.flying {
            return None;
        }
        if s.link_loss_returns() {
            self.acted = true;
            return Some(return_or_land(s, "GCS failsafe: RTL"));
        }
        if !s.mode.is_vtol() {
            return None;
        }
        self.acted = true;
        if matches!(s.mode, FlightMode::QLand | FlightMode::QRtl) {
            return None;
        }
        Some(if s.home_set && s.health.has(Health::HORIZ_POS | Health::VERT_POS) {
            Action::Switch { mode: FlightMode::QRtl, text: "GCS failsafe: QRTL" }
        } else {
            Action::Switch { mode: FlightMode::QLand, text: "GCS failsafe: QLAND" }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::situation;

    #[test]
    fn acts_once_per_loss_after_the_timeout() {
        let mut p = Params::defaults();
        p.set(P::FS_GCS_ENABL, 1.0).unwrap();
        let timeout_us = (p.get(P::FS_GCS_TIMEOUT) * 1e6) as u64;
        let hb = Some(Micros(1_000_000));
        let s = situation(FlightMode::QLoiter);
        let mut fs = GcsFailsafe::default();
        assert_eq!(fs.check(Micros(1_000_000 + timeout_us / 2), hb, &p, &s), None);
        let late = Micros(1_000_000 + timeout_us);
        assert_eq!(
            fs.check(late, hb, &p, &s),
            Some(Action::Switch { mode: FlightMode::QRtl, text: "GCS failsafe: QRTL" })
        );
        assert_eq!(fs.check(late, hb, &p, &s), None, "once per loss");
        assert_eq!(fs.check(late, None, &p, &s), None, "never seen: no failsafe");
        assert!(fs.check(late, hb, &p, &s).is_some(), "a new loss acts again");
    }
}
