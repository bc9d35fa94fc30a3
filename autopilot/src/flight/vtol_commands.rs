//! Ground-station commands of VTOL flight: DO_VTOL_TRANSITION, DO_CHANGE_SPEED and
//! DO_REPOSITION (gcs/host_impl.rs maps the errors to COMMAND_ACK results).

use super::fixed_wing::has_nav;
use super::{CommandError, LandedState, ModeError, Vehicle, VtolState};
use crate::estimation::Health;
use crate::math::f;
use crate::types::modes::FlightMode;
use crate::types::time::Micros;

/// DO_REPOSITION's point (bundled: AVR argument note).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goto {
    pub lat_e7: i32,
    pub lon_e7: i32,
    /// Above home if `alt_relative`, else AMSL, m.
    pub alt_m: f32,
    pub alt_relative: bool,
}

impl Vehicle {
    fn flying_check(&self) -> Result<(), CommandError> {
        if !self.armed {
            return Err(CommandError::NotArmed);
        }
        if self.landed == LandedState::OnGround || self.landed == LandedState::Takeoff {
            return Err(CommandError::OnGround);
        }
        Ok(())
    }

    /// DO_VTOL_TRANSITION: to fixed-wing (`true`) or multicopter. In AUTO and GUIDED the
    /// mode stays (GUIDED loiters in FW, holds where the brake ends in hover); from a Q mode
    /// the forward transition goes to GUIDED (PX4-like: any hover mode may transition), from
    /// another fixed-wing mode the back transition to QLOITER (QHOVER without position).
    pub fn request_transition(&mut self, now: Micros, to_fw: bool) -> Result<(), CommandError> {
        self.flying_check()?;
        match (self.fw.transition.state(), to_fw) {
            (VtolState::TransitionToFw | VtolState::TransitionToMc, _) => {
                Err(CommandError::InTransition)
            }
            (VtolState::Fw, true) => Ok(()),
            (VtolState::Mc | VtolState::Undefined, false) => Ok(()),
            (_, true) => {
                if !self.estimator.estimate().health.has(Health::ATTITUDE) {
                    return Err(CommandError::NoAttitude);
                }
                match self.mode {
                    FlightMode::Auto => self.start_forward(),
                    FlightMode::QLand | FlightMode::QRtl => return Err(CommandError::WrongMode),
                    m => {
                        if !has_nav(self.estimator.estimate()) {
                            return Err(CommandError::Mode(ModeError::NeedsPosition));
                        }
                        if m != FlightMode::Guided {
                            self.request_mode(now, FlightMode::Guided)
                                .map_err(CommandError::Mode)?;
                        }
                        self.start_forward();
                        // Past the transition's run-out, so the circle starts in cruise.
                        self.loiter_ahead(0.5 * self.cfg.rtl_trans_m);
                    }
                }
                Ok(())
            }
            (_, false) => {
                match self.mode {
                    FlightMode::Auto | FlightMode::Guided => self.start_back(),
                    _ => {
                        let m = if has_nav(self.estimator.estimate()) {
                            FlightMode::QLoiter
                        } else {
                            FlightMode::QHover
                        };
                        self.request_mode(now, m).map_err(CommandError::Mode)?;
                    }
                }
                Ok(())
            }
        }
    }

    /// DO_CHANGE_SPEED: an airspeed is the fixed-wing target (the navigator keeps it within
    /// AIRSPEED_MIN..AIRSPEED_MAX); a ground speed is the hover speed limit (never above
    /// Q_LOIT_SPEED).
    pub fn request_speed(
        &mut self,
        now: Micros,
        airspeed: bool,
        speed_m_s: f32,
    ) -> Result<(), CommandError> {
        let _ = now;
        // Validated by the command parser and mission upload (0 < v <= SPEED_MAX_M_S).
        if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
            return Ok(());
        }
        self.fw.set_speed(airspeed, speed_m_s);
        Ok(())
    }

    /// DO_REPOSITION: go to the point and hold it (GUIDED: hover there, or loiter round it in
    /// FW); switches to GUIDED first as ArduPlane and PX4 do.
    pub fn request_goto(&mut self, now: Micros, g: &Goto) -> Result<(), CommandError> {
        self.flying_check()?;
        let Some(o) = self.estimator.origin().copied() else {
            return Err(CommandError::Mode(ModeError::NeedsPosition));
        };
        if !has_nav(self.estimator.estimate()) {
            return Err(CommandError::Mode(ModeError::NeedsPosition));
        }
        if self.mode != FlightMode::Guided {
            self.request_mode(now, FlightMode::Guided).map_err(CommandError::Mode)?;
        }
        let (n, e) = o.to_ne(g.lat_e7, g.lon_e7);
        let home_down = self.home.filter(|h| h.resolved).map_or(0.0, |h| h.down_m);
        self.targets.north_m = n;
        self.targets.east_m = e;
        self.targets.down_m =
            if g.alt_relative { home_down - g.alt_m } else { o.alt_msl_m - g.alt_m };
        self.targets.stick_h = false;
        self.targets.stick_v = false;
        Ok(())
    }

    /// RTL's destination (the rally point it would choose, else home) within the distance
    /// where RTL in hover is flown as QRTL.
    pub(super) fn home_within_rtl_transition(&self) -> bool {
        let Some((n, e0)) = self.return_ne(self.rally) else { return true };
        let e = self.estimator.estimate();
        let (dn, de) = (n - e.pos_ned_m.x, e0 - e.pos_ned_m.y);
        f::sqrtf(dn * dn + de * de) < self.cfg.rtl_trans_m
    }
}
