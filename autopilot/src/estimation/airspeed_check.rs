//! Is the pitot telling the truth? Its true airspeed against the synthetic one (GPS ground
//! velocity minus the learnt wind, [`super::wind`]), as ArduPilot's airspeed health check
//! does it: a health probability that decays fast while the two disagree by more than a gate
//! and grows slowly while they agree; below `FAIL_BELOW` the sensor is not used, above
//! `RECOVER_ABOVE` it is used again (ArduPilot's ARSPD_OPTIONS "disable on failure" and
//! "re-enable" bits, both on).
//!
//! A blocked pitot (ram port iced or plugged) reads near zero in cruise while the aircraft
//! flies on at 18 m/s: the estimate that lift, stall and every airspeed target go by would
//! say "stalled" and the speed loop would dive for speed. With this check the vehicle flies on
//! the synthetic airspeed instead (the estimator publishes it with `Health::AIRSPEED_SYNTHETIC`).

/// Check period, s (ArduPilot checks at 5 Hz).
pub const PERIOD_S: f32 = 0.2;
/// Largest believable difference between the pitot's and the synthetic true airspeed, m/s
/// (assumed: moderate turbulence gusts of 1-2 m/s, a 0.9 m/s wind error from a 3 deg heading
/// error, and sideslip in turns; a blocked pitot differs by the whole airspeed, 13-25 m/s).
pub const GATE_M_S: f32 = 5.0;
/// Probability factor per check while the two disagree (ArduPilot: 0.90): from 1 to below
/// 0.1 in 22 checks, 4.4 s.
const DECAY: f32 = 0.90;
/// Weight of the old probability per agreeing check (ArduPilot: 0.98): from 0.1 back above
/// 0.95 in about 29 s.
const GROW: f32 = 0.98;
const FAIL_BELOW: f32 = 0.1;
const RECOVER_ABOVE: f32 = 0.95;

/// 9 bytes of state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirspeedCheck {
    probability: f32,
    since_s: f32,
    failed: bool,
}

impl Default for AirspeedCheck {
    fn default() -> Self {
        Self::new()
    }
}

impl AirspeedCheck {
    pub const fn new() -> Self {
        AirspeedCheck { probability: 1.0, since_s: 0.0, failed: false }
    }

    /// One outer step with both airspeeds (the synthetic one from a GPS velocity and a learnt
    /// wind: the caller checks both are there). True when the verdict changed.
    pub fn update(&mut self, pitot_tas_m_s: f32, synthetic_tas_m_s: f32, dt_s: f32) -> bool {
        self.since_s += dt_s;
        if self.since_s < PERIOD_S {
            return false;
        }
        self.since_s = 0.0;
        if (pitot_tas_m_s - synthetic_tas_m_s).abs() > GATE_M_S {
            self.probability *= DECAY;
        } else {
            self.probability = GROW * self.probability + (1.0 - GROW);
        }
        let failed = if self.failed {
            self.probability < RECOVER_ABOVE
        } else {
            self.probability < FAIL_BELOW
        };
        let changed = failed != self.failed;
        self.failed = failed;
        changed
    }

    /// The pitot is not to be used.
    pub fn failed(&self) -> bool {
        self.failed
    }

    /// The pitot agrees with the synthetic airspeed (the wind may be learnt from it).
    pub fn trusted(&self) -> bool {
        !self.failed && self.probability > RECOVER_ABOVE
    }

    pub fn probability(&self) -> f32 {
        self.probability
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(c: &mut AirspeedCheck, pitot: f32, synthetic: f32, seconds: f32) -> Option<f32> {
        let mut t = 0.0;
        let mut changed_at = None;
        while t < seconds {
            t += 0.02;
            if c.update(pitot, synthetic, 0.02) && changed_at.is_none() {
                changed_at = Some(t);
            }
        }
        changed_at
    }

    #[test]
    fn a_blocked_pitot_fails_in_about_4_s_and_recovers_in_about_30_s() {
        let mut c = AirspeedCheck::new();
        assert_eq!(run(&mut c, 18.2, 18.0, 60.0), None);
        assert!(c.trusted());
        let failed_after = run(&mut c, 0.4, 18.0, 10.0).expect("fails");
        assert!((4.2..=4.8).contains(&failed_after), "{failed_after}");
        assert!(c.failed() && !c.trusted());
        let back_after = run(&mut c, 17.5, 18.0, 60.0).expect("recovers");
        assert!((25.0..=35.0).contains(&back_after), "{back_after}");
        assert!(!c.failed());
    }

    /// Gusts: a few seconds out of the gate now and then are not a failure.
    #[test]
    fn short_disagreements_are_not_a_failure() {
        let mut c = AirspeedCheck::new();
        for _ in 0..20 {
            assert_eq!(run(&mut c, 25.0, 18.0, 2.0), None);
            assert_eq!(run(&mut c, 18.0, 18.0, 8.0), None);
        }
        assert!(!c.failed());
    }
}
