//! The strip loads of `Aero::loads` in the form the physics loop evaluates: the same section
//! model and geometry as `Aero::loads_reference`, arranged so that nothing per strip depends
//! on the state except what must, four strips at a time in vector registers.
//!
//! Per strip the body-axis chord and normal directions c, n, their moment arms r x c, r x n and
//! the pitching-moment axis (span direction times chord) are fixed at load time. With
//! u = c.(v + w x r) = c.v + (r x c).w and likewise for the normal component, the air speed in
//! the section plane is sqrt(u^2 + w^2) and the angle of attack atan2(w, u): its sine and cosine
//! are w/V and u/V, so the flat-plate terms need no trigonometry. The lift direction is
//! (w c - u n)/V and the drag direction -(u c + w n)/V, so each strip adds two scalar forces
//! along c and n and one moment along its span. `fastmath` supplies atan2 and exp.
//!
//! The strips sit in blocks of `LANES` (structure of arrays, unused lanes with zero area) and
//! every step is written lane by lane without branches, so the compiler emits vector code; on
//! CPUs with AVX2 the same code is compiled a second time for 256-bit registers and chosen at
//! run time. Neither uses fused multiply-add, so both give bit-identical results.

use crate::aero::{Section, Surfaces};
use crate::fastmath;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Strips per block: four f64 lanes fill one AVX2 register.
const LANES: usize = 4;
type Lanes = [f64; LANES];

/// Air speed in the section plane below which a strip carries no load (as the reference).
const STILL_AIR_M_S: f64 = 1e-6;

/// Largest exponent of the stall blend's exponentials: e^300 squared stays finite, and
/// beyond it the blend is 0 or 1 to far below rounding.
const BLEND_EXP_MAX: f64 = 300.0;

/// One strip's load-time constants (the input to `StripBlocks::new`).
#[derive(Clone, Debug)]
pub(crate) struct StripConst {
    pub pos_m: Vector3<f64>,
    pub chord_dir: Vector3<f64>,
    pub normal: Vector3<f64>,
    pub span_dir: Vector3<f64>,
    pub area_m2: f64,
    pub chord_m: f64,
    pub section: Section,
    /// Control-surface effectiveness.
    pub tau: f64,
    /// Counted in the wing's mean lift coefficient.
    pub is_wing: bool,
    /// Deflection per aileron, elevator and rudder angle.
    pub delta_per_surface: [f64; 3],
    /// Sees the wing's downwash (the horizontal tail).
    pub downwash: bool,
}

/// `LANES` strips, field by field.
#[derive(Clone, Debug, Default)]
struct Block {
    chord: [Lanes; 3],
    normal: [Lanes; 3],
    arm_chord: [Lanes; 3],
    arm_normal: [Lanes; 3],
    /// Span direction times chord length.
    moment_axis_m: [Lanes; 3],
    half_area_m2: Lanes,
    wing_area_m2: Lanes,
    delta_per_surface: [Lanes; 3],
    cl0: Lanes,
    lift_slope: Lanes,
    lift_slope_tau: Lanes,
    cd0: Lanes,
    induced_k: Lanes,
    cm0: Lanes,
    alpha_stall: Lanes,
    blend: Lanes,
    /// e^(2 m alpha_stall), m the blend rate: the blend's two exponentials are e^(m (alpha +
    /// alpha_stall)) and this over it.
    blend_exp_span: Lanes,
    cd90: Lanes,
    /// 1 for strips that see the wing's downwash, 0 for the others.
    downwash: Lanes,
}

