//! The two tilt actuators: the front tilt mechanism (both front rotors, 0 = up .. 90 deg =
//! forward, rate limited) and the rear tilt servo (thesis alpha, +-15 deg).
//!
//! Sign convention (the mixer must match): a positive rear tilt command gives a positive alpha,
//! which turns the rear thrust towards body -y; that pushes the tail left and gives a positive
//! (nose-right) yaw torque +L_b F_rear sin(alpha), the `+L_b` entry of the thesis mixer.

use crate::airframe::Servos;
use crate::servo::Servo;

#[derive(Clone, Debug)]
pub struct Tilts {
    pub front: Servo,
    pub rear: Servo,
}

impl Tilts {
    pub fn new(servos: &Servos) -> Tilts {
        Tilts { front: Servo::new(&servos.front_tilt), rear: Servo::new(&servos.rear_tilt) }
    }

    /// Advance both actuators towards wire commands 4 (front) and 3 (rear).
    pub fn update(&mut self, front_cmd: f64, rear_cmd: f64, dt_s: f64) {
        self.front.update(front_cmd, dt_s);
        self.rear.update(rear_cmd, dt_s);
    }

    pub fn front_rad(&self) -> f64 {
        self.front.angle_rad()
    }

    pub fn rear_rad(&self) -> f64 {
        self.rear.angle_rad()
    }
}
