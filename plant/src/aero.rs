//! Aerodynamics over the whole angle-of-attack range: wing (strips), horizontal and vertical
//! tail with their control surfaces, and fuselage drag.
//!
//! Each lifting surface uses one section model (`Section::coefficients`):
//! - attached flow: CL = CL0 + a (alpha) + a tau delta, CD = CD0 + CL^2 / (pi e AR), Cm = Cm0,
//!   with the finite-wing lift slope a = 2 pi AR / (2 + sqrt(AR^2 + 4));
//! - post-stall flat plate: CL = (CD90/2) sin 2alpha, CD = CD0 + CD90 sin^2 alpha, centre of
//!   pressure at half chord (Cm = -0.25 CN about the quarter chord);
//! - the two blend with the sigmoid of Beard & McLain (Small Unmanned Aircraft, eq. 4.10)
//!   around +-alpha_stall, so the model is continuous over -180..180 deg.
//!
//! Rate damping and the aileron/rudder/elevator moments come out of the geometry: every strip
//! sees its own local air velocity v + w x r. Downwash at the tail: eps = k * CL_wing.

pub use crate::aero_strips::Flow;
use crate::aero_strips::{LaneIn, StripBlocks, StripConst};
use crate::airframe::Airframe;
use crate::prop_wash::RotorFlow;
use nalgebra::Vector3;

/// Most wing strips per side (the strip sums keep one weight per strip on the stack).
pub const MAX_STRIPS_PER_SIDE: usize = 32;
/// Blocks of four strips: the wing's strips at most, or the tails' two.
const MAX_BLOCKS: usize = MAX_STRIPS_PER_SIDE / 2;

/// Section model of one lifting surface.
#[derive(Clone, Debug)]
pub struct Section {
    pub cl0: f64,
    pub lift_slope_per_rad: f64,
    pub cd0: f64,
    pub induced_k: f64,
    pub cm0: f64,
    pub alpha_stall_rad: f64,
    pub blend_per_rad: f64,
    pub cd90: f64,
}

/// Finite-wing lift-curve slope (Helmbold).
pub fn lift_slope_per_rad(aspect_ratio: f64) -> f64 {
    2.0 * std::f64::consts::PI * aspect_ratio / (2.0 + (aspect_ratio * aspect_ratio + 4.0).sqrt())
}

impl Section {
    /// A symmetric tail surface: no camber, no pitching moment of its own, Oswald factor 0.8
    /// (assumed: a plain low-aspect-ratio planform).
    fn tail(
        aspect_ratio: f64,
        cd0: f64,
        cd90: f64,
        alpha_stall_deg: f64,
        blend_per_rad: f64,
    ) -> Section {
        Section {
            cl0: 0.0,
            lift_slope_per_rad: lift_slope_per_rad(aspect_ratio),
            cd0,
            induced_k: 1.0 / (std::f64::consts::PI * 0.8 * aspect_ratio),
            cm0: 0.0,
            alpha_stall_rad: alpha_stall_deg.to_radians(),
            blend_per_rad,
            cd90,
        }
    }

    /// Blending weight of the flat-plate model (0 attached .. 1 fully separated).
    pub fn separation(&self, alpha: f64) -> f64 {
        let m = self.blend_per_rad;
        let a0 = self.alpha_stall_rad;
        let e1 = (-m * (alpha - a0)).exp();
        let e2 = (m * (alpha + a0)).exp();
        ((1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2))).clamp(0.0, 1.0)
    }

    /// (CL, CD, Cm about the quarter chord) at angle of attack `alpha` (any value) with a
    /// control deflection `delta_rad` (trailing edge towards the surface normal, i.e. down for
    /// the wing) of effectiveness `tau`.
    pub fn coefficients(&self, alpha: f64, delta_rad: f64, tau: f64) -> (f64, f64, f64) {
        let alpha = wrap_pi(alpha);
        let sigma = self.separation(alpha);
        let cl_att = self.cl0 + self.lift_slope_per_rad * (alpha + tau * delta_rad);
        let cd_att = self.cd0 + self.induced_k * cl_att * cl_att;
        let (s, c) = alpha.sin_cos();
        let cl_fp = 0.5 * self.cd90 * 2.0 * s * c;
        let cd_fp = self.cd0 + self.cd90 * s * s;
        let cn_fp = cl_fp * c + cd_fp * s;
        let cm_fp = -0.25 * cn_fp;
        (
            (1.0 - sigma) * cl_att + sigma * cl_fp,
            (1.0 - sigma) * cd_att + sigma * cd_fp,
            (1.0 - sigma) * self.cm0 + sigma * cm_fp,
        )
    }
}

fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut x = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    }
    x
}

/// Which control surface moves a strip, and with which sign.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Control {
    None,
    /// Sign of the aileron's trailing-edge-down deflection per positive aileron angle.
    Aileron(f64),
    Elevator,
    Rudder,
}

