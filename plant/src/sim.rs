//! The simulation: configuration, state stepping (`Integrator` at `physics_rate_hz`) and sensor
//! outputs.
//!
//! One `step` holds the eight wire-order commands for a whole number of physics steps. Servo
//! and tilt positions, battery voltage, wind and gusts are updated between physics steps and
//! held within one; the rigid body and the three motor speeds are integrated together.

use crate::aero::Surfaces;
use crate::airframe::Airframe;
use crate::battery::Battery;
use crate::environment::{atmosphere, disturbance_at, DensityTrack, Gusts};
use crate::fastmath;
use crate::geo::LocalFrame;
use crate::model::{Aux, Inputs, Model, StateVec};
use crate::rigid_body::{BodyState, BODY_STATES};
use crate::rotor::{thrust_axes, thrust_axis_rates};
use crate::sensors::{SensorTruth, Sensors};
use crate::servo::Servo;
use crate::tilt::Tilts;
use crate::trim::{self, Trim};
use crate::vibration::Vibration;

pub use crate::config::{
    Disturbance, GeoOrigin, InitialState, Integrator, SensorFault, SensorFaultKind, SimConfig,
    Thermal, Turbulence, Wind,
};
pub use crate::outputs::{AirspeedOut, BaroOut, GpsOut, ImuOut, MagOut, StepOutput, TruthState};
pub use crate::trim::{hover_equilibrium, hover_yaw_balance_tilt_rad};
use nalgebra::{UnitQuaternion, Vector3};
use std::cell::Cell;

/// Wire channel ranges (autopilot/src/types/actuators.rs) and the value a NaN is replaced with.
const CHANNEL_RANGE: [(f64, f64); 8] = [
    (0.0, 1.0),
    (0.0, 1.0),
    (0.0, 1.0),
    (-1.0, 1.0),
    (0.0, 1.0),
    (-1.0, 1.0),
    (-1.0, 1.0),
    (-1.0, 1.0),
];
/// NaN -> the SAFE command of actuators.rs (motors off, rotors up, surfaces neutral).
const NAN_VALUE: f64 = 0.0;
/// Settling time on the gear before t = 0 for a ground start.
const GROUND_SETTLE_S: f64 = 2.0;
/// Slowest physics rate accepted (RK4 stays stable on the gear friction and the motors).
pub const MIN_PHYSICS_RATE_HZ: f64 = 500.0;
/// Below this initial airspeed an air start hovers instead of flying trimmed.
const HOVER_START_MAX_AIRSPEED_M_S: f64 = 0.5;