impl Block {
    fn set(&mut self, l: usize, s: &StripConst) {
        let arm_chord = s.pos_m.cross(&s.chord_dir);
        let arm_normal = s.pos_m.cross(&s.normal);
        let moment_axis = s.span_dir * s.chord_m;
        for k in 0..3 {
            self.chord[k][l] = s.chord_dir[k];
            self.normal[k][l] = s.normal[k];
            self.arm_chord[k][l] = arm_chord[k];
            self.arm_normal[k][l] = arm_normal[k];
            self.moment_axis_m[k][l] = moment_axis[k];
            self.delta_per_surface[k][l] = s.delta_per_surface[k];
        }
        self.half_area_m2[l] = 0.5 * s.area_m2;
        self.wing_area_m2[l] = if s.is_wing { s.area_m2 } else { 0.0 };
        let sec = &s.section;
        self.cl0[l] = sec.cl0;
        self.lift_slope[l] = sec.lift_slope_per_rad;
        self.lift_slope_tau[l] = sec.lift_slope_per_rad * s.tau;
        self.cd0[l] = sec.cd0;
        self.induced_k[l] = sec.induced_k;
        self.cm0[l] = sec.cm0;
        self.alpha_stall[l] = sec.alpha_stall_rad;
        self.blend[l] = sec.blend_per_rad;
        self.blend_exp_span[l] = (2.0 * sec.blend_per_rad * sec.alpha_stall_rad)
            .clamp(-BLEND_EXP_MAX, BLEND_EXP_MAX)
            .exp();
        self.cd90[l] = sec.cd90;
        self.downwash[l] = if s.downwash { 1.0 } else { 0.0 };
    }
}

/// A set of strips in blocks; those marked `downwash` see the same downwash.
#[derive(Clone, Debug, Default)]
pub(crate) struct StripBlocks {
    blocks: Vec<Block>,
    /// Flow angle taken off by the downwash per unit mean wing lift coefficient.
    downwash_per_cl: f64,
}

/// Sums over a set of strips.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct StripSums {
    pub force_body_n: Vector3<f64>,
    pub torque_body_nm: Vector3<f64>,
    /// Sum of lift coefficient times area over the wing strips, and their area.
    pub cl_area_m2: f64,
    pub wing_area_m2: f64,
}

impl StripSums {
    /// The wing strips' mean lift coefficient (0 without wing area).
    pub fn mean_cl(&self) -> f64 {
        if self.wing_area_m2 > 0.0 {
            self.cl_area_m2 / self.wing_area_m2
        } else {
            0.0
        }
    }
}

/// Tail blocks whose flow `StripBlocks::loads_with_tail` works out ahead (the horizontal and
/// vertical tail fill one).
const TAIL_BLOCKS: usize = 1;

/// The flow state the strips see.
#[derive(Clone, Copy, Debug)]
pub struct Flow {
    pub v_air_body_m_s: Vector3<f64>,
    pub rates_body_rad_s: Vector3<f64>,
    /// Aileron, elevator, rudder.
    pub surfaces_rad: [f64; 3],
    pub rho_kg_m3: f64,
    /// Mean wing lift coefficient (for the strips that see downwash).
    pub cl_wing: f64,
}

impl Flow {
    /// The flow for the CoG's velocity relative to the air `v_air_body` (body axes), body
    /// rates, surface deflections and air density, before the wing's lift is known
    /// (`cl_wing` 0); None in a vacuum (no loads).
    pub fn new(
        v_air_body: &Vector3<f64>,
        rates_body: &Vector3<f64>,
        surf: &Surfaces,
        rho_kg_m3: f64,
    ) -> Option<Flow> {
        (rho_kg_m3 > 0.0).then_some(Flow {
            v_air_body_m_s: *v_air_body,
            rates_body_rad_s: *rates_body,
            surfaces_rad: [surf.aileron_rad, surf.elevator_rad, surf.rudder_rad],
            rho_kg_m3,
            cl_wing: 0.0,
        })
    }
}

impl StripBlocks {
    pub fn new(strips: &[StripConst], downwash_per_cl: f64) -> StripBlocks {
        let mut blocks = vec![Block::default(); strips.len().div_ceil(LANES)];
        for (i, s) in strips.iter().enumerate() {
            blocks[i / LANES].set(i % LANES, s);
        }
        StripBlocks { blocks, downwash_per_cl }
    }

    /// Number of blocks (of `LANES` strips, in the order given to `new`).
    pub fn len(&self) -> usize {
        self.blocks.len()
    }

    /// Loads of all strips in `flow`; `lanes`, when given, holds one `LaneIn` per block
    /// (a weight and an added air velocity per strip: the prop wash).
    pub fn loads(&self, flow: &Flow, lanes: Option<&[LaneIn]>) -> StripSums {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been checked to support AVX2.
            return unsafe { self.loads_avx2(flow, lanes) };
        }
        self.loads_portable(flow, lanes)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn loads_avx2(&self, flow: &Flow, lanes: Option<&[LaneIn]>) -> StripSums {
        self.loads_portable(flow, lanes)
    }

