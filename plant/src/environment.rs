//! Environment: ISA atmosphere, steady wind, Dryden-class turbulence, scripted disturbances.

use crate::airframe::EnvironmentParams;
use crate::config::{Disturbance, Turbulence};
use crate::rng::Pcg32;
use nalgebra::Vector3;

/// Specific gas constant of dry air, J/(kg K).
const R_AIR: f64 = 287.053;

/// Air state at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    pub pressure_pa: f64,
    pub temperature_k: f64,
    pub density_kg_m3: f64,
}

/// ISA troposphere at `alt_msl_m`; the density is multiplied by `air_density_scale`
/// (0 turns the aerodynamics off for vacuum checks).
pub fn atmosphere(p: &EnvironmentParams, alt_msl_m: f64) -> Air {
    let t = p.sea_level_temperature_k - p.lapse_rate_k_m * alt_msl_m;
    let exponent = p.gravity_m_s2 / (R_AIR * p.lapse_rate_k_m);
    let pressure = p.sea_level_pressure_pa * (t / p.sea_level_temperature_k).powf(exponent);
    Air {
        pressure_pa: pressure,
        temperature_k: t,
        density_kg_m3: p.air_density_scale * pressure / (R_AIR * t),
    }
}

/// Largest altitude step over which `DensityTrack` extrapolates before it recomputes.
const DENSITY_TRACK_SPAN_M: f64 = 1.0;

/// `atmosphere`'s density along a trajectory without its power function every physics step:
/// the second-order Taylor expansion about the last altitude where it was worked out, redone
/// after a metre of climb or descent. With rho ~ (T/T0)^n, n = g/(R L) - 1 (4.26 in the ISA
/// troposphere), the first term left out is n (n-1) (n-2) / 6 (L dh / T)^3 of the density:
/// below 1e-13 within the metre.
#[derive(Clone, Copy, Debug)]
pub struct DensityTrack {
    alt_msl_m: f64,
    density_kg_m3: f64,
    /// d rho / dh / rho and d2 rho / dh2 / (2 rho) at `alt_msl_m`.
    slope_per_m: f64,
    curvature_per_m2: f64,
}

impl DensityTrack {
    pub fn new(p: &EnvironmentParams, alt_msl_m: f64) -> DensityTrack {
        let air = atmosphere(p, alt_msl_m);
        let n = p.gravity_m_s2 / (R_AIR * p.lapse_rate_k_m) - 1.0;
        let l_over_t = p.lapse_rate_k_m / air.temperature_k;
        DensityTrack {
            alt_msl_m,
            density_kg_m3: air.density_kg_m3,
            slope_per_m: -n * l_over_t,
            curvature_per_m2: 0.5 * n * (n - 1.0) * l_over_t * l_over_t,
        }
    }

    /// Density at `alt_msl_m` (re-centred there when it is more than a metre away).
    pub fn density_kg_m3(&mut self, p: &EnvironmentParams, alt_msl_m: f64) -> f64 {
        let dh = alt_msl_m - self.alt_msl_m;
        if dh.is_nan() || dh.abs() > DENSITY_TRACK_SPAN_M {
            *self = DensityTrack::new(p, alt_msl_m);
            return self.density_kg_m3;
        }
        self.density_kg_m3 * (1.0 + dh * (self.slope_per_m + dh * self.curvature_per_m2))
    }
}

/// Pressure altitude (ISA inverse) of a static pressure.
pub fn pressure_altitude_m(p: &EnvironmentParams, pressure_pa: f64) -> f64 {
    let exponent = R_AIR * p.lapse_rate_k_m / p.gravity_m_s2;
    p.sea_level_temperature_k / p.lapse_rate_k_m
        * (1.0 - (pressure_pa / p.sea_level_pressure_pa).powf(exponent))
}

