//! Second-order low-pass on three axes: a Butterworth section by the bilinear transform,
//! prewarped so that its corner is exactly the cut-off (the filter ArduPilot's
//! INS_GYRO_FILTER selects, its `LowPassFilter2p`; the coefficients here are derived afresh).
//!
//! H(z) = b0 (1 + z^-1)^2 / (1 + a1 z^-1 + a2 z^-2), with k = tan(pi fc / fs):
//! b0 = k^2 / (1 + sqrt2 k + k^2), a1 = 2 (k^2 - 1) / (...), a2 = (1 - sqrt2 k + k^2) / (...).
//! Its gain is 1 at DC, 1 / sqrt 2 at the cut-off and
//! 1 / sqrt(1 + (tan(pi f / fs) / k)^4) at any f below fs / 2; 0 at fs / 2.
//!
//! Cost per step (transposed direct form II, b1 = 2 b0 and b2 = b0 folded in): 3 multiplies
//! and 5 additions per axis, 9 and 15 for the three. The coefficients (one `tan`, one
//! division) are worked out only when the cut-off or the rate changes.

use super::f;
use super::Vec3;

/// Coefficients of one section; the numerator is b0 (1, 2, 1).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coefficients {
    b0: f32,
    a1: f32,
    a2: f32,
}

impl Coefficients {
    /// The Butterworth section of corner `cutoff_hz` at `rate_hz`; `None` (pass through) for
    /// a cut-off of 0 or less, or at or above half the rate (nothing to take away there).
    fn butterworth(cutoff_hz: f32, rate_hz: f32) -> Option<Coefficients> {
        if !(cutoff_hz > 0.0 && rate_hz > 0.0 && cutoff_hz < 0.5 * rate_hz) {
            return None;
        }
        let k = f::tanf(core::f32::consts::PI * cutoff_hz / rate_hz);
        let k2 = k * k;
        let r2k = core::f32::consts::SQRT_2 * k;
        let norm = 1.0 / (1.0 + r2k + k2);
        Some(Coefficients {
            b0: k2 * norm,
            a1: 2.0 * (k2 - 1.0) * norm,
            a2: (1.0 - r2k + k2) * norm,
        })
    }
}

/// The filter on three axes, with the cut-off and rate its coefficients are for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass2 {
    cutoff_hz: f32,
    rate_hz: f32,
    c: Option<Coefficients>,
    z1: Vec3,
    z2: Vec3,
    /// The state holds a past input (false: the next input starts it in steady state).
    primed: bool,
}

impl Default for LowPass2 {
    fn default() -> Self {
        Self::new()
    }
}

impl LowPass2 {
    /// Not configured: passes its input through until [`configure`](Self::configure).
    pub const fn new() -> Self {
        LowPass2 {
            cutoff_hz: 0.0,
            rate_hz: 0.0,
            c: None,
            z1: Vec3::ZERO,
            z2: Vec3::ZERO,
            primed: false,
        }
    }

    /// Set the cut-off (0 = off) and the rate the filter is stepped at. Cheap when neither
    /// changed (two comparisons), so it can be called before every step; a change restarts
    /// the filter from its next input.
    pub fn configure(&mut self, cutoff_hz: f32, rate_hz: f32) {
        if cutoff_hz != self.cutoff_hz || rate_hz != self.rate_hz {
            self.cutoff_hz = cutoff_hz;
            self.rate_hz = rate_hz;
            self.c = Coefficients::butterworth(cutoff_hz, rate_hz);
            self.primed = false;
        }
    }

    /// The filter is on (a cut-off inside (0, rate / 2)).
    pub fn active(&self) -> bool {
        self.c.is_some()
    }

    /// Start again from the next input (as if it had always been that value).
    pub fn reset(&mut self) {
        self.primed = false;
    }

