//! Cruise (fixed-wing) attitude control (thesis §4.2.2, fig. 4.4): one PID per axis on the
//! angle error, ailerons for roll, elevator for pitch, rudder for yaw damping and turn
//! coordination. The cruise airframe is almost decoupled, so no mixer is needed.
//!
//! Speed scaler (thesis §4.2.2, from ArduPlane): a surface's moment grows with the dynamic
//! pressure, so the P and D parts are multiplied by `sigma = SCALING_SPEED / |v_x|`, bounded to
//! `[SCALER_MIN, SCALER_MAX]`; the integrator is not scaled (scaling it would change the trim it
//! has learned when the speed changes, a static error the thesis warns about).
//!
//! Elevator trim: the plant's level trims (plant/MODEL.md, `cargo run -p pacflyer-plant
//! --example trim`) follow `delta = TRIM_ELEV_DEG + TRIM_ELEV_V2 / V^2` within 0.3 deg from 14 to
//! 22 m/s (the tail must balance a lift coefficient that goes as 1/V^2); that feed-forward
//! carries the speed-dependent trim so the integrator only learns the residual.
//!
//! Pitch damping in turns: the pitch D term acts on the body pitch rate less the rate of a
//! level turn at the bank, (g tan(phi) / V) sin(phi), as ArduPlane's pitch controller offsets
//! its rate demand; damped whole, that rate is a steady nose-down command in every turn that
//! the P term has to hold off with a pitch error. sin(phi) is taken as phi (5 % high at 30 deg
//! of bank) and the rate is the previous step's, from the rudder's step (flash on the board).
//! Gains (PTCH2SRV_*): the thesis gives none; they are tuned on the plant with cruise-attitude
//! (fig. 4.7). At fixed throttle the pitch pulse turns into a speed and path swing the pitch
//! loop has to hold the attitude through; PTCH2SRV_P 4 needed 7-8 s for that, 10 needs
//! 1.3-1.5 s without overshoot (docs/scenarios.md, cruise-attitude).
//!
//! Anti-windup: the integrator is bounded (`*_IMAX`, surface-command units) and frozen while
//! the surface is pinned at its travel limit in the direction the error pushes.
//! ACRO ([`CruiseAttitude::update_acro`]) flies body rates on the same PIDs: the rate error
//! integrated into an angle error (roll; pitch with its stick out), the bank and pitch of the
//! stick's release held with it centred (ArduPlane ACRO with ACRO_LOCKING 1, the roll lock on
//! the bank instead of the body axis).
//! STABILIZE adds the sticks to the surfaces with [`stick_mix`].
//!
//! All arguments of the public functions are references: the AVR backend misreads arguments
//! passed on the stack (firmware/README.md, Known problems).
//! Cost: about 62 float operations per step, one division, no trigonometry except the turn
//! rate's `tan` (a 3-term series, 0.7 % low at the 40 deg bank limit).

use crate::math::{f, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};

/// Lowest airspeed used in the divisions (speed scaler, turn coordination), m/s (assumed:
/// below it the surfaces have no authority anyway and the airspeed sensor is noise).
const MIN_DIV_SPEED_M_S: f32 = 5.0;
/// Largest angle error ACRO's rate error integrates to, rad (assumed: about 17 deg of lag
/// behind the demanded rotation; a rate the airframe cannot reach does not wind it up further).
const ACRO_ERR_MAX_RAD: f32 = 0.3;
/// Pitch up to which ACRO's roll hold corrects for the turn's body roll rate, rad (40 deg,
/// the `tan_small` range; steeper, the correction stays at its 40 deg value).
const ACRO_EULER_PITCH_RAD: f32 = 0.698;

/// Gains of one axis in surface-command units (the -1..1 wire range of actuators.rs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisGains {
    /// Command per rad of angle error.
    pub kp: f32,
    /// Command per rad s of integrated error.
    pub ki: f32,
    /// Command per rad/s of body rate (damping; derivative on the measurement).
    pub kd: f32,
    /// Integrator limit, command units.
    pub i_max: f32,
}

/// One axis: `u = sigma (kp e - kd rate) + I + feed-forward`, clamped to -1..1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisPid {
    integrator: f32,
    /// The last output was clamped high / low.
    sat_upper: bool,
    sat_lower: bool,
}

/// One step's inputs of an axis (bundled: AVR argument note).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisInput {
    pub error: f32,
    pub rate: f32,
    pub sigma: f32,
    pub feed_forward: f32,
    pub dt_s: f32,
}