    /// `loads` of these strips (the wing: no downwash, no slipstream) and then of `tail` in
    /// the downwash of their lift: (the wing's sums, the tail's sums, the wing's mean lift
    /// coefficient). The same figures as the two calls one after the other, but the tail's
    /// flow (everything but the downwash) is worked out before the wing's strips, so that its
    /// dependency chains overlap theirs instead of running alone after them.
    pub fn loads_with_tail(&self, tail: &StripBlocks, flow: &Flow) -> (StripSums, StripSums, f64) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been checked to support AVX2.
            return unsafe { self.loads_with_tail_avx2(tail, flow) };
        }
        self.loads_with_tail_portable(tail, flow)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn loads_with_tail_avx2(&self, tail: &StripBlocks, flow: &Flow) -> (StripSums, StripSums, f64) {
        self.loads_with_tail_portable(tail, flow)
    }

    #[inline(always)]
    fn loads_with_tail_portable(
        &self,
        tail: &StripBlocks,
        flow: &Flow,
    ) -> (StripSums, StripSums, f64) {
        let dry = &LaneIn::DRY;
        let mut early = [BlockFlow::default(); TAIL_BLOCKS];
        let n = tail.blocks.len().min(TAIL_BLOCKS);
        for (g, b) in early.iter_mut().zip(&tail.blocks) {
            *g = block_flow(b, flow, dry);
        }
        let wing = self.loads_portable(flow, None);
        let cl_wing = wing.mean_cl();
        let eps = tail.downwash_per_cl * cl_wing;
        let (se, ce) = if eps == 0.0 { (0.0, 1.0) } else { fastmath::sin_cos(eps) };
        let downwash = Downwash { eps_rad: eps, sin: se, cos: ce };
        let mut acc = Accumulators::default();
        // The sums in block order, as `loads_portable` takes them.
        for (b, g) in tail.blocks.iter().zip(&early) {
            acc.add(b, &block_coefficients(b, g, &downwash, dry), dry);
        }
        for b in &tail.blocks[n..] {
            acc.add(b, &block_loads(b, flow, &downwash, dry), dry);
        }
        (wing, acc.sums(), cl_wing)
    }

    #[inline(always)]
    fn loads_portable(&self, flow: &Flow, lanes: Option<&[LaneIn]>) -> StripSums {
        let eps = self.downwash_per_cl * flow.cl_wing;
        let (se, ce) = if eps == 0.0 { (0.0, 1.0) } else { fastmath::sin_cos(eps) };
        let downwash = Downwash { eps_rad: eps, sin: se, cos: ce };
        let mut acc = Accumulators::default();
        let lane = |i: usize| lanes.map_or(&LaneIn::DRY, |l| &l[i]);
        // Two blocks per iteration: their dependency chains are independent, and side by
        // side in the instruction stream the CPU overlaps them (the loop is latency bound).
        let n = self.blocks.len();
        let mut i = 0;
        // Three at a time where there are three (the wing of six strips a side): a block left
        // over alone costs as long as a pair. The sums are taken in block order either way.
        while i + 2 < n {
            let (b0, b1, b2) = (&self.blocks[i], &self.blocks[i + 1], &self.blocks[i + 2]);
            let (l0, l1, l2) = (lane(i), lane(i + 1), lane(i + 2));
            let out0 = block_loads(b0, flow, &downwash, l0);
            let out1 = block_loads(b1, flow, &downwash, l1);
            let out2 = block_loads(b2, flow, &downwash, l2);
            acc.add(b0, &out0, l0);
            acc.add(b1, &out1, l1);
            acc.add(b2, &out2, l2);
            i += 3;
        }
        while i + 1 < n {
            let (b0, b1) = (&self.blocks[i], &self.blocks[i + 1]);
            let (l0, l1) = (lane(i), lane(i + 1));
            let out0 = block_loads(b0, flow, &downwash, l0);
            let out1 = block_loads(b1, flow, &downwash, l1);
            acc.add(b0, &out0, l0);
            acc.add(b1, &out1, l1);
            i += 2;
        }
        if i < n {
            let (b, l) = (&self.blocks[i], lane(i));
            let out = block_loads(b, flow, &downwash, l);
            acc.add(b, &out, l);
        }
        acc.sums()
    }
}

