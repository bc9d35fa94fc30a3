//! The PID building block of every loop: derivative on the measurement (a set-point step gives
//! no derivative kick), a first-order low-pass on the derivative (gyro noise, thesis ch. 6.2),
//! a bounded integrator and anti-windup from the actuator's saturation flags (ArduPilot's
//! `limit` style): while the output stage reports the output pinned in one direction, the
//! integrator may only move the other way.
//!
//! Gains are not stored here: they are read from the parameter table on every call, so the
//! state is three floats (SRAM) and a `PARAM_SET` takes effect on the next step.
//! Cost: about 16 float operations per call and no division in the steady state (the
//! derivative filter's coefficient is kept while the step and the cut-off stay put).

use crate::math::lpf_alpha;

/// Gains and limits of one loop, as read from the parameter table.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidGains {
    pub kp: f32,
    pub ki: f32,
    pub kd: f32,
    /// Integrator contribution limit (output units).
    pub i_max: f32,
    /// Derivative low-pass cut-off, Hz (0 = unfiltered).
    pub d_lpf_hz: f32,
}

/// Saturation reported by the stage after the controller (mixer or limiter).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Saturation {
    /// Output could not go higher.
    pub upper: bool,
    /// Output could not go lower.
    pub lower: bool,
}

/// The per-step inputs of [`Pid::step`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidInput {
    /// Set-point, in the loop's input units.
    pub target: f32,
    pub measurement: f32,
    /// Time since the previous step (> 0).
    pub t: StepTime,
    /// What the downstream stage did with the previous output.
    pub sat: Saturation,
}

/// A task step's length and its reciprocal: the one division a task makes for all its loops
/// (a soft-float division costs about 500 cycles on the AVR, a multiplication 140). The
/// default (zero) step makes a PID skip its derivative and integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTime {
    pub dt_s: f32,
    pub inv_dt_s: f32,
}

impl StepTime {
    /// `dt_s` > 0.
    pub fn new(dt_s: f32) -> Self {
        StepTime { dt_s, inv_dt_s: 1.0 / dt_s }
    }
}

/// The derivative filter's coefficient alpha = dt / (dt + rc), for the step and cut-off it
/// was computed at. Recomputed when the cut-off changes or the step moves by more than
/// [`FILTER_DT_TOLERANCE`], not on every call: the loop's steps jitter (they start when the
/// main loop gets to them), and two divisions per call were a fifth of the rate loops' cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct FilterCoefficient {
    /// The band of steps alpha still serves, s: two comparisons per call instead of a
    /// subtraction and a multiplication (both soft float on the AVR).
    dt_lo_s: f32,
    dt_hi_s: f32,
    hz: f32,
    alpha: f32,
}

/// Relative change of the step that refreshes the filter coefficient. Within 10 % of the
/// step alpha is off by under 5 % (d alpha / alpha = rc / (dt + rc) d dt / dt), a cut-off
/// 5 % off for that step: far inside the cut-off's own uncertainty.
const FILTER_DT_TOLERANCE: f32 = 0.1;

