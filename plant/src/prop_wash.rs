//! The slipstream of a rotor over the lifting surfaces behind it (momentum theory).
//!
//! A rotor of radius R with induced velocity v_i at the disc (Glauert's, `rotor`) pushes the air
//! along minus its thrust axis. Along the slipstream, at a distance s from the disc, the ideal
//! (vortex-cylinder) rotor induces `v(s) = v_i (1 + s / sqrt(s^2 + R^2))`: v_i at the disc,
//! 2 v_i in the far wake (momentum theory), and the inflow's v_i (1 - ...) ahead of it, so the
//! model is continuous through the disc plane. The stream tube contracts as mass conservation
//! says, `r(s) = R sqrt((V_a + v_i) / (V_a + v(s)))` (V_a the axial speed through the disc,
//! `R / sqrt(2)` far behind a hovering rotor). The tube's axis leaves the hub along the far
//! wake's velocity relative to the aircraft, the free stream at the hub plus 2 v_i along minus
//! the thrust axis, so the tilt and the airspeed set where it goes (Leishman, *Principles of
//! Helicopter Aerodynamics*, 2006, ch. 2 and 3; the skewed far wake of a rotor in forward flight).
//!
//! A strip (a spanwise piece of a wing or tail, `aero`) is in the tube over the part of its span
//! that lies inside the tube's circle at the strip's station; that part sees the strip's own air
//! velocity plus the induced velocity along minus the thrust axis, the rest the free stream.
//! Left out: the swirl of the slipstream, the tube's growth by mixing further downstream, the
//! deflection of the slipstream by the wing itself, and a surface inside the disc's own plane
//! (a propeller cannot turn through a wing; the airframe file must place them apart).

use nalgebra::Vector3;

/// One rotor's flow state: where its slipstream starts and how fast it is.
#[derive(Clone, Copy, Debug, Default)]
pub struct RotorFlow {
    /// Hub position relative to the CoG, body axes.
    pub hub_m: Vector3<f64>,
    /// Unit thrust axis, body.
    pub axis: Vector3<f64>,
    /// The hub's velocity relative to the air, body axes.
    pub v_hub_m_s: Vector3<f64>,
    /// Glauert's induced velocity at the disc (0: no slipstream).
    pub induced_velocity_m_s: f64,
    pub radius_m: f64,
}

/// Where the slipstream stands at one point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WashAt {
    /// Distance along the slipstream from the disc (negative: ahead of it).
    pub s_m: f64,
    /// Induced velocity at that station.
    pub induced_m_s: f64,
    /// Stream tube radius at that station.
    pub tube_radius_m: f64,
    /// The point's distance from the tube's axis, its spanwise part along `span_dir` and the
    /// rest.
    pub span_offset_m: f64,
    pub height_m: f64,
}

impl RotorFlow {
    /// The slipstream at point `p_m` (relative to the CoG, body), the span measured along
    /// `span_dir`; None when the rotor makes no slipstream.
    pub fn at(&self, p_m: &Vector3<f64>, span_dir: &Vector3<f64>) -> Option<WashAt> {
        let vi = self.induced_velocity_m_s;
        if vi <= 0.0 {
            return None;
        }
        let far = -self.v_hub_m_s - self.axis * (2.0 * vi);
        let far_speed = far.norm();
        if far_speed <= 0.0 {
            return None;
        }
        let d = far / far_speed;
        let r = p_m - self.hub_m;
        let s = r.dot(&d);
        let big_r = self.radius_m;
        let induced = vi * (1.0 + s / (s * s + big_r * big_r).sqrt());
        let va = self.v_hub_m_s.dot(&self.axis).max(0.0);
        let tube = big_r * ((va + vi) / (va + induced)).sqrt();
        let perp = r - d * s;
        let span_offset = perp.dot(span_dir);
        let height = (perp - span_dir * span_offset).norm();
        Some(WashAt {
            s_m: s,
            induced_m_s: induced,
            tube_radius_m: tube,
            span_offset_m: span_offset,
            height_m: height,
        })
    }

