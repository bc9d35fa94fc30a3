//! Ground contact: spring-damper points (gear legs and hard points: wing tips, nose, fin) on a
//! flat ground at NED down = 0, with regularised Coulomb friction.
//!
//! The normal force is k d + c d' (never pulling), so the aircraft rests on its gear, a hard
//! landing is damped out within a few bounces, and nothing sinks through the ground (any part of
//! the airframe that reaches the ground is a contact point). Friction is -mu N v_t / sqrt(v_t^2
//! + v_eps^2): Coulomb above a few mm/s, viscous below, which keeps the integration stiff-free.

use crate::airframe::GroundParams;
use nalgebra::{UnitQuaternion, Vector3};

#[derive(Clone, Debug)]
pub struct Ground {
    params: GroundParams,
    /// Contact points relative to the CoG, body axes.
    points_m: Vec<Vector3<f64>>,
    /// Largest distance of a contact point from the CoG: above this height no attitude
    /// brings a point to the ground.
    reach_m: f64,
}

/// Contact loads in body axes about the CoG.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactLoads {
    pub force_body_n: Vector3<f64>,
    pub torque_body_nm: Vector3<f64>,
    pub in_contact: bool,
}

impl Ground {
    pub fn new(params: &GroundParams, cog_m: [f64; 3]) -> Ground {
        let cog = Vector3::from(cog_m);
        let points_m: Vec<Vector3<f64>> =
            params.contacts_m.iter().map(|p| Vector3::from(*p) - cog).collect();
        let reach_m = points_m.iter().map(|r| r.norm()).fold(0.0, f64::max);
        Ground { params: params.clone(), points_m, reach_m }
    }

    /// Contact points relative to the CoG (body axes).
    pub fn points_m(&self) -> &[Vector3<f64>] {
        &self.points_m
    }

    pub fn loads(
        &self,
        pos_ned_m: &Vector3<f64>,
        vel_ned_m_s: &Vector3<f64>,
        attitude: &UnitQuaternion<f64>,
        rates_body_rad_s: &Vector3<f64>,
    ) -> ContactLoads {
        let p = &self.params;
        let mut out = ContactLoads::default();
        if pos_ned_m.z + self.reach_m < 0.0 {
            return out;
        }
        for r in &self.points_m {
            let r_ned = attitude * r;
            let depth = pos_ned_m.z + r_ned.z;
            if depth <= 0.0 {
                continue;
            }
            out.in_contact = true;
            let v = vel_ned_m_s + attitude * rates_body_rad_s.cross(r);
            let normal = (p.stiffness_n_m * depth + p.damping_n_s_m * v.z).max(0.0);
            let vt = Vector3::new(v.x, v.y, 0.0);
            let slip = (vt.norm_squared() + p.friction_slip_m_s * p.friction_slip_m_s).sqrt();
            let f_ned = Vector3::new(0.0, 0.0, -normal) - vt * (p.friction * normal / slip);
            let f_body = attitude.inverse() * f_ned;
            out.force_body_n += f_body;
            out.torque_body_nm += r.cross(&f_body);
        }
        out
    }
}