impl AxisPid {
    pub const fn new() -> Self {
        AxisPid { integrator: 0.0, sat_upper: false, sat_lower: false }
    }

    pub fn update(&mut self, g: &AxisGains, i: &AxisInput) -> f32 {
        let di = g.ki * i.error * i.dt_s;
        if !((di > 0.0 && self.sat_upper) || (di < 0.0 && self.sat_lower)) {
            self.integrator = (self.integrator + di).clamp(-g.i_max, g.i_max);
        }
        let u = i.sigma * (g.kp * i.error - g.kd * i.rate) + self.integrator + i.feed_forward;
        self.sat_upper = u >= 1.0;
        self.sat_lower = u <= -1.0;
        u.clamp(-1.0, 1.0)
    }

    pub fn integrator(&self) -> f32 {
        self.integrator
    }

    pub fn reset(&mut self) {
        *self = Self::new();
    }
}

/// The estimate the cruise loops need.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CruiseState {
    pub roll_rad: f32,
    pub pitch_rad: f32,
    /// Body rates p, q, r, rad/s.
    pub rate_rad_s: [f32; 3],
    /// Airspeed, m/s (the thesis's v_x: the body-x airspeed; the pitot measures it).
    pub airspeed_m_s: f32,
    pub dt_s: f32,
}

/// Attitude wanted by the navigation loop or the pilot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CruiseTarget {
    pub roll_rad: f32,
    pub pitch_rad: f32,
    /// Pilot's rudder (-1..1), added to the coordination and damping output.
    pub rudder_ff: f32,
    /// Hold the (roll, pitch) integrator: STABILIZE with that stick out (ArduPlane: the
    /// stabiliser's levelling must not wind up against the pilot).
    pub hold_i: [bool; 2],
}

/// ACRO's body-rate demand, rad/s (+ = roll right, nose up), and the pilot's rudder.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RateTarget {
    pub roll_rad_s: f32,
    pub pitch_rad_s: f32,
    /// -1..1, added to the damper's rudder (ArduPlane's ACRO rudder is the pilot's).
    pub rudder: f32,
}

/// ACRO's state between steps: the angle errors integrated from the rate errors, and the
/// pitch held while the pitch stick is centred. Default (cleared) at each entry to ACRO.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AcroState {
    roll_err_rad: f32,
    pitch_err_rad: f32,
    roll_locked: bool,
    pitch_lock_rad: Option<f32>,
}

/// Surface commands, -1..1 (actuators.rs signs: + = roll right, pitch up, yaw right).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceCommands {
    pub aileron: f32,
    pub elevator: f32,
    pub rudder: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CruiseAttitude {
    roll: AxisPid,
    pitch: AxisPid,
    yaw: AxisPid,
    /// A level turn's body pitch rate at the last step's bank, (g tan(phi) / V) phi, rad/s
    /// (set by the rudder's step).
    turn_pitch_rad_s: f32,
    /// The last step's terms per axis, for the PIDR/PIDP/PIDY log records (`logs` builds).
    #[cfg(feature = "logs")]
    terms: [crate::log::PidLog; 3],
}

/// Speed scaler (thesis §4.2.2): `SCALING_SPEED / v`, bounded.
/// STABILIZE's direct stick mixing: the stabiliser's command fades out as the stick moves
/// out and the stick is added, so full stick is full surface (ArduPlane `stick_mix_channel`).
pub fn stick_mix(auto: &f32, stick: &f32) -> f32 {
    (auto * (1.0 - stick.abs()) + stick).clamp(-1.0, 1.0)
}

pub fn speed_scaler(p: &Params, airspeed_m_s: &f32) -> f32 {
    let v = airspeed_m_s.abs().max(MIN_DIV_SPEED_M_S);
    (p.get(P::SCALING_SPEED) / v).clamp(p.get(P::SCALER_MIN), p.get(P::SCALER_MAX))
}

/// Elevator trim feed-forward, surface-command units, for level flight at `airspeed_m_s`.
pub fn elevator_trim(p: &Params, airspeed_m_s: &f32) -> f32 {
    let v = airspeed_m_s.abs().max(p.get(P::AIRSPEED_MIN));
    let deg = p.get(P::TRIM_ELEV_DEG) + p.get(P::TRIM_ELEV_V2) / (v * v);
    elevator_deg_to_command(p, deg)
}