impl FilterCoefficient {
    fn get(&mut self, dt_s: f32, hz: f32) -> f32 {
        let stale = hz != self.hz || !(dt_s >= self.dt_lo_s && dt_s <= self.dt_hi_s);
        if stale {
            *self = FilterCoefficient {
                dt_lo_s: dt_s * (1.0 - FILTER_DT_TOLERANCE),
                dt_hi_s: dt_s * (1.0 + FILTER_DT_TOLERANCE),
                hz,
                alpha: lpf_alpha(hz, dt_s),
            };
        }
        self.alpha
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pid {
    integrator: f32,
    last_measurement: f32,
    derivative: f32,
    primed: bool,
    filter: FilterCoefficient,
}

impl Pid {
    pub const fn new() -> Self {
        Pid {
            integrator: 0.0,
            last_measurement: 0.0,
            derivative: 0.0,
            primed: false,
            filter: FilterCoefficient { dt_lo_s: 0.0, dt_hi_s: 0.0, hz: 0.0, alpha: 0.0 },
        }
    }

    /// One step. `target` and `measurement` in the loop's input units. Returns the
    /// unclamped output; `sat` says what the downstream stage did with the previous output.
    ///
    /// Always inlined over [`step`](Self::step): as an out-of-line call its 20 bytes of
    /// arguments would pass partly on the stack, which the AVR backend miscompiles (the
    /// saturation flags were read from the wrong bytes; firmware/README.md).
    #[inline(always)]
    pub fn update(
        &mut self,
        g: &PidGains,
        target: f32,
        measurement: f32,
        t: StepTime,
        sat: Saturation,
    ) -> f32 {
        self.step(g, &PidInput { target, measurement, t, sat })
    }

    /// [`update`](Self::update) with its inputs in one struct.
    pub fn step(&mut self, g: &PidGains, input: &PidInput) -> f32 {
        let PidInput { target, measurement, t, sat } = *input;
        let dt_s = t.dt_s;
        let error = target - measurement;
        if self.primed && dt_s > 0.0 {
            // d(error)/dt with a constant target = -d(measurement)/dt, low-passed:
            // d += alpha (raw - d), alpha kept between calls (`FilterCoefficient`); rc = 0
            // (alpha = 1) is the unfiltered derivative.
            let raw = (self.last_measurement - measurement) * t.inv_dt_s;
            let alpha = self.filter.get(dt_s, g.d_lpf_hz);
            self.derivative += alpha * (raw - self.derivative);
        }
        self.last_measurement = measurement;
        self.primed = true;

        let di = g.ki * error * dt_s;
        // Anti-windup: never integrate further into a saturated direction.
        if !((di > 0.0 && sat.upper) || (di < 0.0 && sat.lower)) {
            self.integrator = (self.integrator + di).clamp(-g.i_max, g.i_max);
        }
        g.kp * error + self.integrator + g.kd * self.derivative
    }

    /// Forget the integrator and derivative history (mode change, on the ground).
    pub fn reset(&mut self) {
        *self = Pid { filter: self.filter, ..Pid::new() };
    }

    /// Decay the integrator towards zero (on the ground, so it does not carry trim into flight).
    pub fn relax_integrator(&mut self, factor: f32) {
        self.integrator *= factor;
    }

    pub fn integrator(&self) -> f32 {
        self.integrator
    }

    /// The filtered derivative of the error (of minus the measurement), per second.
    pub fn derivative(&self) -> f32 {
        self.derivative
    }

    /// Preload the integrator (e.g. with a hover trim), clamped to `i_max`.
    pub fn set_integrator(&mut self, value: f32, i_max: f32) {
        self.integrator = value.clamp(-i_max, i_max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filtered_derivative_is_the_low_pass_of_the_difference_quotient() {
        // The PID's derivative against the low-pass of the difference quotient written out.
        let g = PidGains { kp: 0.0, ki: 0.0, kd: 1.0, i_max: 0.0, d_lpf_hz: 20.0 };
        let (mut pid, mut d) = (Pid::new(), 0.0f32);
        let dt = 0.01;
        let mut last = 0.0f32;
        for k in 0..200 {
            let m = (k as f32 * 0.07).sin() * 3.0 + if k > 50 { 1.0 } else { 0.0 };
            let out = pid.update(&g, 0.0, m, StepTime::new(dt), Saturation::default());
            if k > 0 {
                let raw = -(m - last) / dt;
                d += crate::math::lpf_alpha(g.d_lpf_hz, dt) * (raw - d);
                assert!((out - d).abs() <= 1e-4 * (1.0 + d.abs()), "step {k}: {out} vs {d}");
            }
            last = m;
        }
    }

    #[test]
    fn filter_coefficient_follows_the_step_and_the_cut_off() {
        // Steps jittering inside the tolerance keep the coefficient; a new rate or cut-off
        // refreshes it, so the derivative stays the low-pass of the difference quotient.
        let mut f = FilterCoefficient::default();
        let exact = |dt: f32, hz: f32| crate::math::lpf_alpha(hz, dt);
        assert_eq!(f.get(0.010, 20.0), exact(0.010, 20.0));
        let kept = f.get(0.0109, 20.0);
        assert_eq!(kept, exact(0.010, 20.0));
        assert!((kept / exact(0.0109, 20.0) - 1.0).abs() < 0.05);
        assert_eq!(f.get(0.020, 20.0), exact(0.020, 20.0));
        assert_eq!(f.get(0.020, 5.0), exact(0.020, 5.0));
        assert_eq!(f.get(0.020, 0.0), 1.0);
    }

    const G: PidGains = PidGains { kp: 2.0, ki: 1.0, kd: 0.5, i_max: 0.3, d_lpf_hz: 0.0 };
    const FREE: Saturation = Saturation { upper: false, lower: false };

    #[test]
    fn derivative_acts_on_measurement_not_setpoint() {
        let mut pid = Pid::new();
        let g = PidGains { ki: 0.0, ..G };
        pid.update(&g, 0.0, 0.0, StepTime::new(0.01), FREE);
        // Set-point step: only P changes, no derivative kick.
        let u = pid.update(&g, 1.0, 0.0, StepTime::new(0.01), FREE);
        assert!((u - 2.0).abs() < 1e-6);
        // Measurement rising at 1/s: derivative opposes it.
        let u = pid.update(&g, 1.0, 0.01, StepTime::new(0.01), FREE);
        assert!((u - (2.0 * 0.99 - 0.5)).abs() < 1e-4, "{u}");
    }

    #[test]
    fn derivative_filter_smooths_a_spike() {
        let mut pid = Pid::new();
        let g = PidGains { kp: 0.0, ki: 0.0, kd: 1.0, i_max: 0.0, d_lpf_hz: 5.0 };
        pid.update(&g, 0.0, 0.0, StepTime::new(0.01), FREE);
        let u = pid.update(&g, 0.0, 0.01, StepTime::new(0.01), FREE);
        // Unfiltered this would be -1.0; a 5 Hz filter at 100 Hz passes about a quarter.
        assert!(u < -0.1 && u > -0.4, "{u}");
    }

    #[test]
    fn integrator_is_bounded_and_frozen_when_saturated() {
        let mut pid = Pid::new();
        let g = PidGains { kp: 0.0, kd: 0.0, ..G };
        for _ in 0..1000 {
            pid.update(&g, 1.0, 0.0, StepTime::new(0.01), FREE);
        }
        assert!((pid.integrator() - 0.3).abs() < 1e-6, "i_max limits");
        pid.reset();
        for _ in 0..100 {
            pid.update(&g, 1.0, 0.0, StepTime::new(0.01), Saturation { upper: true, lower: false });
        }
        assert_eq!(pid.integrator(), 0.0, "no wind-up into the upper limit");
        // ... but it may unwind in the other direction.
        pid.set_integrator(0.2, g.i_max);
        pid.update(&g, -1.0, 0.0, StepTime::new(0.01), Saturation { upper: true, lower: false });
        assert!(pid.integrator() < 0.2);
    }
}