/// One strip / surface: quarter-chord point relative to the CoG, axes, area, chord.
#[derive(Clone, Debug)]
struct Strip {
    pos_m: Vector3<f64>,
    chord_dir: Vector3<f64>,
    normal: Vector3<f64>,
    span_dir: Vector3<f64>,
    area_m2: f64,
    chord_m: f64,
    section: usize,
    control: Control,
    tau: f64,
    downwash: bool,
}

/// Surface deflections in the actuator sign convention of `autopilot/src/types/actuators.rs`:
/// aileron positive = right trailing edge up; elevator positive = trailing edge up;
/// rudder positive = trailing edge right.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Surfaces {
    pub aileron_rad: f64,
    pub elevator_rad: f64,
    pub rudder_rad: f64,
}

/// Aerodynamic loads about the CoG in body axes, with diagnostics.
#[derive(Clone, Copy, Debug, Default)]
pub struct AeroLoads {
    pub force_body_n: Vector3<f64>,
    pub torque_body_nm: Vector3<f64>,
    /// Wing lift coefficient (area-weighted over the strips).
    pub cl_wing: f64,
}

/// The assembled aerodynamic model of an airframe.
#[derive(Clone, Debug)]
pub struct Aero {
    sections: Vec<Section>,
    strips: Vec<Strip>,
    /// The same strips for `loads`: the wing's first, then the tails (the horizontal one sees
    /// the wing's downwash).
    wing_strips: StripBlocks,
    tail_strips: StripBlocks,
    downwash_per_cl: f64,
    wing_area_m2: f64,
    fuselage_drag_area_m2: Vector3<f64>,
    /// Copies of the strips a rotor's slipstream can reach (`prop_wash`), the wing's and the
    /// tails'; empty without prop wash.
    wing_wash: WashSet,
    tail_wash: WashSet,
}

/// One strip that a rotor's slipstream can reach: its copy carries the blown part.
#[derive(Clone, Debug)]
struct WashCopy {
    rotor: usize,
    /// The strip's index in `Aero::strips` and its block and lane in its `StripBlocks`.
    strip: usize,
    block: usize,
    lane: usize,
    pos_m: Vector3<f64>,
    span_dir: Vector3<f64>,
    span_len_m: f64,
}

/// The blown copies of some strips: `copies` holds `meta[i]` at block i / 4, lane i % 4.
#[derive(Clone, Debug, Default)]
struct WashSet {
    copies: StripBlocks,
    meta: Vec<WashCopy>,
}

