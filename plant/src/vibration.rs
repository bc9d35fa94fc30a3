//! IMU vibration at the rotor frequencies: what the accelerometer and the gyro of a real
//! airframe pick up from its propellers, added to the IMU's samples at the physics rate (the
//! aircraft's motion does not see it).
//!
//! Per rotor, with phase phi its shaft angle and s = (w / w_max)^2 (a mass imbalance's force
//! and the blade loads' pulsation both grow with the shaft speed squared):
//! - 1P (once per revolution, mass and aerodynamic imbalance): a vector of amplitude
//!   `A_1P s` turning with the shaft in the disc plane;
//! - blade pass (`blades` times per revolution, each blade passing the airframe): amplitude
//!   `A_BP s` along the thrust axis, `cos(blades phi)`;
//! - the gyro's part: the same vector times `gyro_per_accel` (rad/s per m/s^2), the rotation
//!   the imbalance's moment about the CoG gives the frame.
//!
//! The amplitudes are `[sensors]`'s `vibration_*` values (assumed, docs/airframe.md); the whole
//! effect scales with `vibration_scale` (0 switches it off). The tones pass the IMU chip's own
//! low-pass (the MPU-6000's DLPF at `imu_accel_bandwidth_hz`, modelled as a second-order
//! Butterworth, bilinear at the physics rate; the data sheet gives only its bandwidth and
//! delay), which the aircraft's motion, far below it, is taken to pass unchanged. The step
//! means that the plant delivers average the physics-rate samples, so a sensor read at the
//! step rate meets what that sampling makes of the rotor tones (mostly averaged away, partly
//! aliased to low frequency).

use crate::airframe::SensorParams;
use nalgebra::Vector3;

/// Vibration amplitudes of one airframe and the three rotors' shaft phases.
#[derive(Clone, Debug)]
pub struct Vibration {
    accel_1p_m_s2: f64,
    accel_blade_pass_m_s2: f64,
    gyro_per_accel_rad_s_per_m_s2: f64,
    blades: f64,
    /// 1 / w_max^2 of each rotor.
    inv_max_speed2: [f64; 3],
    /// Shaft angles in turns, 0..1.
    phase_turns: [f64; 3],
    dlpf: [Biquad; 3],
    /// (axis, e1, e2) of each rotor's disc as last worked out.
    discs: [(Vector3<f64>, Vector3<f64>, Vector3<f64>); 3],
}

/// A second-order Butterworth low-pass by the bilinear transform (prewarped at its corner),
/// transposed direct form II.
#[derive(Clone, Copy, Debug)]
pub struct Biquad {
    b0: f64,
    a1: f64,
    a2: f64,
    z1: f64,
    z2: f64,
}

impl Biquad {
    pub fn low_pass(corner_hz: f64, rate_hz: f64) -> Biquad {
        let k = (std::f64::consts::PI * (corner_hz / rate_hz).min(0.49)).tan();
        let r2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + r2 * k + k * k);
        Biquad {
            b0: k * k * norm,
            a1: 2.0 * (k * k - 1.0) * norm,
            a2: (1.0 - r2 * k + k * k) * norm,
            z1: 0.0,
            z2: 0.0,
        }
    }

    /// Its gain at `f_hz`: 1 / sqrt(1 + (tan(pi f / fs) / tan(pi fc / fs))^4).
    pub fn gain(corner_hz: f64, rate_hz: f64, f_hz: f64) -> f64 {
        let pi = std::f64::consts::PI;
        let ratio = (pi * f_hz / rate_hz).tan() / (pi * (corner_hz / rate_hz).min(0.49)).tan();
        1.0 / (1.0 + ratio.powi(4)).sqrt()
    }

    pub fn apply(&mut self, x: f64) -> f64 {
        // b1 = 2 b0, b2 = b0.
        let y = self.b0 * x + self.z1;
        self.z1 = 2.0 * self.b0 * x - self.a1 * y + self.z2;
        self.z2 = self.b0 * x - self.a2 * y;
        y
    }
}