    /// One step: the filtered value of `x`. The first input after a (re)start sets the state
    /// to where a constant `x` would have left it, so there is no transient from zero.
    pub fn apply(&mut self, x: Vec3) -> Vec3 {
        let Some(c) = self.c else {
            return x;
        };
        if !self.primed {
            // Steady state of a constant input x: y = x, z1 = (1 - b0) x, z2 = (b0 - a2) x.
            self.z1 = x * (1.0 - c.b0);
            self.z2 = x * (c.b0 - c.a2);
            self.primed = true;
            return x;
        }
        let bx = x * c.b0;
        let y = bx + self.z1;
        self.z1 = bx + bx - y * c.a1 + self.z2;
        self.z2 = bx - y * c.a2;
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic gain of the prewarped Butterworth section at `f_hz`.
    fn analytic_gain(cutoff_hz: f64, rate_hz: f64, f_hz: f64) -> f64 {
        let pi = std::f64::consts::PI;
        let ratio = (pi * f_hz / rate_hz).tan() / (pi * cutoff_hz / rate_hz).tan();
        1.0 / (1.0 + ratio.powi(4)).sqrt()
    }

    /// Amplitude and phase (rad, negative = lag) of the filter's steady response to a unit
    /// sine at `f_hz` on each axis, from a single-bin DFT over whole periods after 2 s.
    fn response(cutoff_hz: f32, rate_hz: f32, f_hz: f64) -> [(f64, f64); 3] {
        let mut lp = LowPass2::new();
        lp.configure(cutoff_hz, rate_hz);
        let fs = rate_hz as f64;
        let w = std::f64::consts::TAU * f_hz / fs;
        let settle = (2.0 * fs) as usize;
        // A whole number of periods: f_hz is chosen so that fs / f_hz * m is an integer.
        let n = (10.0 * fs) as usize;
        let mut sums = [(0.0f64, 0.0f64); 3];
        for k in 0..settle + n {
            let s = (w * k as f64).sin() as f32;
            // Axis 1 and 2 get the input scaled: the axes are independent and linear.
            let y = lp.apply(Vec3::new(s, 2.0 * s, -0.5 * s));
            if k >= settle {
                let a = w * k as f64;
                for (i, (v, scale)) in [(y.x, 1.0), (y.y, 2.0), (y.z, -0.5)].into_iter().enumerate()
                {
                    let v = v as f64 / scale;
                    sums[i].0 += v * a.sin();
                    sums[i].1 += v * a.cos();
                }
            }
        }
        sums.map(|(s, c)| {
            let (s, c) = (2.0 * s / n as f64, 2.0 * c / n as f64);
            ((s * s + c * c).sqrt(), c.atan2(s))
        })
    }

    /// Gain 1 at DC (a step settles on its value), 1 / sqrt 2 at the cut-off, and the analytic
    /// gain elsewhere, at the fast task's 100 Hz and 20 Hz (INS_GYRO_FILTER's default) and at
    /// another pair.
    #[test]
    fn gain_matches_the_analytic_butterworth_response() {
        for (fc, fs) in [(20.0f32, 100.0f32), (20.0, 400.0), (8.0, 100.0)] {
            let mut lp = LowPass2::new();
            lp.configure(fc, fs);
            assert!(lp.active());
            // DC: a unit step from zero (primed at 0) ends at 1.
            lp.apply(Vec3::ZERO);
            let mut y = Vec3::ZERO;
            for _ in 0..(2.0 * fs) as usize {
                y = lp.apply(Vec3::new(1.0, -3.0, 0.25));
            }
            assert!(
                (y.x - 1.0).abs() < 1e-5 && (y.y + 3.0).abs() < 3e-5 && (y.z - 0.25).abs() < 1e-5
            );
            // 2 Hz, 5 Hz, the cut-off and 40 Hz: each a whole number of periods in 10 s.
            for f in [2.0, 5.0, fc as f64, 40.0] {
                let want = analytic_gain(fc as f64, fs as f64, f);
                for (axis, (gain, _)) in response(fc, fs, f).into_iter().enumerate() {
                    assert!(
                        (gain - want).abs() < 2e-3,
                        "{fc} Hz at {fs} Hz, {f} Hz axis {axis}: gain {gain}, analytic {want}"
                    );
                }
            }
            let (at_cutoff, phase) = response(fc, fs, fc as f64)[0];
            assert!((at_cutoff - 0.5f64.sqrt()).abs() < 2e-3, "gain at the cut-off {at_cutoff}");
            // A second-order Butterworth lags 90 deg at its corner (the bilinear map keeps it).
            assert!(
                (phase + std::f64::consts::FRAC_PI_2).abs() < 0.01,
                "phase at the cut-off {phase}"
            );
        }
    }

    /// Off (0 Hz, or a cut-off at or above half the rate): the input passes unchanged. A
    /// change of cut-off restarts the filter on its next input without a transient.
    #[test]
    fn off_passes_through_and_a_restart_has_no_transient() {
        let x = Vec3::new(0.3, -0.2, 0.1);
        for (fc, fs) in [(0.0, 100.0), (50.0, 100.0), (-1.0, 100.0)] {
            let mut lp = LowPass2::new();
            lp.configure(fc, fs);
            assert!(!lp.active());
            assert_eq!(lp.apply(x), x);
        }
        let mut lp = LowPass2::new();
        lp.configure(20.0, 100.0);
        // The first input passes unchanged and a constant stays constant.
        for _ in 0..5 {
            let y = lp.apply(x);
            assert!((y - x).norm() < 1e-6, "{y:?}");
        }
        lp.configure(10.0, 100.0);
        let y = lp.apply(x * 2.0);
        assert_eq!(y, x * 2.0);
        let y = lp.apply(x * 2.0);
        assert!((y - x * 2.0).norm() < 1e-6, "{y:?}");
    }
}