impl Aero {
    pub fn new(af: &Airframe) -> Aero {
        let w = &af.wing;
        let cog = Vector3::from(af.mass.cog_m);
        let ar = w.aspect_ratio();
        let wing = Section {
            cl0: w.cl0,
            lift_slope_per_rad: lift_slope_per_rad(ar),
            cd0: w.cd0,
            induced_k: 1.0 / (std::f64::consts::PI * w.oswald * ar),
            cm0: w.cm0,
            alpha_stall_rad: w.alpha_stall_deg.to_radians(),
            blend_per_rad: w.stall_blend_per_rad,
            cd90: w.cd90,
        };
        let ht = &af.htail;
        let vt = &af.vtail;
        let htail = Section::tail(
            ht.aspect_ratio,
            ht.cd0,
            ht.cd90,
            ht.alpha_stall_deg,
            w.stall_blend_per_rad,
        );
        let vtail = Section::tail(
            vt.aspect_ratio,
            vt.cd0,
            vt.cd90,
            vt.alpha_stall_deg,
            w.stall_blend_per_rad,
        );
        let mut strips = Vec::new();
        let n = w.strips_per_side;
        let semi = 0.5 * w.span_m;
        let (sg, cg) = w.dihedral_deg.to_radians().sin_cos();
        let (si, ci) = w.incidence_deg.to_radians().sin_cos();
        let chord_dir = Vector3::new(ci, 0.0, -si);
        for side in [1.0, -1.0] {
            // Normal (down-ish) tilted by dihedral; span_dir = normal x chord points to +y.
            let normal = Vector3::new(si * cg, side * sg, ci * cg).normalize();
            let span_dir = normal.cross(&chord_dir).normalize();
            for k in 0..n {
                let eta = (k as f64 + 0.5) / n as f64;
                let y = side * eta * semi * cg;
                let z = -eta * semi * sg;
                let control = if eta >= w.aileron_span_start {
                    // Positive aileron = right trailing edge up = right wing TE-down negative.
                    Control::Aileron(-side)
                } else {
                    Control::None
                };
                strips.push(Strip {
                    pos_m: Vector3::new(0.0, y, z) - cog,
                    chord_dir,
                    normal,
                    span_dir,
                    area_m2: w.chord_m * semi / n as f64,
                    chord_m: w.chord_m,
                    section: 0,
                    control,
                    tau: w.flap_effectiveness,
                    downwash: false,
                });
            }
        }
        let (sit, cit) = ht.incidence_deg.to_radians().sin_cos();
        let ht_chord = (ht.area_m2 / ht.aspect_ratio).sqrt();
        let ht_chord_dir = Vector3::new(cit, 0.0, -sit);
        let ht_normal = Vector3::new(sit, 0.0, cit);
        strips.push(Strip {
            pos_m: Vector3::new(-ht.arm_m, 0.0, ht.dz_m),
            chord_dir: ht_chord_dir,
            normal: ht_normal,
            span_dir: ht_normal.cross(&ht_chord_dir),
            area_m2: ht.area_m2,
            chord_m: ht_chord,
            section: 1,
            control: Control::Elevator,
            tau: ht.elevator_effectiveness,
            downwash: true,
        });
        let vt_normal = Vector3::new(0.0, 1.0, 0.0);
        let vt_chord_dir = Vector3::new(1.0, 0.0, 0.0);
        strips.push(Strip {
            pos_m: Vector3::new(-vt.arm_m, 0.0, vt.dz_m),
            chord_dir: vt_chord_dir,
            normal: vt_normal,
            span_dir: vt_normal.cross(&vt_chord_dir),
            area_m2: vt.area_m2,
            chord_m: (vt.area_m2 / vt.aspect_ratio).sqrt(),
            section: 2,
            control: Control::Rudder,
            tau: vt.rudder_effectiveness,
            downwash: false,
        });
        let f = &af.fuselage;
        let sections = vec![wing, htail, vtail];
        let (mut wing_strips, mut tail_strips) = (Vec::new(), Vec::new());
        let (mut wing_copies, mut tail_copies) = (Vec::new(), Vec::new());
        let (mut wing_meta, mut tail_meta) = (Vec::new(), Vec::new());
        let hubs = crate::rotor::hub_positions_m(af);
        let radii = [
            0.5 * af.front_propulsion.diameter_m,
            0.5 * af.front_propulsion.diameter_m,
            0.5 * af.rear_propulsion.diameter_m,
        ];
        let blowing = [af.prop_wash.front, af.prop_wash.front, af.prop_wash.rear];
        for (index, s) in strips.iter().enumerate() {
            let delta_per_surface = match s.control {
                Control::None => [0.0, 0.0, 0.0],
                Control::Aileron(sign) => [sign, 0.0, 0.0],
                Control::Elevator => [0.0, -1.0, 0.0],
                Control::Rudder => [0.0, 0.0, 1.0],
            };
            let c = StripConst {
                pos_m: s.pos_m,
                chord_dir: s.chord_dir,
                normal: s.normal,
                span_dir: s.span_dir,
                area_m2: s.area_m2,
                chord_m: s.chord_m,
                section: sections[s.section].clone(),
                tau: s.tau,
                is_wing: s.section == 0,
                delta_per_surface,
                downwash: s.downwash,
            };
            // A horizontal strip is a candidate for a rotor's slipstream when its span overlaps
            // the rotor's disc seen along the span (the tube is never wider than the disc
            // behind it; the fin, spanning vertically, is left out).
            let span_len = if s.section == 0 { w.span_m / 2.0 / n as f64 } else { ht_span(ht) };
            for r in 0..3 {
                let offset = (hubs[r] - s.pos_m).dot(&s.span_dir);
                let horizontal = s.span_dir.y.abs() > 0.9;
                if blowing[r] && horizontal && offset.abs() < radii[r] + 0.5 * span_len {
                    let (copies, meta, count) = if s.section == 0 {
                        (&mut wing_copies, &mut wing_meta, wing_strips.len())
                    } else {
                        (&mut tail_copies, &mut tail_meta, tail_strips.len())
                    };
                    copies.push(c.clone());
                    meta.push(WashCopy {
                        rotor: r,
                        strip: index,
                        block: count / 4,
                        lane: count % 4,
                        pos_m: s.pos_m,
                        span_dir: s.span_dir,
                        span_len_m: span_len,
                    });
                }
            }
            // The wing's lift sets the downwash: its strips go first, the tails after it
            // (together, in one block).
            if s.section == 0 {
                wing_strips.push(c);
            } else {
                tail_strips.push(c);
            }
        }
        assert!(wing_strips.len() <= 4 * MAX_BLOCKS && wing_copies.len() <= 4 * MAX_BLOCKS);
        Aero {
            sections,
            strips,
            wing_strips: StripBlocks::new(&wing_strips, 0.0),
            tail_strips: StripBlocks::new(&tail_strips, ht.downwash_per_cl),
            downwash_per_cl: ht.downwash_per_cl,
            wing_area_m2: w.area_m2(),
            fuselage_drag_area_m2: Vector3::new(
                f.drag_area_x_m2,
                f.drag_area_y_m2,
                f.drag_area_z_m2,
            ),
            wing_wash: WashSet { copies: StripBlocks::new(&wing_copies, 0.0), meta: wing_meta },
            tail_wash: WashSet {
                copies: StripBlocks::new(&tail_copies, ht.downwash_per_cl),
                meta: tail_meta,
            },
        }
    }

