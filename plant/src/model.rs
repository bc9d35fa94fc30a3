//! The assembled equations of motion: rigid body + three motor speeds, with rotor, aero,
//! ground, gravity and disturbance loads. `Simulation` integrates it; `trim` solves it.

use crate::aero::{Aero, Surfaces};
use crate::airframe::Airframe;
use crate::ground::Ground;
use crate::motor::Motor;
use crate::prop_wash::RotorFlow;
use crate::rigid_body::{self, BodyState, MassModel, BODY_STATES};
use crate::rotor::{self, Rotor, RotorLoads};
use nalgebra::{SVector, Vector3};

/// Rigid body (13) + motor speeds (3).
pub const STATES: usize = BODY_STATES + 3;
pub type StateVec = SVector<f64, STATES>;

/// Inputs held constant over one physics step.
#[derive(Clone, Copy, Debug, Default)]
pub struct Inputs {
    /// Voltage each ESC applies to its motor.
    pub applied_v: [f64; 3],
    pub front_tilt_rad: f64,
    pub rear_tilt_rad: f64,
    pub surfaces: Surfaces,
    /// Velocity of the air (steady wind + gusts), NED.
    pub wind_ned_m_s: Vector3<f64>,
    pub ext_force_body_n: Vector3<f64>,
    pub ext_torque_body_nm: Vector3<f64>,
    pub rho_kg_m3: f64,
    /// `rotor::thrust_axes` of the two tilts when the caller has them (the simulation computes
    /// them once per physics step, not once per integration stage); None: from the tilts.
    pub thrust_axes_body: Option<[Vector3<f64>; 3]>,
    /// Each rotor's induced velocity at a nearby state, where the Glauert iteration starts
    /// (`Rotor::loads_from`); 0: from the hover value.
    pub induced_guess_m_s: [f64; 3],
    /// Time derivative of each thrust axis in body axes while the tilts move
    /// (`rotor::thrust_axis_rates`): turning a spinning rotor's axis takes a gyroscopic torque.
    pub thrust_axis_rates_body: [Vector3<f64>; 3],
}

/// Quantities computed along with the derivative.
#[derive(Clone, Copy, Debug, Default)]
pub struct Aux {
    /// Non-gravitational force / mass, body axes.
    pub specific_force_body_m_s2: Vector3<f64>,
    pub thrust_n: [f64; 3],
    /// Shaft power of each rotor.
    pub shaft_power_w: [f64; 3],
    pub motor_current_a: [f64; 3],
    pub on_ground: bool,
    pub v_air_body_m_s: Vector3<f64>,
    pub cl_wing: f64,
    pub torque_body_nm: Vector3<f64>,
    pub induced_velocity_m_s: [f64; 3],
}

#[derive(Clone, Debug)]
pub struct Model {
    pub mass: MassModel,
    pub motors: [Motor; 3],
    pub rotors: [Rotor; 3],
    pub aero: Aero,
    pub ground: Ground,
    hubs_m: [Vector3<f64>; 3],
    signs: [f64; 3],
    gravity_m_s2: f64,
}

impl Model {
    pub fn new(af: &Airframe) -> Model {
        let m = &af.mass;
        let front = Motor::new(&af.front_propulsion, &af.esc);
        let rear = Motor::new(&af.rear_propulsion, &af.esc);
        let front_rotor = Rotor::new(&af.front_propulsion);
        Model {
            mass: MassModel::new(m.total_kg(), m.ixx_kg_m2, m.iyy_kg_m2, m.izz_kg_m2, m.ixz_kg_m2),
            motors: [front.clone(), front, rear],
            rotors: [front_rotor.clone(), front_rotor, Rotor::new(&af.rear_propulsion)],
            aero: Aero::new(af),
            ground: Ground::new(&af.ground, af.mass.cog_m),
            hubs_m: rotor::hub_positions_m(af),
            signs: rotor::reaction_signs(af),
            gravity_m_s2: af.environment.gravity_m_s2,
        }
    }

    pub fn gravity_m_s2(&self) -> f64 {
        self.gravity_m_s2
    }

    /// Each rotor's spin sense (`rotor::reaction_signs`).
    pub fn reaction_signs(&self) -> [f64; 3] {
        self.signs
    }

