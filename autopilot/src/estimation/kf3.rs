//! A three-state Kalman filter per axis: position, velocity and accelerometer bias (earth
//! frame), driven by the measured acceleration. North and east share one covariance (same
//! models, same measurements), so the horizontal filter costs one covariance update for two
//! axes. Measurements are scalar (no matrix inverse): about 25 float operations each; the
//! prediction is about 60 and runs at the outer-loop rate.

/// Symmetric 3x3 covariance stored in full for simple indexing (36 bytes).
pub type Cov3 = [[f32; 3]; 3];

pub const POS: usize = 0;
pub const VEL: usize = 1;
pub const BIAS: usize = 2;

/// Process noise of one prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProcessNoise {
    /// Acceleration white noise, m/s^2.
    pub accel: f32,
    /// Accelerometer bias random walk, m/s^3 (per sqrt s).
    pub bias: f32,
}

/// Advance one axis state `x = [p, v, b]` with acceleration `a` over `dt_s`.
#[inline]
pub fn predict_state(x: &mut [f32; 3], a: f32, dt_s: f32) {
    let acc = a - x[BIAS];
    x[POS] += (x[VEL] + 0.5 * acc * dt_s) * dt_s;
    x[VEL] += acc * dt_s;
}

/// Advance the covariance: P = F P F^T + Q, F = [[1, dt, -dt^2/2], [0, 1, -dt], [0, 0, 1]].
pub fn predict_cov(p: &mut Cov3, dt_s: f32, q: &ProcessNoise) {
    let dt = dt_s;
    let h = -0.5 * dt * dt;
    // A = F P
    let mut a = [[0.0f32; 3]; 3];
    for c in 0..3 {
        a[0][c] = p[0][c] + dt * p[1][c] + h * p[2][c];
        a[1][c] = p[1][c] - dt * p[2][c];
        a[2][c] = p[2][c];
    }
    // P = A F^T
    for r in 0..3 {
        let (a0, a1, a2) = (a[r][0], a[r][1], a[r][2]);
        p[r][0] = a0 + dt * a1 + h * a2;
        p[r][1] = a1 - dt * a2;
        p[r][2] = a2;
    }
    let qa = q.accel * q.accel;
    p[0][0] += qa * dt * dt * dt * (1.0 / 3.0);
    p[0][1] += qa * dt * dt * 0.5;
    p[1][0] += qa * dt * dt * 0.5;
    p[1][1] += qa * dt;
    p[2][2] += q.bias * q.bias * dt;
}

/// Kalman gain for a direct measurement of state `i` with noise variance `r`, and the
/// covariance update. Apply the gain to each axis sharing `p` with [`apply`].
pub fn gain_and_update(p: &mut Cov3, i: usize, r: f32) -> [f32; 3] {
    let s = p[i][i] + r;
    if s <= 0.0 {
        return [0.0; 3];
    }
    let inv = 1.0 / s;
    let k = [p[0][i] * inv, p[1][i] * inv, p[2][i] * inv];
    let row = p[i];
    for (r_i, k_r) in k.iter().enumerate() {
        for c in 0..3 {
            p[r_i][c] -= k_r * row[c];
        }
    }
    k
}

/// x += K * innovation.
#[inline]
pub fn apply(x: &mut [f32; 3], k: &[f32; 3], innovation: f32) {
    for (xi, ki) in x.iter_mut().zip(k) {
        *xi += ki * innovation;
    }
}

/// Initial covariance: position and velocity sigmas, bias sigma.
pub fn initial_cov(pos_sigma: f32, vel_sigma: f32, bias_sigma: f32) -> Cov3 {
    [
        [pos_sigma * pos_sigma, 0.0, 0.0],
        [0.0, vel_sigma * vel_sigma, 0.0],
        [0.0, 0.0, bias_sigma * bias_sigma],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_accelerometer_bias_from_position_fixes() {
        // True vehicle at rest; accelerometer reads a 0.2 m/s^2 bias.
        let mut x = [0.0f32; 3];
        let mut p = initial_cov(1.0, 0.5, 0.3);
        let q = ProcessNoise { accel: 0.3, bias: 0.005 };
        for step in 0..3000 {
            predict_state(&mut x, 0.2, 0.02);
            predict_cov(&mut p, 0.02, &q);
            if step % 10 == 0 {
                let k = gain_and_update(&mut p, POS, 0.25);
                let y = -x[POS];
                apply(&mut x, &k, y);
                let k = gain_and_update(&mut p, VEL, 0.01);
                let y = -x[VEL];
                apply(&mut x, &k, y);
            }
        }
        assert!((x[BIAS] - 0.2).abs() < 0.02, "{x:?}");
        assert!(x[POS].abs() < 0.05 && x[VEL].abs() < 0.02, "{x:?}");
        assert!(p[0][1] - p[1][0] == 0.0 || (p[0][1] - p[1][0]).abs() < 1e-6);
    }
}