    /// Whether any rotor's slipstream can reach a strip (the airframe's `[prop_wash]`).
    pub fn has_prop_wash(&self) -> bool {
        !(self.wing_wash.meta.is_empty() && self.tail_wash.meta.is_empty())
    }

    /// The wing's section model (for checks such as CL_max).
    pub fn wing_section(&self) -> &Section {
        &self.sections[0]
    }

    /// Loads for the CoG's velocity relative to the air `v_air_body` (body axes), body rates,
    /// surface deflections and air density: the strip sums of `aero_strips` (equal to
    /// `loads_reference` to rounding; `tests::fast_loads_match_reference`).
    pub fn loads(
        &self,
        v_air_body: &Vector3<f64>,
        rates_body: &Vector3<f64>,
        surf: &Surfaces,
        rho_kg_m3: f64,
    ) -> AeroLoads {
        self.loads_in_wash(v_air_body, rates_body, surf, rho_kg_m3, None)
    }

    /// `loads` with the slipstreams of the rotors in `rotors` (wire order) over the strips
    /// they reach (`prop_wash`; equal to `loads_reference_in_wash` to rounding).
    pub fn loads_in_wash(
        &self,
        v_air_body: &Vector3<f64>,
        rates_body: &Vector3<f64>,
        surf: &Surfaces,
        rho_kg_m3: f64,
        rotors: Option<&[RotorFlow; 3]>,
    ) -> AeroLoads {
        let Some(mut flow) = Flow::new(v_air_body, rates_body, surf, rho_kg_m3) else {
            return AeroLoads::default();
        };
        let (a, b, cl_wing) = if rotors.is_none() || !self.has_prop_wash() {
            self.wing_strips.loads_with_tail(&self.tail_strips, &flow)
        } else {
            let a = self.wing_wash.loads(&self.wing_strips, &flow, rotors);
            let cl_wing = a.mean_cl();
            flow.cl_wing = cl_wing;
            (a, self.tail_wash.loads(&self.tail_strips, &flow, rotors), cl_wing)
        };
        AeroLoads {
            force_body_n: a.force_body_n
                + b.force_body_n
                + self.fuselage_drag_n(v_air_body, rho_kg_m3),
            torque_body_nm: a.torque_body_nm + b.torque_body_nm,
            cl_wing,
        }
    }

    /// Fuselage, booms, gear, stopped props: quadratic drag per body axis at the CoG.
    fn fuselage_drag_n(&self, v_air_body: &Vector3<f64>, rho_kg_m3: f64) -> Vector3<f64> {
        let speed = v_air_body.norm();
        -0.5 * rho_kg_m3 * speed * self.fuselage_drag_area_m2.component_mul(v_air_body)
    }

    /// `loads` written out strip by strip as the section model reads (atan2, the blend's
    /// exponentials and the flat plate's sine and cosine per strip), for the flow of
    /// `Flow::new`: the reference the fast path is checked against
    /// (`tests::fast_loads_match_reference`). `flow.cl_wing` is not read: the strips' own sum
    /// gives it.
    pub fn loads_reference(&self, flow: &Flow) -> AeroLoads {
        self.loads_reference_in_wash(flow, None)
    }

    /// `loads_reference` with the rotors' slipstreams of `loads_in_wash`, strip by strip: the
    /// blown part of each strip (`RotorFlow::strip_wash`) at the slipstream's velocity, the rest
    /// in the free stream.
    pub fn loads_reference_in_wash(
        &self,
        flow: &Flow,
        rotors: Option<&[RotorFlow; 3]>,
    ) -> AeroLoads {
        let (v_air_body, rates_body) = (&flow.v_air_body_m_s, &flow.rates_body_rad_s);
        let [aileron_rad, elevator_rad, rudder_rad] = flow.surfaces_rad;
        let rho_kg_m3 = flow.rho_kg_m3;
        let mut out = AeroLoads::default();
        let mut cl_area = 0.0;
        let mut wing_area = 0.0;
        for (index, s) in self.strips.iter().enumerate() {
            let delta = match s.control {
                Control::None => 0.0,
                Control::Aileron(sign) => sign * aileron_rad,
                // Trailing edge up = away from the (downward) normal.
                Control::Elevator => -elevator_rad,
                // Trailing edge right = towards the (+y) normal.
                Control::Rudder => rudder_rad,
            };
            let eps = if s.downwash && wing_area > 0.0 {
                self.downwash_per_cl * cl_area / wing_area
            } else {
                0.0
            };
            // (weight, added velocity) of the strip's parts: the free stream's first.
            let mut parts = vec![(1.0, Vector3::zeros())];
            if let Some(rotors) = rotors {
                let metas = self.wing_wash.meta.iter().chain(self.tail_wash.meta.iter());
                for m in metas.filter(|m| m.strip == index) {
                    let (f, v) = rotors[m.rotor].strip_wash(&m.pos_m, &m.span_dir, m.span_len_m);
                    if f > 0.0 {
                        parts[0].0 = (parts[0].0 - f).max(0.0);
                        parts.push((f, v));
                    }
                }
            }
            for (weight, added) in parts {
                let v = v_air_body + added;
                if let Some((f, m, cl)) = self.strip_loads(s, &v, rates_body, delta, eps, rho_kg_m3)
                {
                    out.force_body_n += f * weight;
                    out.torque_body_nm += (s.pos_m.cross(&f) + m) * weight;
                    if s.section == 0 {
                        cl_area += cl * s.area_m2 * weight;
                    }
                }
                if s.section == 0 {
                    wing_area += s.area_m2 * weight;
                }
            }
        }
        out.cl_wing = if wing_area > 0.0 { cl_area / wing_area } else { 0.0 };
        out.force_body_n += self.fuselage_drag_n(v_air_body, rho_kg_m3);
        out
    }