    /// Loads of rotor `i` at speed `speed` with the body's air velocity `v_air_body` and rates
    /// `rates` (the hub's own velocity `rates x r` adds to the inflow).
    pub fn rotor_loads(
        &self,
        i: usize,
        speed_rad_s: f64,
        v_air_body_m_s: &Vector3<f64>,
        rates_body_rad_s: &Vector3<f64>,
        axis: &Vector3<f64>,
        rho_kg_m3: f64,
    ) -> RotorLoads {
        let v_hub = v_air_body_m_s + rates_body_rad_s.cross(&self.hubs_m[i]);
        self.rotors[i].loads(speed_rad_s, &v_hub, axis, rho_kg_m3)
    }

    /// dx/dt and the auxiliary outputs at state `x` under inputs `u`.
    pub fn derivative(&self, x: &StateVec, u: &Inputs) -> (StateVec, Aux) {
        let body = BodyState::unpack(x);
        let q = body.attitude();
        let w = body.rates_body_rad_s;
        let v_air_body = q.inverse() * (body.vel_ned_m_s - u.wind_ned_m_s);
        let axes = u
            .thrust_axes_body
            .unwrap_or_else(|| rotor::thrust_axes(u.front_tilt_rad, u.rear_tilt_rad));
        let mut dmotor = [0.0; 3];
        let mut aux = Aux { v_air_body_m_s: v_air_body, ..Aux::default() };
        let mut h_rotors = Vector3::zeros();
        let mut force = u.ext_force_body_n;
        let mut torque = u.ext_torque_body_nm;
        // Without slipstreams the aerodynamics do not depend on the rotors: worked out first,
        // their long dependency chains overlap the rotors' in the CPU (added in the same order
        // as with slipstreams, after the rotors).
        let wash = self.aero.has_prop_wash();
        let dry_aero = (!wash)
            .then(|| self.aero.loads_in_wash(&v_air_body, &w, &u.surfaces, u.rho_kg_m3, None));
        let mut flows = [RotorFlow::default(); 3];
        for i in 0..3 {
            let motor = &self.motors[i];
            let speed = x[BODY_STATES + i].max(0.0);
            // `rotor_loads` with the Glauert iteration's warm start.
            let v_hub = v_air_body + w.cross(&self.hubs_m[i]);
            let loads = self.rotors[i].loads_from(
                speed,
                &v_hub,
                &axes[i],
                u.rho_kg_m3,
                u.induced_guess_m_s[i],
            );
            let thrust = loads.thrust_n;
            let load = loads.torque_nm;
            let acc = motor.acceleration_rad_s2(speed, u.applied_v[i], load);
            dmotor[i] = acc;
            // Body reacts to the motor torque J w' + load along the spin axis (-sign * axis).
            let reaction = motor.inertia_kg_m2 * acc + load;
            let fi = axes[i] * thrust + loads.h_force_body_n;
            force += fi;
            torque += self.hubs_m[i].cross(&fi) + axes[i] * (self.signs[i] * reaction);
            // The rotor's spin momentum h_i = -sign J w axis turned by the tilt: the body takes
            // -J w d(-sign axis)/dt (the part of -dh_i/dt that the reaction above leaves).
            torque += u.thrust_axis_rates_body[i] * (self.signs[i] * motor.inertia_kg_m2 * speed);
            h_rotors += axes[i] * (-self.signs[i] * motor.inertia_kg_m2 * speed);
            if wash {
                flows[i] = RotorFlow {
                    hub_m: self.hubs_m[i],
                    axis: axes[i],
                    v_hub_m_s: v_hub,
                    induced_velocity_m_s: loads.induced_velocity_m_s,
                    radius_m: self.rotors[i].radius_m,
                };
            }
            aux.thrust_n[i] = thrust;
            aux.shaft_power_w[i] = loads.shaft_power_w;
            aux.induced_velocity_m_s[i] = loads.induced_velocity_m_s;
            aux.motor_current_a[i] = if speed > 0.0 || u.applied_v[i] > 0.0 {
                motor.current_a(speed, u.applied_v[i])
            } else {
                0.0
            };
        }
        let aero = dry_aero.unwrap_or_else(|| {
            self.aero.loads_in_wash(&v_air_body, &w, &u.surfaces, u.rho_kg_m3, Some(&flows))
        });
        aux.cl_wing = aero.cl_wing;
        force += aero.force_body_n;
        torque += aero.torque_body_nm;

        let contact = self.ground.loads(&body.pos_ned_m, &body.vel_ned_m_s, &q, &w);
        force += contact.force_body_n;
        torque += contact.torque_body_nm;
        aux.on_ground = contact.in_contact;
        aux.specific_force_body_m_s2 = force / self.mass.mass_kg;
        aux.torque_body_nm = torque;

        let d = rigid_body::derivative(
            &body,
            &self.mass,
            &force,
            &torque,
            &h_rotors,
            self.gravity_m_s2,
        );
        let mut dx = StateVec::zeros();
        d.pack(&mut dx);
        for i in 0..3 {
            dx[BODY_STATES + i] = dmotor[i];
        }
        (dx, aux)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// In vacuum (no rotor or air loads) with the motors held at their speeds, the body's
    /// angular acceleration is the rigid body's with the rotors' spin momentum h = sum -s J W n
    /// (I w' = -w x (I w + h)) plus the torque of turning that momentum with the tilts,
    /// -dh/dt = sum s J W dn/dt: the gyroscopic terms against first principles.
    #[test]
    fn gyroscopic_torque_of_the_spinning_rotors_for_body_and_tilt_rates() {
        let mut af = Airframe::pacflyer();
        af.environment.air_density_scale = 0.0;
        let model = Model::new(&af);
        let rates = Vector3::new(0.3, -0.2, 0.5);
        let speeds = [500.0, 520.0, 700.0];
        let (front, rear) = (0.7, 0.1);
        let (front_rate, rear_rate) = (0.785, -5.2);
        let body = BodyState {
            pos_ned_m: Vector3::new(0.0, 0.0, -100.0),
            vel_ned_m_s: Vector3::zeros(),
            quat: *UnitQuaternion::identity().quaternion(),
            rates_body_rad_s: rates,
        };
        let mut x = StateVec::zeros();
        body.pack(&mut x);
        let mut applied = [0.0; 3];
        for i in 0..3 {
            x[BODY_STATES + i] = speeds[i];
            applied[i] = model.motors[i].voltage_for_load_v(speeds[i], 0.0);
        }
        let axes = rotor::thrust_axes(front, rear);
        let axis_rates = rotor::thrust_axis_rates(front, rear, front_rate, rear_rate);
        let u = Inputs {
            applied_v: applied,
            front_tilt_rad: front,
            rear_tilt_rad: rear,
            rho_kg_m3: 0.0,
            thrust_axis_rates_body: axis_rates,
            ..Inputs::default()
        };
        let (dx, _) = model.derivative(&x, &u);
        let wdot = Vector3::new(dx[10], dx[11], dx[12]);
        let signs = rotor::reaction_signs(&af);
        let j = [
            af.front_propulsion.inertia_kg_m2,
            af.front_propulsion.inertia_kg_m2,
            af.rear_propulsion.inertia_kg_m2,
        ];
        let (mut h, mut tilt_torque) = (Vector3::zeros(), Vector3::zeros());
        for i in 0..3 {
            h += axes[i] * (-signs[i] * j[i] * speeds[i]);
            tilt_torque += axis_rates[i] * (signs[i] * j[i] * speeds[i]);
            // The motors are held: no spin-up reaction.
            assert!(
                dx[BODY_STATES + i].abs() < 1e-6,
                "motor {i} accelerates {}",
                dx[BODY_STATES + i]
            );
        }
        let i_body = model.mass.inertia;
        let want = -rates.cross(&(i_body * rates + h)) + tilt_torque;
        let got = i_body * wdot;
        assert!((got - want).norm() < 1e-9, "{got} against {want}");
        // The axis rates are the tilt derivatives of the axes (central difference).
        let e = 1e-6;
        let (p, m) =
            (rotor::thrust_axes(front + e, rear + e), rotor::thrust_axes(front - e, rear - e));
        for i in 0..3 {
            let rate = if i < 2 { front_rate } else { rear_rate };
            let fd = (p[i] - m[i]) / (2.0 * e) * rate;
            assert!((fd - axis_rates[i]).norm() < 1e-6, "axis {i}: {fd} against {}", axis_rates[i]);
        }
        // Tilting the counter-rotating front pair together: their gyroscopic torques cancel.
        let pair =
            axis_rates[0] * (signs[0] * j[0] * 1.0) + axis_rates[1] * (signs[1] * j[1] * 1.0);
        assert!(pair.norm() < 1e-15);
        // The rear servo's full slew at the hover speed pitches with J W rate.
        let kick = (axis_rates[2] * (signs[2] * j[2] * speeds[2])).norm();
        assert!((kick - j[2] * speeds[2] * rear_rate.abs()).abs() < 1e-12);
    }
}