/// The elevator's asymmetric travel (docs/airframe.md: +10 deg up = +1, -6.5 deg down = -1).
pub fn elevator_deg_to_command(p: &Params, deg: f32) -> f32 {
    if deg >= 0.0 {
        deg / p.get(P::ELEV_UP_DEG)
    } else {
        deg / p.get(P::ELEV_DN_DEG)
    }
}

/// tan(x) for |x| below the bank limit: x + x^3/3 + 2x^5/15 (0.7 % low at 40 deg).
fn tan_small(x: f32) -> f32 {
    let x2 = x * x;
    x * (1.0 + x2 * (1.0 / 3.0 + x2 * (2.0 / 15.0)))
}

fn gains(p: &Params) -> [AxisGains; 2] {
    [
        AxisGains {
            kp: p.get(P::RLL2SRV_P),
            ki: p.get(P::RLL2SRV_I),
            kd: p.get(P::RLL2SRV_D),
            i_max: p.get(P::RLL2SRV_IMAX),
        },
        AxisGains {
            kp: p.get(P::PTCH2SRV_P),
            ki: p.get(P::PTCH2SRV_I),
            kd: p.get(P::PTCH2SRV_D),
            i_max: p.get(P::PTCH2SRV_IMAX),
        },
    ]
}

/// Yaw: a damper on the yaw-rate error against the coordinated-turn rate (ArduPlane's
/// YAW2SRV_DAMP / YAW2SRV_INT); the "angle" error is that rate error.
fn yaw_gains(p: &Params) -> AxisGains {
    AxisGains { kp: 0.0, ki: p.get(P::YAW2SRV_INT), kd: 0.0, i_max: p.get(P::YAW2SRV_IMAX) }
}

impl CruiseAttitude {
    pub const fn new() -> Self {
        CruiseAttitude {
            roll: AxisPid::new(),
            pitch: AxisPid::new(),
            yaw: AxisPid::new(),
            turn_pitch_rad_s: 0.0,
            #[cfg(feature = "logs")]
            terms: [crate::log::PidLog::ZERO; 3],
        }
    }

    /// One fast-loop step.
    pub fn update(&mut self, p: &Params, s: &CruiseState, t: &CruiseTarget) -> SurfaceCommands {
        let mut g = gains(p);
        for (axis, hold) in g.iter_mut().zip(t.hold_i) {
            if hold {
                axis.ki = 0.0;
            }
        }
        let sigma = speed_scaler(p, &s.airspeed_m_s);
        let [rp, rq, _] = s.rate_rad_s;
        // A level turn's pitch rate is not damped (module doc).
        let rq = rq - self.turn_pitch_rad_s;
        let roll_max = p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD;
        let roll_t = t.roll_rad.clamp(-roll_max, roll_max);
        let aileron = self.roll.update(
            &g[0],
            &AxisInput {
                error: roll_t - s.roll_rad,
                rate: rp,
                sigma,
                feed_forward: 0.0,
                dt_s: s.dt_s,
            },
        );
        let pitch_t = t.pitch_rad.clamp(
            p.get(P::PTCH_LIM_MIN_DEG) * DEG_TO_RAD,
            p.get(P::PTCH_LIM_MAX_DEG) * DEG_TO_RAD,
        );
        let elevator = self.pitch.update(
            &g[1],
            &AxisInput {
                error: pitch_t - s.pitch_rad,
                rate: rq,
                sigma,
                feed_forward: elevator_trim(p, &s.airspeed_m_s),
                dt_s: s.dt_s,
            },
        );
        let rudder = self.rudder(p, s, &[sigma, t.rudder_ff]);
        #[cfg(feature = "logs")]
        {
            use crate::log::PidLog;
            // Roll and pitch: angle loops with rate damping (target and actual are angles);
            // the yaw's terms come from `rudder`.
            let angle =
                |pid: &AxisPid, g: &AxisGains, target: f32, actual: f32, rate: f32, ff| PidLog {
                    target,
                    actual,
                    p: sigma * g.kp * (target - actual),
                    i: pid.integrator(),
                    d: -sigma * g.kd * rate,
                    ff,
                };
            self.terms[0] = angle(&self.roll, &g[0], roll_t, s.roll_rad, rp, 0.0);
            let trim = elevator_trim(p, &s.airspeed_m_s);
            self.terms[1] = angle(&self.pitch, &g[1], pitch_t, s.pitch_rad, rq, trim);
        }
        SurfaceCommands { aileron, elevator, rudder }
    }