/// Dryden-class gusts: each body-axis component is a first-order Gauss-Markov process with RMS
/// `intensity` and correlation time `scale / V` (the first-order form of the Dryden spectra),
/// stepped exactly in discrete time. Own random stream, so gusts do not depend on sensor noise.
#[derive(Clone, Debug)]
pub struct Gusts {
    spec: Option<Turbulence>,
    rng: Pcg32,
    gust_body_m_s: Vector3<f64>,
}

/// Speed floor for the gust correlation time (hover: frozen turbulence convected by 1 m/s wind).
const MIN_CONVECTION_SPEED_M_S: f64 = 1.0;

impl Gusts {
    pub fn new(spec: Option<Turbulence>, seed: u64) -> Gusts {
        let mut g =
            Gusts { spec, rng: Pcg32::new(seed, 0x7475_7262), gust_body_m_s: Vector3::zeros() };
        if let Some(t) = spec {
            let s = g.rng.normal3(t.intensity_m_s);
            g.gust_body_m_s = Vector3::from(s);
        }
        g
    }

    /// Advance by `dt_s` at airspeed `airspeed_m_s`.
    pub fn update(&mut self, dt_s: f64, airspeed_m_s: f64) {
        let Some(t) = self.spec else { return };
        if t.intensity_m_s <= 0.0 || t.scale_m <= 0.0 {
            return;
        }
        let tau = t.scale_m / airspeed_m_s.max(MIN_CONVECTION_SPEED_M_S);
        let a = (-dt_s / tau).exp();
        let b = t.intensity_m_s * (1.0 - a * a).sqrt();
        let n = self.rng.normal3(b);
        self.gust_body_m_s = self.gust_body_m_s * a + Vector3::from(n);
    }

    /// Present gust velocity of the air, body axes.
    pub fn body_m_s(&self) -> Vector3<f64> {
        self.gust_body_m_s
    }
}

/// Sum of the scripted disturbances active at `t_s`: (force, torque) in body axes.
pub fn disturbance_at(list: &[Disturbance], t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
    let mut f = Vector3::zeros();
    let mut m = Vector3::zeros();
    for d in list {
        if t_s >= d.start_s && t_s < d.start_s + d.duration_s {
            f += Vector3::from(d.force_body_n);
            m += Vector3::from(d.torque_body_nm);
        }
    }
    (f, m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Airframe;

    #[test]
    fn isa_values() {
        let p = Airframe::pacflyer().environment;
        let a0 = atmosphere(&p, 0.0);
        assert!((a0.density_kg_m3 - 1.225).abs() < 0.001);
        let a1 = atmosphere(&p, 1000.0);
        assert!((a1.pressure_pa - 89874.6).abs() < 5.0);
        assert!((pressure_altitude_m(&p, a1.pressure_pa) - 1000.0).abs() < 1e-6);
    }

    #[test]
    fn density_track_follows_the_isa() {
        let p = Airframe::pacflyer().environment;
        let mut track = DensityTrack::new(&p, 488.0);
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            // A climb and descent of 500 m in 5 mm steps, then a jump.
            let alt = 488.0 + 500.0 * (std::f64::consts::PI * i as f64 / 20_000.0).sin();
            let exact = atmosphere(&p, alt).density_kg_m3;
            worst = worst.max((track.density_kg_m3(&p, alt) - exact).abs() / exact);
        }
        assert!(worst < 1e-12, "largest relative difference {worst:e}");
        let exact = atmosphere(&p, 3000.0).density_kg_m3;
        assert_eq!(track.density_kg_m3(&p, 3000.0), exact);
    }

    #[test]
    fn gust_rms_matches_intensity() {
        let mut g = Gusts::new(Some(Turbulence { intensity_m_s: 2.0, scale_m: 50.0 }), 7);
        let mut sum2 = 0.0;
        let n = 200_000;
        for _ in 0..n {
            g.update(0.01, 20.0);
            sum2 += g.body_m_s().x.powi(2);
        }
        let rms = (sum2 / n as f64).sqrt();
        assert!((rms - 2.0).abs() < 0.2, "rms {rms}");
    }
}