impl Vibration {
    /// The vibration of `p` for rotors whose top speeds are `max_speed_rad_s`; None when
    /// `vibration_scale` is 0 (or not a positive number).
    /// The IMU's low-pass runs at `physics_rate_hz`.
    pub fn new(
        p: &SensorParams,
        max_speed_rad_s: [f64; 3],
        physics_rate_hz: f64,
    ) -> Option<Vibration> {
        let scale = p.vibration_scale;
        if !(scale.is_finite() && scale > 0.0) {
            return None;
        }
        Some(Vibration {
            accel_1p_m_s2: scale * p.vibration_1p_m_s2,
            accel_blade_pass_m_s2: scale * p.vibration_blade_pass_m_s2,
            gyro_per_accel_rad_s_per_m_s2: p.vibration_gyro_per_accel_s,
            blades: p.vibration_blades as f64,
            inv_max_speed2: max_speed_rad_s.map(|w| 1.0 / (w * w)),
            // Distinct starting angles: the rotors are not phase-locked.
            phase_turns: [0.0, 0.33, 0.67],
            discs: [(Vector3::zeros(), Vector3::zeros(), Vector3::zeros()); 3],
            dlpf: [Biquad::low_pass(p.imu_accel_bandwidth_hz, physics_rate_hz); 3],
        })
    }

    /// Turn each rotor's phase by its speed over `dt_s` and return the (accelerometer, gyro)
    /// vibration at the new phases. `axes` are the unit thrust axes (body), `signs` the
    /// spin senses of `rotor::reaction_signs` (+1: spin vector along -axis).
    pub fn advance(
        &mut self,
        speeds_rad_s: &[f64; 3],
        axes: &[Vector3<f64>; 3],
        signs: &[f64; 3],
        dt_s: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut accel = Vector3::zeros();
        for i in 0..3 {
            let w = speeds_rad_s[i].max(0.0);
            self.phase_turns[i] = (self.phase_turns[i] + w * dt_s / std::f64::consts::TAU).fract();
            if w == 0.0 {
                continue;
            }
            if self.discs[i].0 != axes[i] {
                let (e1, e2) = disc_axes(&axes[i]);
                self.discs[i] = (axes[i], e1, e2);
            }
            accel += self.rotor_accel(i, w, signs[i]);
        }
        for k in 0..3 {
            accel[k] = self.dlpf[k].apply(accel[k]);
        }
        (accel, accel * self.gyro_per_accel_rad_s_per_m_s2)
    }

    /// Rotor `i`'s accelerometer vibration at speed `w` and its present phase.
    fn rotor_accel(&self, i: usize, w: f64, sign: f64) -> Vector3<f64> {
        let (axis, e1, e2) = &self.discs[i];
        let s = w * w * self.inv_max_speed2[i];
        let turns = self.phase_turns[i];
        let (sp, cp) = crate::fastmath::sin_cos_turns(turns);
        // The shaft turns about -sign * axis = e1 x e2 * (-sign).
        let in_plane = (e1 * cp - e2 * (sign * sp)) * (self.accel_1p_m_s2 * s);
        let blade = if self.blades == 2.0 {
            cp * cp - sp * sp
        } else {
            crate::fastmath::sin_cos_turns((self.blades * turns).fract()).1
        };
        let axial = axis * (self.accel_blade_pass_m_s2 * s * blade);
        in_plane + axial
    }
}