/// ZYX Euler angles (roll, pitch, yaw) of a body -> NED rotation, as `rigid_body::euler_rad`
/// (to 1e-15 rad away from pitch +-90 deg) with the polynomial atan2: `truth` is read every
/// step by in-process flights.
fn euler_fast_rad(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let roll = fastmath::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = fastmath::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

/// The simulated aircraft.
pub struct Simulation {
    airframe: Airframe,
    config: SimConfig,
    model: Model,
    x: StateVec,
    tilts: Tilts,
    aileron: Servo,
    elevator: Servo,
    rudder: Servo,
    battery: Battery,
    gusts: Gusts,
    sensors: Sensors,
    physics_steps: u64,
    bad_controls: u64,
    aux: Aux,
    applied_v: [f64; 3],
    /// (motor command, its throttle shape) of the last physics step, per motor.
    throttle_shapes: [(f64, f64); 3],
    /// (front tilt, rear tilt, their thrust axes) of the last physics step.
    thrust_axes: (f64, f64, [Vector3<f64>; 3]),
    frame: LocalFrame,
    /// `truth()` of the present state once worked out (in-process flights read it several
    /// times a step); emptied by everything that changes the state.
    truth_cache: Cell<Option<TruthState>>,
    /// The physics step in whole microseconds when it is one (the clock then needs no
    /// floating-point rounding, which is a library call on baseline x86-64).
    us_per_physics_step: Option<u64>,
    /// The air density along the trajectory, for the physics steps.
    density: DensityTrack,
    /// The rotors' vibration in the IMU (None: off, or ideal sensors).
    vibration: Option<Vibration>,
}

impl Simulation {
    /// A simulation of `airframe` under `config`. A physics rate that is not a finite number
    /// of at least `MIN_PHYSICS_RATE_HZ` is replaced by the 1 kHz default (see `config()`).
    pub fn new(airframe: Airframe, mut config: SimConfig) -> Simulation {
        if !(config.physics_rate_hz.is_finite() && config.physics_rate_hz >= MIN_PHYSICS_RATE_HZ) {
            config.physics_rate_hz = SimConfig::default().physics_rate_hz;
        }
        let model = Model::new(&airframe);
        let mut sim = Simulation {
            tilts: Tilts::new(&airframe.servos),
            aileron: Servo::new(&airframe.servos.aileron),
            elevator: Servo::new(&airframe.servos.elevator),
            rudder: Servo::new(&airframe.servos.rudder),
            battery: Battery::new(&airframe.battery),
            gusts: Gusts::new(config.turbulence, config.seed),
            sensors: Sensors::new(
                &airframe.sensors,
                &airframe.environment,
                config.origin,
                config.seed,
                config.sensor_noise,
                &config.sensor_faults,
            ),
            model,
            x: StateVec::zeros(),
            physics_steps: 0,
            bad_controls: 0,
            aux: Aux::default(),
            applied_v: [0.0; 3],
            throttle_shapes: [(0.0, 0.0); 3],
            thrust_axes: (0.0, 0.0, thrust_axes(0.0, 0.0)),
            frame: LocalFrame::new(&config.origin),
            truth_cache: Cell::new(None),
            density: DensityTrack::new(&airframe.environment, config.origin.alt_msl_m),
            vibration: if config.sensor_noise {
                let rpm = [
                    airframe.front_propulsion.max_rpm,
                    airframe.front_propulsion.max_rpm,
                    airframe.rear_propulsion.max_rpm,
                ];
                let w_max = rpm.map(|r| r * std::f64::consts::TAU / 60.0);
                Vibration::new(&airframe.sensors, w_max, config.physics_rate_hz)
            } else {
                None
            },
            us_per_physics_step: {
                let us = 1e6 / config.physics_rate_hz;
                (us.fract() == 0.0 && us >= 1.0).then_some(us as u64)
            },
            airframe,
            config,
        };
        sim.place_initial();
        sim
    }

    fn place_initial(&mut self) {
        self.truth_cache.set(None);
        let wind = Vector3::from(self.config.wind.steady_ned_m_s);
        match self.config.initial {
            InitialState::Ground { heading_deg } => {
                let q = UnitQuaternion::from_euler_angles(0.0, 0.0, heading_deg.to_radians());
                let lowest =
                    self.model.ground.points_m().iter().map(|r| (q * r).z).fold(f64::MIN, f64::max);
                BodyState::at_rest(Vector3::new(0.0, 0.0, -lowest), q).pack(&mut self.x);
                let n = (GROUND_SETTLE_S * self.config.physics_rate_hz).round() as u64;
                // Before t = 0: no scripted disturbance applies yet.
                for _ in 0..n {
                    self.physics_step(&[0.0; 8], f64::NEG_INFINITY);
                }
            }
            InitialState::Air { altitude_m, heading_deg, airspeed_m_s } => {
                let yaw = heading_deg.to_radians();
                if airspeed_m_s <= HOVER_START_MAX_AIRSPEED_M_S {
                    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
                    BodyState::at_rest(Vector3::new(0.0, 0.0, -altitude_m), q).pack(&mut self.x);
                    let w = self.hover_speeds_rad_s();
                    for (i, wi) in w.iter().enumerate() {
                        self.x[BODY_STATES + i] = *wi;
                    }
                    self.tilts.rear.set_angle_rad(hover_yaw_balance_tilt_rad(&self.airframe));
                } else {
                    let rho = self.air_density(altitude_m);
                    let t = trim::level(&self.model, airspeed_m_s, rho)
                        .or_else(|_| trim::glide(&self.model, airspeed_m_s, rho))
                        .unwrap_or(Trim {
                            airspeed_m_s,
                            alpha_rad: 0.0,
                            gamma_rad: 0.0,
                            pitch_rad: 0.0,
                            elevator_rad: 0.0,
                            front_motor_rad_s: 0.0,
                            front_thrust_n: 0.0,
                            front_motor_voltage_v: 0.0,
                            front_electrical_power_w: 0.0,
                            glide_ratio: 0.0,
                        });
                    self.x[2] = -altitude_m;
                    self.set_trim_heading(&t, yaw, wind);
                }
            }
        }
        self.physics_steps = 0;
    }

    fn air_density(&self, altitude_m: f64) -> f64 {
        atmosphere(&self.airframe.environment, self.config.origin.alt_msl_m + altitude_m)
            .density_kg_m3
    }

    fn hover_density_kg_m3(&self) -> f64 {
        let rho = self.air_density(-self.x[2]);
        if rho > 0.0 {
            rho
        } else {
            self.model.rotors[0].reference_density_kg_m3
        }
    }

    /// Rotor thrusts of the exact hover equilibrium (`hover_equilibrium`): the thesis's split
    /// (table 2.1) within 0.1 %, carrying the weight with zero torque.
    pub fn hover_thrusts_n(&self) -> [f64; 3] {
        hover_equilibrium(&self.airframe).0
    }

    /// Motor speeds that give `hover_thrusts_n` in still air at the present altitude's density
    /// (at the bench density in vacuum, where rotors give no thrust at any speed).
    pub fn hover_speeds_rad_s(&self) -> [f64; 3] {
        let t = self.hover_thrusts_n();
        let rho = self.hover_density_kg_m3();
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = (t[i] / self.model.rotors[i].b_at(rho)).sqrt();
        }
        out
    }

    /// Voltages the ESCs apply to hold `hover_speeds_rad_s` against the rotor torques.
    pub fn hover_voltages_v(&self) -> [f64; 3] {
        let w = self.hover_speeds_rad_s();
        let rho = self.hover_density_kg_m3();
        let mut out = [0.0; 3];
        for i in 0..3 {
            let torque = self.model.rotors[i].shaft_power_w(w[i], 0.0, 0.0, rho) / w[i];
            out[i] = self.model.motors[i].voltage_for_load_v(w[i], torque);
        }
        out
    }

    /// Wire commands that hold the hover split at the present battery voltage, with the rear
    /// tilt that cancels the net rotor drag torque in yaw (open-loop hover trim).
    pub fn hover_commands(&self) -> [f32; 8] {
        let u = self.hover_voltages_v();
        let v = self.battery.voltage_v();
        let mut c = [0.0f32; 8];
        for i in 0..3 {
            c[i] = self.model.motors[i].command_for_voltage(u[i], v) as f32;
        }
        let alpha = hover_yaw_balance_tilt_rad(&self.airframe);
        c[3] = self.tilts.rear.command_for_rad(alpha) as f32;
        c
    }

    /// Put the aircraft into a trimmed wings-level condition at its present position,
    /// heading north (glide or level flight from `trim`), servos and motors at the trim values.
    pub fn set_trim(&mut self, t: &Trim) {
        let wind = Vector3::from(self.config.wind.steady_ned_m_s);
        self.set_trim_heading(t, 0.0, wind);
    }

    fn set_trim_heading(&mut self, t: &Trim, yaw: f64, wind: Vector3<f64>) {
        self.truth_cache.set(None);
        let q = UnitQuaternion::from_euler_angles(0.0, t.pitch_rad, yaw);
        let v_air = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw)
            * Vector3::new(
                t.airspeed_m_s * t.gamma_rad.cos(),
                0.0,
                -t.airspeed_m_s * t.gamma_rad.sin(),
            );
        let pos = Vector3::new(self.x[0], self.x[1], self.x[2]);
        let body = BodyState {
            pos_ned_m: pos,
            vel_ned_m_s: v_air + wind,
            quat: *q.quaternion(),
            rates_body_rad_s: Vector3::zeros(),
        };
        body.pack(&mut self.x);
        self.x[BODY_STATES] = t.front_motor_rad_s;
        self.x[BODY_STATES + 1] = t.front_motor_rad_s;
        self.x[BODY_STATES + 2] = 0.0;
        self.tilts.front.set_angle_rad(std::f64::consts::FRAC_PI_2);
        self.tilts.rear.set_angle_rad(0.0);
        self.elevator.set_angle_rad(t.elevator_rad);
        self.aileron.set_angle_rad(0.0);
        self.rudder.set_angle_rad(0.0);
    }

    /// Wire commands that hold trim `t` (motors, front tilt forward, elevator).
    pub fn trim_commands(&self, t: &Trim) -> [f32; 8] {
        let mut c = [0.0f32; 8];
        if t.front_motor_rad_s > 0.0 {
            let v = self.battery.voltage_v();
            let cmd = self.model.motors[0].command_for_voltage(t.front_motor_voltage_v, v) as f32;
            c[0] = cmd;
            c[1] = cmd;
        }
        c[4] = 1.0;
        c[6] = self.elevator.command_for_rad(t.elevator_rad) as f32;
        c
    }

    /// Sanitise the wire commands: clamp to range, NaN -> safe value; count the bad ones.
    fn sanitize(&mut self, controls: &[f32; 8]) -> [f64; 8] {
        let mut c = [0.0; 8];
        for i in 0..8 {
            let v = controls[i] as f64;
            let (lo, hi) = CHANNEL_RANGE[i];
            if !v.is_finite() || v < lo || v > hi {
                self.bad_controls += 1;
            }
            c[i] = if v.is_nan() { NAN_VALUE } else { v.clamp(lo, hi) };
        }
        c
    }

    fn physics_dt_s(&self) -> f64 {
        1.0 / self.config.physics_rate_hz
    }

    /// One physics step with sanitised commands; returns the step's specific force and rates.
    fn physics_step(&mut self, c: &[f64; 8], t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        self.truth_cache.set(None);
        let h = self.physics_dt_s();
        let tilts_before = (self.tilts.front_rad(), self.tilts.rear_rad());
        self.tilts.update(c[4], c[3], h);
        self.aileron.update(c[5], h);
        self.elevator.update(c[6], h);
        self.rudder.update(c[7], h);
        let v_batt = self.battery.voltage_v();
        for i in 0..3 {
            let motor = &self.model.motors[i];
            if self.throttle_shapes[i].0 != c[i] {
                self.throttle_shapes[i] = (c[i], motor.throttle_shape(c[i]));
            }
            self.applied_v[i] =
                motor.applied_voltage_for_shape_v(self.throttle_shapes[i].1, v_batt);
        }
        let (front, rear) = (self.tilts.front_rad(), self.tilts.rear_rad());
        if (self.thrust_axes.0, self.thrust_axes.1) != (front, rear) {
            self.thrust_axes = (front, rear, thrust_axes(front, rear));
        }
        // The tilts move at a constant rate over the step (the servo's slew).
        let axis_rates = if tilts_before != (front, rear) {
            let (f_rate, r_rate) = ((front - tilts_before.0) / h, (rear - tilts_before.1) / h);
            thrust_axis_rates(front, rear, f_rate, r_rate)
        } else {
            [Vector3::zeros(); 3]
        };
        let body = BodyState::unpack(&self.x);
        let q = body.attitude();
        let steady = Vector3::from(self.config.wind.steady_ned_m_s);
        let wind = match self.config.turbulence {
            Some(_) => steady + q * self.gusts.body_m_s(),
            None => steady,
        };
        // Thermals: the air rises (NED: its down velocity is negative) where the aircraft is.
        let up = crate::config::updraft_m_s(
            &self.config.thermals,
            body.pos_ned_m.x,
            body.pos_ned_m.y,
            t_s,
        );
        let wind = wind - Vector3::new(0.0, 0.0, up);
        let (f_ext, m_ext) = disturbance_at(&self.config.disturbances, t_s);
        let inputs = Inputs {
            applied_v: self.applied_v,
            front_tilt_rad: self.tilts.front_rad(),
            rear_tilt_rad: self.tilts.rear_rad(),
            surfaces: Surfaces {
                aileron_rad: self.aileron.angle_rad(),
                elevator_rad: self.elevator.angle_rad(),
                rudder_rad: self.rudder.angle_rad(),
            },
            wind_ned_m_s: wind,
            ext_force_body_n: f_ext,
            ext_torque_body_nm: m_ext,
            rho_kg_m3: {
                let alt_msl_m = self.config.origin.alt_msl_m - body.pos_ned_m.z;
                self.density.density_kg_m3(&self.airframe.environment, alt_msl_m)
            },
            thrust_axes_body: Some(self.thrust_axes.2),
            induced_guess_m_s: self.aux.induced_velocity_m_s,
            thrust_axis_rates_body: axis_rates,
        };
        let m = &self.model;
        let (k1, aux) = m.derivative(&self.x, &inputs);
        let inputs = Inputs { induced_guess_m_s: aux.induced_velocity_m_s, ..inputs };
        match self.config.integrator {
            Integrator::Rk4 => {
                let k2 = m.derivative(&(self.x + k1 * (h / 2.0)), &inputs).0;
                let k3 = m.derivative(&(self.x + k2 * (h / 2.0)), &inputs).0;
                let k4 = m.derivative(&(self.x + k3 * h), &inputs).0;
                self.x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            }
            Integrator::Heun => {
                let k2 = m.derivative(&(self.x + k1 * h), &inputs).0;
                self.x += (k1 + k2) * (h / 2.0);
            }
        }
        let mut b = BodyState::unpack(&self.x);
        b.normalize();
        b.pack(&mut self.x);
        for i in 0..3 {
            self.x[BODY_STATES + i] = self.x[BODY_STATES + i].max(0.0);
        }
        // ESC power balance: battery current = sum of motor current x duty (U_a / V_batt).
        let batt_current: f64 = if v_batt > 0.0 {
            (0..3).map(|i| aux.motor_current_a[i] * self.applied_v[i] / v_batt).sum()
        } else {
            0.0
        };
        self.battery.draw(batt_current, h);
        self.gusts.update(h, aux.v_air_body_m_s.norm());
        self.aux = aux;
        self.physics_steps += 1;
        let (mut accel, mut gyro) = (aux.specific_force_body_m_s2, b.rates_body_rad_s);
        if let Some(v) = &mut self.vibration {
            let speeds = [self.x[BODY_STATES], self.x[BODY_STATES + 1], self.x[BODY_STATES + 2]];
            let signs = self.model.reaction_signs();
            let (va, vg) = v.advance(&speeds, &self.thrust_axes.2, &signs, h);
            accel += va;
            gyro += vg;
        }
        (accel, gyro)
    }

    /// Advance by `dt_s` (rounded to whole physics steps, at least one) holding `controls`
    /// (wire order). Out-of-range and NaN commands are clamped and counted.
    pub fn step(&mut self, controls: &[f32; 8], dt_s: f64) -> StepOutput {
        let c = self.sanitize(controls);
        let h = self.physics_dt_s();
        let n = ((dt_s / h).round() as u64).max(1);
        let mut acc = Vector3::zeros();
        let mut gyro = Vector3::zeros();
        for _ in 0..n {
            let t_s = self.physics_steps as f64 * h;
            let (a, w) = self.physics_step(&c, t_s);
            acc += a;
            gyro += w;
        }
        let body = BodyState::unpack(&self.x);
        let truth = SensorTruth {
            time_us: self.time_us(),
            accel_body_m_s2: acc / n as f64,
            gyro_body_rad_s: gyro / n as f64,
            pos_ned_m: body.pos_ned_m,
            vel_ned_m_s: body.vel_ned_m_s,
            attitude: body.attitude(),
            v_air_body_m_s: self.aux.v_air_body_m_s,
        };
        let (imu, baro, mag, airspeed, gps) = self.sensors.sample(&truth);
        StepOutput { imu, baro, mag, airspeed, gps }
    }

    /// Simulated time since the start (microseconds).
    pub fn time_us(&self) -> u64 {
        match self.us_per_physics_step {
            Some(us) => self.physics_steps * us,
            None => (self.physics_steps as f64 * 1e6 / self.config.physics_rate_hz).round() as u64,
        }
    }

    pub fn truth(&self) -> TruthState {
        if let Some(t) = self.truth_cache.get() {
            return t;
        }
        let t = self.compute_truth();
        self.truth_cache.set(Some(t));
        t
    }

    fn compute_truth(&self) -> TruthState {
        let b = BodyState::unpack(&self.x);
        let q = b.attitude();
        let (lat, lon, alt) = self.frame.to_geodetic(b.pos_ned_m.into());
        let va = self.aux.v_air_body_m_s;
        let mut rpm = [0.0; 3];
        for (i, r) in rpm.iter_mut().enumerate() {
            *r = crate::motor::Motor::rpm(self.x[BODY_STATES + i]);
        }
        TruthState {
            time_us: self.time_us(),
            position_ned_m: b.pos_ned_m.into(),
            velocity_ned_m_s: b.vel_ned_m_s.into(),
            attitude_quat: [q.w, q.i, q.j, q.k],
            euler_rad: euler_fast_rad(&q),
            rates_body_rad_s: b.rates_body_rad_s.into(),
            accel_body_m_s2: self.aux.specific_force_body_m_s2.into(),
            lat_deg: lat,
            lon_deg: lon,
            alt_msl_m: alt,
            airspeed_m_s: va.norm(),
            alpha_rad: fastmath::atan2(va.z, va.x),
            on_ground: self.aux.on_ground,
            motor_rpm: rpm,
            motor_current_a: self.aux.motor_current_a,
            battery_voltage_v: self.battery.voltage_v(),
            battery_remaining: self.battery.remaining(),
            front_tilt_rad: self.tilts.front_rad(),
            rear_tilt_rad: self.tilts.rear_rad(),
            thrust_n: self.aux.thrust_n,
            surfaces_rad: [
                self.aileron.angle_rad(),
                self.elevator.angle_rad(),
                self.rudder.angle_rad(),
            ],
            battery_current_a: self.battery.current_a(),
        }
    }

    /// Number of command values that were out of range or NaN so far.
    pub fn bad_controls(&self) -> u64 {
        self.bad_controls
    }

    /// Energy drawn from the battery since the start (Wh, at its terminals).
    pub fn energy_used_wh(&self) -> f64 {
        self.battery.energy_used_wh()
    }

    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }

    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The assembled equations of motion (for trim and checks).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// (NED linear, body angular) acceleration at the present state if `controls` were applied
    /// with every servo already at its commanded angle and the ESCs at their commanded voltage
    /// (for equilibrium and control-sign checks; does not advance anything).
    pub fn accelerations(&self, controls: &[f32; 8]) -> (Vector3<f64>, Vector3<f64>) {
        let c: Vec<f64> = (0..8)
            .map(|i| {
                let v = controls[i] as f64;
                if v.is_nan() {
                    NAN_VALUE
                } else {
                    v.clamp(CHANNEL_RANGE[i].0, CHANNEL_RANGE[i].1)
                }
            })
            .collect();
        let v_batt = self.battery.voltage_v();
        let mut applied = [0.0; 3];
        for i in 0..3 {
            applied[i] = self.model.motors[i].applied_voltage_v(c[i], v_batt);
        }
        let body = BodyState::unpack(&self.x);
        let inputs = Inputs {
            applied_v: applied,
            front_tilt_rad: self.tilts.front.target_rad(c[4]),
            rear_tilt_rad: self.tilts.rear.target_rad(c[3]),
            surfaces: Surfaces {
                aileron_rad: self.aileron.target_rad(c[5]),
                elevator_rad: self.elevator.target_rad(c[6]),
                rudder_rad: self.rudder.target_rad(c[7]),
            },
            wind_ned_m_s: Vector3::from(self.config.wind.steady_ned_m_s),
            rho_kg_m3: self.air_density(-body.pos_ned_m.z),
            ..Inputs::default()
        };
        let (dx, _) = self.model.derivative(&self.x, &inputs);
        (Vector3::new(dx[3], dx[4], dx[5]), Vector3::new(dx[10], dx[11], dx[12]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rigid_body::euler_rad;
    use crate::rng::Pcg32;

    #[test]
    fn fast_euler_angles_match_nalgebra_away_from_gimbal_lock() {
        let mut rng = Pcg32::new(5, 1);
        let mut worst = 0.0f64;
        for _ in 0..20_000 {
            let mut a = || std::f64::consts::PI * (2.0 * rng.uniform() - 1.0);
            let (roll, pitch, yaw) = (a(), 0.95 * a() / 2.0, a());
            let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
            let (f, r) = (euler_fast_rad(&q), euler_rad(&q));
            for i in 0..3 {
                let d = (f[i] - r[i] + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                worst = worst.max(d.abs());
            }
        }
        assert!(worst < 1e-13, "largest difference {worst:e} rad");
    }
}