    /// Yaw damper and turn coordination.
    /// `ff`: the speed scaler and the pilot's rudder (bundled: AVR argument note).
    /// Sets `turn_pitch_rad_s`.
    fn rudder(&mut self, p: &Params, s: &CruiseState, ff: &[f32; 2]) -> f32 {
        let [sigma, rudder_ff] = *ff;
        // Coordinated turn: yaw rate g tan(phi) / V (about the vertical; in body axes
        // r = that times cos(phi), ignored: 1 - cos 40 deg = 23 % is absorbed by the damper).
        let v = s.airspeed_m_s.abs().max(MIN_DIV_SPEED_M_S);
        let turn = GRAVITY_M_S2 * tan_small(s.roll_rad) / v;
        self.turn_pitch_rad_s = turn * s.roll_rad;
        let r_coord = p.get(P::YAW2SRV_RLL) * turn;
        let r_err = r_coord - s.rate_rad_s[2];
        let damp = p.get(P::YAW2SRV_DAMP);
        let rudder = self.yaw.update(
            &yaw_gains(p),
            &AxisInput {
                error: r_err,
                rate: 0.0,
                sigma: 1.0,
                feed_forward: sigma * damp * r_err + rudder_ff,
                dt_s: s.dt_s,
            },
        );
        // The damper on the coordinated-turn rate error, logged as its P term.
        #[cfg(feature = "logs")]
        {
            self.terms[2] = crate::log::PidLog {
                target: r_coord,
                actual: s.rate_rad_s[2],
                p: sigma * damp * r_err,
                i: self.yaw.integrator(),
                d: 0.0,
                ff: rudder_ff,
            };
        }
        rudder
    }

    /// One fast-loop step of ACRO: roll and pitch rates `t` (a zero rate holds the attitude
    /// it stopped at), the yaw as in [`CruiseAttitude::update`] with the pilot's rudder added.
    /// No angle limits.
    pub fn update_acro(
        &mut self,
        p: &Params,
        s: &CruiseState,
        t: &RateTarget,
        a: &mut AcroState,
    ) -> SurfaceCommands {
        let g = gains(p);
        let sigma = speed_scaler(p, &s.airspeed_m_s);
        let [rp, rq, _] = s.rate_rad_s;
        let dt = s.dt_s;
        // Roll: the stick's rate about the body axis; centred, the bank of the release held.
        // The error restarts at the release so the lag of the stick's rotation is not flown
        // on after it.
        if t.roll_rad_s == 0.0 && !a.roll_locked {
            a.roll_err_rad = 0.0;
        }
        a.roll_locked = t.roll_rad_s == 0.0;
        let roll_rate = if a.roll_locked {
            // The bank's own rate, p + tan(pitch) (q sin(roll) + r cos(roll)): in a turn with
            // the nose off the horizon the body roll rate is not zero at a constant bank, so
            // ArduPlane's body-axis lock lets the bank creep (about 1 deg/s, measured in
            // test_fw_stick_modes.py). The pitch is clamped to the `tan_small` range so the
            // term stays bounded towards the vertical.
            let (sr, cr) = f::sincosf(s.roll_rad);
            let tp = tan_small(s.pitch_rad.clamp(-ACRO_EULER_PITCH_RAD, ACRO_EULER_PITCH_RAD));
            rp + tp * (rq * sr + s.rate_rad_s[2] * cr)
        } else {
            rp
        };
        a.roll_err_rad = (a.roll_err_rad + (t.roll_rad_s - roll_rate) * dt)
            .clamp(-ACRO_ERR_MAX_RAD, ACRO_ERR_MAX_RAD);
        let aileron = self.roll.update(
            &g[0],
            &AxisInput {
                error: a.roll_err_rad,
                rate: roll_rate - t.roll_rad_s,
                sigma,
                feed_forward: 0.0,
                dt_s: dt,
            },
        );
        // Pitch: the Euler pitch of the release held (a banked turn keeps its nose up), a
        // rate with the stick out.
        let (error, rate) = if t.pitch_rad_s == 0.0 {
            a.pitch_err_rad = 0.0;
            (*a.pitch_lock_rad.get_or_insert(s.pitch_rad) - s.pitch_rad, rq)
        } else {
            a.pitch_lock_rad = None;
            a.pitch_err_rad = (a.pitch_err_rad + (t.pitch_rad_s - rq) * dt)
                .clamp(-ACRO_ERR_MAX_RAD, ACRO_ERR_MAX_RAD);
            (a.pitch_err_rad, rq - t.pitch_rad_s)
        };
        let elevator = self.pitch.update(
            &g[1],
            &AxisInput {
                error,
                rate,
                sigma,
                feed_forward: elevator_trim(p, &s.airspeed_m_s),
                dt_s: dt,
            },
        );
        let rudder = self.rudder(p, s, &[sigma, t.rudder]);
        SurfaceCommands { aileron, elevator, rudder }
    }