/// What one block's strips get on top of the common flow: a weight on each strip's load
/// (the part of its span in or out of a rotor's slipstream) and an air velocity added to the
/// strip's own (body axes; the strip's velocity relative to the air in the slipstream).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneIn {
    pub scale: Lanes,
    pub vel_m_s: [Lanes; 3],
}

impl LaneIn {
    /// Whole strips, no added velocity.
    pub const DRY: LaneIn = LaneIn { scale: [1.0; LANES], vel_m_s: [[0.0; LANES]; 3] };
}

/// The downwash angle and its sine and cosine.
struct Downwash {
    eps_rad: f64,
    sin: f64,
    cos: f64,
}

/// Per-lane results of one block.
#[derive(Default)]
struct BlockOut {
    f_chord_n: Lanes,
    f_normal_n: Lanes,
    moment_nm_per_m: Lanes,
    cl_area_m2: Lanes,
}

/// Lane-wise partial sums (kept apart until the end so the adds stay in vector registers).
#[derive(Default)]
struct Accumulators {
    force: [Lanes; 3],
    torque: [Lanes; 3],
    cl_area: Lanes,
    wing_area: Lanes,
}

impl Accumulators {
    #[inline(always)]
    fn add(&mut self, b: &Block, o: &BlockOut, lane: &LaneIn) {
        for k in 0..3 {
            for l in 0..LANES {
                self.force[k][l] +=
                    b.chord[k][l] * o.f_chord_n[l] + b.normal[k][l] * o.f_normal_n[l];
                self.torque[k][l] += b.arm_chord[k][l] * o.f_chord_n[l]
                    + b.arm_normal[k][l] * o.f_normal_n[l]
                    + b.moment_axis_m[k][l] * o.moment_nm_per_m[l];
            }
        }
        for l in 0..LANES {
            self.cl_area[l] += o.cl_area_m2[l];
            self.wing_area[l] += b.wing_area_m2[l] * lane.scale[l];
        }
    }

    fn sums(&self) -> StripSums {
        let total = |x: &Lanes| x.iter().sum::<f64>();
        StripSums {
            force_body_n: Vector3::new(
                total(&self.force[0]),
                total(&self.force[1]),
                total(&self.force[2]),
            ),
            torque_body_nm: Vector3::new(
                total(&self.torque[0]),
                total(&self.torque[1]),
                total(&self.torque[2]),
            ),
            cl_area_m2: total(&self.cl_area),
            wing_area_m2: total(&self.wing_area),
        }
    }
}

/// The parts of one block's strip loads that do not depend on the downwash: each strip's
/// in-plane flow, its dynamic-pressure factor, deflection and geometric flow angle.
#[derive(Clone, Copy, Default)]
struct BlockFlow {
    live: [bool; LANES],
    u: Lanes,
    wn: Lanes,
    v2: Lanes,
    k: Lanes,
    speed: Lanes,
    delta: Lanes,
    gamma: Lanes,
    sin_gamma: Lanes,
    cos_gamma: Lanes,
}

/// `BlockFlow` of block `b` in flow `f`.
#[inline(always)]
fn block_flow(b: &Block, f: &Flow, lane: &LaneIn) -> BlockFlow {
    let v = f.v_air_body_m_s;
    let w = f.rates_body_rad_s;
    let [da, de, dr] = f.surfaces_rad;
    let mut out = BlockFlow::default();
    let e = &lane.vel_m_s;
    for l in 0..LANES {
        let (vx, vy, vz) = (v.x + e[0][l], v.y + e[1][l], v.z + e[2][l]);
        let u_raw = b.chord[0][l] * vx
            + b.chord[1][l] * vy
            + b.chord[2][l] * vz
            + (b.arm_chord[0][l] * w.x + b.arm_chord[1][l] * w.y + b.arm_chord[2][l] * w.z);
        let wn_raw = b.normal[0][l] * vx
            + b.normal[1][l] * vy
            + b.normal[2][l] * vz
            + (b.arm_normal[0][l] * w.x + b.arm_normal[1][l] * w.y + b.arm_normal[2][l] * w.z);
        let v2_raw = u_raw * u_raw + wn_raw * wn_raw;
        // Still air (and unused lanes): a harmless stand-in flow, and no load.
        let live = v2_raw >= STILL_AIR_M_S * STILL_AIR_M_S;
        let u = if live { u_raw } else { 1.0 };
        let wn = if live { wn_raw } else { 0.0 };
        let v2 = if live { v2_raw } else { 1.0 };
        out.live[l] = live;
        out.u[l] = u;
        out.wn[l] = wn;
        out.v2[l] = v2;
        out.k[l] = if live { f.rho_kg_m3 * b.half_area_m2[l] * lane.scale[l] } else { 0.0 };
        let speed = v2.sqrt();
        let inv_speed = 1.0 / speed;
        out.speed[l] = speed;
        out.delta[l] = b.delta_per_surface[0][l] * da
            + b.delta_per_surface[1][l] * de
            + b.delta_per_surface[2][l] * dr;
        out.gamma[l] = fastmath::atan2(wn, u);
        out.sin_gamma[l] = wn * inv_speed;
        out.cos_gamma[l] = u * inv_speed;
    }
    out
}

