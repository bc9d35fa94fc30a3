//! 6-DoF rigid body (thesis eq. 3.1.5-3.1.7 with the full inertia tensor) and the RK4 step.
//!
//! State: NED position and velocity of the CoG, attitude quaternion (w,x,y,z, body -> NED),
//! body rates. Forces and torques come in body axes about the CoG; gravity is added here.
//! Rotating rotors contribute their spin angular momentum `h_body` (gyroscopic coupling).

use nalgebra::{Matrix3, Quaternion, SVector, UnitQuaternion, Vector3};

/// Mass and inertia about the CoG in body axes.
#[derive(Clone, Debug)]
pub struct MassModel {
    pub mass_kg: f64,
    pub inertia: Matrix3<f64>,
    pub inertia_inv: Matrix3<f64>,
}

impl MassModel {
    /// Inertia with the product Ixz (the thesis's sign convention: the tensor holds +Ixz
    /// off the diagonal, eq. 3.1.8).
    pub fn new(mass_kg: f64, ixx: f64, iyy: f64, izz: f64, ixz: f64) -> MassModel {
        let inertia = Matrix3::new(ixx, 0.0, ixz, 0.0, iyy, 0.0, ixz, 0.0, izz);
        let inertia_inv = inertia.try_inverse().expect("inertia tensor is invertible");
        MassModel { mass_kg, inertia, inertia_inv }
    }
}

/// Rigid-body state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_m_s: Vector3<f64>,
    /// Body -> NED rotation (kept unit by `normalize`).
    pub quat: Quaternion<f64>,
    pub rates_body_rad_s: Vector3<f64>,
}

/// Number of scalars a `BodyState` packs into.
pub const BODY_STATES: usize = 13;

impl BodyState {
    pub fn at_rest(pos_ned_m: Vector3<f64>, attitude: UnitQuaternion<f64>) -> BodyState {
        BodyState {
            pos_ned_m,
            vel_ned_m_s: Vector3::zeros(),
            quat: *attitude.quaternion(),
            rates_body_rad_s: Vector3::zeros(),
        }
    }

    pub fn attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(self.quat)
    }

    pub fn normalize(&mut self) {
        self.quat = *self.attitude().quaternion();
    }

    pub fn pack<const N: usize>(&self, x: &mut SVector<f64, N>) {
        x.fixed_rows_mut::<3>(0).copy_from(&self.pos_ned_m);
        x.fixed_rows_mut::<3>(3).copy_from(&self.vel_ned_m_s);
        x[6] = self.quat.w;
        x[7] = self.quat.i;
        x[8] = self.quat.j;
        x[9] = self.quat.k;
        x.fixed_rows_mut::<3>(10).copy_from(&self.rates_body_rad_s);
    }

    pub fn unpack<const N: usize>(x: &SVector<f64, N>) -> BodyState {
        BodyState {
            pos_ned_m: x.fixed_rows::<3>(0).into_owned(),
            vel_ned_m_s: x.fixed_rows::<3>(3).into_owned(),
            quat: Quaternion::new(x[6], x[7], x[8], x[9]),
            rates_body_rad_s: x.fixed_rows::<3>(10).into_owned(),
        }
    }

    /// Rotational kinetic energy 0.5 w^T I w.
    pub fn rotational_energy_j(&self, m: &MassModel) -> f64 {
        0.5 * self.rates_body_rad_s.dot(&(m.inertia * self.rates_body_rad_s))
    }

    /// Angular momentum of the body in NED axes.
    pub fn angular_momentum_ned(&self, m: &MassModel) -> Vector3<f64> {
        self.attitude() * (m.inertia * self.rates_body_rad_s)
    }
}

/// Time derivative of the body state (as a `BodyState` of rates). The quaternion derivative
/// uses the non-normalised quaternion; `normalize` after each step removes the drift.
pub fn derivative(
    x: &BodyState,
    m: &MassModel,
    force_body_n: &Vector3<f64>,
    torque_body_nm: &Vector3<f64>,
    h_rotors_body: &Vector3<f64>,
    gravity_m_s2: f64,
) -> BodyState {
    let q = x.attitude();
    let w = x.rates_body_rad_s;
    let acc = q * (force_body_n / m.mass_kg) + Vector3::new(0.0, 0.0, gravity_m_s2);
    let h = m.inertia * w + h_rotors_body;
    let wdot = m.inertia_inv * (torque_body_nm - w.cross(&h));
    let qdot = x.quat * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
    BodyState { pos_ned_m: x.vel_ned_m_s, vel_ned_m_s: acc, quat: qdot, rates_body_rad_s: wdot }
}

/// One classical Runge-Kutta 4 step of dx/dt = f(x).
pub fn rk4<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (h / 2.0)));
    let k3 = f(&(x + k2 * (h / 2.0)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// ZYX Euler angles (roll, pitch, yaw) of a body -> NED rotation.
pub fn euler_rad(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (r, p, y) = q.euler_angles();
    [r, p, y]
}