/// Two unit vectors spanning the disc plane of `axis` with e1 x e2 = axis: e1 along body y
/// projected into the plane (body x for an axis along y).
fn disc_axes(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let y = Vector3::new(0.0, 1.0, 0.0);
    let e1 = y - axis * axis.dot(&y);
    let e1 = if e1.norm_squared() > 1e-6 {
        e1.normalize()
    } else {
        Vector3::new(1.0, 0.0, 0.0) - axis * axis.x
    };
    let e1 = e1.normalize();
    (e1, axis.cross(&e1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::Airframe;

    /// Amplitude of the tone at `f_hz` in `x` sampled at `fs_hz` (a single-bin DFT, the
    /// record a whole number of periods long).
    fn tone_amplitude(x: &[f64], f_hz: f64, fs_hz: f64) -> f64 {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate() {
            let a = std::f64::consts::TAU * f_hz * k as f64 / fs_hz;
            re += v * a.cos();
            im -= v * a.sin();
        }
        2.0 * (re * re + im * im).sqrt() / x.len() as f64
    }

    /// One rotor at a constant speed sampled at 10 kHz: the 1P tone in the disc plane and the
    /// blade-pass tone along the axis have the stated amplitudes times (w / w_max)^2, and the
    /// spectrum's peak is at the shaft frequency.
    #[test]
    fn spectrum_peaks_at_the_rotor_frequencies_with_the_stated_amplitudes() {
        let p = SensorParams { vibration_scale: 1.0, ..Airframe::pacflyer().sensors };
        let w_max = 700.0;
        let fs = 10_000.0;
        let mut v = Vibration::new(&p, [w_max, w_max, w_max], fs).expect("vibration on");
        // 100 Hz shaft frequency: exactly 100 revolutions in the 1 s record.
        let w = std::f64::consts::TAU * 100.0;
        let axes = [Vector3::new(0.0, 0.0, -1.0); 3];
        let (mut x, mut y, mut z, mut gx) = (vec![], vec![], vec![], vec![]);
        // 0.2 s for the low-pass to settle, then a 1 s record.
        for _ in 0..2_000 {
            v.advance(&[w, 0.0, 0.0], &axes, &[1.0, -1.0, -1.0], 1.0 / fs);
        }
        for _ in 0..10_000 {
            let (a, g) = v.advance(&[w, 0.0, 0.0], &axes, &[1.0, -1.0, -1.0], 1.0 / fs);
            x.push(a.x);
            y.push(a.y);
            z.push(a.z);
            gx.push(g.x);
        }
        let s = (w / w_max).powi(2);
        let bp_hz = 100.0 * p.vibration_blades as f64;
        let dlpf = |f: f64| Biquad::gain(p.imu_accel_bandwidth_hz, fs, f);
        let a1 = p.vibration_scale * p.vibration_1p_m_s2 * s * dlpf(100.0);
        let abp = p.vibration_scale * p.vibration_blade_pass_m_s2 * s * dlpf(bp_hz);
        for (name, got, want) in [
            ("x 1P", tone_amplitude(&x, 100.0, fs), a1),
            ("y 1P", tone_amplitude(&y, 100.0, fs), a1),
            ("z blade pass", tone_amplitude(&z, bp_hz, fs), abp),
            ("z 1P", tone_amplitude(&z, 100.0, fs), 0.0),
            ("x blade pass", tone_amplitude(&x, bp_hz, fs), 0.0),
            ("gyro x 1P", tone_amplitude(&gx, 100.0, fs), a1 * p.vibration_gyro_per_accel_s),
        ] {
            assert!((got - want).abs() < 2e-3 * a1, "{name}: {got} against {want}");
        }
        // The peak of the x spectrum over 1-1000 Hz is the shaft frequency.
        let peak = (1..1000)
            .map(|f| (f, tone_amplitude(&x, f as f64, fs)))
            .fold((0, 0.0), |b, c| if c.1 > b.1 { c } else { b });
        assert_eq!(peak.0, 100);
        // Scale 0: no vibration.
        let off = SensorParams { vibration_scale: 0.0, ..p };
        assert!(Vibration::new(&off, [w_max; 3], fs).is_none());
        // The low-pass's gain at the corner is 1 / sqrt 2.
        assert!((dlpf(p.imu_accel_bandwidth_hz) - 0.5f64.sqrt()).abs() < 1e-12);
    }
}