    /// Force, moment and CL of one strip, or None in still air.
    fn strip_loads(
        &self,
        s: &Strip,
        v_air_body: &Vector3<f64>,
        rates_body: &Vector3<f64>,
        delta: f64,
        eps: f64,
        rho: f64,
    ) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        let v = v_air_body + rates_body.cross(&s.pos_m);
        let vp = v - s.span_dir * v.dot(&s.span_dir);
        let speed = vp.norm();
        if speed < 1e-6 {
            return None;
        }
        let alpha = vp.dot(&s.normal).atan2(vp.dot(&s.chord_dir)) - eps;
        let (cl, cd, cm) = self.sections[s.section].coefficients(alpha, delta, s.tau);
        let q_area = 0.5 * rho * speed * speed * s.area_m2;
        let dir = vp / speed;
        let lift_dir = s.span_dir.cross(&dir);
        let force = lift_dir * (q_area * cl) - dir * (q_area * cd);
        let moment = s.span_dir * (q_area * s.chord_m * cm);
        Some((force, moment, cl))
    }

    /// Wing reference area (for coefficients in checks).
    pub fn wing_area_m2(&self) -> f64 {
        self.wing_area_m2
    }
}

/// Span of the horizontal tail, sqrt(S AR).
fn ht_span(ht: &crate::airframe::HTailParams) -> f64 {
    (ht.area_m2 * ht.aspect_ratio).sqrt()
}

