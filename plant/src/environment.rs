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