    /// Clear the integrators (mode change, hover, disarm).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// The last step's roll, pitch and yaw terms (PIDR, PIDP, PIDY; surface-command units).
    #[cfg(feature = "logs")]
    pub fn terms(&self) -> &[crate::log::PidLog; 3] {
        &self.terms
    }

    /// (roll, pitch, yaw) integrators, command units.
    pub fn integrators(&self) -> [f32; 3] {
        [self.roll.integrator(), self.pitch.integrator(), self.yaw.integrator()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(roll: f32, pitch: f32, v: f32) -> CruiseState {
        CruiseState {
            roll_rad: roll,
            pitch_rad: pitch,
            rate_rad_s: [0.0; 3],
            airspeed_m_s: v,
            dt_s: 0.01,
        }
    }

    #[test]
    fn scaler_is_k_over_v_and_bounded() {
        let p = Params::defaults();
        let k = p.get(P::SCALING_SPEED);
        assert!((speed_scaler(&p, &k) - 1.0).abs() < 1e-6);
        assert!((speed_scaler(&p, &(k * 1.25)) - 0.8).abs() < 1e-5);
        assert_eq!(speed_scaler(&p, &0.0), p.get(P::SCALER_MAX));
        assert_eq!(speed_scaler(&p, &1e4), p.get(P::SCALER_MIN));
    }

    #[test]
    fn elevator_trim_matches_the_plant_level_trims() {
        // plant trim example (true airspeed at 588 m MSL, rho 1.1573): 20 m/s -4.57 deg,
        // 16 m/s +1.06 deg, 18 m/s -2.26 deg, 22 m/s -6.25 deg; the trim takes EAS (and holds
        // below AIRSPEED_MIN, 15.5 m/s EAS = 15.95 true there).
        let p = Params::defaults();
        let eas_per_tas = (1.1573f32 / 1.225).sqrt();
        for (v, deg) in [(20.0f32, -4.57f32), (16.0, 1.06), (18.0, -2.26), (22.0, -6.25)] {
            let want = elevator_deg_to_command(&p, deg);
            let got = elevator_trim(&p, &(v * eas_per_tas));
            assert!((got - want).abs() < 0.05, "{v} m/s: {got} vs {want}");
        }
    }

    #[test]
    fn signs_follow_the_actuator_conventions() {
        let p = Params::defaults();
        let mut c = CruiseAttitude::new();
        // Rolled left, target level: aileron right (+).
        let u = c.update(&p, &state(-0.2, 0.0, 20.0), &CruiseTarget::default());
        assert!(u.aileron > 0.1, "{u:?}");
        // Nose low: more up elevator than the trim.
        let trim = elevator_trim(&p, &20.0);
        c.reset();
        let u = c.update(&p, &state(0.0, -0.1, 20.0), &CruiseTarget::default());
        assert!(u.elevator > trim + 0.05, "{u:?}");
        // Banked right with no yaw rate: rudder right (+) to coordinate.
        c.reset();
        let u = c.update(
            &p,
            &state(0.5, 0.0, 20.0),
            &CruiseTarget { roll_rad: 0.5, ..Default::default() },
        );
        assert!(u.rudder > 0.0 && u.aileron.abs() < 1e-6, "{u:?}");
    }

    #[test]
    fn a_level_turns_pitch_rate_is_not_damped() {
        // Banked 30 deg at the target pitch, pitching at the turn's own rate g tan(phi)
        // sin(phi) / V: the elevator is the trim within the sin(phi) ~ phi error, as in level
        // flight; the same rate wings level is damped (nose-down).
        let p = Params::defaults();
        let (phi, v) = (30.0 * DEG_TO_RAD, 20.0);
        let q = GRAVITY_M_S2 * libm::tanf(phi) * libm::sinf(phi) / v;
        let trim = elevator_trim(&p, &v);
        let mut c = CruiseAttitude::new();
        let mut s = state(phi, 0.0, v);
        s.rate_rad_s = [0.0, q, 0.0];
        let t = CruiseTarget { roll_rad: phi, ..Default::default() };
        // The turn's rate comes from the step before (the rudder's).
        c.update(&p, &s, &t);
        let u = c.update(&p, &s, &t);
        assert!((u.elevator - trim).abs() < 0.01, "{u:?} trim {trim}");
        c.reset();
        s.roll_rad = 0.0;
        let u = c.update(&p, &s, &CruiseTarget::default());
        assert!(u.elevator < trim - 0.05, "{u:?} trim {trim}");
    }

    #[test]
    fn p_and_d_scale_with_speed_but_not_i() {
        let p = Params::defaults();
        let g = gains(&p)[0];
        let mut slow = AxisPid::new();
        let mut fast = AxisPid::new();
        let inp = |sigma| AxisInput { error: 0.1, rate: 0.2, sigma, feed_forward: 0.0, dt_s: 0.01 };
        let us = slow.update(&g, &inp(2.0));
        let uf = fast.update(&g, &inp(1.0));
        let i = g.ki * 0.1 * 0.01;
        assert!((us - i - 2.0 * (uf - i)).abs() < 1e-5, "{us} {uf}");
        assert_eq!(slow.integrator(), fast.integrator());
    }

    #[test]
    fn integrator_is_bounded_and_frozen_at_the_stop() {
        let g = AxisGains { kp: 20.0, ki: 1.0, kd: 0.0, i_max: 0.2 };
        let mut a = AxisPid::new();
        let inp = AxisInput { error: 0.1, rate: 0.0, sigma: 1.0, feed_forward: 0.0, dt_s: 0.01 };
        // kp e = 2: pinned at +1 from the first step, so the integrator must not grow.
        for _ in 0..500 {
            assert_eq!(a.update(&g, &inp), 1.0);
        }
        assert!(a.integrator() <= 0.1 * 0.01 + 1e-7, "{}", a.integrator());
        // Unpinned: it grows to the bound and stops there.
        let g = AxisGains { kp: 0.0, ..g };
        for _ in 0..5000 {
            a.update(&g, &inp);
        }
        assert!((a.integrator() - 0.2).abs() < 1e-6);
        // And it unwinds the other way at once.
        a.update(&g, &AxisInput { error: -0.1, ..inp });
        assert!(a.integrator() < 0.2);
    }

    #[test]
    fn stick_mix_fades_the_stabiliser_out_and_reaches_full_surface() {
        assert_eq!(stick_mix(&0.4, &0.0), 0.4);
        assert!((stick_mix(&0.4, &0.5) - 0.7).abs() < 1e-6);
        assert_eq!(stick_mix(&-0.8, &1.0), 1.0);
        assert_eq!(stick_mix(&0.8, &-1.0), -1.0);
    }

    #[test]
    fn acro_holds_a_released_attitude_and_follows_a_rate() {
        let p = Params::defaults();
        let mut c = CruiseAttitude::new();
        let mut a = AcroState::default();
        let centred = RateTarget::default();
        // Released banked at 0.5 rad and still: no aileron to level it (FBWA would roll back).
        let u = c.update_acro(&p, &state(0.5, 0.05, 20.0), &centred, &mut a);
        assert!(u.aileron.abs() < 1e-6, "{u:?}");
        // Rolling on at 0.2 rad/s after the release: aileron against it.
        let mut s = state(0.5, 0.05, 20.0);
        s.rate_rad_s = [0.2, 0.0, 0.0];
        let u = c.update_acro(&p, &s, &centred, &mut a);
        assert!(u.aileron < -0.04, "{u:?}");
        // The pitch of the release is held: nose dropping below it gives up elevator.
        let trim = elevator_trim(&p, &20.0);
        let u = c.update_acro(&p, &state(0.5, -0.05, 20.0), &centred, &mut a);
        assert!(u.elevator > trim + 0.1, "{u:?}");
        // Stick out: a rate demand, not an angle, with nothing rotating yet.
        let mut c = CruiseAttitude::new();
        let mut a = AcroState::default();
        let t = RateTarget { roll_rad_s: 1.0, pitch_rad_s: -1.0, rudder: 0.0 };
        let u = c.update_acro(&p, &state(2.5, 0.0, 20.0), &t, &mut a);
        assert!(u.aileron > 0.2 && u.elevator < trim - 0.2, "{u:?}");
    }

    #[test]
    fn tan_series_is_close_over_the_bank_range() {
        for deg in [0.0f32, 10.0, 25.0, 40.0] {
            let x = deg * DEG_TO_RAD;
            let t = libm::tanf(x);
            assert!((tan_small(x) - t).abs() <= 0.008 * t.max(1e-3), "{deg}");
        }
    }
}