impl WashSet {
    /// The sums of `strips` with the blown parts of the strips in this set moved to their
    /// copies: each copy carries its blown fraction of the strip with the slipstream's
    /// velocity, the strip itself the rest.
    fn loads(
        &self,
        strips: &StripBlocks,
        flow: &Flow,
        rotors: Option<&[RotorFlow; 3]>,
    ) -> crate::aero_strips::StripSums {
        let (Some(rotors), false) = (rotors, self.meta.is_empty()) else {
            return strips.loads(flow, None);
        };
        let mut dry = [LaneIn::DRY; MAX_BLOCKS];
        let mut wet = [LaneIn { scale: [0.0; 4], vel_m_s: [[0.0; 4]; 3] }; MAX_BLOCKS];
        let mut any = false;
        for (i, m) in self.meta.iter().enumerate() {
            let (f, v) = rotors[m.rotor].strip_wash(&m.pos_m, &m.span_dir, m.span_len_m);
            if f > 0.0 {
                any = true;
                let d = &mut dry[m.block].scale[m.lane];
                *d = (*d - f).max(0.0);
                let w = &mut wet[i / 4];
                w.scale[i % 4] = f;
                for k in 0..3 {
                    w.vel_m_s[k][i % 4] = v[k];
                }
            }
        }
        if !any {
            return strips.loads(flow, None);
        }
        let a = strips.loads(flow, Some(&dry[..strips.len()]));
        let b = self.copies.loads(flow, Some(&wet[..self.copies.len()]));
        crate::aero_strips::StripSums {
            force_body_n: a.force_body_n + b.force_body_n,
            torque_body_nm: a.torque_body_nm + b.torque_body_nm,
            cl_area_m2: a.cl_area_m2 + b.cl_area_m2,
            wing_area_m2: a.wing_area_m2 + b.wing_area_m2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    /// How far two evaluations of the loads differ, the force and the torque (over a 1.2 m
    /// lever) against the dynamic-pressure force scale `q` of their state, and the wing's CL.
    fn scaled_difference(a: &AeroLoads, r: &AeroLoads, q: f64) -> f64 {
        let force = (a.force_body_n - r.force_body_n).norm();
        let torque = (a.torque_body_nm - r.torque_body_nm).norm() / 1.2;
        (force.max(torque) / q).max((a.cl_wing - r.cl_wing).abs())
    }

    /// The fast strip sums against the reference over random flow states: every angle of
    /// attack and sideslip, hover to fast cruise, tumbling rates, full surface travel.
    #[test]
    fn fast_loads_match_reference() {
        let aero = Aero::new(&Airframe::pacflyer());
        let mut rng = Pcg32::new(3, 9);
        let mut sym = |scale: f64| scale * (2.0 * rng.uniform() - 1.0);
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            let speed = [0.3, 3.0, 12.0, 25.0][i % 4];
            let v = Vector3::new(sym(1.0), sym(1.0), sym(1.0)).normalize() * speed;
            let w = Vector3::new(sym(3.0), sym(3.0), sym(3.0));
            let surf =
                Surfaces { aileron_rad: sym(0.44), elevator_rad: sym(0.17), rudder_rad: sym(0.35) };
            let a = aero.loads(&v, &w, &surf, 1.15);
            let r = aero.loads_reference(&Flow::new(&v, &w, &surf, 1.15).unwrap());
            // Relative to the dynamic-pressure scale of the state (forces ~ q S).
            let q = 0.5 * 1.15 * (speed + 3.0 * w.norm()).powi(2) * aero.wing_area_m2();
            worst = worst.max(scaled_difference(&a, &r, q));
        }
        assert!(worst < 1e-12, "largest scaled difference {worst:e}");
        let zero = aero.loads(&Vector3::zeros(), &Vector3::zeros(), &Surfaces::default(), 1.2);
        assert_eq!(zero.force_body_n, Vector3::zeros());
    }

    /// The wing and tail in one call (`StripBlocks::loads_with_tail`, the physics loop's path)
    /// give the very figures of the two calls one after the other, the tail's downwash from
    /// the wing's mean lift coefficient.
    #[test]
    fn wing_and_tail_in_one_call_match_the_two_calls_to_the_bit() {
        let aero = Aero::new(&Airframe::pacflyer());
        let mut rng = Pcg32::new(8, 5);
        let mut sym = |scale: f64| scale * (2.0 * rng.uniform() - 1.0);
        for i in 0..5_000 {
            let speed = [0.0, 0.3, 3.0, 12.0, 25.0][i % 5];
            let v = Vector3::new(sym(1.0), sym(1.0), sym(1.0)).normalize() * speed;
            let w = Vector3::new(sym(3.0), sym(3.0), sym(3.0));
            let surf =
                Surfaces { aileron_rad: sym(0.44), elevator_rad: sym(0.17), rudder_rad: sym(0.35) };
            let mut flow = Flow::new(&v, &w, &surf, 1.15).unwrap();
            let (wing, tail, cl) = aero.wing_strips.loads_with_tail(&aero.tail_strips, &flow);
            let a = aero.wing_strips.loads(&flow, None);
            flow.cl_wing = a.mean_cl();
            let b = aero.tail_strips.loads(&flow, None);
            assert_eq!(cl, flow.cl_wing);
            for (one, two) in [(wing, a), (tail, b)] {
                assert_eq!(one.force_body_n, two.force_body_n, "state {i}");
                assert_eq!(one.torque_body_nm, two.torque_body_nm, "state {i}");
                assert_eq!(one.cl_area_m2, two.cl_area_m2);
                assert_eq!(one.wing_area_m2, two.wing_area_m2);
            }
        }
    }

    /// The same with the front rotors' slipstreams over the wing (random tilts, induced
    /// velocities and hub flows, so that strips are partly, wholly or not blown).
    #[test]
    fn fast_loads_in_wash_match_reference() {
        let mut af = Airframe::pacflyer();
        af.prop_wash.front = true;
        let aero = Aero::new(&af);
        assert!(aero.has_prop_wash());
        let default = Airframe::pacflyer();
        assert!(default.prop_wash.front, "the default airframe blows the wing");
        assert!(Aero::new(&default).has_prop_wash());
        let hubs = crate::rotor::hub_positions_m(&af);
        let mut rng = Pcg32::new(4, 2);
        let mut sym = |scale: f64| scale * (2.0 * rng.uniform() - 1.0);
        let (mut worst, mut blown) = (0.0f64, 0);
        for i in 0..20_000 {
            let speed = [0.3, 3.0, 12.0, 25.0][i % 4];
            let v = Vector3::new(sym(1.0), sym(1.0), sym(1.0)).normalize() * speed;
            let w = Vector3::new(sym(1.0), sym(1.0), sym(1.0));
            let surf =
                Surfaces { aileron_rad: sym(0.44), elevator_rad: sym(0.17), rudder_rad: sym(0.35) };
            let tilt = 0.8 + sym(0.8);
            let axes = crate::rotor::thrust_axes(tilt, sym(0.26));
            let rotors = [0, 1, 2].map(|r| RotorFlow {
                hub_m: hubs[r],
                axis: axes[r],
                v_hub_m_s: v + w.cross(&hubs[r]),
                induced_velocity_m_s: 8.0 + sym(7.0),
                radius_m: 0.5 * af.front_propulsion.diameter_m,
            });
            let a = aero.loads_in_wash(&v, &w, &surf, 1.15, Some(&rotors));
            let flow = Flow::new(&v, &w, &surf, 1.15).unwrap();
            let r = aero.loads_reference_in_wash(&flow, Some(&rotors));
            let dry = aero.loads_reference(&flow);
            if (r.force_body_n - dry.force_body_n).norm() > 1e-6 {
                blown += 1;
            }
            let q = 0.5 * 1.15 * (speed + 20.0 + 3.0 * w.norm()).powi(2) * aero.wing_area_m2();
            worst = worst.max(scaled_difference(&a, &r, q));
        }
        assert!(worst < 1e-12, "largest scaled difference {worst:e}");
        assert!(blown > 2000, "only {blown} of 20000 states blew on the wing");
    }

    /// The three rotors at rest (the hubs still) with the front tilt `tilt_rad`: those that
    /// `blows` picks each give the momentum-theory slipstream of `thrust_n` through a disc of
    /// `radius_m` in air of `rho`, the others none. Also that induced velocity, m/s.
    fn rotors_at_rest(
        af: &Airframe,
        tilt_rad: f64,
        radius_m: f64,
        rho: f64,
        thrust_n: f64,
        blows: impl Fn(usize) -> bool,
    ) -> ([RotorFlow; 3], f64) {
        let hubs = crate::rotor::hub_positions_m(af);
        let vi = (thrust_n / (2.0 * rho * std::f64::consts::PI * radius_m * radius_m)).sqrt();
        let axes = crate::rotor::thrust_axes(tilt_rad, 0.0);
        let rotors = [0, 1, 2].map(|r| RotorFlow {
            hub_m: hubs[r],
            axis: axes[r],
            v_hub_m_s: Vector3::zeros(),
            induced_velocity_m_s: if blows(r) { vi } else { 0.0 },
            radius_m,
        });
        (rotors, vi)
    }

    /// The rear rotor's thrust in the hover, N.
    const REAR_HOVER_THRUST_N: f64 = 11.87;

    /// The hover's air density and rotors: the rear one alone blowing, at
    /// `REAR_HOVER_THRUST_N`, the front ones up and still.
    fn rear_hover_wash(af: &Airframe) -> (f64, [RotorFlow; 3]) {
        let rho = 1.15;
        let radius = 0.5 * af.rear_propulsion.diameter_m;
        (rho, rotors_at_rest(af, 0.0, radius, rho, REAR_HOVER_THRUST_N, |r| r == 2).0)
    }

    /// At rest in still air with the front rotors forward at hover thrust, the wing's lift
    /// is the blown strips' lift in the slipstream: each blown part of span at the slipstream's
    /// speed v(s) (momentum theory), lift coefficient CL0 at zero angle of attack, and the
    /// rest of the wing none.
    #[test]
    fn the_blown_wing_lifts_with_the_slipstream_dynamic_pressure() {
        let mut af = Airframe::pacflyer();
        af.prop_wash.front = true;
        let aero = Aero::new(&af);
        let (rho, thrust) = (1.15, 18.75);
        let radius = 0.5 * af.front_propulsion.diameter_m;
        let tilt = std::f64::consts::FRAC_PI_2;
        let (rotors, vi) = rotors_at_rest(&af, tilt, radius, rho, thrust, |r| r < 2);
        let still = Vector3::zeros();
        let none = Surfaces::default();
        // In still air without the slipstream there is no load at all.
        assert_eq!(aero.loads(&still, &still, &none, rho).force_body_n, Vector3::zeros());
        let loads = aero.loads_in_wash(&still, &still, &none, rho, Some(&rotors));
        // Expected: sum over the blown strips of f q(s) S CL0, with the wing's incidence 0
        // and no dihedral's worth of difference (3 deg: cos 3 deg on the lift).
        let mut lift = 0.0;
        let mut blown_span = 0.0;
        for m in &aero.wing_wash.meta {
            let (f, v) = rotors[m.rotor].strip_wash(&m.pos_m, &m.span_dir, m.span_len_m);
            let s = &aero.strips[m.strip];
            let speed = v.norm();
            // At the wing's station, v(s) from the vortex cylinder, between v_i and 2 v_i.
            if f > 0.0 {
                assert!(speed > 1.5 * vi && speed < 2.0 * vi, "{speed} {vi}");
            }
            let (cl, _, _) = aero.sections[0].coefficients(0.0, 0.0, 0.0);
            lift += f * 0.5 * rho * speed * speed * s.area_m2 * cl * s.normal.z;
            blown_span += f * m.span_len_m;
        }
        // Each slipstream covers about its contracted diameter of the span (both sides).
        let tube = radius * (vi / (1.9 * vi)).sqrt();
        assert!((blown_span - 2.0 * 2.0 * tube).abs() < 0.1 * blown_span, "{blown_span}");
        println!("blown span {blown_span:.3} m, lift {lift:.2} N, v_i {vi:.2} m/s");
        assert!(lift > 1.0, "the blown wing lifts {lift} N");
        // The tilt from which the slipstream reaches the wing at rest.
        let onset = (0..=90)
            .find(|deg| {
                let axes = crate::rotor::thrust_axes((*deg as f64).to_radians(), 0.0);
                let r = RotorFlow { axis: axes[0], ..rotors[0] };
                aero.wing_wash.meta.iter().any(|m| {
                    m.rotor == 0 && r.strip_wash(&m.pos_m, &m.span_dir, m.span_len_m).0 > 0.0
                })
            })
            .unwrap();
        println!("the slipstream reaches the wing from {onset} deg of tilt");
        assert!((60..=80).contains(&onset), "{onset}");
        let got = -loads.force_body_n.z;
        assert!((got - lift).abs() < 0.01 * lift, "lift {got} N against {lift} N");
    }

    /// With `[prop_wash] rear` on, the hover's rear slipstream blows down on the horizontal
    /// tail, which the assumed geometry puts inside the rear disc: the download that keeps
    /// the switch off (docs/airframe.md).
    #[test]
    fn the_rear_slipstream_would_push_the_tail_down_in_the_hover() {
        let mut af = Airframe::pacflyer();
        af.prop_wash.rear = true;
        af.prop_wash.front = true;
        let aero = Aero::new(&af);
        let (rho, rotors) = rear_hover_wash(&af);
        let still = Vector3::zeros();
        let loads = aero.loads_in_wash(&still, &still, &Surfaces::default(), rho, Some(&rotors));
        println!(
            "tail force {:.2} N, pitch moment {:.2} N m",
            loads.force_body_n.z, loads.torque_body_nm.y
        );
        assert!(loads.force_body_n.z > 1.0 && loads.torque_body_nm.y > 1.0);
        // The front slipstreams (rotors up) miss the wing in the hover.
        let front_radius = 0.5 * af.front_propulsion.diameter_m;
        let front = [0, 1, 2].map(|r| RotorFlow {
            induced_velocity_m_s: 9.0,
            radius_m: front_radius,
            ..rotors[r]
        });
        let front = [front[0], front[1], RotorFlow { induced_velocity_m_s: 0.0, ..front[2] }];
        let l = aero.loads_in_wash(&still, &still, &Surfaces::default(), rho, Some(&front));
        assert_eq!(l.force_body_n, Vector3::zeros());
    }

    /// The rear rotor's hover download on the assumed tail (1.0 m behind the CoG) for a rear
    /// pod that lifts the rotor above the tail (the tail `dz` below the disc, whose hub stays
    /// in the CoG plane): a fifth of the rear thrust with the two in one plane, more the
    /// higher the pod, as the slipstream speeds up below the disc (27.6 % at 5 cm, 31 % at 8
    /// cm); none once the tail is clear of the disc (its quarter chord at 0.86 m: the trailing
    /// edge at the disc's leading edge). Printed for docs/airframe.md.
    #[test]
    fn the_rear_download_grows_with_the_pod_height_and_vanishes_clear_of_the_disc() {
        let download = |arm_m: f64, dz_m: f64| {
            let mut af = Airframe::pacflyer();
            af.prop_wash.rear = true;
            af.htail.arm_m = arm_m;
            af.htail.dz_m = dz_m;
            let aero = Aero::new(&af);
            let (rho, rotors) = rear_hover_wash(&af);
            let still = Vector3::zeros();
            let l = aero.loads_in_wash(&still, &still, &Surfaces::default(), rho, Some(&rotors));
            l.force_body_n.z / REAR_HOVER_THRUST_N
        };
        let mut last = 0.0;
        for dz in [0.0, 0.03, 0.05, 0.08, 0.12, 0.2] {
            let share = download(1.0, dz);
            println!(
                "tail {dz:.2} m below the rear disc: download {:.1} % of the thrust",
                100.0 * share
            );
            assert!(share > last, "the download grows with the pod height");
            last = share;
        }
        assert!((0.19..0.20).contains(&download(1.0, 0.0)));
        assert!(download(1.0, 0.05) > 0.27);
        assert_eq!(download(0.86, 0.05), 0.0);
    }

    #[test]
    fn wing_section_cl_max_near_airframe_value() {
        let aero = Aero::new(&Airframe::pacflyer());
        let sec = aero.wing_section();
        let (mut best, mut at) = (f64::MIN, 0.0);
        for i in 0..3600 {
            let a = (-180.0 + 0.1 * i as f64).to_radians();
            let (cl, _, _) = sec.coefficients(a, 0.0, 0.0);
            if cl > best {
                best = cl;
                at = a;
            }
        }
        println!("wing CL_max {best:.3} at {:.1} deg", at.to_degrees());
        assert!((best - 1.2).abs() < 0.05, "CL_max {best}");
        // Post-stall: flat plate at 90 deg gives no lift and drag CD0 + CD90.
        let (cl90, cd90, _) = sec.coefficients(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        assert!(cl90.abs() < 0.01 && (cd90 - 1.99).abs() < 0.01);
    }
}