/// The section model (`Section::coefficients`) and strip forces for one block.
#[inline(always)]
fn block_loads(b: &Block, f: &Flow, dw: &Downwash, lane: &LaneIn) -> BlockOut {
    block_coefficients(b, &block_flow(b, f, lane), dw, lane)
}

/// The section model and strip forces for one block from its `BlockFlow`.
#[inline(always)]
fn block_coefficients(b: &Block, g: &BlockFlow, dw: &Downwash, lane: &LaneIn) -> BlockOut {
    let mut out = BlockOut::default();
    for l in 0..LANES {
        let (live, u, wn, v2, k, speed) = (g.live[l], g.u[l], g.wn[l], g.v2[l], g.k[l], g.speed[l]);
        let delta = g.delta[l];
        // Angle of attack: the geometric flow angle less the downwash, wrapped to (-pi, pi];
        // its sine and cosine by the angle-difference formulas.
        let d = b.downwash[l];
        let (eps, se, ce) = (d * dw.eps_rad, d * dw.sin, d * dw.cos + (1.0 - d));
        let mut alpha = g.gamma[l] - eps;
        alpha = if alpha > PI { alpha - 2.0 * PI } else { alpha };
        alpha = if alpha <= -PI { alpha + 2.0 * PI } else { alpha };
        let (sg, cg) = (g.sin_gamma[l], g.cos_gamma[l]);
        let sa = sg * ce - cg * se;
        let ca = cg * ce + sg * se;
        // Beard & McLain blend (`Section::separation`): with e1 = E / e2 (E the span term)
        // (1 + e1 + e2) / ((1 + e1)(1 + e2)) = (e2 + E + e2^2) / ((e2 + E)(1 + e2)).
        let x2 = (b.blend[l] * (alpha + b.alpha_stall[l])).clamp(-BLEND_EXP_MAX, BLEND_EXP_MAX);
        let e2 = fastmath::exp(x2);
        let big_e = b.blend_exp_span[l];
        let sigma = ((e2 + big_e + e2 * e2) / ((e2 + big_e) * (1.0 + e2))).clamp(0.0, 1.0);
        let cl_att = b.cl0[l] + b.lift_slope[l] * alpha + b.lift_slope_tau[l] * delta;
        let cd_att = b.cd0[l] + b.induced_k[l] * cl_att * cl_att;
        let cl_fp = b.cd90[l] * sa * ca;
        let cd_fp = b.cd0[l] + b.cd90[l] * sa * sa;
        let cm_fp = -0.25 * (cl_fp * ca + cd_fp * sa);
        let cl = (1.0 - sigma) * cl_att + sigma * cl_fp;
        let cd = (1.0 - sigma) * cd_att + sigma * cd_fp;
        let cm = (1.0 - sigma) * b.cm0[l] + sigma * cm_fp;
        // q S / V times the in-plane components gives the forces along chord and normal.
        let kv = k * speed;
        out.f_chord_n[l] = kv * (cl * wn - cd * u);
        out.f_normal_n[l] = -kv * (cl * u + cd * wn);
        out.moment_nm_per_m[l] = k * v2 * cm;
        out.cl_area_m2[l] = if live { cl * b.wing_area_m2[l] * lane.scale[l] } else { 0.0 };
    }
    out
}
