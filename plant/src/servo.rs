//! Servo: command -> angle map over the travel (thesis table 3.2) and a slew-rate limit.

use crate::airframe::ServoParams;

#[derive(Clone, Debug)]
pub struct Servo {
    params: ServoParams,
    angle_rad: f64,
}

impl Servo {
    pub fn new(params: &ServoParams) -> Servo {
        Servo { params: params.clone(), angle_rad: 0.0 }
    }

    /// Target angle for a command, piecewise linear through (cmd_min, deg_at_min), (0, 0),
    /// (cmd_max, deg_at_max); the command is clamped to its range.
    pub fn target_rad(&self, cmd: f64) -> f64 {
        let p = &self.params;
        let c = cmd.clamp(p.cmd_min, p.cmd_max);
        let deg = if c >= 0.0 {
            if p.cmd_max > 0.0 {
                c / p.cmd_max * p.deg_at_max
            } else {
                0.0
            }
        } else if p.cmd_min < 0.0 {
            c / p.cmd_min * p.deg_at_min
        } else {
            0.0
        };
        deg.to_radians()
    }

    /// Inverse of `target_rad` (for initial trim states).
    pub fn command_for_rad(&self, angle_rad: f64) -> f64 {
        let p = &self.params;
        let deg = angle_rad.to_degrees();
        let c = if deg >= 0.0 {
            if p.deg_at_max != 0.0 {
                deg / p.deg_at_max * p.cmd_max
            } else {
                0.0
            }
        } else if p.deg_at_min != 0.0 {
            deg / p.deg_at_min * p.cmd_min
        } else {
            0.0
        };
        c.clamp(p.cmd_min, p.cmd_max)
    }

    /// Move towards the commanded angle for `dt_s` at most at the rated speed.
    pub fn update(&mut self, cmd: f64, dt_s: f64) {
        let target = self.target_rad(cmd);
        let max_step = self.params.rate_deg_s.to_radians() * dt_s;
        self.angle_rad += (target - self.angle_rad).clamp(-max_step, max_step);
    }

    /// Place the servo at an angle instantly (initial conditions).
    pub fn set_angle_rad(&mut self, angle_rad: f64) {
        self.angle_rad = angle_rad;
    }

    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Airframe;

    #[test]
    fn travel_asymmetry_and_rate_limit() {
        let af = Airframe::pacflyer();
        let mut e = Servo::new(&af.servos.elevator);
        assert!((e.target_rad(1.0).to_degrees() - 10.0).abs() < 1e-9);
        assert!((e.target_rad(-1.0).to_degrees() + 6.5).abs() < 1e-9);
        assert!((e.target_rad(7.0).to_degrees() - 10.0).abs() < 1e-9);
        assert!((e.command_for_rad(e.target_rad(-0.4)) + 0.4).abs() < 1e-12);
        // 300 deg/s: 10 deg takes 1/30 s.
        e.update(1.0, 0.01);
        assert!((e.angle_rad().to_degrees() - 3.0).abs() < 1e-9);
        for _ in 0..10 {
            e.update(1.0, 0.01);
        }
        assert!((e.angle_rad().to_degrees() - 10.0).abs() < 1e-9);
    }
}