    /// The part of a strip (centre `p_m`, span `span_len_m` along `span_dir`) inside the
    /// slipstream, and the velocity to add to the strip's own air-relative velocity there:
    /// (0, zero) outside.
    pub fn strip_wash(
        &self,
        p_m: &Vector3<f64>,
        span_dir: &Vector3<f64>,
        span_len_m: f64,
    ) -> (f64, Vector3<f64>) {
        let Some(w) = self.at(p_m, span_dir) else {
            return (0.0, Vector3::zeros());
        };
        if w.height_m >= w.tube_radius_m {
            return (0.0, Vector3::zeros());
        }
        // The chord of the tube's circle along the span at this height, and its overlap with
        // the strip's span [offset - L/2, offset + L/2] (the axis at 0).
        let half = (w.tube_radius_m * w.tube_radius_m - w.height_m * w.height_m).sqrt();
        let lo = (w.span_offset_m - 0.5 * span_len_m).max(-half);
        let hi = (w.span_offset_m + 0.5 * span_len_m).min(half);
        let fraction = ((hi - lo) / span_len_m).clamp(0.0, 1.0);
        if fraction == 0.0 {
            return (0.0, Vector3::zeros());
        }
        // The air moves along -axis at v(s); the strip's velocity relative to it gains +axis v(s).
        (fraction, self.axis * w.induced_m_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hover_rotor(thrust_n: f64, rho: f64, radius_m: f64) -> RotorFlow {
        let area = std::f64::consts::PI * radius_m * radius_m;
        RotorFlow {
            hub_m: Vector3::zeros(),
            axis: Vector3::new(1.0, 0.0, 0.0),
            v_hub_m_s: Vector3::zeros(),
            induced_velocity_m_s: (thrust_n / (2.0 * rho * area)).sqrt(),
            radius_m,
        }
    }

    /// A rotor at rest blowing aft (thrust forward): momentum theory's far-wake velocity 2 v_i
    /// and contracted radius R / sqrt(2) far behind it, v_i at the disc, and the vortex
    /// cylinder's v_i (1 + s / sqrt(s^2 + R^2)) between.
    #[test]
    fn slipstream_velocity_and_radius_follow_momentum_theory() {
        let (t, rho, big_r) = (18.75, 1.15, 0.1778);
        let rotor = hover_rotor(t, rho, big_r);
        let vi = (t / (2.0 * rho * std::f64::consts::PI * big_r * big_r)).sqrt();
        let span = Vector3::new(0.0, 1.0, 0.0);
        let far = rotor.at(&Vector3::new(-100.0, 0.0, 0.0), &span).unwrap();
        assert!((far.induced_m_s - 2.0 * vi).abs() < 1e-5 * vi, "{far:?}");
        assert!((far.tube_radius_m - big_r / 2f64.sqrt()).abs() < 1e-5 * big_r);
        let disc = rotor.at(&Vector3::zeros(), &span).unwrap();
        assert!(
            (disc.induced_m_s - vi).abs() < 1e-12 && (disc.tube_radius_m - big_r).abs() < 1e-12
        );
        let s = 2.0 * big_r;
        let mid = rotor.at(&Vector3::new(-s, 0.0, 0.0), &span).unwrap();
        assert!((mid.induced_m_s - vi * (1.0 + 2.0 / 5f64.sqrt())).abs() < 1e-12);
        // A strip wider than the tube far behind: the tube's diameter of it is blown, at 2 v_i.
        let (f, v) = rotor.strip_wash(&Vector3::new(-100.0, 0.0, 0.0), &span, 1.0);
        assert!((f - 2.0 * big_r / 2f64.sqrt()).abs() < 1e-5, "{f}");
        assert!((v - Vector3::new(2.0 * vi, 0.0, 0.0)).norm() < 1e-5 * vi);
        // Beside the tube, above it, and with the rotor stopped: nothing.
        assert_eq!(rotor.strip_wash(&Vector3::new(-1.0, 0.5, 0.0), &span, 0.2).0, 0.0);
        assert_eq!(rotor.strip_wash(&Vector3::new(-1.0, 0.0, 0.2), &span, 0.2).0, 0.0);
        let stopped = RotorFlow { induced_velocity_m_s: 0.0, ..rotor };
        assert_eq!(stopped.strip_wash(&Vector3::new(-1.0, 0.0, 0.0), &span, 0.2).0, 0.0);
    }

    /// Flying forward the tube's axis follows the far wake's velocity: a rotor pointing up
    /// (thrust -z) at 10 m/s blows down and back, so a surface straight below the hub leaves
    /// the tube once the wake is swept back past it.
    #[test]
    fn the_free_stream_sweeps_the_slipstream_back() {
        let span = Vector3::new(0.0, 1.0, 0.0);
        let mut rotor = hover_rotor(18.75, 1.15, 0.1778);
        rotor.axis = Vector3::new(0.0, 0.0, -1.0);
        let below = Vector3::new(0.0, 0.0, 0.5);
        assert!(rotor.strip_wash(&below, &span, 0.2).0 > 0.0);
        rotor.v_hub_m_s = Vector3::new(10.0, 0.0, 0.0);
        assert_eq!(rotor.strip_wash(&below, &span, 0.2).0, 0.0);
        let behind = Vector3::new(-0.5 * 10.0 / (2.0 * rotor.induced_velocity_m_s), 0.0, 0.5);
        assert!(rotor.strip_wash(&behind, &span, 0.2).0 > 0.0);
    }
}
